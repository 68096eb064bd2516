#include "foeground/core/gray.h"

#include <opencv2/imgproc.hpp>

namespace foeground {

void ToGray(const cv::Mat& frame, cv::Mat* gray) {
  if (frame.channels() == 3) {
    cv::cvtColor(frame, *gray, cv::COLOR_BGR2GRAY);
  } else if (frame.channels() == 4) {
    cv::cvtColor(frame, *gray, cv::COLOR_BGRA2GRAY);
  } else {
    frame.copyTo(*gray);
  }
}

}  // namespace foeground
