#include "foeground/eval/sequences.h"

#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

namespace foeground::eval {
namespace {

namespace fs = std::filesystem;

fs::path Fresh(const std::string& name) {
  const fs::path p = fs::path(FOEGROUND_BINARY_DIR) / "eval_sequences_test" / name;
  fs::remove_all(p);
  fs::create_directories(p);
  return p;
}

void WriteMask(const fs::path& p, int value) {
  cv::imwrite(p.string(), cv::Mat(4, 6, CV_8U, cv::Scalar(value)));
}

TEST(FindGroundTruth, SynthLayoutIsNumberedFromZero) {
  const fs::path root = Fresh("synth");
  fs::create_directories(root / "groundtruth");
  WriteMask(root / "groundtruth/gt000000.png", 0);
  WriteMask(root / "groundtruth/gt000001.png", 255);
  std::ofstream(root / "truth.jsonl") << "{\"frame\": 0}\n";
  const GroundTruthSequence gt = FindGroundTruth(root.string());
  EXPECT_EQ(gt.format, GtFormat::kCdnet);
  EXPECT_EQ(gt.file_index_offset, 0);
  ASSERT_EQ(gt.masks.size(), 2u);
  EXPECT_EQ(fs::path(gt.masks.at(1)).filename(), "gt000001.png");
  EXPECT_FALSE(gt.truth_path.empty());
  EXPECT_TRUE(gt.roi.empty());
}

TEST(FindGroundTruth, CdnetLayoutIsNumberedFromOneWithRoi) {
  const fs::path root = Fresh("cdnet");
  fs::create_directories(root / "groundtruth");
  for (int i = 1; i <= 3; ++i) {
    WriteMask(root / ("groundtruth/gt00000" + std::to_string(i) + ".png"), 0);
  }
  cv::Mat roi(4, 6, CV_8U, cv::Scalar(255));
  roi.col(0).setTo(0);
  cv::imwrite((root / "ROI.bmp").string(), roi);
  std::ofstream(root / "temporalROI.txt") << "2 3\n";
  for (const fs::path& arg : {root, root / "groundtruth"}) {
    const GroundTruthSequence gt = FindGroundTruth(arg.string());
    EXPECT_EQ(gt.file_index_offset, 1);
    ASSERT_EQ(gt.masks.size(), 3u);
    // gt000001.png is the first input frame = frame 0.
    EXPECT_EQ(fs::path(gt.masks.at(0)).filename(), "gt000001.png");
    EXPECT_EQ(gt.masks.count(3), 0u);
    ASSERT_FALSE(gt.roi.empty()) << arg;
    EXPECT_EQ(cv::countNonZero(gt.roi), 4 * 5);
    ASSERT_TRUE(gt.temporal_roi.has_value());
    EXPECT_EQ(gt.temporal_roi->first, 1);
    EXPECT_EQ(gt.temporal_roi->second, 2);
  }
}

TEST(FindGroundTruth, DavisFolderOrItsParent) {
  const fs::path parent = Fresh("davis");
  fs::create_directories(parent / "bear");
  WriteMask(parent / "bear/00000.png", 0);
  WriteMask(parent / "bear/00001.png", 3);
  for (const fs::path& arg : {parent / "bear", parent}) {
    const GroundTruthSequence gt = FindGroundTruth(arg.string());
    EXPECT_EQ(gt.format, GtFormat::kDavis);
    EXPECT_EQ(gt.file_index_offset, 0);
    EXPECT_EQ(gt.masks.size(), 2u);
    // Any non-zero label is foreground.
    const cv::Mat m = ReadGroundTruthMask(gt, gt.masks.at(1));
    EXPECT_EQ(cv::countNonZero(m == kGtForeground), 24);
  }
  fs::create_directories(parent / "cat");
  WriteMask(parent / "cat/00000.png", 0);
  EXPECT_THROW(FindGroundTruth(parent.string()), std::runtime_error);  // ambiguous
  EXPECT_THROW(FindGroundTruth(Fresh("empty").string()), std::runtime_error);
  EXPECT_THROW(FindGroundTruth((parent / "missing").string()), std::runtime_error);
}

TEST(ReadGroundTruthMask, MapsCdnetLabels) {
  const fs::path root = Fresh("labels");
  fs::create_directories(root / "groundtruth");
  cv::Mat m(1, 6, CV_8U);
  const unsigned char values[6] = {0, 50, 85, 170, 255, 200};
  for (int i = 0; i < 6; ++i) m.at<unsigned char>(0, i) = values[i];
  cv::imwrite((root / "groundtruth/gt000000.png").string(), m);
  const GroundTruthSequence gt = FindGroundTruth(root.string());
  const cv::Mat r = ReadGroundTruthMask(gt, gt.masks.at(0));
  const unsigned char expected[6] = {kGtBackground, kGtIgnore,     kGtIgnore,
                                     kGtIgnore,     kGtForeground, kGtForeground};
  for (int i = 0; i < 6; ++i) EXPECT_EQ(r.at<unsigned char>(0, i), expected[i]) << i;
  GtReadOptions o;
  o.shadow_is_background = true;
  EXPECT_EQ(ReadGroundTruthMask(gt, gt.masks.at(0), o).at<unsigned char>(0, 1), kGtBackground);
}

TEST(ReadPredictedFrames, ParsesTheRunFormat) {
  const fs::path root = Fresh("frames");
  std::ofstream(root / "frames.jsonl")
      << R"({"frame": 1, "foe": [480.5, 216], "speed_kmh": 39.5, "n_vectors": 10, "n_static": 7, "n_moving": 2, "n_outlier": 1, "objects": [{"box": [1, 2, 3, 4], "id": 7}]})"
      << "\n"
      << R"({"frame": 2, "foe": null, "speed_kmh": null, "n_vectors": 0, "n_static": 0, "n_moving": 0, "n_outlier": 0, "objects": []})"
      << "\n";
  const auto frames = ReadPredictedFrames((root / "frames.jsonl").string());
  ASSERT_EQ(frames.size(), 2u);
  EXPECT_EQ(frames[0].frame, 1);
  ASSERT_TRUE(frames[0].foe.has_value());
  EXPECT_DOUBLE_EQ(frames[0].foe->x(), 480.5);
  EXPECT_DOUBLE_EQ(*frames[0].speed_kmh, 39.5);
  EXPECT_EQ(frames[0].n_moving, 2);
  ASSERT_EQ(frames[0].objects.size(), 1u);
  EXPECT_DOUBLE_EQ(frames[0].objects[0].h, 4.0);
  EXPECT_FALSE(frames[1].foe.has_value());
  EXPECT_FALSE(frames[1].speed_kmh.has_value());
  std::ofstream(root / "bad.jsonl") << R"({"frame": 1, "foe": [1]})"
                                    << "\n";
  EXPECT_THROW(ReadPredictedFrames((root / "bad.jsonl").string()), std::runtime_error);
}

TEST(ReadVectorsCsv, ParsesRowsAndRejectsBadLabels) {
  const fs::path root = Fresh("vectors");
  std::ofstream(root / "vectors.csv") << "frame,track_id,x0,y0,x1,y1,label\n"
                                      << "1,5,10.5,20,11.5,21,moving\n"
                                      << "1,6,1,2,3,4,outlier\n";
  const auto v = ReadVectorsCsv((root / "vectors.csv").string());
  ASSERT_EQ(v.size(), 2u);
  EXPECT_EQ(v[0].track_id, 5);
  EXPECT_EQ(v[0].label, VectorLabel::kMoving);
  EXPECT_DOUBLE_EQ(v[0].p1.x(), 11.5);
  EXPECT_EQ(v[1].label, VectorLabel::kOutlier);
  std::ofstream(root / "bad.csv") << "frame,track_id,x0,y0,x1,y1,label\n1,5,1,2,3,4,walking\n";
  EXPECT_THROW(ReadVectorsCsv((root / "bad.csv").string()), std::runtime_error);
  std::ofstream(root / "nohdr.csv") << "1,5,1,2,3,4,moving\n";
  EXPECT_THROW(ReadVectorsCsv((root / "nohdr.csv").string()), std::runtime_error);
}

}  // namespace
}  // namespace foeground::eval
