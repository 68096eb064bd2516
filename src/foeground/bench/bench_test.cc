#include "foeground/bench/bench.h"

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include "foeground/baselines/test_scene.h"
#include "foeground/io/calibration.h"
#include "foeground/io/frame_source.h"

namespace foeground::bench {
namespace {
namespace fs = std::filesystem;

const std::string kSample = std::string(FOEGROUND_SOURCE_DIR) + "/data/udacity-highway";

TEST(ScaleCamera, ScalesIntrinsicsWithPixelCentres) {
  Camera c = Camera::Approximate(1280, 720);
  c.K(0, 2) = 639.5;  // the exact image centre in the pixel-centre convention
  c.K(1, 2) = 359.5;
  const Camera half = ScaleCamera(c, cv::Size(640, 360));
  EXPECT_EQ(half.width, 640);
  EXPECT_EQ(half.height, 360);
  EXPECT_DOUBLE_EQ(half.fx(), 640.0);
  EXPECT_DOUBLE_EQ(half.fy(), 640.0);
  // The centre stays the centre.
  EXPECT_DOUBLE_EQ(half.cx(), 319.5);
  EXPECT_DOUBLE_EQ(half.cy(), 179.5);
  const Camera same = ScaleCamera(c, cv::Size(1280, 720));
  EXPECT_TRUE(same.K.isApprox(c.K));
  Camera unknown = c;
  unknown.width = 0;
  EXPECT_THROW(ScaleCamera(unknown, cv::Size(640, 360)), std::invalid_argument);
}

TEST(BenchOptions, CheckNamesTheField) {
  BenchOptions o;
  EXPECT_THROW(o.Check(), std::invalid_argument);  // no input
  o.input = "x";
  o.frames = 1;
  try {
    o.Check();
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("frames"), std::string::npos);
  }
}

// Asking for timings must not change a single output of the pipeline.
TEST(PipelineTimings, DoNotChangeResults) {
  const Camera camera = LoadCalibration(kSample + "/calib.yaml").camera;
  for (DetectionMode mode : {DetectionMode::kGeometric, DetectionMode::kPaper}) {
    PipelineOptions options;
    options.mode = mode;
    const cv::Size size(camera.width, camera.height);
    Pipeline timed(camera, camera.camera_height_m, camera.fps, size, options);
    Pipeline plain(camera, camera.camera_height_m, camera.fps, size, options);
    std::unique_ptr<FrameSource> source = FrameSource::Open(kSample + "/test_video.mp4");
    cv::Mat frame;
    for (int i = 0; i < 6 && source->Read(&frame); ++i) {
      PipelineTimings t;
      const FrameResult a = timed.Process(frame, &t);
      const FrameResult b = plain.Process(frame);
      ASSERT_EQ(a.vectors.size(), b.vectors.size());
      EXPECT_EQ(a.labels, b.labels);
      EXPECT_EQ(a.p_moving, b.p_moving);
      EXPECT_EQ(a.foe.has_value(), b.foe.has_value());
      if (a.foe && b.foe) EXPECT_EQ(*a.foe, *b.foe);
      EXPECT_EQ(a.speed_kmh, b.speed_kmh);
      EXPECT_EQ(cv::countNonZero(a.mask != b.mask), 0);
      EXPECT_EQ(a.objects.size(), b.objects.size());
      EXPECT_EQ(t.classified, i > 0);
      EXPECT_GT(t.total_ms, 0.0);
      // The detection and the dense flow run on the helper thread while the vectors are
      // classified (PipelineOptions.concurrent_detection, concurrent_dense): the other stages
      // add up, they overlap them.
      const double stages = t.gray_ms + t.tracking_ms + t.ego_motion_ms + t.classification_ms +
                            t.dense_ms + t.masks_ms;
      EXPECT_LE(stages, t.total_ms * 1.0001);
      EXPECT_LE(t.detection_ms, t.total_ms * 1.0001);
      EXPECT_LE(t.dense_flow_ms, t.total_ms * 1.0001);
      if (i > 0) {
        EXPECT_GT(t.tracking_ms, 0.0);
        EXPECT_GT(t.ego_motion_ms, 0.0);
        EXPECT_GT(t.masks_ms, 0.0);
        EXPECT_EQ(t.dense_ms > 0.0, mode == DetectionMode::kGeometric);
        EXPECT_EQ(t.dense_flow_ms > 0.0, mode == DetectionMode::kGeometric);
      }
    }
  }
}

class RunBenchTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("foeground_bench_" + std::to_string(getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    test_scene::MovingSquareSceneOptions o;
    o.size = cv::Size(320, 180);
    o.square_side_px = 40;
    o.square_start_px = {60.0, 50.0};
    const test_scene::MovingSquareScene scene(o);
    for (int t = 0; t < 4; ++t) {
      cv::imwrite((dir_ / ("f" + std::to_string(t) + ".png")).string(), scene.Frame(t));
    }
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path dir_;
};

TEST_F(RunBenchTest, LoopsTheInputAndReportsEveryStage) {
  BenchOptions o;
  o.input = dir_.string();
  o.frames = 10;  // 4 frames: passes of 4, 4, 2
  const BenchResult r = RunBench(o);
  EXPECT_EQ(r.frames, 10);
  EXPECT_EQ(r.passes, 3);
  EXPECT_EQ(r.classified_frames, 10 - 3);  // the first frame of each pass has no flow
  EXPECT_EQ(r.size, cv::Size(320, 180));
  EXPECT_EQ(r.mode, "geometric");
  EXPECT_TRUE(r.dense);
  std::vector<std::string> names;
  for (const StageStats& s : r.stages) {
    names.push_back(s.name);
    EXPECT_GE(s.p95_ms, 0.0);
    EXPECT_GE(s.mean_ms, 0.0);
  }
  // Pipelined by default: decoding on its own thread, and the wait for it as a stage.
  EXPECT_TRUE(r.pipelined);
  EXPECT_EQ(names, (std::vector<std::string>{"decode", "wait", "gray", "tracking", "pyramid", "LK",
                                             "detection", "ego-motion", "classification",
                                             "dense flow", "dense", "masks/objects", "frame"}));
  // Tracking is its two parts, frame by frame (sums of the same samples; means to rounding).
  const auto stage = [&](const std::string& name) {
    for (const StageStats& s : r.stages) {
      if (s.name == name) return s;
    }
    ADD_FAILURE() << "no stage " << name;
    return StageStats();
  };
  EXPECT_NEAR(stage("tracking").mean_ms, stage("pyramid").mean_ms + stage("LK").mean_ms, 1e-9);
  EXPECT_GT(stage("pyramid").mean_ms, 0.0);
  EXPECT_GT(stage("LK").mean_ms, 0.0);
  EXPECT_GT(r.frames_per_s, 0.0);
  EXPECT_GT(r.peak_rss_mb, 1.0);
  EXPECT_GT(r.mean_vectors, 10.0);
  const nlohmann::json j = BenchResultToJson(r);
  EXPECT_EQ(j.at("frames").get<int>(), 10);
  EXPECT_TRUE(j.at("stages").contains("tracking"));
  EXPECT_TRUE(j.at("pipelined").get<bool>());
  EXPECT_TRUE(j.at("lookahead").get<bool>());
}

// Without pipelining the same frames and passes, decoding timed inline and no wait stage.
TEST_F(RunBenchTest, DecodesInlineWithoutPipelining) {
  BenchOptions o;
  o.input = dir_.string();
  o.frames = 10;
  o.pipeline_decode = false;
  o.lookahead = false;
  const BenchResult r = RunBench(o);
  EXPECT_FALSE(r.pipelined);
  EXPECT_FALSE(r.lookahead);
  EXPECT_EQ(r.frames, 10);
  EXPECT_EQ(r.passes, 3);
  EXPECT_EQ(r.classified_frames, 7);
  EXPECT_EQ(r.stages[0].name, "decode");
  EXPECT_EQ(r.stages[1].name, "gray");
}

// With a directory to write to, `run`'s outputs are written (every frame: the masks, the
// frames.jsonl line of each frame after the first, the vectors) and timed as the stage "write",
// on the writer thread when pipelined and on the processing thread when not; the sweep's rows
// write nothing.
TEST_F(RunBenchTest, WritesRunsOutputsWhenAsked) {
  for (bool pipelined : {true, false}) {
    SCOPED_TRACE(pipelined);
    const fs::path out = dir_ / (pipelined ? "out_pipelined" : "out_inline");
    BenchOptions o;
    o.input = dir_.string();
    o.frames = 6;  // 4 frames: passes of 4 and 2
    o.pipeline_decode = pipelined;
    o.write_dir = out.string();
    o.write_video = !pipelined;  // the video in one of the two
    const BenchResult r = RunBench(o);
    EXPECT_EQ(r.write_dir, out.string());
    ASSERT_GE(r.stages.size(), 2u);
    EXPECT_EQ(r.stages[r.stages.size() - 2].name, "write");  // before "frame"
    EXPECT_GT(r.stages[r.stages.size() - 2].mean_ms, 0.0);
    std::ifstream frames(out / "frames.jsonl");
    int lines = 0;
    for (std::string line; std::getline(frames, line);) ++lines;
    EXPECT_EQ(lines, 5);  // frame indices 1-5 (the second pass goes on counting)
    int masks = 0;
    for (const auto& entry : fs::directory_iterator(out / "masks"))
      masks += entry.is_regular_file();
    EXPECT_EQ(masks, 6);
    EXPECT_TRUE(fs::exists(out / "vectors.csv"));
    EXPECT_EQ(fs::exists(out / "overlay.mp4"), !pipelined);
    EXPECT_EQ(BenchResultToJson(r).at("write_dir"), out.string());
  }
  BenchOptions o;
  o.input = dir_.string();
  o.frames = 3;
  o.write_dir = (dir_ / "sweep").string();
  const std::vector<SweepRow> rows = RunSweep(o, {100}, {});
  ASSERT_EQ(rows.size(), 1u);
  EXPECT_TRUE(rows[0].result.write_dir.empty());
  EXPECT_FALSE(fs::exists(dir_ / "sweep"));
  EXPECT_TRUE(BenchResultToJson(rows[0].result).at("write_dir").is_null());
}

TEST_F(RunBenchTest, ResizesAndSweeps) {
  BenchOptions o;
  o.input = dir_.string();
  o.frames = 3;
  o.pipeline.mode = DetectionMode::kPaper;
  const std::vector<SweepRow> rows = RunSweep(o, {100, 200}, {cv::Size(160, 90)});
  ASSERT_EQ(rows.size(), 3u);
  EXPECT_EQ(rows[0].axis, "features");
  EXPECT_EQ(rows[0].result.max_features, 100);
  EXPECT_EQ(rows[1].result.max_features, 200);
  EXPECT_EQ(rows[2].axis, "resolution");
  EXPECT_EQ(rows[2].result.size, cv::Size(160, 90));
  EXPECT_EQ(rows[2].result.native_size, cv::Size(320, 180));
  EXPECT_EQ(rows[2].result.stages[2].name, "resize");  // after decode and wait
  EXPECT_FALSE(FormatSweep(rows).empty());
}

TEST_F(RunBenchTest, MissingInputIsARuntimeError) {
  BenchOptions o;
  o.input = (dir_ / "missing.mp4").string();
  EXPECT_THROW(RunBench(o), std::runtime_error);
}

}  // namespace
}  // namespace foeground::bench
