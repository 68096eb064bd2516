#include "python/result.h"

#include <cstdint>
#include <string>
#include <vector>

#include "foeground/core/types.h"

namespace py = pybind11;

namespace foeground::python {
namespace {

py::object Optional(const std::optional<double>& value) {
  return value ? py::object(py::float_(*value)) : py::object(py::none());
}

py::object Point(const std::optional<Eigen::Vector2d>& p) {
  return p ? py::object(py::make_tuple((*p).x(), (*p).y())) : py::object(py::none());
}

// N x 2 float64 array of one end of every vector, or of the flow (end - start).
template <typename Get>
py::array_t<double> PointArray(const std::vector<FlowVector>& vectors, Get get) {
  py::array_t<double> out({static_cast<py::ssize_t>(vectors.size()), py::ssize_t{2}});
  auto view = out.mutable_unchecked<2>();
  for (size_t i = 0; i < vectors.size(); ++i) {
    const Eigen::Vector2d p = get(vectors[i]);
    view(i, 0) = p.x();
    view(i, 1) = p.y();
  }
  return out;
}

std::string Repr(const Result& r) {
  auto number = [](const py::object& value) {
    return value.is_none() ? std::string("None") : py::repr(value).cast<std::string>();
  };
  return "Result(frame=" + std::to_string(r.frame) + ", foe=" + number(r.foe) +
         ", speed_kmh=" + number(r.speed_kmh) + ", n_vectors=" + std::to_string(r.labels.size()) +
         ", objects=" + std::to_string(r.objects.size()) +
         (r.note.empty() ? "" : ", note=" + py::repr(py::str(r.note)).cast<std::string>()) + ")";
}

}  // namespace

py::array NumpyFromMat(const cv::Mat& mat) {
  CV_Assert(mat.depth() == CV_8U && mat.isContinuous());
  // The capsule owns a reference to the Mat's buffer, so numpy reads the pixels in place.
  auto* owner = new cv::Mat(mat);
  py::capsule free(owner, [](void* p) { delete static_cast<cv::Mat*>(p); });
  std::vector<py::ssize_t> shape = {mat.rows, mat.cols};
  if (mat.channels() > 1) shape.push_back(mat.channels());
  return py::array_t<std::uint8_t>(shape, owner->data, free);
}

cv::Mat FrameFromNumpy(py::handle frame, const char* what, py::array* keep) {
  if (!py::isinstance<py::array>(frame)) {
    throw py::type_error(std::string(what) + ": expected a numpy uint8 array, got " +
                         py::str(frame.get_type().attr("__name__")).cast<std::string>());
  }
  py::array array = py::reinterpret_borrow<py::array>(frame);
  if (!array.dtype().is(py::dtype::of<std::uint8_t>())) {
    throw py::type_error(std::string(what) + ": expected dtype uint8 (8-bit image), got " +
                         py::str(array.dtype()).cast<std::string>());
  }
  const bool gray = array.ndim() == 2 || (array.ndim() == 3 && array.shape(2) == 1);
  const bool bgr = array.ndim() == 3 && array.shape(2) == 3;
  if (!gray && !bgr) {
    std::string shape;
    for (py::ssize_t i = 0; i < array.ndim(); ++i) {
      shape += (i ? "x" : "") + std::to_string(array.shape(i));
    }
    throw py::value_error(std::string(what) + ": expected shape HxW or HxWx3 (BGR), got " +
                          (shape.empty() ? "a scalar" : shape));
  }
  if (array.shape(0) == 0 || array.shape(1) == 0) {
    throw py::value_error(std::string(what) + ": empty image");
  }
  // Strided views (a crop, a channel slice) are copied once into C order.
  *keep = py::array_t<std::uint8_t, py::array::c_style>::ensure(array);
  // The library only reads frames, so a read-only array is fine (cv::Mat has no const view).
  return cv::Mat(static_cast<int>(keep->shape(0)), static_cast<int>(keep->shape(1)),
                 bgr ? CV_8UC3 : CV_8UC1, const_cast<void*>(keep->data()));
}

Result ToPython(const FrameResult& result) {
  Result r;
  r.frame = result.frame_index;
  r.foe = Point(result.foe);
  r.foe_ideal = Point(result.foe_ideal);
  r.speed_kmh = Optional(result.speed_kmh);
  r.speed_sigma_kmh = Optional(result.speed_sigma_kmh);
  r.flow_scale = Optional(result.flow_scale);
  r.estimated_camera_height_m = Optional(result.estimated_camera_height_m);
  r.contracting = result.contracting;
  r.stationary = result.stationary;
  const std::vector<FlowVector>& v = result.vectors;
  const auto n = static_cast<py::ssize_t>(v.size());
  py::array_t<std::int64_t> ids(n);
  py::array_t<std::uint8_t> labels(n);
  py::array_t<double> p_moving(n);
  for (py::ssize_t i = 0; i < n; ++i) {
    ids.mutable_at(i) = v[i].track_id;
    labels.mutable_at(i) = static_cast<std::uint8_t>(result.labels[i]);
    p_moving.mutable_at(i) = result.p_moving[i];
  }
  r.track_ids = ids;
  r.labels = labels;
  r.p_moving = p_moving;
  r.points0 = PointArray(v, [](const FlowVector& f) { return f.p0; });
  r.points = PointArray(v, [](const FlowVector& f) { return f.p1; });
  r.flows = PointArray(v, [](const FlowVector& f) { return Eigen::Vector2d(f.p1 - f.p0); });
  py::array_t<double> apertures(std::vector<py::ssize_t>{n, 3});
  auto a = apertures.mutable_unchecked<2>();
  for (py::ssize_t i = 0; i < n; ++i) {
    a(i, 0) = v[i].aperture(0, 0);
    a(i, 1) = v[i].aperture(0, 1);
    a(i, 2) = v[i].aperture(1, 1);
  }
  r.apertures = apertures;
  if (!result.mask.empty()) {
    r.mask = NumpyFromMat(result.mask.isContinuous() ? result.mask : result.mask.clone());
  } else {
    r.mask = py::array_t<std::uint8_t>(std::vector<py::ssize_t>{0, 0});
  }
  for (const DetectedObject& o : result.objects) {
    py::dict object;
    // The keys of frames.jsonl's objects (README "Output formats").
    object["id"] = o.id;
    object["box"] = py::make_tuple(o.box.x, o.box.y, o.box.width, o.box.height);
    object["n_vectors"] = o.num_vectors;
    object["distance_m"] = Optional(o.distance_m);
    r.objects.append(object);
  }
  r.note = result.note;
  return r;
}

void BindResult(py::module_& m) {
  py::class_<Result>(m, "Result",
                     "What the detector says about one frame (C++ FrameResult). Per-vector arrays "
                     "share their row order; labels are STATIC, MOVING or OUTLIER.")
      .def_readonly("frame", &Result::frame, "Index of the frame, from 0")
      .def_readonly("foe", &Result::foe,
                    "Focus of expansion (x, y) in input-image pixels, or None (see note)")
      .def_readonly("foe_ideal", &Result::foe_ideal, "The FOE in undistorted pixels, or None")
      .def_readonly("speed_kmh", &Result::speed_kmh, "Vehicle speed in km/h, or None")
      .def_readonly("speed_sigma_kmh", &Result::speed_sigma_kmh,
                    "One standard deviation of speed_kmh (geometric mode), or None")
      .def_readonly("flow_scale", &Result::flow_scale,
                    "Observed / modelled road flow (paper) or displacement per frame in camera "
                    "heights (geometric), or None")
      .def_readonly("estimated_camera_height_m", &Result::estimated_camera_height_m,
                    "Camera height estimated from a known speed, metres, or None")
      .def_readonly("contracting", &Result::contracting,
                    "The flow converges on the FOE: the vehicle reverses")
      .def_readonly("stationary", &Result::stationary, "The camera does not translate")
      .def_readonly("track_ids", &Result::track_ids, "int64 (N,): track id of each vector")
      .def_readonly("points0", &Result::points0,
                    "float64 (N, 2): each vector's start in the previous frame, pixels")
      .def_readonly("points", &Result::points,
                    "float64 (N, 2): each vector's end in this frame, pixels")
      .def_readonly("flows", &Result::flows, "float64 (N, 2): points - points0")
      .def_readonly("apertures", &Result::apertures,
                    "float64 (N, 3): (xx, xy, yy) of each end point's aperture, the shape of its "
                    "position uncertainty relative to a corner's (identity (1, 0, 1) when unknown)")
      .def_readonly("labels", &Result::labels,
                    "uint8 (N,): 0 static, 1 moving, 2 outlier (LABEL_NAMES[label])")
      .def_readonly("p_moving", &Result::p_moving,
                    "float64 (N,): probability that the vector is on a moving object")
      .def_readonly("mask", &Result::mask, "uint8 (H, W): 255 = moving, 0 = not")
      .def_readonly("objects", &Result::objects,
                    "list of dicts: id, box (x, y, w, h), n_vectors, distance_m")
      .def_readonly("note", &Result::note, "Why something is missing; empty when all is there")
      .def_property_readonly(
          "success", [](const Result& r) { return r.note.empty(); },
          "True when FOE, speed and labels were all determined; otherwise note says why")
      .def_property_readonly(
          "label_names",
          [](const Result&) { return py::make_tuple("static", "moving", "outlier"); },
          "('static', 'moving', 'outlier'): the name of each label value")
      .def("__repr__", &Repr);
}

}  // namespace foeground::python
