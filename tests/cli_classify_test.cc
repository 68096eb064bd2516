// `foeground classify` end to end, and the key property of the issue: classifying the tracks
// that `foeground run` itself produced gives exactly run's labels (one classifier, two front
// doors).
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "cli_util.h"

namespace {
namespace fs = std::filesystem;

const std::string kSample = std::string(FOEGROUND_SOURCE_DIR) + "/data/udacity-highway";
const std::string kCalib = kSample + "/calib.yaml";

using foeground::cli_test::CommandResult;
using foeground::cli_test::RunCli;

std::vector<std::string> SplitCsv(const std::string& line) {
  std::vector<std::string> f;
  std::stringstream ss(line);
  std::string field;
  while (std::getline(ss, field, ',')) f.push_back(field);
  return f;
}

// One row of vectors.csv (frame,track_id,x0,y0,x1,y1,label), kept as text.
struct VectorRow {
  int frame = 0;
  std::string track_id, x0, y0, x1, y1, label;
};

std::vector<VectorRow> ReadVectors(const fs::path& path) {
  std::ifstream in(path);
  std::string line;
  std::getline(in, line);
  EXPECT_EQ(line, "frame,track_id,x0,y0,x1,y1,label");
  std::vector<VectorRow> rows;
  while (std::getline(in, line)) {
    const auto f = SplitCsv(line);
    EXPECT_EQ(f.size(), 7u) << line;
    if (f.size() != 7) continue;
    rows.push_back({std::stoi(f[0]), f[1], f[2], f[3], f[4], f[5], f[6]});
  }
  return rows;
}

// run's vectors as a front end's tracks: frame f holds the end points (x1, y1) of frame f's
// vectors, in vectors.csv order, then the start points (x0, y0) of frame f+1's vectors whose
// track has no vector at f (tracks born at f). vectors.csv chains (x0, y0 of frame f+1 = x1, y1
// of frame f for the same track), so this is exactly what run's tracker saw.
void WriteTracks(const std::vector<VectorRow>& rows, const fs::path& path) {
  std::map<int, std::vector<const VectorRow*>> by_frame;
  for (const VectorRow& r : rows) by_frame[r.frame].push_back(&r);
  const int last = by_frame.empty() ? -1 : by_frame.rbegin()->first;
  std::ofstream out(path);
  out << "frame,track_id,x,y\n";
  for (int f = 0; f <= last; ++f) {
    std::set<std::string> seen;
    for (const VectorRow* r : by_frame[f]) {
      out << f << ',' << r->track_id << ',' << r->x1 << ',' << r->y1 << '\n';
      seen.insert(r->track_id);
    }
    for (const VectorRow* r : by_frame[f + 1]) {
      if (!seen.count(r->track_id))
        out << f << ',' << r->track_id << ',' << r->x0 << ',' << r->y0 << '\n';
    }
  }
}

class CliClassifyTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("foeground_cli_classify_" + std::to_string(getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  // Runs `run --write-tracks` on the first 15 frames, then `classify` on the tracks.csv it
  // wrote; returns both. Also checks that tracks.csv holds exactly the points of vectors.csv,
  // in the order WriteTracks rebuilds them, plus each point's aperture.
  void RunAndClassify(const std::string& run_flags, const std::string& classify_flags,
                      std::vector<VectorRow>* vectors,
                      std::vector<std::vector<std::string>>* labels) {
    const fs::path out = dir_ / "run";
    fs::remove_all(out);
    const CommandResult run = RunCli("run " + kSample + "/test_video.mp4 --calib " + kCalib +
                                     " --max-frames 15 --no-video --write-tracks --out " +
                                     out.string() + " " + run_flags);
    ASSERT_EQ(run.exit_code, 0) << run.stderr_text;
    *vectors = ReadVectors(out / "vectors.csv");
    ASSERT_GT(vectors->size(), 1000u);
    WriteTracks(*vectors, dir_ / "from_vectors.csv");
    std::ifstream written(out / "tracks.csv"), rebuilt(dir_ / "from_vectors.csv");
    std::string a, b;
    std::getline(written, a);
    std::getline(rebuilt, b);
    EXPECT_EQ(a, "frame,track_id,x,y,aperture_xx,aperture_xy,aperture_yy");
    int rows = 0, anisotropic = 0;
    while (std::getline(rebuilt, b)) {
      ASSERT_TRUE(std::getline(written, a)) << "tracks.csv ends early, before: " << b;
      const std::vector<std::string> fa = SplitCsv(a), fb = SplitCsv(b);
      ASSERT_EQ(fa.size(), 7u) << a;
      ASSERT_EQ(std::vector<std::string>(fa.begin(), fa.begin() + 4), fb) << "row " << rows;
      anisotropic += fa[4] != "1" || fa[5] != "0" || fa[6] != "1";
      ++rows;
    }
    EXPECT_FALSE(std::getline(written, a)) << "tracks.csv has more rows: " << a;
    EXPECT_GT(anisotropic, rows / 2);  // real windows are never exactly isotropic
    const CommandResult cls =
        RunCli("classify --tracks " + (out / "tracks.csv").string() + " --calib " + kCalib +
               " --out " + (dir_ / "labels.csv").string() + " " + classify_flags);
    ASSERT_EQ(cls.exit_code, 0) << cls.stderr_text;
    std::ifstream in(dir_ / "labels.csv");
    std::string line;
    std::getline(in, line);
    ASSERT_EQ(line, "frame,track_id,label,p_moving");
    labels->clear();
    while (std::getline(in, line)) labels->push_back(SplitCsv(line));
  }

  fs::path dir_;
};

// Same rows in the same order, same labels.
void ExpectSameLabels(const std::vector<VectorRow>& vectors,
                      const std::vector<std::vector<std::string>>& labels, int* moving) {
  ASSERT_EQ(labels.size(), vectors.size());
  int differ = 0;
  *moving = 0;
  for (size_t i = 0; i < vectors.size(); ++i) {
    ASSERT_EQ(labels[i].size(), 4u);
    ASSERT_EQ(labels[i][0], std::to_string(vectors[i].frame)) << "row " << i;
    ASSERT_EQ(labels[i][1], vectors[i].track_id) << "row " << i;
    differ += labels[i][2] != vectors[i].label;
    *moving += vectors[i].label == "moving";
    const double p = std::stod(labels[i][3]);
    EXPECT_GE(p, 0.0);
    EXPECT_LE(p, 1.0);
  }
  EXPECT_EQ(differ, 0) << "of " << vectors.size() << " labels";
}

TEST_F(CliClassifyTest, GeometricLabelsEqualRunsOwnLabels) {
  std::vector<VectorRow> vectors;
  std::vector<std::vector<std::string>> labels;
  // run with its dense masks on (the default): dense flow shapes the mask only.
  RunAndClassify("--mode geometric", "--mode geometric", &vectors, &labels);
  int moving = 0;
  ExpectSameLabels(vectors, labels, &moving);
  EXPECT_GT(moving, 20);  // the clip has cars: the comparison covers moving labels too
  // And run with dense off labels exactly the same vectors the same way.
  std::vector<VectorRow> sparse;
  RunAndClassify("--mode geometric --no-dense", "", &sparse, &labels);
  ASSERT_EQ(sparse.size(), vectors.size());
  for (size_t i = 0; i < sparse.size(); ++i) ASSERT_EQ(sparse[i].label, vectors[i].label);
  ExpectSameLabels(sparse, labels, &moving);
}

TEST_F(CliClassifyTest, PaperLabelsEqualRunsOwnLabels) {
  std::vector<VectorRow> vectors;
  std::vector<std::vector<std::string>> labels;
  RunAndClassify("--mode paper", "--mode paper", &vectors, &labels);
  int moving = 0;
  ExpectSameLabels(vectors, labels, &moving);
  EXPECT_GT(moving, 20);
}

TEST_F(CliClassifyTest, OfflineGivesEachTrackOneLabel) {
  std::vector<VectorRow> vectors;
  std::vector<std::vector<std::string>> labels;
  RunAndClassify("", "--offline", &vectors, &labels);
  ASSERT_EQ(labels.size(), vectors.size());
  std::map<std::string, std::set<std::string>> per_track;
  int changed = 0;
  for (size_t i = 0; i < labels.size(); ++i) {
    if (labels[i][2] != "outlier") per_track[labels[i][1]].insert(labels[i][2]);
    changed += labels[i][2] != vectors[i].label;
  }
  for (const auto& [id, set] : per_track) EXPECT_EQ(set.size(), 1u) << "track " << id;
  EXPECT_GT(changed, 0);  // the causal labels do flicker on real footage
}

// The geometric tests are in units of the front end's flow noise (--flow-noise-px,
// --flow-noise-rel): told that the tracks are about three times noisier, the classifier calls
// far fewer of them moving. (The count, not each label: the object extent and the support rule
// make single labels depend on their neighbours'.)
TEST_F(CliClassifyTest, FlowNoiseIsTheFrontEndsAndScalesTheEvidence) {
  std::vector<VectorRow> vectors;
  std::vector<std::vector<std::string>> plain, noisy;
  const std::string hood = "--ignore-mask " + kSample + "/hood_mask.png";
  RunAndClassify(hood, "", &vectors, &plain);
  RunAndClassify(hood, "--flow-noise-px 1.0 --flow-noise-rel 0.08", &vectors, &noisy);
  ASSERT_EQ(plain.size(), noisy.size());
  int moving_plain = 0, moving_noisy = 0;
  for (size_t i = 0; i < plain.size(); ++i) {
    moving_plain += plain[i][2] == "moving";
    moving_noisy += noisy[i][2] == "moving";
  }
  std::printf("[ noise    ] moving labels: default %d, --flow-noise-px 1.0 %d\n", moving_plain,
              moving_noisy);
  EXPECT_GT(moving_plain, 20);
  EXPECT_LT(moving_noisy, 0.6 * moving_plain);  // measured: 1384 -> 549
}

void WriteFile(const fs::path& path, const std::string& text) { std::ofstream(path) << text; }

TEST_F(CliClassifyTest, BadRowIsOneLineWithLineNumberAndExitOne) {
  const fs::path tracks = dir_ / "bad.csv";
  WriteFile(tracks, "frame,track_id,x,y\n0,1,10,10\n1,1,nan,10\n");
  const CommandResult r = RunCli("classify --tracks " + tracks.string() + " --calib " + kCalib +
                                 " --out " + (dir_ / "out.csv").string());
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.stderr_text.find(tracks.string() + ":3: x: must be finite"), std::string::npos)
      << r.stderr_text;
  EXPECT_FALSE(fs::exists(dir_ / "out.csv"));
}

TEST_F(CliClassifyTest, UsageErrorsExitTwo) {
  const fs::path tracks = dir_ / "t.csv";
  WriteFile(tracks, "frame,track_id,x,y\n0,1,10,10\n1,1,11,10\n");
  const std::string base = "classify --tracks " + tracks.string() + " --calib " + kCalib +
                           " --out " + (dir_ / "out.csv").string();
  EXPECT_EQ(RunCli("classify --calib " + kCalib + " --out x.csv").exit_code, 2);
  EXPECT_EQ(RunCli(base + " --mode nonsense").exit_code, 2);
  EXPECT_EQ(RunCli(base + " --image-size 12x").exit_code, 2);
  const CommandResult mismatch = RunCli(base + " --image-size 640x480");
  EXPECT_EQ(mismatch.exit_code, 2);
  EXPECT_NE(mismatch.stderr_text.find("contradicts"), std::string::npos) << mismatch.stderr_text;
  EXPECT_EQ(RunCli(base + " --camera-height -1").exit_code, 2);
  for (const char* bad : {" --flow-noise-px 0", " --flow-noise-px nan", " --flow-noise-rel -0.1",
                          " --mode paper --flow-noise-px 0.5"}) {
    const CommandResult r = RunCli(base + bad);
    EXPECT_EQ(r.exit_code, 2) << bad;
    EXPECT_NE(r.stderr_text.find("--flow-noise"), std::string::npos)
        << bad << ": " << r.stderr_text;
  }
  EXPECT_EQ(RunCli(base + " --image-size 1280x720").exit_code, 0);
  EXPECT_TRUE(fs::exists(dir_ / "out.csv"));
  EXPECT_EQ(RunCli("classify --help").exit_code, 0);
}

}  // namespace
