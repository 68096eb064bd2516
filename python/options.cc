#include "python/options.h"

#include <algorithm>
#include <string>
#include <utility>
#include <vector>

#include <pybind11/stl.h>

#include "foeground/detect/geometric_classifier.h"
#include "foeground/detect/mask_refine.h"
#include "foeground/detect/paper_classifier.h"
#include "foeground/detect/track_evidence.h"
#include "foeground/estimators/ego_motion.h"
#include "foeground/estimators/foe_estimator.h"
#include "foeground/flow/feature_tracker.h"
#include "foeground/geometry/ground_plane.h"

namespace py = pybind11;

namespace foeground::python {
namespace {

// The fields of an options object are exactly the properties of its class (def_readwrite and
// def_property make Python properties; methods such as check() are not fields).
std::vector<std::string> FieldNames(py::handle options) {
  const py::module_ builtins = py::module_::import("builtins");
  const py::object property = builtins.attr("property");
  const py::handle type = options.get_type();
  std::vector<std::string> names;
  for (py::handle name : builtins.attr("dir")(type)) {
    const std::string text = name.cast<std::string>();
    if (text.rfind("_", 0) == 0) continue;
    if (py::isinstance(type.attr(text.c_str()), property)) names.push_back(text);
  }
  return names;
}

bool IsOptions(py::handle value) {
  return py::hasattr(value.get_type(), "check") && !FieldNames(value).empty();
}

std::string TypeName(py::handle value) { return py::str(value.get_type().attr("__name__")); }

std::string Repr(py::handle options) {
  std::string text = TypeName(options) + "(";
  bool first = true;
  for (const std::string& name : FieldNames(options)) {
    if (!first) text += ", ";
    first = false;
    text += name + "=" + py::repr(options.attr(name.c_str())).cast<std::string>();
  }
  return text + ")";
}

// Registers an options class with the parts every one of them has: a keyword constructor over
// the C++ defaults, check() and a repr that lists every field (so the defaults are visible).
template <typename T>
py::class_<T> OptionsClass(py::module_& m, const char* name, const char* doc) {
  py::class_<T> cls(m, name, doc);
  const std::string what = name;
  cls.def(py::init([what](const py::kwargs& kwargs) {
            py::object options = py::cast(T());
            ApplyOptions(options, kwargs, what);
            return options.cast<T>();
          }),
          "Any field as a keyword argument; the others keep the C++ defaults.")
      .def("check", &T::Check,
           "Raises ValueError naming the field when a value is impossible (the C++ Check()).")
      .def("__repr__", [](py::handle self) { return Repr(self); });
  return cls;
}

// An enum field exposed as one of a fixed set of strings (Python has no use for the C++ enum).
template <typename T, typename E, size_t N>
void EnumField(py::class_<T>& cls, const char* name, E T::*field,
               const std::pair<E, const char*> (&names)[N], const char* doc) {
  cls.def_property(
      name,
      [field, &names](const T& self) {
        for (const auto& [value, text] : names) {
          if (self.*field == value) return std::string(text);
        }
        return std::string(names[0].second);
      },
      [field, &names, name](T& self, const std::string& text) {
        std::string accepted;
        for (const auto& [value, candidate] : names) {
          if (text == candidate) {
            self.*field = value;
            return;
          }
          accepted += std::string(accepted.empty() ? "" : ", ") + candidate;
        }
        throw py::value_error(std::string(name) + ": unknown value '" + text +
                              "' (accepted: " + accepted + ")");
      },
      doc);
}

const std::pair<FeatureTrackerOptions::Detector, const char*> kDetectors[] = {
    {FeatureTrackerOptions::Detector::kShiTomasi, "shi-tomasi"},
    {FeatureTrackerOptions::Detector::kFast, "fast"}};
const std::pair<FoeEstimatorOptions::Weighting, const char*> kWeightings[] = {
    {FoeEstimatorOptions::Weighting::kFlowMagnitudeSquared, "flow-magnitude-squared"},
    {FoeEstimatorOptions::Weighting::kUnit, "unit"}};

}  // namespace

void ApplyOptions(py::handle target, py::handle values, const std::string& what) {
  const std::vector<std::string> fields = FieldNames(target);
  for (const auto& [key_handle, value] : py::reinterpret_borrow<py::dict>(values)) {
    const std::string key = py::str(key_handle);
    const std::string field = what + "." + key;
    if (std::find(fields.begin(), fields.end(), key) == fields.end()) {
      throw py::type_error(what + ": unknown option '" + key + "'");
    }
    const py::object current = target.attr(key.c_str());
    if (py::isinstance<py::dict>(value) && IsOptions(current)) {
      // Nested options are returned by reference: setting their fields changes `target`.
      ApplyOptions(current, value, field);
      continue;
    }
    try {
      py::setattr(target, key.c_str(), value);
    } catch (py::error_already_set& e) {
      // pybind11's own message lists C++ signatures; say what the field wanted instead.
      if (!e.matches(PyExc_TypeError)) throw;
      throw py::type_error(field + ": expected " + TypeName(current) + ", got " + TypeName(value) +
                           " " + py::repr(value).cast<std::string>());
    }
  }
}

void BindOptions(py::module_& m) {
  auto tracker = OptionsClass<FeatureTrackerOptions>(
      m, "TrackerOptions",
      "Sparse feature tracking (C++ FeatureTrackerOptions, flow/feature_tracker.h).");
  tracker.def_readwrite("max_features", &FeatureTrackerOptions::max_features)
      .def_readwrite("grid_cols", &FeatureTrackerOptions::grid_cols)
      .def_readwrite("grid_rows", &FeatureTrackerOptions::grid_rows)
      .def_readwrite("redetect_fraction", &FeatureTrackerOptions::redetect_fraction)
      .def_readwrite("barren_retry_frames", &FeatureTrackerOptions::barren_retry_frames)
      .def_readwrite("max_cell_factor", &FeatureTrackerOptions::max_cell_factor)
      .def_readwrite("quality_level", &FeatureTrackerOptions::quality_level)
      .def_readwrite("min_distance_px", &FeatureTrackerOptions::min_distance_px)
      .def_readwrite("block_size", &FeatureTrackerOptions::block_size)
      .def_readwrite("min_eigenvalue", &FeatureTrackerOptions::min_eigenvalue)
      .def_readwrite("fast_threshold", &FeatureTrackerOptions::fast_threshold)
      .def_readwrite("lk_window_px", &FeatureTrackerOptions::lk_window_px)
      .def_readwrite("lk_levels", &FeatureTrackerOptions::lk_levels)
      .def_readwrite("lk_max_iterations", &FeatureTrackerOptions::lk_max_iterations)
      .def_readwrite("lk_epsilon", &FeatureTrackerOptions::lk_epsilon)
      .def_readwrite("max_forward_backward_px", &FeatureTrackerOptions::max_forward_backward_px)
      .def_readwrite("backward_lk_levels", &FeatureTrackerOptions::backward_lk_levels)
      .def_readwrite("max_patch_error", &FeatureTrackerOptions::max_patch_error)
      .def_readwrite("min_corner_ratio", &FeatureTrackerOptions::min_corner_ratio)
      .def_readwrite("priority_max_features", &FeatureTrackerOptions::priority_max_features)
      .def_readwrite("priority_min_distance_px", &FeatureTrackerOptions::priority_min_distance_px)
      .def_readwrite("priority_max_area_fraction",
                     &FeatureTrackerOptions::priority_max_area_fraction)
      .def_readwrite("border_px", &FeatureTrackerOptions::border_px)
      .def_readwrite("max_tracking_pixels", &FeatureTrackerOptions::max_tracking_pixels);
  EnumField(tracker, "detector", &FeatureTrackerOptions::detector, kDetectors,
            "'shi-tomasi' or 'fast'");

  auto foe = OptionsClass<FoeEstimatorOptions>(
      m, "FoeOptions", "Paper mode's FOE estimation (C++ FoeEstimatorOptions).");
  foe.def_readwrite("outlier_percentile", &FoeEstimatorOptions::outlier_percentile)
      .def_readwrite("iterations", &FoeEstimatorOptions::iterations)
      .def_readwrite("min_flow_px", &FoeEstimatorOptions::min_flow_px)
      .def_readwrite("min_vectors", &FoeEstimatorOptions::min_vectors)
      .def_readwrite("min_reciprocal_condition", &FoeEstimatorOptions::min_reciprocal_condition)
      .def_readwrite("max_distance_in_extents", &FoeEstimatorOptions::max_distance_in_extents);
  EnumField(foe, "weighting", &FoeEstimatorOptions::weighting, kWeightings,
            "'flow-magnitude-squared' (the paper's alpha) or 'unit'");

  OptionsClass<GroundFlowModelOptions>(
      m, "GroundModelOptions",
      "Paper mode's simulated road-flow model (C++ GroundFlowModelOptions).")
      .def_readwrite("reference_speed_kmh", &GroundFlowModelOptions::reference_speed_kmh)
      .def_readwrite("num_points", &GroundFlowModelOptions::num_points)
      .def_readwrite("max_distance_m", &GroundFlowModelOptions::max_distance_m)
      .def_readwrite("seed", &GroundFlowModelOptions::seed);

  OptionsClass<PaperClassifierOptions>(
      m, "PaperOptions", "mode='paper' (C++ PaperClassifierOptions, detect/paper_classifier.h).")
      .def_readwrite("foe", &PaperClassifierOptions::foe)
      .def_readwrite("model", &PaperClassifierOptions::model)
      .def_readwrite("num_scale_samples", &PaperClassifierOptions::num_scale_samples)
      .def_readwrite("sampling_seed", &PaperClassifierOptions::sampling_seed)
      .def_readwrite("min_model_flow_px", &PaperClassifierOptions::min_model_flow_px)
      .def_readwrite("moving_absolute_px", &PaperClassifierOptions::moving_absolute_px)
      .def_readwrite("moving_relative", &PaperClassifierOptions::moving_relative)
      .def_readwrite("classify_above_horizon", &PaperClassifierOptions::classify_above_horizon)
      .def_readwrite("mask_radius_px", &PaperClassifierOptions::mask_radius_px)
      .def_readwrite("min_object_vectors", &PaperClassifierOptions::min_object_vectors);

  OptionsClass<EgoMotionOptions>(m, "EgoMotionOptions",
                                 "Geometric mode's ego-motion (C++ EgoMotionOptions).")
      .def_readwrite("ransac_threshold_px", &EgoMotionOptions::ransac_threshold_px)
      .def_readwrite("ransac_confidence", &EgoMotionOptions::ransac_confidence)
      .def_readwrite("ransac_max_iterations", &EgoMotionOptions::ransac_max_iterations)
      .def_readwrite("stationary_threshold_px", &EgoMotionOptions::stationary_threshold_px)
      .def_readwrite("stationary_inlier_fraction", &EgoMotionOptions::stationary_inlier_fraction)
      .def_readwrite("max_rotation_deg", &EgoMotionOptions::max_rotation_deg)
      .def_readwrite("min_points", &EgoMotionOptions::min_points)
      .def_readwrite("refinement_iterations", &EgoMotionOptions::refinement_iterations)
      .def_readwrite("refinement_huber_px", &EgoMotionOptions::refinement_huber_px)
      .def_readwrite("max_refinement_shift_px", &EgoMotionOptions::max_refinement_shift_px);

  OptionsClass<TrackEvidenceOptions>(
      m, "TrackEvidenceOptions", "Geometric mode's per-track log-odds (C++ TrackEvidenceOptions).")
      .def_readwrite("decay", &TrackEvidenceOptions::decay)
      .def_readwrite("on", &TrackEvidenceOptions::on)
      .def_readwrite("off", &TrackEvidenceOptions::off)
      .def_readwrite("min_log_odds", &TrackEvidenceOptions::min_log_odds)
      .def_readwrite("max_log_odds", &TrackEvidenceOptions::max_log_odds)
      .def_readwrite("forget_after_frames", &TrackEvidenceOptions::forget_after_frames);

  OptionsClass<MaskRefineOptions>(
      m, "MaskRefineOptions",
      "Geometric mode's appearance refinement of dense masks (C++ MaskRefineOptions, "
      "detect/mask_refine.h).")
      .def_readwrite("margin_px", &MaskRefineOptions::margin_px)
      .def_readwrite("margin_fraction", &MaskRefineOptions::margin_fraction)
      .def_readwrite("smoothness", &MaskRefineOptions::smoothness)
      .def_readwrite("histogram_bins", &MaskRefineOptions::histogram_bins)
      .def_readwrite("colour_bins", &MaskRefineOptions::colour_bins)
      .def_readwrite("min_region_px", &MaskRefineOptions::min_region_px)
      .def_readwrite("max_box_px", &MaskRefineOptions::max_box_px)
      .def_readwrite("max_frame_px", &MaskRefineOptions::max_frame_px)
      .def_readwrite("seed_radius_px", &MaskRefineOptions::seed_radius_px)
      .def_readwrite("region_prior", &MaskRefineOptions::region_prior)
      .def_readwrite("region_prior_min_seeds", &MaskRefineOptions::region_prior_min_seeds);

  OptionsClass<OutlineTrackOptions>(
      m, "OutlineTrackOptions",
      "Geometric mode's test for outline tracks, which the colour cut does not take as "
      "foreground (C++ OutlineTrackOptions, flow/outline_tracks.h).")
      .def_readwrite("patch_radius_px", &OutlineTrackOptions::patch_radius_px)
      .def_readwrite("num_neighbors", &OutlineTrackOptions::num_neighbors)
      .def_readwrite("ratio", &OutlineTrackOptions::ratio);

  using G = GeometricClassifierOptions;
  OptionsClass<G>(m, "GeometricOptions",
                  "mode='geometric' (C++ GeometricClassifierOptions, "
                  "detect/geometric_classifier.h).")
      .def_readwrite("ego", &G::ego)
      .def_readwrite("evidence", &G::evidence)
      .def_readwrite("flow_noise_px", &G::flow_noise_px)
      .def_readwrite("flow_noise_rel", &G::flow_noise_rel)
      .def_readwrite("attached_min_road_flow_px", &G::attached_min_road_flow_px)
      .def_readwrite("attached_max_flow_fraction", &G::attached_max_flow_fraction)
      .def_readwrite("object_depth_max_height_m", &G::object_depth_max_height_m)
      .def_readwrite("join_gate", &G::join_gate)
      .def_readwrite("join_max_height_m", &G::join_max_height_m)
      .def_readwrite("foe_sigma_floor_px", &G::foe_sigma_floor_px)
      .def_readwrite("min_foe_distance_px", &G::min_foe_distance_px)
      .def_readwrite("max_foe_sigma_px", &G::max_foe_sigma_px)
      .def_readwrite("aperture_max_inflation", &G::aperture_max_inflation)
      .def_readwrite("ground_margin", &G::ground_margin)
      .def_readwrite("ground_min_below_horizon_px", &G::ground_min_below_horizon_px)
      .def_readwrite("road_max_lateral_m", &G::road_max_lateral_m)
      .def_readwrite("road_min_distance_m", &G::road_min_distance_m)
      .def_readwrite("road_max_distance_m", &G::road_max_distance_m)
      .def_readwrite("road_min_vectors", &G::road_min_vectors)
      .def_readwrite("speed_process_noise", &G::speed_process_noise)
      .def_readwrite("scale_gate_sigma", &G::scale_gate_sigma)
      .def_readwrite("min_support_tracks", &G::min_support_tracks)
      .def_readwrite("support_exempts_saturated", &G::support_exempts_saturated)
      .def_readwrite("new_track_min_group", &G::new_track_min_group)
      .def_readwrite("new_track_min_log_odds", &G::new_track_min_log_odds)
      .def_readwrite("new_track_min_sum", &G::new_track_min_sum)
      .def_readwrite("still_min_frames", &G::still_min_frames)
      .def_readwrite("still_max_displacement_px", &G::still_max_displacement_px)
      .def_readwrite("support_radius_px", &G::support_radius_px)
      .def_readwrite("neutral_z", &G::neutral_z)
      .def_readwrite("track_jump_sigmas", &G::track_jump_sigmas)
      .def_readwrite("track_jump_rel", &G::track_jump_rel)
      .def_readwrite("known_speed_kmh", &G::known_speed_kmh)
      .def_readwrite("dense", &G::dense)
      .def_readwrite("dense_downscale", &G::dense_downscale)
      .def_readwrite("dense_z", &G::dense_z)
      .def_readwrite("dense_min_texture", &G::dense_min_texture)
      .def_readwrite("mask_radius_px", &G::mask_radius_px)
      .def_readwrite("mask_radius_flow_fraction", &G::mask_radius_flow_fraction)
      .def_readwrite("mask_max_radius_px", &G::mask_max_radius_px)
      .def_readwrite("cluster_radius_metric_m", &G::cluster_radius_metric_m)
      .def_readwrite("cluster_bridge_factor", &G::cluster_bridge_factor)
      .def_readwrite("cluster_bridge_clear_px", &G::cluster_bridge_clear_px)
      .def_readwrite("cluster_bridge_flat_fraction", &G::cluster_bridge_flat_fraction)
      .def_readwrite("cluster_expansion", &G::cluster_expansion)
      .def_readwrite("cluster_expansion_min_flow_px", &G::cluster_expansion_min_flow_px)
      .def_readwrite("min_object_area_px", &G::min_object_area_px)
      .def_readwrite("min_object_area_m2", &G::min_object_area_m2)
      .def_readwrite("object_metric_max_distance_m", &G::object_metric_max_distance_m)
      .def_readwrite("object_keep_area_fraction", &G::object_keep_area_fraction)
      .def_readwrite("mask_objects_only", &G::mask_objects_only)
      .def_readwrite("min_object_moving_vectors", &G::min_object_moving_vectors)
      .def_readwrite("dense_min_tracks", &G::dense_min_tracks)
      .def_readwrite("dense_grow_flow_tolerance_px", &G::dense_grow_flow_tolerance_px)
      .def_readwrite("dense_grow_flow_tolerance_rel", &G::dense_grow_flow_tolerance_rel)
      .def_readwrite("dense_grow_radius_px", &G::dense_grow_radius_px)
      .def_readwrite("dense_grow_min_z", &G::dense_grow_min_z)
      .def_readwrite("dense_grow_seed_min_z", &G::dense_grow_seed_min_z)
      .def_readwrite("dense_grow_textureless", &G::dense_grow_textureless)
      .def_readwrite("dense_max_road_flow_px", &G::dense_max_road_flow_px)
      .def_readwrite("dense_support_flow_fraction", &G::dense_support_flow_fraction)
      .def_readwrite("dense_support_max_px", &G::dense_support_max_px)
      .def_readwrite("refine_masks", &G::refine_masks)
      .def_readwrite("fill_holes", &G::fill_holes)
      .def_readwrite("carry_masks", &G::carry_masks)
      .def_readwrite("carry_min_flow_rad", &G::carry_min_flow_rad)
      .def_readwrite("carry_min_tracks", &G::carry_min_tracks)
      .def_readwrite("carry_max_scale", &G::carry_max_scale)
      .def_readwrite("carry_still_max_rotation_deg", &G::carry_still_max_rotation_deg)
      .def_readwrite("carry_veto_radius_px", &G::carry_veto_radius_px)
      .def_readwrite("refine", &G::refine)
      .def_readwrite("outline", &G::outline);
}

}  // namespace foeground::python
