#include "foeground/baselines/mask_method_factory.h"

#include <stdexcept>
#include <string>

#include <gtest/gtest.h>

namespace foeground {
namespace {

TEST(CreateMaskMethod, BuildsEveryListedName) {
  const std::vector<std::string> names = MaskMethodNames();
  ASSERT_EQ(names.size(), 3u);
  const cv::Mat frame(48, 64, CV_8UC3, cv::Scalar(10, 20, 30));
  for (const std::string& n : names) {
    const std::unique_ptr<MaskMethod> method = CreateMaskMethod(n);
    ASSERT_NE(method, nullptr);
    EXPECT_EQ(method->name(), n);
    const cv::Mat mask = method->Apply(frame);
    EXPECT_EQ(mask.size(), frame.size()) << n;
    EXPECT_EQ(mask.type(), CV_8UC1) << n;
    EXPECT_EQ(cv::countNonZero(mask), 0) << n;
  }
}

TEST(CreateMaskMethod, PassesTheMethodsOptions) {
  BaselineOptions o;
  o.mog2.warmup_frames = 0;
  EXPECT_THROW(CreateMaskMethod("mog2", o), std::invalid_argument);
  EXPECT_NO_THROW(CreateMaskMethod("homography-diff", o));  // other methods' options irrelevant
  EXPECT_THROW(o.Check(), std::invalid_argument);
}

TEST(CreateMaskMethod, UnknownNameListsTheAcceptedOnes) {
  try {
    CreateMaskMethod("vibe");
    FAIL() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("vibe"), std::string::npos) << what;
    EXPECT_NE(what.find("homography-diff"), std::string::npos) << what;
  }
}

}  // namespace
}  // namespace foeground
