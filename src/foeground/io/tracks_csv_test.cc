#include "foeground/io/tracks_csv.h"

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>

#include <gtest/gtest.h>

namespace foeground {
namespace {
namespace fs = std::filesystem;

class TracksCsvTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("foeground_tracks_csv_" + std::to_string(getpid()));
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  std::string Write(const std::string& content) {
    const std::string path = (dir_ / "tracks.csv").string();
    std::ofstream(path, std::ios::trunc) << content;
    return path;
  }

  // The error message of reading `content`; fails the test when nothing is thrown.
  std::string ErrorOf(const std::string& content) {
    const std::string path = Write(content);
    try {
      ReadTracksCsv(path);
    } catch (const std::runtime_error& e) {
      const std::string what = e.what();
      EXPECT_EQ(what.find('\n'), std::string::npos) << "not one line: " << what;
      EXPECT_EQ(what.rfind(path, 0), 0u) << "does not start with the path: " << what;
      return what.substr(path.size());
    }
    ADD_FAILURE() << "no error for:\n" << content;
    return "";
  }

  fs::path dir_;
};

constexpr const char* kHeader = "frame,track_id,x,y\n";

TEST_F(TracksCsvTest, ReadsFramesInOrderWithTheirPoints) {
  const auto frames = ReadTracksCsv(Write(std::string(kHeader) + "0,7,10.5,20.25\n"
                                                                 "0,3,1e2,-4\n"
                                                                 "1,7,11,21\r\n"  // CRLF is fine
                                                                 "4, 3 ,100.5,0\n"));
  ASSERT_EQ(frames.size(), 3u);
  EXPECT_EQ(frames[0].frame, 0);
  ASSERT_EQ(frames[0].points.size(), 2u);
  EXPECT_EQ(frames[0].points[0].track_id, 7);
  EXPECT_DOUBLE_EQ(frames[0].points[0].p.x(), 10.5);
  EXPECT_DOUBLE_EQ(frames[0].points[0].p.y(), 20.25);
  EXPECT_EQ(frames[0].points[1].track_id, 3);
  EXPECT_DOUBLE_EQ(frames[0].points[1].p.x(), 100.0);
  EXPECT_DOUBLE_EQ(frames[0].points[1].p.y(), -4.0);
  EXPECT_EQ(frames[1].frame, 1);
  ASSERT_EQ(frames[1].points.size(), 1u);
  EXPECT_EQ(frames[2].frame, 4);  // frames may be skipped
  EXPECT_EQ(frames[2].points[0].track_id, 3);
  EXPECT_DOUBLE_EQ(frames[2].points[0].p.x(), 100.5);
}

TEST_F(TracksCsvTest, HeaderOnlyIsNoFrames) { EXPECT_TRUE(ReadTracksCsv(Write(kHeader)).empty()); }

TEST_F(TracksCsvTest, RejectsMissingOrWrongHeader) {
  EXPECT_NE(ErrorOf("0,1,2,3\n").find(":1: expected the header"), std::string::npos);
  EXPECT_NE(ErrorOf("frame,id,x,y\n").find(":1: expected the header"), std::string::npos);
  const std::string path = Write("");
  EXPECT_THROW(ReadTracksCsv(path), std::runtime_error);
}

TEST_F(TracksCsvTest, ReportsEachBadRowKindWithItsLineNumber) {
  const std::string ok = std::string(kHeader) + "0,1,10,10\n";  // lines 1-2
  struct Case {
    std::string row;
    std::string expected;
  };
  const Case cases[] = {
      {"1,2,abc,4", ":3: x: not a number: 'abc'"},
      {"1,2,3,4px", ":3: y: not a number: '4px'"},
      {"1.5,2,3,4", ":3: frame: not an integer: '1.5'"},
      {"1,two,3,4", ":3: track_id: not an integer: 'two'"},
      {"1,2,nan,4", ":3: x: must be finite"},
      {"1,2,3,inf", ":3: y: must be finite"},
      {"1,2,3,-inf", ":3: y: must be finite"},
      {"-1,2,3,4", ":3: frame: must be >= 0"},
      {"1,2,3", ":3: expected 4 columns (frame,track_id,x,y), got 3"},
      {"1,2,3,4,5", ":3: expected 4 columns (frame,track_id,x,y), got 5"},
      {"1,2,,4", ":3: x: not a number: ''"},
      {"", ":3: empty line"},
      {"0,1,5,5", ":3: track 1 appears twice in frame 0"},
  };
  for (const Case& c : cases) {
    const std::string error = ErrorOf(ok + c.row + "\n1,9,1,1\n");
    EXPECT_NE(error.find(c.expected), std::string::npos) << c.row << " -> " << error;
  }
}

// The optional aperture columns (what `run --write-tracks` writes): read into the
// observation's aperture, symmetric; absent columns give the identity.
TEST_F(TracksCsvTest, ReadsTheOptionalApertureColumns) {
  const auto frames =
      ReadTracksCsv(Write("frame,track_id,x,y,aperture_xx,aperture_xy,aperture_yy\n"
                          "0,7,10,20,1,0,1\n"
                          "1,7,11,21,25.5,-3,1.5\n"));
  ASSERT_EQ(frames.size(), 2u);
  EXPECT_EQ(frames[0].points[0].aperture, Eigen::Matrix2d::Identity());
  const Eigen::Matrix2d& a = frames[1].points[0].aperture;
  EXPECT_DOUBLE_EQ(a(0, 0), 25.5);
  EXPECT_DOUBLE_EQ(a(0, 1), -3.0);
  EXPECT_DOUBLE_EQ(a(1, 0), -3.0);
  EXPECT_DOUBLE_EQ(a(1, 1), 1.5);
  EXPECT_DOUBLE_EQ(frames[1].points[0].p.x(), 11.0);
  const auto plain = ReadTracksCsv(Write(std::string(kHeader) + "0,7,10,20\n"));
  EXPECT_EQ(plain[0].points[0].aperture, Eigen::Matrix2d::Identity());
}

TEST_F(TracksCsvTest, ReportsBadApertureValuesWithTheLineNumber) {
  const std::string ok =
      "frame,track_id,x,y,aperture_xx,aperture_xy,aperture_yy\n0,1,10,10,1,0,1\n";
  struct Case {
    std::string row;
    std::string expected;
  };
  const Case cases[] = {
      {"1,2,3,4,1,0", ":3: expected 7 columns"},
      {"1,2,3,4", ":3: expected 7 columns"},
      {"1,2,3,4,x,0,1", ":3: aperture_xx: not a number: 'x'"},
      {"1,2,3,4,1,nan,1", ":3: aperture_xy: must be finite"},
      {"1,2,3,4,1,0,inf", ":3: aperture_yy: must be finite"},
      {"1,2,3,4,0,0,1", ":3: aperture: must be positive definite"},
      {"1,2,3,4,1,2,1", ":3: aperture: must be positive definite"},  // det < 0
      {"1,2,3,4,-1,0,-1", ":3: aperture: must be positive definite"},
  };
  for (const Case& c : cases) {
    const std::string error = ErrorOf(ok + c.row + "\n");
    EXPECT_NE(error.find(c.expected), std::string::npos) << c.row << " -> " << error;
  }
  // A 7-column row under the 4-column header is an error, not silently truncated.
  EXPECT_NE(ErrorOf(std::string(kHeader) + "0,1,2,3,1,0,1\n")
                .find(":2: expected 4 columns (frame,track_id,x,y), got 7"),
            std::string::npos);
}

TEST_F(TracksCsvTest, RejectsUnsortedFramesWithTheLineNumber) {
  const std::string error = ErrorOf(std::string(kHeader) +
                                    "0,1,1,1\n"
                                    "2,1,1,1\n"
                                    "2,5,1,1\n"
                                    "1,1,1,1\n");
  EXPECT_NE(error.find(":5: frame 1 after frame 2: rows must be sorted by frame"),
            std::string::npos)
      << error;
}

// The in-memory entry point (for the fuzzer) is the file reader minus the file.
TEST_F(TracksCsvTest, ParseTracksCsvMatchesReadTracksCsv) {
  const std::string text = std::string(kHeader) + "0,7,10.5,20.25\n0,3,1e2,-4\n2,7,11,21\n";
  const auto from_file = ReadTracksCsv(Write(text));
  const auto from_text = ParseTracksCsv(text, "memory");
  ASSERT_EQ(from_text.size(), from_file.size());
  for (size_t i = 0; i < from_file.size(); ++i) {
    EXPECT_EQ(from_text[i].frame, from_file[i].frame);
    ASSERT_EQ(from_text[i].points.size(), from_file[i].points.size());
    for (size_t j = 0; j < from_file[i].points.size(); ++j) {
      EXPECT_EQ(from_text[i].points[j].track_id, from_file[i].points[j].track_id);
      EXPECT_EQ(from_text[i].points[j].p, from_file[i].points[j].p);
    }
  }
  try {
    ParseTracksCsv(std::string(kHeader) + "0,1,x,1\n", "memory");
    FAIL() << "no error";
  } catch (const std::runtime_error& e) {
    EXPECT_EQ(std::string(e.what()), "memory:2: x: not a number: 'x'");
  }
}

TEST_F(TracksCsvTest, SameTrackIdInDifferentFramesIsFine) {
  const auto frames = ReadTracksCsv(Write(std::string(kHeader) + "0,1,1,1\n1,1,2,2\n"));
  ASSERT_EQ(frames.size(), 2u);
}

TEST_F(TracksCsvTest, MissingFileNamesThePath) {
  const std::string path = (dir_ / "nope.csv").string();
  try {
    ReadTracksCsv(path);
    FAIL() << "no error";
  } catch (const std::runtime_error& e) {
    EXPECT_EQ(std::string(e.what()).rfind(path + ": ", 0), 0u) << e.what();
  }
}

TEST_F(TracksCsvTest, WritesOneRowPerVectorAtomically) {
  FrameResult first;  // no vectors: no rows
  first.frame_index = 3;
  FrameResult r;
  r.frame_index = 4;
  FlowVector a, b;
  a.track_id = 7;
  b.track_id = 12;
  r.vectors = {a, b};
  r.labels = {VectorLabel::kMoving, VectorLabel::kOutlier};
  r.p_moving = {0.875, 0.0};
  const std::string path = (dir_ / "labels.csv").string();
  std::ofstream(path) << "old content\n";
  WriteTrackLabelsCsv(path, {first, r});
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  EXPECT_EQ(ss.str(),
            "frame,track_id,label,p_moving\n"
            "4,7,moving,0.875000\n"
            "4,12,outlier,0.000000\n");
  EXPECT_FALSE(fs::exists(path + ".tmp"));
}

TEST_F(TracksCsvTest, UnwritableOutputThrowsNamingThePath) {
  const std::string path = (dir_ / "missing_dir" / "labels.csv").string();
  try {
    WriteTrackLabelsCsv(path, {});
    FAIL() << "no error";
  } catch (const std::runtime_error& e) {
    EXPECT_EQ(std::string(e.what()).rfind(path + ": ", 0), 0u) << e.what();
  }
}

}  // namespace
}  // namespace foeground
