#include "foeground/detect/mask_refine.h"

#include <gtest/gtest.h>

#include <algorithm>

#include <opencv2/imgproc.hpp>
#include <random>
#include <stdexcept>
#include <vector>

namespace foeground {
namespace {

// A frame with a textured two-tone background (sky over road) and a uniform object: the
// intensities differ by far more than the texture's noise, so the object's outline is the only
// strong edge inside it.
struct Scene {
  cv::Mat image;   // CV_8UC3
  cv::Mat object;  // CV_8UC1 0/255: the true object
};

Scene MakeScene(cv::Size size, const cv::Rect& object, const cv::Scalar& object_colour,
                const cv::Scalar& sky, const cv::Scalar& road, unsigned seed) {
  Scene s;
  s.image.create(size, CV_8UC3);
  s.image.rowRange(0, size.height / 2).setTo(sky);
  s.image.rowRange(size.height / 2, size.height).setTo(road);
  cv::theRNG().state = seed;
  cv::Mat signed_noise(size, CV_16SC3), image16;
  cv::randn(signed_noise, cv::Scalar::all(0), cv::Scalar::all(4));
  s.image.convertTo(image16, CV_16SC3);
  image16 += signed_noise;
  image16.convertTo(s.image, CV_8UC3);  // saturating
  s.image(object).setTo(object_colour);
  s.object = cv::Mat::zeros(size, CV_8UC1);
  s.object(object).setTo(255);
  return s;
}

int Errors(const cv::Mat& a, const cv::Mat& b) { return cv::countNonZero(a != b); }

const cv::Size kSize(320, 240);
const cv::Rect kCar(130, 110, 60, 40);  // straddles the horizon (row 120)

// The hull of a car's tracks that also took in background tracks above it (the bleed seen on
// the synthetic straight scene): a wedge from the car's top up into the sky.
cv::Mat BledMask() {
  cv::Mat mask = cv::Mat::zeros(kSize, CV_8UC1);
  const std::vector<cv::Point> hull = {{130, 150}, {189, 150}, {189, 110},
                                       {175, 70},  {145, 70},  {130, 110}};
  cv::fillConvexPoly(mask, hull, 255);
  return mask;
}

TEST(RefineMaskByAppearance, CutsTheHullBackToTheObject) {
  const Scene s = MakeScene(kSize, kCar, {40, 40, 200}, {230, 200, 160}, {90, 90, 90}, 1);
  cv::Mat mask = BledMask();
  const int before = Errors(mask, s.object);
  MaskRefineScratch scratch;
  RefineMaskByAppearance(s.image, {}, {}, MaskRefineOptions(), &scratch, &mask);
  // The outline may be off by a pixel all round: at most the perimeter's worth of errors.
  const int perimeter = 2 * (kCar.width + kCar.height);
  ASSERT_GT(before, 1500);  // the wedge: 1869 px
  EXPECT_LE(Errors(mask, s.object), perimeter) << "before " << before;
}

// The same cut at full resolution (a box within max_box_px: factor 1, the write-back's own path).
TEST(RefineMaskByAppearance, BoxesWithinTheBoundAreCutAtFullResolution) {
  const Scene s = MakeScene(kSize, kCar, {40, 40, 200}, {230, 200, 160}, {90, 90, 90}, 1);
  cv::Mat mask = BledMask();
  const int before = Errors(mask, s.object);
  MaskRefineOptions options;
  options.max_box_px = options.max_frame_px = 20000;
  MaskRefineScratch scratch;
  MaskRefineReport report;
  RefineMaskByAppearance(s.image, {}, {}, options, &scratch, &mask, &report);
  ASSERT_EQ(report.factors.size(), 1u);
  EXPECT_EQ(report.factors[0], 1);
  EXPECT_LE(report.boxes[0].area(), options.max_box_px);
  const int perimeter = 2 * (kCar.width + kCar.height);
  EXPECT_LE(Errors(mask, s.object), perimeter) << "before " << before;
  // Nothing outside the box is touched.
  cv::Mat outside = mask.clone();
  outside(report.boxes[0]).setTo(0);
  EXPECT_EQ(cv::countNonZero(outside), 0);
}

TEST(RefineMaskByAppearance, TrimsAHaloOfDiscsAroundTheObject) {
  const Scene s = MakeScene(kSize, kCar, {40, 40, 200}, {230, 200, 160}, {90, 90, 90}, 2);
  cv::Mat mask;
  cv::dilate(s.object, mask, cv::getStructuringElement(cv::MORPH_ELLIPSE, {13, 13}));
  MaskRefineScratch scratch;
  RefineMaskByAppearance(s.image, {}, {}, MaskRefineOptions(), &scratch, &mask);
  EXPECT_LE(Errors(mask, s.object), 2 * (kCar.width + kCar.height));
}

TEST(RefineMaskByAppearance, AnObjectLeavingTheFrameKeepsItsPixelsAtTheEdge) {
  // The box's border is fixed background only inside the frame: at the frame's edge the object
  // goes on.
  // Touches the left and bottom edges (240 rows).
  const Scene s =
      MakeScene(kSize, {0, 150, 60, 90}, {40, 40, 200}, {230, 200, 160}, {90, 90, 90}, 7);
  cv::Mat mask;
  cv::dilate(s.object, mask, cv::getStructuringElement(cv::MORPH_ELLIPSE, {13, 13}));
  MaskRefineScratch scratch;
  RefineMaskByAppearance(s.image, {}, {}, MaskRefineOptions(), &scratch, &mask);
  EXPECT_LE(Errors(mask, s.object), 60 + 90);  // its two inner sides, a pixel each
  EXPECT_EQ(cv::countNonZero(mask.col(0)), 90);
  EXPECT_EQ(cv::countNonZero(mask.row(kSize.height - 1)), 60);
}

TEST(RefineMaskByAppearance, UsesColourWhereGrayLevelsAreEqual) {
  // Object and road of (nearly) one gray level, different hues: only colour separates them.
  const cv::Scalar red(40, 40, 200), grayish(88, 88, 88);
  cv::Mat probe(1, 2, CV_8UC3), probe_gray;
  probe.at<cv::Vec3b>(0, 0) = cv::Vec3b(40, 40, 200);
  probe.at<cv::Vec3b>(0, 1) = cv::Vec3b(88, 88, 88);
  cv::cvtColor(probe, probe_gray, cv::COLOR_BGR2GRAY);
  ASSERT_NEAR(probe_gray.at<unsigned char>(0, 0), probe_gray.at<unsigned char>(0, 1), 2);
  const cv::Rect low_car(130, 150, 60, 40);  // all on the road
  const Scene s = MakeScene(kSize, low_car, red, {230, 200, 160}, grayish, 3);
  cv::Mat halo;
  cv::dilate(s.object, halo, cv::getStructuringElement(cv::MORPH_ELLIPSE, {13, 13}));
  MaskRefineScratch scratch;
  cv::Mat colour_mask = halo.clone(), gray_mask = halo.clone(), gray;
  cv::cvtColor(s.image, gray, cv::COLOR_BGR2GRAY);
  RefineMaskByAppearance(s.image, {}, {}, MaskRefineOptions(), &scratch, &colour_mask);
  RefineMaskByAppearance(gray, {}, {}, MaskRefineOptions(), &scratch, &gray_mask);
  const int perimeter = 2 * (low_car.width + low_car.height);
  EXPECT_LE(Errors(colour_mask, s.object), perimeter);
  EXPECT_GT(Errors(gray_mask, s.object), 2 * perimeter);
}

TEST(RefineMaskByAppearance, SeedsFixTheirLabels) {
  // A static track inside the object is background around it, whatever its colour says; a
  // moving track in the bled wedge keeps a foreground disc there.
  const Scene s = MakeScene(kSize, kCar, {40, 40, 200}, {230, 200, 160}, {90, 90, 90}, 4);
  cv::Mat mask = BledMask();
  MaskRefineOptions options;
  options.seed_radius_px = 2;
  const cv::Point static_track(160, 130), moving_track(160, 85);
  MaskRefineScratch scratch;
  RefineMaskByAppearance(s.image, {moving_track}, {static_track}, options, &scratch, &mask);
  EXPECT_EQ(mask.at<unsigned char>(static_track), 0);
  EXPECT_EQ(mask.at<unsigned char>(moving_track), 255);
  EXPECT_EQ(mask.at<unsigned char>(moving_track + cv::Point(2, 0)), 255);
  EXPECT_EQ(mask.at<unsigned char>(140, 140), 255);  // the object elsewhere is kept
}

// A car whose grey cabin is the colour of the grey wall around it, outlined by a dark frame,
// over a red body: the region is the car, exactly. Every cabin pixel's colour is likelier in
// the surroundings (all wall) than in the region (two thirds cabin), so GrabCut's energy gives
// the cabin to the background; the region prior keeps it, once enough moving tracks vouch for
// the region.
TEST(RefineMaskByAppearance, RegionPriorKeepsPixelsOfAmbiguousColour) {
  const cv::Rect car(130, 80, 60, 60), body(132, 120, 56, 18), cabin(132, 82, 56, 38);
  const cv::Scalar wall(128, 128, 128);
  Scene s = MakeScene(kSize, body, {40, 40, 200}, wall, wall, 7);
  // The frame: the car's outermost 2 px, black.
  cv::Mat frame_mask = cv::Mat::zeros(kSize, CV_8UC1);
  frame_mask(car).setTo(255);
  frame_mask(cv::Rect(car.x + 2, car.y + 2, car.width - 4, car.height - 4)).setTo(0);
  s.image.setTo(cv::Scalar::all(0), frame_mask);
  const std::vector<cv::Point> seeds = {
      {140, 125}, {150, 130}, {160, 125}, {170, 130}, {180, 125}};  // on the body
  auto cabin_kept = [&](double prior, size_t num_seeds) {
    cv::Mat mask = cv::Mat::zeros(kSize, CV_8UC1);
    mask(car).setTo(255);
    MaskRefineOptions options;
    options.max_box_px = options.max_frame_px = 20000;
    options.region_prior = prior;
    MaskRefineScratch scratch;
    const std::vector<cv::Point> used(seeds.begin(), seeds.begin() + num_seeds);
    RefineMaskByAppearance(s.image, used, {}, options, &scratch, &mask);
    EXPECT_GE(cv::countNonZero(mask(body)), body.area() * 95 / 100);  // the body stays
    return cv::countNonZero(mask(cabin)) / static_cast<double>(cabin.area());
  };
  ASSERT_EQ(MaskRefineOptions().region_prior_min_seeds, 5);
  EXPECT_GT(cabin_kept(0.7, 5), 0.95);
  EXPECT_LT(cabin_kept(0.0, 5), 0.05);
  EXPECT_LT(cabin_kept(0.7, 4), 0.05);  // too few tracks: no prior
}

TEST(RefineMaskByAppearance, LargeBoxesAreCutAtReducedResolution) {
  // The region's box (the 220 x 140 px halo grown by a quarter of its larger side, clipped to
  // the frame) is cut at most 2000 px: factor 7 (the report says), so the outline may be off
  // by a few pixels all round. The margin is set: the factor follows from it.
  const cv::Rect big(60, 60, 200, 120);
  const Scene s = MakeScene(kSize, big, {40, 40, 200}, {230, 200, 160}, {90, 90, 90}, 5);
  cv::Mat halo;
  cv::dilate(s.object, halo, cv::getStructuringElement(cv::MORPH_ELLIPSE, {21, 21}));
  MaskRefineOptions options;
  options.margin_fraction = 0.25;
  options.max_box_px = 2000;
  options.max_frame_px = 2000;
  MaskRefineScratch scratch;
  MaskRefineReport report;
  cv::Mat mask = halo.clone();
  RefineMaskByAppearance(s.image, {}, {}, options, &scratch, &mask, &report);
  ASSERT_EQ(report.factors.size(), 1u);
  EXPECT_EQ(report.factors[0], 7);
  const int perimeter = 2 * (big.width + big.height);
  EXPECT_LT(Errors(mask, s.object), Errors(halo, s.object) / 2);
  EXPECT_LE(Errors(mask, s.object), 4 * perimeter);
}

// At a reduced resolution the cut's pixel is a block of factor x factor pixels, also where the
// box is no multiple of the factor: the outline is then off by less than one block on every side,
// the far ones included.
TEST(RefineMaskByAppearance, ReducedCutIsOffByLessThanOneBlockOnEverySide) {
  const cv::Size size(400, 300);
  // From mid-frame to the bottom right, where the box is clipped and the object's far edges lie
  // close to the box's.
  for (const cv::Point& corner : {cv::Point(71, 63), cv::Point(120, 150), cv::Point(181, 160),
                                  cv::Point(193, 168), cv::Point(195, 171)}) {
    const cv::Rect object(corner.x, corner.y, 203, 127);
    const Scene s = MakeScene(size, object, {40, 40, 200}, {230, 200, 160}, {90, 90, 90}, 7);
    cv::Mat halo;
    cv::dilate(s.object, halo, cv::getStructuringElement(cv::MORPH_ELLIPSE, {15, 15}));
    MaskRefineOptions options;
    options.max_box_px = 2000;
    options.max_frame_px = 2000;
    MaskRefineScratch scratch;
    MaskRefineReport report;
    cv::Mat mask = halo.clone();
    RefineMaskByAppearance(s.image, {}, {}, options, &scratch, &mask, &report);
    // One region, cut in one box at a reduction that brings it to at most max_box_px.
    ASSERT_EQ(report.factors.size(), 1u);
    const cv::Rect box = report.boxes[0];
    const int factor = report.factors[0];
    ASSERT_GE(factor, 3);
    EXPECT_TRUE(box.contains(cv::boundingRect(halo).tl()));
    // The smallest integer factor whose blocks bring the box to at most max_box_px of them.
    EXPECT_LE(box.area(), factor * factor * options.max_box_px);
    EXPECT_GT(box.area(), (factor - 1) * (factor - 1) * options.max_box_px);
    // Every wrong pixel lies within one block of the true outline.
    cv::Mat near_outline;
    cv::Mat outline = cv::Mat::zeros(size, CV_8UC1);
    cv::rectangle(outline, object, 255, 1);
    cv::dilate(outline, near_outline,
               cv::getStructuringElement(cv::MORPH_RECT, {2 * factor - 1, 2 * factor - 1}));
    const cv::Mat wrong = mask != s.object;
    EXPECT_EQ(cv::countNonZero(wrong & ~near_outline), 0)
        << "object at " << corner << ", box " << box << ", factor " << factor;
    EXPECT_GT(cv::countNonZero(mask & s.object), 0.95 * object.area());
  }
}

// Regions are cut in parallel, each into buffers of its own: the result is the OR of each
// region refined alone (with a frame budget that no box reaches, so that each box's reduction is
// its own either way), also where two regions' boxes overlap, and the same on every call.
TEST(RefineMaskByAppearance, RegionsCutInParallelGiveEachRegionsOwnCut) {
  const cv::Size size(480, 240);
  Scene s = MakeScene(size, kCar, {40, 40, 200}, {230, 200, 160}, {90, 90, 90}, 3);
  const std::vector<cv::Rect> cars = {
      kCar, {200, 112, 50, 34}, {330, 100, 110, 70}, {20, 120, 24, 16}};
  const std::vector<cv::Scalar> colours = {
      {40, 40, 200}, {30, 160, 30}, {200, 60, 60}, {20, 20, 20}};
  cv::Mat mask = cv::Mat::zeros(size, CV_8UC1);
  std::vector<cv::Mat> alone;
  for (size_t k = 0; k < cars.size(); ++k) {
    s.image(cars[k]).setTo(colours[k]);
    // Each region bleeds upwards into the sky, as BledMask's wedge.
    const cv::Rect bled(cars[k].x, cars[k].y - cars[k].height / 2, cars[k].width,
                        cars[k].height * 3 / 2);
    cv::Mat one = cv::Mat::zeros(size, CV_8UC1);
    one(bled).setTo(255);
    mask |= one;
    alone.push_back(one);
  }
  MaskRefineOptions options;
  options.max_box_px = 2000;  // the larger boxes are cut reduced
  options.max_frame_px = 1000000;
  MaskRefineScratch scratch;
  cv::Mat expected = cv::Mat::zeros(size, CV_8UC1);
  for (cv::Mat& one : alone) {
    RefineMaskByAppearance(s.image, {}, {}, options, &scratch, &one);
    expected |= one;
  }
  MaskRefineReport report;
  for (int call = 0; call < 5; ++call) {
    cv::Mat all = mask.clone();
    RefineMaskByAppearance(s.image, {}, {}, options, &scratch, &all, &report);
    ASSERT_EQ(report.boxes.size(), cars.size());
    EXPECT_EQ(Errors(all, expected), 0) << "call " << call;
  }
  // The comparison covers reduced and full-resolution cuts, and boxes that overlap.
  EXPECT_NE(std::count(report.factors.begin(), report.factors.end(), 1), 0);
  EXPECT_NE(
      std::count_if(report.factors.begin(), report.factors.end(), [](int f) { return f > 1; }), 0);
  bool overlap = false;
  for (size_t a = 0; a < report.boxes.size(); ++a) {
    for (size_t b = a + 1; b < report.boxes.size(); ++b) {
      overlap = overlap || !(report.boxes[a] & report.boxes[b]).empty();
    }
  }
  EXPECT_TRUE(overlap);
  // And the cut did its work: the sky above every car is gone.
  cv::Mat objects = cv::Mat::zeros(size, CV_8UC1);
  for (const cv::Rect& c : cars) objects(c).setTo(255);
  EXPECT_LT(Errors(expected, objects), Errors(mask, objects) / 4);
}

TEST(RefineMaskByAppearance, KeepsSmallRegionsAndEmptyMasks) {
  const Scene s = MakeScene(kSize, kCar, {40, 40, 200}, {230, 200, 160}, {90, 90, 90}, 6);
  cv::Mat mask = cv::Mat::zeros(kSize, CV_8UC1);
  MaskRefineScratch scratch;
  RefineMaskByAppearance(s.image, {}, {}, MaskRefineOptions(), &scratch, &mask);
  EXPECT_EQ(cv::countNonZero(mask), 0);
  // A 4x4 blob in the sky: below min_region_px (30), kept although it is sky.
  mask(cv::Rect(20, 20, 4, 4)).setTo(255);
  RefineMaskByAppearance(s.image, {}, {}, MaskRefineOptions(), &scratch, &mask);
  EXPECT_EQ(cv::countNonZero(mask), 16);
}

TEST(RefineMaskByAppearance, RejectsBadInputsAndOptions) {
  MaskRefineScratch scratch;
  cv::Mat mask = cv::Mat::zeros(kSize, CV_8UC1);
  EXPECT_THROW(RefineMaskByAppearance(cv::Mat(), {}, {}, {}, &scratch, &mask),
               std::invalid_argument);
  EXPECT_THROW(RefineMaskByAppearance(cv::Mat(kSize, CV_32FC1), {}, {}, {}, &scratch, &mask),
               std::invalid_argument);
  EXPECT_THROW(
      RefineMaskByAppearance(cv::Mat(cv::Size(10, 10), CV_8UC1), {}, {}, {}, &scratch, &mask),
      std::invalid_argument);
  auto message = [](MaskRefineOptions o) {
    try {
      o.Check();
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  MaskRefineOptions o;
  EXPECT_EQ(message(o), "");
  o.smoothness = 0.0;
  EXPECT_NE(message(o).find("smoothness"), std::string::npos);
  o = MaskRefineOptions();
  o.histogram_bins = 1;
  EXPECT_NE(message(o).find("histogram_bins"), std::string::npos);
  o = MaskRefineOptions();
  o.colour_bins = 64;
  EXPECT_NE(message(o).find("colour_bins"), std::string::npos);
  o = MaskRefineOptions();
  o.max_frame_px = o.max_box_px - 1;
  EXPECT_NE(message(o).find("max_frame_px"), std::string::npos);
  o = MaskRefineOptions();
  o.margin_px = 0;
  EXPECT_NE(message(o).find("margin_px"), std::string::npos);
  o = MaskRefineOptions();
  o.region_prior = -0.1;
  EXPECT_NE(message(o).find("region_prior"), std::string::npos);
  o = MaskRefineOptions();
  o.region_prior_min_seeds = -1;
  EXPECT_NE(message(o).find("region_prior_min_seeds"), std::string::npos);
}

}  // namespace
}  // namespace foeground
