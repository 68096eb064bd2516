#include "foeground/io/run_writer.h"

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

namespace foeground {
namespace {
namespace fs = std::filesystem;

std::string ReadText(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

FrameResult Result(int index) {
  FrameResult r;
  r.frame_index = index;
  r.mask = cv::Mat::zeros(48, 64, CV_8UC1);
  r.mask(cv::Rect(index, 5, 10, 10)).setTo(255);
  if (index > 0) {
    FlowVector v;
    v.track_id = index;
    v.p0 = {10.25, 20.5};
    v.p1 = {11.0 + index, 21.125};
    r.vectors.push_back(v);
    r.labels.push_back(VectorLabel::kMoving);
    r.p_moving.push_back(0.9);
    r.foe = Eigen::Vector2d(32.0, 24.0);
  }
  return r;
}

class RunWriterTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("foeground_rw_" + std::to_string(::testing::UnitTest::GetInstance()->random_seed()) +
            "_" + ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  // Writes 8 frames with queue_frames = queue into dir_/name; returns the per-frame write times
  // (recorded only when `record`).
  std::vector<double> WriteRun(const std::string& name, int queue, bool record = true) {
    RunWriterOptions o;
    o.write_video = false;
    o.queue_frames = queue;
    o.record_frame_ms = record;
    RunWriter writer((dir_ / name).string(), cv::Size(64, 48), o);
    for (int i = 0; i < 8; ++i) {
      cv::Mat frame(48, 64, CV_8UC3, cv::Scalar(i, 2 * i, 3 * i));
      writer.Write(frame, Result(i));
    }
    writer.Finish();
    return writer.frame_write_ms();
  }
  fs::path dir_;
};

// The writer thread writes the same bytes as writing on the caller's thread, and either times
// every frame it writes.
TEST_F(RunWriterTest, WriterThreadWritesTheSameFiles) {
  for (int queue : {0, 2}) {
    const std::vector<double> ms = WriteRun(queue == 0 ? "direct" : "threaded", queue);
    ASSERT_EQ(ms.size(), 8u) << queue;
    for (double t : ms) {
      EXPECT_GT(t, 0.0) << queue;  // a mask PNG written each time
      EXPECT_LT(t, 10000.0) << queue;
    }
  }
  EXPECT_TRUE(WriteRun("unrecorded", 2, /*record=*/false).empty());  // nothing kept unasked
  for (const char* f : {"frames.jsonl", "vectors.csv", "masks/000000.png", "masks/000007.png"}) {
    SCOPED_TRACE(f);
    const std::string a = ReadText(dir_ / "direct" / f);
    EXPECT_FALSE(a.empty());
    EXPECT_EQ(a, ReadText(dir_ / "threaded" / f));
  }
}

// A write failure on the writer thread reaches the caller (at a later Write or at Finish) as
// the same one-line error, and no finished-looking file is left.
TEST_F(RunWriterTest, WriterThreadFailureReachesTheCaller) {
  for (int queue : {0, 2}) {
    SCOPED_TRACE(queue);
    const fs::path out = dir_ / ("q" + std::to_string(queue));
    RunWriterOptions o;
    o.write_video = false;
    o.queue_frames = queue;
    std::string message;
    try {
      RunWriter writer(out.string(), cv::Size(64, 48), o);
      fs::remove_all(out / "masks");  // every mask write fails from now on
      for (int i = 0; i < 8; ++i) {
        writer.Write(cv::Mat(48, 64, CV_8UC3, cv::Scalar::all(0)), Result(i));
      }
      writer.Finish();
    } catch (const std::runtime_error& e) {
      message = e.what();
    }
    EXPECT_NE(message.find("000000.png: cannot write"), std::string::npos) << message;
    EXPECT_FALSE(fs::exists(out / "frames.jsonl"));
    EXPECT_FALSE(fs::exists(out / "frames.jsonl.tmp"));
  }
}

}  // namespace
}  // namespace foeground
