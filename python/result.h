// Conversions between numpy and the library's images and results.
#pragma once

#include <optional>
#include <string>

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <opencv2/core.hpp>

#include "foeground/detect/frame_result.h"

namespace foeground::python {

// One frame's result with every member already a Python object (numpy arrays, tuples, None),
// built once from a FrameResult so that reading an attribute costs nothing.
struct Result {
  int frame = 0;
  pybind11::object foe, foe_ideal, speed_kmh, speed_sigma_kmh, flow_scale;
  pybind11::object estimated_camera_height_m;
  bool contracting = false;
  bool stationary = false;
  pybind11::array track_ids, points0, points, flows, apertures, labels, p_moving;
  pybind11::array mask;
  pybind11::list objects;
  std::string note;
};

// Converts with the GIL held. The mask is shared with the FrameResult's cv::Mat, not copied.
Result ToPython(const FrameResult& result);

// Registers the Result class.
void BindResult(pybind11::module_& m);

// A view of a numpy frame as a cv::Mat (no copy when it is C-contiguous): uint8, HxW, HxWx1 or
// HxWx3 (BGR). Raises TypeError for another dtype and ValueError for another shape, naming
// `what`. `keep` receives the array the Mat points into; it must outlive the Mat, and the Mat
// must not be written (the array may be read-only).
cv::Mat FrameFromNumpy(pybind11::handle frame, const char* what, pybind11::array* keep);

// A numpy array sharing the Mat's (continuous, 8-bit) pixels: HxW or HxWxC.
pybind11::array NumpyFromMat(const cv::Mat& mat);

}  // namespace foeground::python
