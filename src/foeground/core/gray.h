#pragma once

#include <opencv2/core.hpp>

namespace foeground {

// The gray image the pipeline tracks on: an 8-bit BGR or BGRA frame converted by cv::cvtColor
// (COLOR_BGR2GRAY / COLOR_BGRA2GRAY), any other frame copied as it is (one channel: already
// gray; what else the tracker refuses). One function for every thread that makes it (the
// pipeline, PrefetchingFrameSource's decoding thread), so that a gray image made ahead on
// another thread is the one the pipeline would have made.
void ToGray(const cv::Mat& frame, cv::Mat* gray);

}  // namespace foeground
