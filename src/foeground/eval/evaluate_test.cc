#include "foeground/eval/evaluate.h"

#include <cmath>
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include "foeground/synth/synth.h"

namespace foeground::eval {
namespace {

namespace fs = std::filesystem;

fs::path Fresh(const std::string& name) {
  const fs::path p = fs::path(FOEGROUND_BINARY_DIR) / "eval_evaluate_test" / name;
  fs::remove_all(p);
  fs::create_directories(p);
  return p;
}

std::vector<synth::FrameTruth> TruthLines(const fs::path& p, const std::string& text) {
  std::ofstream(p) << text;
  return synth::ReadTruthJsonl(p.string());
}

TEST(EvaluateEgoMotion, FoeAndSpeedErrorsOnHandWrittenFiles) {
  const fs::path dir = Fresh("ego");
  const auto truth = TruthLines(dir / "truth.jsonl",
                                R"({"frame": 0, "foe": null, "speed_kmh": 40}
{"frame": 1, "foe": [100, 100], "speed_kmh": 40}
{"frame": 2, "foe": [100, 100], "speed_kmh": 40}
{"frame": 3, "foe": [100, 100], "speed_kmh": 20}
{"frame": 4, "foe": [100, 100], "speed_kmh": 0.5}
{"frame": 5, "foe": null, "speed_kmh": 0}
)");
  std::ofstream(dir / "frames.jsonl")
      << R"({"frame": 1, "foe": [103, 104], "speed_kmh": 44, "objects": []}
{"frame": 2, "foe": [100, 110], "speed_kmh": 38, "objects": []}
{"frame": 3, "foe": null, "speed_kmh": 21, "objects": []}
{"frame": 4, "foe": [100, 101], "speed_kmh": 1.5, "objects": []}
{"frame": 5, "foe": [7, 7], "speed_kmh": null, "objects": []}
)";
  const auto pred = ReadPredictedFrames((dir / "frames.jsonl").string());
  const EgoMotionEvaluation e = EvaluateEgoMotion(pred, truth, 1.0);
  // FOE errors 5, 10, 1 (frames 1, 2, 4).
  EXPECT_EQ(e.foe_frames, 3);
  EXPECT_DOUBLE_EQ(e.foe_median_px, 5.0);
  EXPECT_DOUBLE_EQ(e.foe_p90_px, 5.0 + 0.8 * 5.0);  // between 5 and 10
  EXPECT_DOUBLE_EQ(e.foe_mean_px, 16.0 / 3.0);
  EXPECT_EQ(e.foe_pred_null_truth_not, 1);  // frame 3
  EXPECT_EQ(e.foe_truth_null_pred_not, 1);  // frame 5
  // Speed errors 4, 2, 1, 1 km/h; percent 10, 5, 5 (frame 4 below 1 km/h is skipped).
  EXPECT_EQ(e.speed_frames, 4);
  EXPECT_DOUBLE_EQ(e.speed_median_abs_kmh, 1.5);
  EXPECT_EQ(e.speed_percent_frames, 3);
  EXPECT_DOUBLE_EQ(e.speed_median_abs_percent, 5.0);
  EXPECT_EQ(e.speed_pred_null_truth_not, 1);
}

TEST(EvaluateObjects, CountsMatchesMissesAndMissingFrames) {
  const fs::path dir = Fresh("objects");
  const auto truth = TruthLines(dir / "truth.jsonl",
                                R"({"frame": 0, "objects": [{"id": 1, "box": [0, 0, 10, 10]}]}
{"frame": 1, "objects": [{"id": 1, "box": [0, 0, 10, 10]}, {"id": 2, "box": [50, 50, 10, 10]}]}
{"frame": 2, "objects": [{"id": 1, "box": [0, 0, 10, 10]}]}
{"frame": 3, "objects": [{"id": 1, "box": [0, 0, 10, 10]}]}
)");
  std::vector<PredictedFrame> pred(2);
  pred[0].frame = 1;
  pred[0].objects = {{1, 0, 10, 10}, {100, 100, 5, 5}};  // hit (IoU 0.82), false alarm
  pred[1].frame = 2;
  pred[1].objects = {{5, 0, 10, 10}};  // IoU 1/3: miss + false alarm
  const ObjectEvaluation e = EvaluateObjects(pred, truth, 0.5);
  EXPECT_EQ(e.frames, 3);  // frame 0 is not scored
  EXPECT_EQ(e.frames_missing_prediction, 1);
  EXPECT_EQ(e.tp, 1);
  EXPECT_EQ(e.fp, 2);
  EXPECT_EQ(e.fn, 3);  // truth 2 in frame 1, frame 2, frame 3
  EXPECT_DOUBLE_EQ(e.precision, 1.0 / 3.0);
  EXPECT_DOUBLE_EQ(e.recall, 0.25);
}

// End to end on a small synthetic sequence: a "detector" that outputs the truth scores
// perfectly, and one frame without a prediction is counted as all background.
TEST(Evaluate, PerfectPredictionFromSyntheticTruth) {
  const fs::path gt_dir = Fresh("seq");
  synth::SynthOptions so;
  so.scenario = "crossing";
  so.frames = 4;
  so.width = 160;
  so.height = 90;
  so.out_dir = gt_dir.string();
  ASSERT_TRUE(synth::WriteSynthSequence(so).success);
  const auto truth = synth::ReadTruthJsonl((gt_dir / "truth.jsonl").string());

  const fs::path pred = Fresh("pred");
  fs::create_directories(pred / "masks");
  std::ofstream frames(pred / "frames.jsonl");
  std::ofstream vectors(pred / "vectors.csv");
  vectors << "frame,track_id,x0,y0,x1,y1,label\n";
  int64_t moving_vectors = 0;
  for (int i = 0; i < 3; ++i) {  // frame 3 deliberately missing
    char name[32];
    std::snprintf(name, sizeof(name), "gt%06d.png", i);
    const cv::Mat gt = cv::imread((gt_dir / "groundtruth" / name).string(), cv::IMREAD_GRAYSCALE);
    std::snprintf(name, sizeof(name), "%06d.png", i);
    cv::imwrite((pred / "masks" / name).string(), gt == 255);
    if (i == 0) continue;
    nlohmann::json j = {{"frame", i},
                        {"foe", {truth[i].foe->x() + 3.0, truth[i].foe->y() + 4.0}},
                        {"speed_kmh", *truth[i].speed_kmh * 1.1},
                        {"n_vectors", 0},
                        {"n_static", 0},
                        {"n_moving", 0},
                        {"n_outlier", 0},
                        {"objects", nlohmann::json::array()}};
    for (const auto& o : truth[i].objects) j["objects"].push_back({{"box", {o.x, o.y, o.w, o.h}}});
    frames << j.dump() << "\n";
    for (int y = 0; y < 90; y += 5) {
      for (int x = 0; x < 160; x += 5) {
        const unsigned char g = gt.at<unsigned char>(y, x);
        moving_vectors += g == 255;
        vectors << i << ",0," << x << "," << y << "," << x << "," << y << ","
                << (g == 255 ? "moving" : "static") << "\n";
      }
    }
  }
  frames.close();
  vectors.close();

  EvalOptions o;
  o.pred_dir = pred.string();
  o.gt_dir = gt_dir.string();
  const EvalReport r = Evaluate(o);
  ASSERT_TRUE(r.success) << r.error;
  EXPECT_EQ(r.masks.frames.size(), 4u);
  EXPECT_EQ(r.masks.frames_missing_prediction, 1);
  EXPECT_EQ(r.masks.counts.fp, 0);
  // Every true pixel of frames 0-2 found; frame 3's are all missed.
  char name[32];
  std::snprintf(name, sizeof(name), "gt%06d.png", 3);
  const cv::Mat gt3 = cv::imread((gt_dir / "groundtruth" / name).string(), cv::IMREAD_GRAYSCALE);
  EXPECT_EQ(r.masks.counts.fn, cv::countNonZero(gt3 == 255));
  EXPECT_GT(r.masks.counts.tp, 0);
  EXPECT_DOUBLE_EQ(r.masks.frames[1].metrics.f_measure, 1.0);
  EXPECT_DOUBLE_EQ(r.masks.metrics.precision, 1.0);
  ASSERT_TRUE(r.objects.has_value());
  EXPECT_EQ(r.objects->fp, 0);
  EXPECT_EQ(r.objects->frames_missing_prediction, 1);
  ASSERT_TRUE(r.ego.has_value());
  EXPECT_EQ(r.ego->foe_frames, 2);
  EXPECT_NEAR(r.ego->foe_median_px, 5.0, 1e-9);
  EXPECT_NEAR(r.ego->speed_median_abs_percent, 10.0, 1e-9);
  ASSERT_TRUE(r.vectors.has_value());
  EXPECT_EQ(r.vectors->counts.tp, moving_vectors);
  EXPECT_EQ(r.vectors->counts.fp, 0);
  EXPECT_EQ(r.vectors->counts.fn, 0);
  const nlohmann::json j = ReportToJson(r);
  EXPECT_EQ(j["masks"]["per_frame"].size(), 4u);
  EXPECT_EQ(j["masks"]["frames_missing_prediction"], 1);
  EXPECT_FALSE(FormatReport(r).empty());
}

TEST(Evaluate, ReportsMissingGroundTruthAsFailure) {
  EvalOptions o;
  o.pred_dir = Fresh("p2").string();
  o.gt_dir = Fresh("g2").string();
  const EvalReport r = Evaluate(o);
  EXPECT_FALSE(r.success);
  EXPECT_FALSE(r.error.empty());
  o.min_iou = 0.0;
  EXPECT_THROW(Evaluate(o), std::invalid_argument);
}

}  // namespace
}  // namespace foeground::eval
