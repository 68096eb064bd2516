// The Python module `foeground`: Detector (the Pipeline, and a cv2.BackgroundSubtractor-like
// apply), classify (the TrackClassifier) and frames (the FrameSource). docs/python.md.
//
// Errors keep the C++ messages: std::invalid_argument (impossible options, a frame the pipeline
// refuses) becomes ValueError, std::runtime_error (a calibration, video or tracks file that is
// missing or broken) RuntimeError; a frame of the wrong dtype is a TypeError. The GIL is
// released while C++ decodes, tracks and classifies, so other Python threads run meanwhile.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include "foeground/detect/pipeline.h"
#include "foeground/detect/track_classifier.h"
#include "foeground/io/calibration.h"
#include "foeground/io/frame_source.h"
#include "foeground/io/tracks_csv.h"
#include "python/options.h"
#include "python/result.h"

namespace py = pybind11;

namespace foeground::python {
namespace {

bool IsPath(py::handle value) {
  return py::isinstance<py::str>(value) || py::hasattr(value, "__fspath__");
}

std::string PathText(py::handle value) {
  return py::str(py::module_::import("os").attr("fspath")(value)).cast<std::string>();
}

DetectionMode ParseMode(const std::string& mode) {
  if (mode == "geometric") return DetectionMode::kGeometric;
  if (mode == "paper") return DetectionMode::kPaper;
  throw py::value_error("mode: unknown mode '" + mode + "' (accepted: geometric, paper)");
}

// The calibration file's camera (or the default camera when there is none, to be replaced by
// Camera::Approximate once the image size is known) with the keyword overrides, checked now so
// that impossible values fail at construction, not at the first frame.
Camera LoadCamera(py::handle calib, const std::string& kitti_camera,
                  std::optional<double> camera_height, std::optional<double> fps) {
  Camera camera;
  if (!calib.is_none()) {
    if (!IsPath(calib)) {
      throw py::type_error("calib: expected a path (str or os.PathLike) or None, got " +
                           py::str(calib.get_type().attr("__name__")).cast<std::string>());
    }
    CalibrationLoadOptions load;
    load.kitti_camera = kitti_camera;
    camera = LoadCalibration(PathText(calib), load).camera;
  }
  if (camera_height) camera.camera_height_m = camera_height;
  if (fps) camera.fps = fps;
  try {
    camera.Check();
  } catch (const std::invalid_argument& e) {
    throw py::value_error(std::string("camera: ") + e.what());
  }
  return camera;
}

// A calibration for another image size is an error of the frames given, hence ValueError.
void CheckFrameSize(const Camera& camera, const std::string& calib_name, cv::Size size) {
  try {
    CheckCalibrationSize(camera, calib_name, size, "the frame");
  } catch (const std::runtime_error& e) {
    throw py::value_error(e.what());
  }
}

class Detector {
 public:
  Detector(py::object calib, const std::string& mode, std::optional<double> camera_height,
           std::optional<double> fps, std::optional<double> speed_kmh, std::optional<bool> dense,
           const std::string& kitti_camera, py::object ignore_mask, py::handle tracker,
           py::handle paper, py::handle geometric)
      : approximate_(calib.is_none()), ignore_arg_(std::move(ignore_mask)) {
    // The same PipelineOptions `foeground run` builds from its flags (tools/run.cc).
    options_.mode = ParseMode(mode);
    options_.tracker = OptionsFrom<FeatureTrackerOptions>(tracker, "tracker");
    options_.paper = OptionsFrom<PaperClassifierOptions>(paper, "paper");
    options_.geometric = OptionsFrom<GeometricClassifierOptions>(geometric, "geometric");
    if (dense) {
      if (!*dense && options_.mode != DetectionMode::kGeometric) {
        throw py::value_error("dense=False applies to mode='geometric' only");
      }
      options_.geometric.dense = *dense;
    }
    if (speed_kmh) {
      if (!(*speed_kmh >= 0.0)) throw py::value_error("speed_kmh: must be >= 0");
      options_.geometric.known_speed_kmh = speed_kmh;
    }
    options_.Check();
    camera_ = LoadCamera(calib, kitti_camera, camera_height, fps);
    if (!approximate_) {
      calib_name_ = PathText(calib);
      // The image size is known: a wrong ignore mask fails now rather than at the first frame.
      ignore_ = ResolveIgnoreMask({camera_.width, camera_.height});
    }
  }

  Result Process(py::handle frame, py::handle next) { return ToPython(Run(frame, next)); }

  // cv2.BackgroundSubtractor.apply(image[, fgmask[, learningRate]]) -> fgmask. learningRate is
  // accepted and ignored: there is no background model; the ego-motion is estimated per frame.
  py::array Apply(py::handle image, py::object fgmask, double /*learning_rate*/) {
    const FrameResult result = Run(image, py::none());
    if (fgmask.is_none()) return NumpyFromMat(result.mask);
    py::array out = py::reinterpret_borrow<py::array>(fgmask);
    if (!py::isinstance<py::array_t<std::uint8_t>>(fgmask) || out.ndim() != 2 ||
        out.shape(0) != result.mask.rows || out.shape(1) != result.mask.cols ||
        !(out.flags() & py::array::c_style) || !out.writeable()) {
      throw py::value_error("fgmask: expected a writable C-contiguous uint8 array of shape (" +
                            std::to_string(result.mask.rows) + ", " +
                            std::to_string(result.mask.cols) + ")");
    }
    std::memcpy(out.mutable_data(), result.mask.data, result.mask.total());
    return out;
  }

  void Reset() {
    py::gil_scoped_release release;
    const std::lock_guard<std::mutex> lock(mutex_);
    if (pipeline_) pipeline_->Reset();
  }

 private:
  // next: None, or the frame the next call will get (Pipeline's lookahead: its tracking overlaps
  // this frame's classification; same results). It is copied, so the caller may reuse its array.
  FrameResult Run(py::handle frame, py::handle next) {
    py::array keep, keep_next;
    const cv::Mat image = FrameFromNumpy(frame, "frame", &keep);
    cv::Mat ahead;
    if (!next.is_none()) ahead = FrameFromNumpy(next, "next", &keep_next);
    // The pipeline is sized by the first frame (the uncalibrated camera needs that size). The
    // GIL is held here, so two threads cannot both create it.
    if (!pipeline_) Start(image.size());
    py::gil_scoped_release release;
    const std::lock_guard<std::mutex> lock(mutex_);
    // A copy of its own: the helper thread may still read it after this call returns (the
    // pipeline holds a reference to it until then), while the caller may reuse its array.
    const cv::Mat ahead_copy = ahead.empty() ? cv::Mat() : ahead.clone();
    return pipeline_->Process(image, nullptr, ahead_copy);
  }

  void Start(cv::Size size) {
    Camera camera = camera_;
    if (approximate_) {
      camera = Camera::Approximate(size.width, size.height);
      camera.camera_height_m = camera_.camera_height_m;
      camera.fps = camera_.fps;
      ignore_ = ResolveIgnoreMask(size);
    } else {
      CheckFrameSize(camera_, calib_name_, size);
    }
    pipeline_ = std::make_unique<Pipeline>(camera, camera.camera_height_m, camera.fps, size,
                                           options_, ignore_);
  }

  // ignore_mask: None, an image file (read as `foeground run --ignore-mask` reads it) or a
  // uint8 HxW array; non-zero pixels are never tracked.
  cv::Mat ResolveIgnoreMask(cv::Size size) const {
    if (ignore_arg_.is_none()) return cv::Mat();
    if (IsPath(ignore_arg_)) return ReadIgnoreMask(PathText(ignore_arg_), size);
    py::array keep;
    const cv::Mat mask = FrameFromNumpy(ignore_arg_, "ignore_mask", &keep);
    if (mask.channels() != 1 || mask.size() != size) {
      throw py::value_error("ignore_mask: expected a uint8 array of shape (" +
                            std::to_string(size.height) + ", " + std::to_string(size.width) +
                            "), the frame size");
    }
    return mask.clone();
  }

  bool approximate_;
  std::string calib_name_;
  Camera camera_;
  PipelineOptions options_;
  py::object ignore_arg_;
  cv::Mat ignore_;
  std::unique_ptr<Pipeline> pipeline_;
  // Guards pipeline_ while the GIL is released: a Detector is stateful (tracks, filters).
  std::mutex mutex_;
};

// Iterates over the frames of a video, image directory or printf pattern (io/frame_source.h).
class FrameReader {
 public:
  explicit FrameReader(py::handle path) : source_(FrameSource::Open(PathText(path))) {}

  py::array Next() {
    if (done_) throw py::stop_iteration();
    cv::Mat frame;
    bool ok = false;
    {
      py::gil_scoped_release release;
      const std::lock_guard<std::mutex> lock(mutex_);
      ok = source_->Read(&frame);
    }
    if (!ok) {
      done_ = true;
      if (!source_->error().empty()) throw std::runtime_error(source_->error());
      throw py::stop_iteration();
    }
    return NumpyFromMat(frame.isContinuous() ? frame : frame.clone());
  }

  std::optional<double> fps() const { return source_->fps(); }
  std::optional<int> frame_count() const { return source_->frame_count(); }

 private:
  std::unique_ptr<FrameSource> source_;
  bool done_ = false;
  // Two threads iterating one reader take turns (the GIL is released while decoding).
  std::mutex mutex_;
};

// One row per classified point, as `foeground classify` writes them, plus each frame's Result.
struct Classification {
  py::array frame, track_id, labels, p_moving;
  py::list results;
};

// Rows (frame, track_id, x, y) or (frame, track_id, x, y, aperture_xx, aperture_xy,
// aperture_yy) grouped into frames. Rows are taken in frame order (a stable sort, so rows of
// one frame keep their order), which is the order ClassifyTrackSequence needs.
std::vector<TrackFrame> TrackFramesFromRows(py::handle tracks) {
  const auto rows = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(tracks);
  if (!rows || rows.ndim() != 2 || (rows.shape(1) != 4 && rows.shape(1) != 7)) {
    throw py::value_error(
        "tracks: expected rows (frame, track_id, x, y) or (frame, track_id, x, y, aperture_xx, "
        "aperture_xy, aperture_yy): an N x 4 or N x 7 array, a list of such tuples or a tracks "
        "CSV path");
  }
  const bool with_aperture = rows.shape(1) == 7;
  const auto view = rows.unchecked<2>();
  const py::ssize_t n = rows.shape(0);
  std::vector<py::ssize_t> order(n);
  for (py::ssize_t i = 0; i < n; ++i) {
    const double frame = view(i, 0), id = view(i, 1);
    // Integral, and exact in a double (|v| < 2^53) so that no two ids collapse into one.
    if (!(frame >= 0.0 && frame < 2147483647.0 &&
          frame == static_cast<double>(static_cast<std::int64_t>(frame)))) {
      throw py::value_error("tracks: row " + std::to_string(i) + ": frame must be an integer >= 0");
    }
    if (!(std::abs(id) < 9007199254740992.0 &&
          id == static_cast<double>(static_cast<std::int64_t>(id)))) {
      throw py::value_error("tracks: row " + std::to_string(i) + ": track_id must be an integer");
    }
    order[i] = i;
  }
  std::stable_sort(order.begin(), order.end(),
                   [&](py::ssize_t a, py::ssize_t b) { return view(a, 0) < view(b, 0); });
  std::vector<TrackFrame> frames;
  for (py::ssize_t i : order) {
    const int frame = static_cast<int>(view(i, 0));
    if (frames.empty() || frames.back().frame != frame) frames.push_back({frame, {}});
    TrackObservation o{static_cast<std::int64_t>(view(i, 1)),
                       Eigen::Vector2d(view(i, 2), view(i, 3))};
    // Validated (finite, positive definite) by TrackClassifier::AddFrame.
    if (with_aperture) o.aperture << view(i, 4), view(i, 5), view(i, 5), view(i, 6);
    frames.back().points.push_back(o);
  }
  return frames;
}

Classification Classify(py::handle tracks, py::handle calib, const std::string& mode,
                        std::optional<double> camera_height, std::optional<double> fps,
                        const std::string& kitti_camera,
                        std::optional<std::pair<int, int>> image_size, bool offline,
                        py::handle paper, py::handle geometric) {
  TrackClassifierOptions options;
  options.mode = ParseMode(mode);
  options.offline = offline;
  options.paper = OptionsFrom<PaperClassifierOptions>(paper, "paper");
  options.geometric = OptionsFrom<GeometricClassifierOptions>(geometric, "geometric");
  options.Check();
  Camera camera = LoadCamera(calib, kitti_camera, camera_height, fps);
  // The image size: the calibration's, else image_size (as `foeground classify --image-size`);
  // without a calibration, the approximate camera of that size.
  cv::Size size(camera.width, camera.height);
  if (image_size) {
    const cv::Size given(image_size->first, image_size->second);
    if (given.width <= 0 || given.height <= 0) {
      throw py::value_error("image_size: expected (width, height) > 0");
    }
    if (!calib.is_none()) CheckFrameSize(camera, PathText(calib), given);
    size = given;
  }
  if (size.width <= 0 || size.height <= 0) {
    throw py::value_error(calib.is_none() ? "image_size: needed without a calibration"
                                          : PathText(calib) +
                                                ": no image size in the calibration: give "
                                                "image_size=(width, height)");
  }
  if (calib.is_none()) {
    const Camera overrides = camera;
    camera = Camera::Approximate(size.width, size.height);
    camera.camera_height_m = overrides.camera_height_m;
    camera.fps = overrides.fps;
  }
  const std::vector<TrackFrame> frames =
      IsPath(tracks) ? ReadTracksCsv(PathText(tracks)) : TrackFramesFromRows(tracks);
  if (frames.empty()) throw py::value_error("tracks: no tracked points");

  std::vector<FrameResult> results;
  {
    py::gil_scoped_release release;
    results =
        ClassifyTrackSequence(camera, camera.camera_height_m, camera.fps, size, options, frames);
  }
  size_t n = 0;
  for (const FrameResult& r : results) n += r.vectors.size();
  py::array_t<std::int64_t> frame_col(n), id_col(n);
  py::array_t<std::uint8_t> label_col(n);
  py::array_t<double> p_col(n);
  Classification out;
  size_t row = 0;
  for (const FrameResult& r : results) {
    for (size_t i = 0; i < r.vectors.size(); ++i, ++row) {
      frame_col.mutable_at(row) = r.frame_index;
      id_col.mutable_at(row) = r.vectors[i].track_id;
      label_col.mutable_at(row) = static_cast<std::uint8_t>(r.labels[i]);
      p_col.mutable_at(row) = r.p_moving[i];
    }
    out.results.append(py::cast(ToPython(r)));
  }
  out.frame = frame_col;
  out.track_id = id_col;
  out.labels = label_col;
  out.p_moving = p_col;
  return out;
}

}  // namespace

void BindModule(py::module_& m) {
  m.doc() =
      "Moving-object detection from a camera on a moving vehicle (C++ library foeground). "
      "See docs/python.md.";
  m.attr("__version__") = FOEGROUND_VERSION;
  m.attr("STATIC") = static_cast<int>(VectorLabel::kStatic);
  m.attr("MOVING") = static_cast<int>(VectorLabel::kMoving);
  m.attr("OUTLIER") = static_cast<int>(VectorLabel::kOutlier);
  m.attr("LABEL_NAMES") =
      py::make_tuple(LabelName(VectorLabel::kStatic), LabelName(VectorLabel::kMoving),
                     LabelName(VectorLabel::kOutlier));
  BindOptions(m);
  BindResult(m);

  py::class_<Detector>(m, "Detector",
                       "The frame-by-frame detector (C++ Pipeline), as `foeground run` builds "
                       "it. calib: a calibration file (OpenCV YAML/XML, KITTI, ROS camera_info) "
                       "or None for the approximate camera (focal = image width, no speed). "
                       "camera_height (m) and fps override the file. dense (geometric mode, "
                       "default True): dense masks. speed_kmh: a known speed (CAN/GPS); the camera "
                       "height is then estimated. ignore_mask: an image path or uint8 HxW array, "
                       "non-zero = never tracked. tracker / paper / geometric: TrackerOptions / "
                       "PaperOptions / GeometricOptions or a dict of their fields.")
      .def(py::init<py::object, const std::string&, std::optional<double>, std::optional<double>,
                    std::optional<double>, std::optional<bool>, const std::string&, py::object,
                    py::handle, py::handle, py::handle>(),
           py::arg("calib") = py::none(), py::kw_only(), py::arg("mode") = "geometric",
           py::arg("camera_height") = py::none(), py::arg("fps") = py::none(),
           py::arg("speed_kmh") = py::none(), py::arg("dense") = py::none(),
           py::arg("kitti_camera") = "02", py::arg("ignore_mask") = py::none(),
           py::arg("tracker") = py::none(), py::arg("paper") = py::none(),
           py::arg("geometric") = py::none())
      .def("process", &Detector::Process, py::arg("frame"), py::arg("next") = py::none(),
           "Processes the next frame (numpy uint8 HxW or HxWx3 BGR) and returns its Result. The "
           "first frame has no flow: no FOE, empty mask. next: the frame the following call "
           "will get, if known (geometric mode then tracks it while this one is classified: "
           "faster, same results; it is copied).")
      .def("apply", &Detector::Apply, py::arg("image"), py::arg("fgmask") = py::none(),
           py::arg("learningRate") = -1.0,
           "As cv2.BackgroundSubtractor.apply: the moving-object mask (uint8 HxW, 255 = "
           "moving) of the next frame, written into fgmask when given. learningRate is ignored.")
      .def("reset", &Detector::Reset, "Forgets the previous frame (e.g. after a gap).");

  py::class_<FrameReader>(m, "FrameReader",
                          "Frames (numpy uint8 HxWx3 BGR, or HxW) of a video file, a directory "
                          "of images or a printf pattern such as frames/%06d.png.")
      .def(py::init<py::handle>(), py::arg("path"))
      .def("__iter__", [](py::object self) { return self; })
      .def("__next__", &FrameReader::Next)
      .def_property_readonly("fps", &FrameReader::fps, "Frame rate stored in a video, or None")
      .def_property_readonly("frame_count", &FrameReader::frame_count,
                             "Number of frames if known in advance (an estimate for videos)");
  m.def(
      "frames", [](py::handle path) { return std::make_unique<FrameReader>(path); },
      py::arg("path"),
      "An iterator over the frames of a video, image directory or printf pattern.");

  py::class_<Classification>(m, "Classification",
                             "One row per classified point (frame, track_id, labels, p_moving "
                             "arrays, as `foeground classify` writes them) and results, one "
                             "Result per input frame.")
      .def_readonly("frame", &Classification::frame)
      .def_readonly("track_id", &Classification::track_id)
      .def_readonly("labels", &Classification::labels)
      .def_readonly("p_moving", &Classification::p_moving)
      .def_readonly("results", &Classification::results)
      .def("__len__", [](const Classification& c) { return c.labels.size(); });
  m.def("classify", &Classify, py::arg("tracks"), py::arg("calib") = py::none(), py::kw_only(),
        py::arg("mode") = "geometric", py::arg("camera_height") = py::none(),
        py::arg("fps") = py::none(), py::arg("kitti_camera") = "02",
        py::arg("image_size") = py::none(), py::arg("offline") = false,
        py::arg("paper") = py::none(), py::arg("geometric") = py::none(),
        "Labels externally tracked points with the classifier the Detector uses (C++ "
        "TrackClassifier). tracks: rows (frame, track_id, x, y) as an N x 4 array or list, or "
        "(frame, track_id, x, y, aperture_xx, aperture_xy, aperture_yy) as N x 7 (each point's "
        "aperture, as Result.apertures), or a tracks CSV path. A point gets a row when its track "
        "also has a point at frame - 1. "
        "offline=True gives every point of a track the track's mean p_moving.");
}

}  // namespace foeground::python

// Outside the namespace: the macro defines the extern "C" PyInit_foeground entry point.
PYBIND11_MODULE(foeground, m) { foeground::python::BindModule(m); }
