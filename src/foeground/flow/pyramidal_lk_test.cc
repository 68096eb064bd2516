#include "foeground/flow/pyramidal_lk.h"

#include <cstring>
#include <stdexcept>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>
#include <opencv2/video/tracking.hpp>

#include "foeground/core/test_textures.h"

namespace foeground {
namespace {

struct Pair {
  std::string name;
  cv::Mat prev, next;
};

// Image pairs with what LK meets in traffic: smooth texture moved by a sub-pixel shift, a zoom
// (expanding flow, tens of pixels at the border), noise (brightness that does not match), hard
// edges with flat areas (covariance sums far above 2^24, aperture-limited points).
std::vector<Pair> TestPairs() {
  std::vector<Pair> pairs;
  const cv::Mat texture = test_textures::SmoothTexture(cv::Size(400, 300), 2.0, 5, 60);
  {
    cv::Mat shifted;
    const cv::Mat m = (cv::Mat_<double>(2, 3) << 1, 0, 3.37, 0, 1, -1.81);
    cv::warpAffine(texture, shifted, m, texture.size(), cv::INTER_LINEAR, cv::BORDER_REFLECT);
    pairs.push_back({"shift", texture, shifted});
  }
  {
    cv::Mat zoomed;
    const double s = 1.08;
    const cv::Mat m = (cv::Mat_<double>(2, 3) << s, 0, (1 - s) * 210, 0, s, (1 - s) * 140);
    cv::warpAffine(texture, zoomed, m, texture.size(), cv::INTER_LINEAR, cv::BORDER_REFLECT);
    cv::Mat noise(texture.size(), CV_8SC1);
    cv::RNG rng(9);
    rng.fill(noise, cv::RNG::NORMAL, 0, 3);
    cv::Mat noisy;
    cv::add(zoomed, noise, noisy, cv::noArray(), CV_8U);
    pairs.push_back({"zoom+noise", texture, noisy});
  }
  {
    cv::Mat a(240, 320, CV_8UC1), b(240, 320, CV_8UC1);
    cv::RNG rng(3);
    rng.fill(a, cv::RNG::UNIFORM, 0, 256);
    rng.fill(b, cv::RNG::UNIFORM, 0, 256);
    cv::addWeighted(a, 0.7, b, 0.3, 0, b);
    pairs.push_back({"noise", a, b});
  }
  {
    cv::Mat board(260, 300, CV_8UC1);
    for (int y = 0; y < board.rows; ++y) {
      for (int x = 0; x < board.cols; ++x) {
        board.at<unsigned char>(y, x) = ((x / 11 + y / 11) % 2) ? 220 : 20;
      }
    }
    cv::circle(board, {150, 120}, 40, 255, -1);
    cv::Mat moved;
    const cv::Mat m = (cv::Mat_<double>(2, 3) << 1, 0.02, 2.6, -0.02, 1, 4.1);
    cv::warpAffine(board, moved, m, board.size(), cv::INTER_LINEAR, cv::BORDER_REPLICATE);
    pairs.push_back({"board", board, moved});
  }
  return pairs;
}

// Points on a grid, at random, on and beyond every border, with guesses near the truth, far off,
// and outside the image.
void TestPoints(const cv::Size& size, std::vector<cv::Point2f>* points,
                std::vector<cv::Point2f>* guesses) {
  cv::RNG rng(17);
  for (float y = 4.25f; y < size.height; y += 9.5f) {
    for (float x = 3.75f; x < size.width; x += 9.5f) points->emplace_back(x, y);
  }
  for (int i = 0; i < 300; ++i) {
    points->emplace_back(rng.uniform(-20.f, size.width + 20.f),
                         rng.uniform(-20.f, size.height + 20.f));
  }
  for (float t : {0.f, 0.5f, 1.f, 7.f, 7.5f}) {
    points->emplace_back(t, size.height * 0.5f);
    points->emplace_back(size.width - 1 - t, size.height * 0.5f);
    points->emplace_back(size.width * 0.5f, t);
    points->emplace_back(size.width * 0.5f, size.height - 1 - t);
  }
  for (size_t i = 0; i < points->size(); ++i) {
    const cv::Point2f& p = (*points)[i];
    const float spread = i % 7 == 0 ? 25.f : 2.f;
    guesses->emplace_back(p.x + rng.uniform(-spread, spread), p.y + rng.uniform(-spread, spread));
  }
}

bool SameBits(float a, float b) { return std::memcmp(&a, &b, sizeof(float)) == 0; }

// Positions, status and patch errors equal OpenCV's bit for bit, for windows that take the AVX2
// path (7, 15, 16 px) and the generic one (21, 9 x 17), one to three levels, with and without
// errors, and the iteration limits of the pipeline and OpenCV's defaults; with the AVX2 code and
// with the portable code alone.
class TrackPyramidalLKTest : public ::testing::TestWithParam<bool> {};

TEST_P(TrackPyramidalLKTest, MatchesOpenCv) {
  const bool use_avx2 = GetParam();
  long long compared = 0, tracked = 0;
  ResetPyramidalLKCounters();
  for (const Pair& pair : TestPairs()) {
    for (const cv::Size window :
         {cv::Size(15, 15), cv::Size(7, 7), cv::Size(16, 16), cv::Size(21, 21), cv::Size(9, 17)}) {
      for (int levels : {0, 2, 3}) {
        SCOPED_TRACE(pair.name + " window " + std::to_string(window.width) + "x" +
                     std::to_string(window.height) + " levels " + std::to_string(levels));
        std::vector<cv::Mat> prev_pyr, next_pyr;
        cv::buildOpticalFlowPyramid(pair.prev, prev_pyr, window, levels, true);
        cv::buildOpticalFlowPyramid(pair.next, next_pyr, window, levels, true);
        std::vector<cv::Point2f> points, guesses;
        TestPoints(pair.prev.size(), &points, &guesses);
        for (const cv::TermCriteria& criteria :
             {cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 30, 0.01),
              cv::TermCriteria(cv::TermCriteria::COUNT, 5, 0)}) {
          for (bool with_error : {true, false}) {
            std::vector<cv::Point2f> expected = guesses, got = guesses;
            std::vector<unsigned char> expected_status, got_status;
            std::vector<float> expected_error, got_error;
            if (with_error) {
              cv::calcOpticalFlowPyrLK(prev_pyr, next_pyr, points, expected, expected_status,
                                       expected_error, window, levels, criteria,
                                       cv::OPTFLOW_USE_INITIAL_FLOW);
            } else {
              cv::calcOpticalFlowPyrLK(prev_pyr, next_pyr, points, expected, expected_status,
                                       cv::noArray(), window, levels, criteria,
                                       cv::OPTFLOW_USE_INITIAL_FLOW);
            }
            TrackPyramidalLK(prev_pyr, next_pyr, points, &got, &got_status,
                             with_error ? &got_error : nullptr, window, levels, criteria, use_avx2);
            ASSERT_EQ(got.size(), expected.size());
            ASSERT_EQ(got_status.size(), expected_status.size());
            int mismatches = 0;
            for (size_t i = 0; i < points.size(); ++i) {
              ++compared;
              tracked += expected_status[i];
              const bool same =
                  got_status[i] == expected_status[i] && SameBits(got[i].x, expected[i].x) &&
                  SameBits(got[i].y, expected[i].y) &&
                  (!with_error || !expected_status[i] || SameBits(got_error[i], expected_error[i]));
              if (!same && ++mismatches <= 3) {
                ADD_FAILURE() << "point " << i << " " << points[i] << " guess " << guesses[i]
                              << ": got " << got[i] << " status " << int(got_status[i])
                              << (with_error ? " error " + std::to_string(got_error[i]) : "")
                              << ", OpenCV " << expected[i] << " status " << int(expected_status[i])
                              << (with_error ? " error " + std::to_string(expected_error[i]) : "");
              }
            }
            EXPECT_EQ(mismatches, 0);
          }
        }
      }
    }
  }
  EXPECT_GT(compared, 100000);
  EXPECT_GT(tracked, compared / 2);  // most points are tracked: the comparison means something
  const PyramidalLKCounters c = GetPyramidalLKCounters();
  EXPECT_GT(c.integer_iterations + c.ordered_iterations, 100000);
  if (use_avx2 && cv::checkHardwareSupport(CV_CPU_AVX2)) {
#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__)
    // Both ways of summing are exercised (the noise and board pairs need the ordered one).
    EXPECT_GT(c.integer_iterations, 10000);
    EXPECT_GT(c.ordered_iterations, 10000);
    EXPECT_GT(c.integer_covariances, 1000);
    EXPECT_GT(c.ordered_covariances, 1000);
#endif
  } else {
    EXPECT_EQ(c.integer_iterations, 0);
    EXPECT_EQ(c.integer_covariances, 0);
  }
}

INSTANTIATE_TEST_SUITE_P(Code, TrackPyramidalLKTest, ::testing::Values(true, false),
                         [](const ::testing::TestParamInfo<bool>& info) {
                           return info.param ? std::string("Avx2") : std::string("Portable");
                         });

TEST(TrackPyramidalLK, EmptyInputEmptiesOutputs) {
  const cv::Mat image = test_textures::SmoothTexture(cv::Size(64, 48), 2.0, 1);
  std::vector<cv::Mat> pyr;
  cv::buildOpticalFlowPyramid(image, pyr, cv::Size(15, 15), 2, true);
  std::vector<cv::Point2f> next = {{1, 2}};
  std::vector<unsigned char> status = {1};
  std::vector<float> error = {0.5f};
  TrackPyramidalLK(pyr, pyr, {}, &next, &status, &error, cv::Size(15, 15), 2,
                   cv::TermCriteria(cv::TermCriteria::COUNT, 10, 0));
  EXPECT_TRUE(next.empty());
  EXPECT_TRUE(status.empty());
  EXPECT_TRUE(error.empty());
}

TEST(TrackPyramidalLK, RejectsBadArguments) {
  const cv::Mat image = test_textures::SmoothTexture(cv::Size(64, 48), 2.0, 1);
  std::vector<cv::Mat> with_deriv, without_deriv;
  cv::buildOpticalFlowPyramid(image, with_deriv, cv::Size(15, 15), 2, true);
  cv::buildOpticalFlowPyramid(image, without_deriv, cv::Size(15, 15), 2, false);
  const std::vector<cv::Point2f> points = {{30, 20}};
  std::vector<cv::Point2f> next = points;
  std::vector<unsigned char> status;
  const cv::TermCriteria criteria(cv::TermCriteria::COUNT, 10, 0);
  EXPECT_THROW(TrackPyramidalLK(without_deriv, with_deriv, points, &next, &status, nullptr,
                                cv::Size(15, 15), 2, criteria),
               std::invalid_argument);
  EXPECT_THROW(TrackPyramidalLK(with_deriv, with_deriv, points, &next, &status, nullptr,
                                cv::Size(2, 15), 2, criteria),
               std::invalid_argument);
  EXPECT_THROW(TrackPyramidalLK(with_deriv, with_deriv, points, &next, &status, nullptr,
                                cv::Size(15, 15), -1, criteria),
               std::invalid_argument);
  std::vector<cv::Point2f> wrong_size;
  EXPECT_THROW(TrackPyramidalLK(with_deriv, with_deriv, points, &wrong_size, &status, nullptr,
                                cv::Size(15, 15), 2, criteria),
               std::invalid_argument);
  std::vector<cv::Mat> smaller;
  cv::buildOpticalFlowPyramid(image(cv::Rect(0, 0, 60, 48)), smaller, cv::Size(15, 15), 2, true);
  EXPECT_THROW(TrackPyramidalLK(with_deriv, smaller, points, &next, &status, nullptr,
                                cv::Size(15, 15), 2, criteria),
               std::invalid_argument);
}

}  // namespace
}  // namespace foeground
