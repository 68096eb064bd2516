#pragma once

#include <functional>
#include <memory>
#include <optional>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/video/tracking.hpp>

#include "foeground/core/camera.h"
#include "foeground/detect/frame_result.h"
#include "foeground/detect/mask_refine.h"
#include "foeground/detect/stage_timings.h"
#include "foeground/detect/track_evidence.h"
#include "foeground/estimators/ego_motion.h"
#include "foeground/estimators/homography_estimator.h"
#include "foeground/flow/outline_tracks.h"
#include "foeground/geometry/ground_plane.h"

namespace foeground {

// The default mode: what the paper's model misses, handled with geometry and time.
//
//  * Ego-rotation: rotation and translation direction from the essential matrix (MAGSAC++) with
//    a joint rotation + FOE refinement (estimators/ego_motion); the flow is de-rotated so that
//    static flow is radial from the FOE. A camera that does not translate (stopped vehicle) is
//    recognised by a pure-rotation fit; reversing gives a focus of contraction.
//  * Per-vector evidence, each test in units of its own noise sigma:
//      direction   - static de-rotated flow lies on the radial line through the FOE and points
//                    away from it (toward it when reversing); off the line or backwards: moving
//                    (crossing pedestrians, an overtaking car whose flow points at the FOE);
//      ground bound - below the horizon a static point can be no farther than the road seen at
//                    that pixel, so its radial flow can be no smaller than the road's at the
//                    current metric scale; smaller: moving (the car ahead moving with us).
//    Static structure closer than the road (parked cars, poles) flows faster than the road and
//    passes both tests, unlike in paper mode.
//  * Metric scale from the road region only: each road-region vector that passes the direction
//    test gives the camera displacement per frame in units of the camera height (exactly, from
//    the plane, without the paper's linearisation); their median, filtered over time (scalar
//    Kalman filter, random-walk speed), with a standard deviation.
//  * Temporal evidence per track (detect/track_evidence): log-odds with hysteresis.
//  * Dense masks: DIS optical flow at reduced resolution, de-rotated and put through the same
//    tests per pixel (where the image has texture), cleaned morphologically, fused with the
//    moving tracks; objects are the mask's connected regions with ids stable across frames and
//    the distance (m) of the point where they touch the road.
//  * Stopped vehicle: static-camera logic, anything with de-rotated flow above noise moves.
//    The same, on a homography's residual, when the translation is too small to give an FOE
//    (max_foe_sigma_px: a panning or hand-held camera).
struct GeometricClassifierOptions {
  EgoMotionOptions ego;
  TrackEvidenceOptions evidence;
  // Standard deviation of one vector's flow (both end points' tracking noise), pixels (> 0).
  double flow_noise_px = 0.35;
  // ... plus this fraction of the flow's length, in quadrature (>= 0).
  double flow_noise_rel = 0.04;
  // Floor of the FOE's standard deviation used in the direction test, pixels (>= 0): the
  // refinement's covariance ignores model error (lens, rolling shutter).
  double foe_sigma_floor_px = 3.0;
  // Vectors closer than this to the FOE have no usable direction: labelled outlier (pixels).
  double min_foe_distance_px = 15.0;
  // Translation the flow does not determine: when the FOE's standard deviation (from the
  // ego-motion refinement's covariance, before foe_sigma_floor_px) exceeds this, the FOE and
  // everything built on it (direction, ground bound, object depth, road scale) mean nothing,
  // and the frame is classified with the static-camera logic on the residual of a background
  // model (see unobservable_homography), the speed unknown, not zero (pixels, > 0). A hand-held
  // or panning camera that barely translates is the case: on the DAVIS clip the FOE's sigma is
  // 10 px to 1e11 px in every frame that has an FOE, while on vehicle footage it stays under
  // 1.6 px (9 synthetic scenes, Udacity, KITTI). The essential matrix there trades the pan for
  // a sideways translation (the bas-relief ambiguity) and the FOE lands thousands of pixels
  // out, on either side from frame to frame. DAVIS mask F 0.249 -> 0.458 with this fallback;
  // the synthetic scenes and the vehicle clips never reach it.
  double max_foe_sigma_px = 6.0;
  // ... and the background's motion is then a homography fitted to all vectors (the dominant
  // plane; the rotation if none fits).
  HomographyEstimatorOptions unobservable_homography;
  // Aperture (FlowVector::aperture): the direction test's flow noise variance is multiplied by
  // the aperture's extent across the radial line, at most by this factor (>= 1; 1 = off). A
  // track on an edge slides along it, and on an edge that is not radial (a building's vertical
  // outline beside the FOE) the slide reads as flow off the radial line. Only the direction
  // test: the ground bound and object depth compare the radial component, and an oncoming car's
  // tracks near the horizon sit on its horizontal outlines, whose slide direction is the radial
  // one there (inflating the radial noise too cost `oncoming` mask F 0.455 -> 0.403). The cap
  // is low because a moving object's own tracks sit on its outline too: on the KITTI clip the
  // car ahead, found by the direction test, is an object in 21 of 29 frames with the aperture
  // off, 23 at 2, 11 at 3 and none of frames 5-17 at 4 or more. On the 9 synthetic scenes
  // (run + eval) mask F mean 0.629 (off) -> 0.635 (2), 0.638 (30); moving-vector F 0.569 ->
  // 0.578 (2), 0.583 (30).
  double aperture_max_inflation = 2.0;
  // Ground bound: a static point's radial flow must be >= (1 - ground_margin) x the road's.
  // The margin absorbs the scale's uncertainty and road slope (0..1).
  double ground_margin = 0.3;
  // Fixed to the camera: below the horizon where the road flows at least
  // attached_min_road_flow_px (pixels per frame), a vector shorter than
  // max(3 noise sigmas, attached_max_flow_fraction x the road's flow) is an outlier, not a mover:
  // a windshield reflection, dirt on the lens, the hood. (A vehicle ahead that keeps our speed
  // within a few metres would be one too; at such road flow that means tailgating at speed.)
  double attached_min_road_flow_px = 8.0;
  double attached_max_flow_fraction = 0.1;
  // Ground bound only this far below the horizon, pixels (near it the road's flow is tiny).
  double ground_min_below_horizon_px = 12.0;
  // Object depth: a point seen above a road track (within object_depth_band_px columns,
  // pixels; 0 = test off) stands behind it and, if static, flows at most (1 + margin) times as
  // fast (relative to its distance from the FOE) as the road there. A track counts as road when
  // its radial flow is within 2 sigma + object_depth_road_tolerance x the road's own.
  double object_depth_band_px = 12.0;
  double object_depth_margin = 0.3;
  double object_depth_road_tolerance = 0.15;
  // ... and only for points that, at the road point's depth, are at most this high above the
  // road (metres): higher up is what overhangs the road (trees, gantries), not what stands on it.
  double object_depth_max_height_m = 4.0;
  // Object extent: a static-labelled track joins a group of moving tracks (grouped as for the
  // mask, at least mask_min_tracks) when it is within cluster_radius_px of the group (or of a
  // track that joined it), no lower than the group's lowest track and at most join_max_height_m
  // above the road at that track's depth, within cluster_radius_px of the group's columns, and
  // its de-rotated flow fits the group's flow field (translation + expansion, fitted to the
  // members) within join_gate sigmas, this frame and summed over its recent frames. This is
  // how the top of a car ahead that keeps our speed is found: near the horizon no test bounds a
  // static point's depth, and its flow is as near zero as the far background's. Needs the
  // camera height (given, or estimated from known_speed_kmh): off in the uncalibrated fallback.
  // join_gate = 0: off (sigmas, >= 0).
  double join_gate = 2.5;
  // Metres (> 0). A car's height. Measured against 3 m: 3 m lets far background behind a car
  // at our speed join (classify lead-vehicle precision 0.90 -> 0.81; mask F straight 0.59 ->
  // 0.55, lead-vehicle 0.76 -> 0.65, crossing 0.46 -> 0.43). The tops of vans and trucks above
  // 2 m are left to the other tests.
  double join_max_height_m = 2.0;
  // Road region for the scale: within this lateral offset and distance range of the road
  // ahead, metres (with a nominal 1.5 m camera height when the height is unknown).
  double road_max_lateral_m = 5.0;
  double road_min_distance_m = 3.0;
  double road_max_distance_m = 35.0;
  // At least this many road vectors for a scale measurement (>= 3).
  int road_min_vectors = 8;
  // The road region's vectors exclude tracks that have stayed within still_max_displacement_px
  // (pixels, > 0) of where they started for still_min_frames frames or more (0 = off): a track
  // fixed to the camera (a visible hood, a reflection in the windshield) has no flow, and in
  // the road region its zero drags the road's median, the speed, down; a road point within
  // road_max_distance_m moves farther than that unless the flow is too slow to measure the
  // scale anyway. On the shipped clip without its hood mask, the speed read 1 km/h in frames
  // 0-14 and 14 km/h in 21-23, and 13497 of 32434 vectors were labelled moving; with the rule,
  // 1 km/h in frames 0-5 (the hood's tracks too young to tell), 112-135 km/h from frame 6 on,
  // and 7845 moving. The 9 synthetic scenes, KITTI and the clip with its mask: masks and
  // objects unchanged, speed errors within 0.01 percentage points (frame 17 of the shipped
  // clip: 127.05 -> 127.36 km/h).
  int still_min_frames = 5;
  double still_max_displacement_px = 2.0;
  // Scale filter: process noise (relative change of speed per frame, 1 sigma) and a
  // measurement is rejected when farther than gate_sigma from the prediction (after 3 frames).
  double speed_process_noise = 0.08;
  double scale_gate_sigma = 4.0;
  // A moving track needs this many other moving tracks within support_radius_px (pixels, > 0)
  // to keep its label (0 = no such requirement). The radius grows with the tracks' residual
  // flow as the groups' link radius does (cluster_radius_flow_fraction, cluster_max_radius_px;
  // not in the unobservable-translation fallback): a near mover's few tracks lie far apart.
  // Measured on the 9 synthetic scenes (run + eval) with the link radius already scaled: mask F
  // stop-and-go 0.684 -> 0.727, overtake 0.673 -> 0.681, straight 0.632 -> 0.626, the others
  // within 0.001; mean 0.673 -> 0.678; classify oncoming 0.874 -> 0.875; Udacity and KITTI
  // objects unchanged.
  int min_support_tracks = 1;
  double support_radius_px = 50.0;
  // ... except a lone mover whose evidence is saturated (its log-odds at
  // evidence.max_log_odds: clear evidence over several frames, e.g. z >= 5 for seven frames
  // running, or z >= 6.25 for three) and that moves in the image (de-rotated flow above 3
  // flow_noise_px: what stays put may be fixed to the camera, a reflection or dirt on the
  // lens, as well as on a vehicle keeping our speed); not in the unobservable-translation
  // fallback (its residuals hold a hand-held camera's parallax: DAVIS mask F 0.450 -> 0.445
  // with it). A far pedestrian or cyclist has a single
  // track at a sparse front end's density, while a bad match (an occlusion edge, a track slipping
  // along a lane marking) rarely looks like a mover that clearly for that long. Measured on
  // classify's synthetic tracks of the crossing scene over five scene seeds (3..7; the pedestrian
  // and the cyclist have one or two tracks each): moving-vector F 0.936, 0.960, 0.655, 0.888, 0.920
  // -> 0.952, 0.986, 0.898, 0.922, 0.971; straight, lead-vehicle and oncoming within 0.002. On
  // `run`'s own LK tracks (9 synthetic scenes, run + eval) the masks do not change but for
  // lead-vehicle 0.785 -> 0.784, moving-vector F mean 0.584 -> 0.581; Udacity and KITTI
  // objects unchanged.
  bool support_exempts_saturated = true;
  // Joint evidence of new tracks. One frame's evidence takes a single track past evidence.on
  // only at z > 4.4 (FrameLogOdds), so an object seen for the first time waits a frame for its
  // label even when several of its tracks agree: at frame 1 (the first with flow) every track
  // is new, and no frame-1 mask was made on any synthetic scene (the car ahead on `straight`
  // had one moving track and five at p_moving 0.27-0.78). Independent evidence adds in
  // log-odds: a track on its first vector (TrackEvidence::State::updates == 1) with at least
  // new_track_min_log_odds (nats), among at least new_track_min_group such new tracks (itself
  // included) within support_radius_px whose de-rotated flows agree with its own (within
  // cluster_flow_tolerance_px + cluster_flow_tolerance_rel x its flow), summing to at least
  // new_track_min_sum, is labelled moving for this frame; its p_moving is raised to
  // Sigmoid(evidence.on), the label's threshold, and its evidence is left as it was, so the next
  // frame decides on its own. The sum asks for twice what one track needs, since nearby
  // tracks share errors (of the FOE, the scale) that are not independent. Not in the
  // unobservable-translation fallback (its residuals hold a hand-held camera's parallax,
  // coherent over the near background). 0 new_track_min_group = off (>= 0).
  // Measured with `compare` on the 45 synthetic scenes of seeds 1-5 (mean mask F 0.8489 without):
  // 0.8524; `straight` +0.003..+0.050 on every seed (seed 1 0.847 -> 0.861: its frame 1 found);
  // the other scenes' changes scatter both ways (the tracker's attention and the carried
  // regions feed on the labels: `curve` seed 1 +0.010, seed 3 +0.002, `reverse` seed 3 -0.013).
  // Sum 2 / 4.5 nats, minimum 0 / 0.3 nats, group 2 / 4: 0.8508-0.8513 (docs/compare.md,
  // "Session 38").
  int new_track_min_group = 3;
  double new_track_min_log_odds = 0.5;
  double new_track_min_sum = 3.0;
  // Evidence z-score at which a frame is neutral for a track (see FrameLogOdds).
  double neutral_z = 2.5;
  // A track whose de-rotated flow (in the translation-not-observable fallback: what the
  // background homography leaves of it) changes from one frame to the next by more than
  // track_jump_sigmas noise sigmas (of the difference of two vectors: sqrt(2) times
  // flow_noise_px and flow_noise_rel of the larger flow, in quadrature; >= 0) and by more than
  // track_jump_rel (>= 0, a fraction) of the larger flow has changed surface: a track at an
  // occlusion edge that a passing mover dragged along, or that fell off it onto the background.
  // Its summed evidence (the per-track sums of the temporal test) restarts there, so that what
  // the mover did is not held against the background it now sits on for the up to ten frames
  // the sums take to decay. Static points' and rigid movers' flow changes smoothly (speed
  // changes and expansion: a few percent a frame), so they keep their sums. 0 sigmas = never
  // restart. Measured (mask F over the 27 synthetic scenes of seeds 1-3, 0.8109 without):
  // 3 sigmas and 0.5 give 0.8166 (2 / 2.5 / 4 / 6 sigmas: 0.8174 / 0.8167 / 0.8164 / 0.8142;
  // relative 0.3 / 0.7 / 1.0 at 3 sigmas: 0.8161 / 0.8152 / 0.8122; forgetting the track's
  // log-odds there too: 0.8163); DAVIS 0.578 -> 0.602; classify's synthetic tracks, which never
  // change surface, within 0.001.
  double track_jump_sigmas = 3.0;
  double track_jump_rel = 0.5;
  // Known vehicle speed (e.g. CAN/GPS), km/h; when given, the scale is not estimated but the
  // camera height is (if unknown). nullopt = estimate the speed.
  std::optional<double> known_speed_kmh;

  // Dense masks.
  bool dense = true;
  // Dense flow resolution = input / dense_downscale (>= 1).
  int dense_downscale = 4;
  // Per-pixel evidence z above which a pixel is moving.
  double dense_z = 4.0;
  // Minimum texture (Shi-Tomasi minimum eigenvalue at the dense resolution) for a pixel's flow
  // to count: DIS propagates flow into textureless areas, where it is a guess.
  double dense_min_texture = 2e-4;
  // Sparse-only fallback / fusion: discs of this radius around moving tracks, pixels (>= 1).
  // With mask_radius_flow_fraction > 0, only around the tracks of groups not filled by a hull
  // (and as their minimum).
  int mask_radius_px = 8;
  // Discs around the tracks of a hull-filled group: radius = this fraction of the group's median
  // de-rotated flow (pixels per frame: a stand-in for the object's size in the image, near
  // objects flow fast), at most mask_max_radius_px pixels (both >= 0; fraction 0 = discs of
  // mask_radius_px around every group's tracks). Measured on the 9 synthetic scenes against
  // fixed 8 px discs: mean mask F 0.557 -> 0.619 (fraction 0.5: 0.615, 1.0: 0.618; raw instead
  // of de-rotated flow at 0.5: 0.613; max 24 px at 0.75: 0.613).
  double mask_radius_flow_fraction = 0.75;
  int mask_max_radius_px = 32;
  // Moving tracks closer than cluster_radius_px (pixels) whose flows differ by less than
  // cluster_flow_tolerance_px + cluster_flow_tolerance_rel x the larger flow belong to one
  // object; an object of at least hull_min_tracks tracks is filled by their convex hull
  // (0 = discs only).
  int hull_min_tracks = 3;
  // Only objects of at least this many moving tracks enter the mask (>= 1): the labels keep
  // smaller groups (a far pedestrian has two or three tracks), but as regions they are mostly
  // a thin pole's or a lane edge's slipping tracks.
  int mask_min_tracks = 3;
  double cluster_radius_px = 40.0;  // (> 0)
  double cluster_flow_tolerance_px = 1.5;
  double cluster_flow_tolerance_rel = 0.25;
  // ... or, for the mask's groups, whose de-rotated flows differ by what one expansion about
  // the FOE explains (one object at one depth coming closer or drawing away; within the same
  // tolerance), when both flow at least cluster_expansion_min_flow_px (pixels per frame,
  // >= 0). A near oncoming or passing car is large in the image, its few tracks lie far apart,
  // and its flow varies across it by tens of pixels: the plain test split it into fragments
  // (the hull of each) or single discs. Only when the translation is observable (not in the
  // fallback) and the vehicle moves; a frame's labels do not change (the tracker's attention
  // boxes, which follow the groups, do). Measured on the 27 synthetic scenes (seeds 1-3, run +
  // eval) against off: mean mask F 0.7829 -> 0.7876, no scene down (oncoming seed 3 0.640 ->
  // 0.711, curve 0.734 / 0.749 / 0.618 -> 0.742 / 0.754 / 0.636, bumpy seed 3 0.708 -> 0.727);
  // DAVIS, Udacity and KITTI objects unchanged. In an earlier form (frame-t positions), at
  // 16 px: 0.7871 (overtake seed 3 -0.016), at 8: 0.7862, at 0: 0.7863 (curve seed 3 -0.030).
  bool cluster_expansion = true;
  double cluster_expansion_min_flow_px = 24.0;
  // ... where "closer than" grows with how far the tracks' flow is from a static point's: two
  // tracks link within max(cluster_radius_px, cluster_radius_flow_fraction x the larger of
  // their residuals), at most cluster_max_radius_px (the residual: the largest of the
  // direction test's offset from the radial line, the flow toward the FOE, the deficit against
  // the road and the excess over the object-depth bound, pixels per frame; fraction >= 0,
  // 0 = the fixed radius; pixels, >= 0). A near mover is large in the image and its residual
  // is large, and its few tracks (a car's panels have no corners) lie far apart: an overtaking
  // car beside us flows 25-30 px per frame toward the FOE with its 4-10 tracks 40-75 px apart,
  // and at a fixed 40 px no three of them linked, so it had no mask at all in its first frames.
  // Not the flow itself: near static structure flows fast too, and its few false movers (a
  // parked car's edge) would link into one region. The same grouping finds the groups the
  // object extent grows. Not in the unobservable-translation fallback, whose residuals hold
  // the parallax of a hand-held camera's near background (DAVIS mask F 0.450 -> 0.420 with
  // it). Measured on the 9 synthetic scenes (run + eval) against the fixed radius: mask F
  // overtake 0.559 -> 0.673, stop-and-go 0.608 -> 0.684, oncoming 0.617 -> 0.637, bumpy 0.673
  // -> 0.688, curve 0.630 -> 0.637, the other four unchanged; mean 0.647 -> 0.673 (fraction 3:
  // 0.672, 5: 0.673; at most 180 px: 0.674; the flow instead of the residual: 0.670, crossing
  // 0.589 -> 0.575); object precision overtake 0.635 -> 0.860, stop-and-go 0.191 -> 0.583, oncoming
  // 0.806 -> 0.758.
  double cluster_radius_flow_fraction = 4.0;
  double cluster_max_radius_px = 120.0;
  // ... and at least the image span of this many metres at the depth of the road seen at the
  // track's pixel (below the horizon, with a camera height; metres, >= 0; 0 = off), up to
  // cluster_max_radius_px: a car near us is large in the image whatever its residual, and a
  // car keeping our speed has almost none. Its few tracks (a dark car's panels have no
  // corners) lie 40-80 px apart at 14 m, and at a fixed 40 px they split into a left and a
  // right group with the body between them in neither: on the lead-vehicle scene of synth seed
  // 2 (960x540) mask F was 0.185. Not for the support rule, whose radius stays as above.
  // Measured with `compare` on the nine synthetic scenes of seeds 1, 2 and 3 (27 scenes) against
  // 0: mean mask F 0.736 -> 0.771; lead-vehicle 0.915 / 0.185 / 0.834 -> 0.932 / 0.911 / 0.925;
  // seed 1's mean 0.784 as before (curve 0.716 -> 0.731, straight 0.802 -> 0.798, crossing
  // 0.723 -> 0.713). 2.5 m gave 0.777, but the two cars side by side ahead on the Udacity clip
  // became one object in 28 of its 33 frames after the fifth (at 1.5 m in 2, frames 12-13).
  double cluster_radius_metric_m = 1.5;
  // Bridges across a blank panel: two of a mask group's moving tracks farther apart than their
  // link radius, up to cluster_bridge_factor x it, still link (flows fitting as above) when
  // nothing between them says background: no static track within cluster_bridge_clear_px of
  // the straight line between them (frame t), none in the box between their columns from the
  // lower of the two groups' tops to the lower of their bottoms (between two cars side by side
  // the road shows there), and at least cluster_bridge_flat_fraction of the line's points
  // without texture for the dense flow (below dense_min_texture, frame t - 1). A car's
  // tracks sit at its corners, lamps and outline; its bare tailgate or door carries none, and
  // where it spans more than the link radius the car was two hulls with its middle in neither
  // (`reverse` seed 3: the receding car's two halves 45 px apart, the scene's mask F 0.744).
  // Textured ground between two movers (a pedestrian beside a cyclist) holds no track either
  // when the tracker's cells are full elsewhere, and its texture is what tells it from a
  // panel: without the texture condition `crossing` seed 1 lost 0.015. Masks only: the groups
  // for the tracker's attention (GeometricReport::track_groups) and the labels are as without
  // it, and it needs the dense stage's texture map (off without dense masks). Not in the
  // unobservable-translation fallback (DAVIS 0.633 -> 0.606 with it: a hand-held camera's near
  // background links). Measured with `compare` on the 27 synthetic scenes (seeds 1-3): mean
  // mask F 0.8503 -> 0.8549, none down by more than 0.0014 (`reverse` seed 3 0.744 -> 0.801,
  // `oncoming` seed 3 0.831 -> 0.865, `curve` seed 3 0.715 -> 0.729); the Udacity and KITTI
  // outputs unchanged (docs/compare.md, "Session 26"). Factor >= 1 (1 = off), pixels >= 0,
  // fraction in [0, 1].
  double cluster_bridge_factor = 1.5;
  double cluster_bridge_clear_px = 6.0;
  double cluster_bridge_flat_fraction = 0.5;
  // Dense pixels count only within this distance of the track-based mask (discs and hulls),
  // full-resolution pixels (0 = anywhere).
  int dense_support_px = 12;
  // ... and within dense_support_flow_fraction x its de-rotated flow (median over its tracks,
  // pixels per frame) of a group of moving tracks, up to dense_support_max_px (full-resolution
  // pixels; fraction >= 0, 0 = off; max >= 0); not in the unobservable-translation fallback. A
  // near car passing or coming at us flows fast and its textureless panels carry no track (the
  // passing car of `overtake`: none on its front half), so its mask stopped 12 px past its
  // tracks; DIS's flow there is the car's and distinct from the background's. A car keeping
  // our speed flows little and keeps 12 px: the background around it flows as little, and DIS
  // spreads the car into it. Measured with `compare` on the 27 synthetic scenes of seeds 1-3:
  // mean mask F 0.7746 -> 0.7829 (overtake 0.819 / 0.853 / 0.812 -> 0.850 / 0.877 / 0.825,
  // bumpy +0.005 to +0.03, oncoming +0.01 to +0.03; straight, lead-vehicle, crossing as before),
  // DAVIS as before; the masks of the Udacity clip differ by 171 pixels over its 38 frames,
  // KITTI's by 1890 over 29, their objects as before.
  // At 4: 0.7847, but on the Udacity clip the guard rail between the two cars joined (frame 25).
  // A fixed 40 / 80 px for every group instead: 0.7789 / 0.7811 without the hole filling, DAVIS
  // 0.578 -> 0.490 / 0.452 and the Udacity cars merged.
  double dense_support_flow_fraction = 2.0;
  int dense_support_max_px = 80;
  // Objects smaller than this (full-resolution pixels) are dropped (>= 0) ...
  int min_object_area_px = 600;
  // ... except where the object's size is known in metres: with a camera height, a region whose
  // foot (its box's bottom centre) is on the road within object_metric_max_distance_m is kept
  // when its area at the foot's depth, pixels x (depth / focal length)^2, is at least
  // min_object_area_m2, whatever its pixel count (a pedestrian is about 0.8 m^2 seen from the
  // front, a car's back 2-3 m^2; 0 = the pixel rule everywhere). Farther out, near the
  // horizon, the depth from the foot's row is too uncertain to size anything (a blob in a tree
  // just below the horizon reads as hundreds of metres away and square metres large), and the
  // pixel rule stays. Measured on the 9 synthetic scenes (run + eval): object precision
  // straight 0.354 -> 0.397, lead-vehicle 0.848 -> 0.982, crossing 0.267 -> 0.306, oncoming
  // 0.533 -> 0.774, overtake 0.476 -> 0.667, bumpy 0.641 -> 0.694, the others +0.005 to +0.02,
  // object recall unchanged on 8, crossing 0.263 -> 0.280; Udacity and KITTI unchanged but for
  // fewer roadside objects on Udacity (0.38 -> 0.34 per frame). The masks did not change then;
  // since mask_objects_only they do. The metric rule reached 40 m until session 35; at 60 m
  // (the foot ~19 px below the horizon at the synthetic scenes' 768 px focal length and 1.5 m
  // height) a far pedestrian of ~350 px is an object, and its mask stays: 27-scene mean mask F
  // 0.8580 -> 0.8589 (crossing seeds 1-3 0.781 / 0.772 / 0.728 -> 0.784 / 0.788 / 0.735, no
  // other scene changed at three decimals; 80 m the same); the Udacity clip's objects the same,
  // KITTI one more (frame 5: the top of the car ahead, 59 m away). (m^2 >= 0; m > 0.)
  double min_object_area_m2 = 0.5;
  double object_metric_max_distance_m = 60.0;
  // A region is an object only if at least this many moving vectors end in it (>= 0; 0 = off).
  // Pieces that the colour cut or the hole filling split off an object's region, and regions
  // carried or grown where no moving track is left, held almost no true pixels: measured in
  // session 35 on the 27 synthetic scenes, 21 objects with no moving vector held 24 true and
  // 36932 false pixels (the largest: 4750 px of static background at 35 m while the vehicle of
  // stop-and-go stood still). At 1: 27-scene mean mask F 0.8589 -> 0.8596 (stop-and-go seed 2
  // 0.933 -> 0.939, reverse seeds 2 / 3 0.770 / 0.801 -> 0.777 / 0.807, no scene down), DAVIS
  // 0.6370 -> 0.6372, the Udacity clip's and KITTI's objects the same; 2 gave 0.8597.
  int min_object_moving_vectors = 1;
  // Hysteresis on the two size rules: a region that overlaps one of the previous frame's
  // objects (box IoU > 0.2) needs only this fraction of the size a new object needs, so that
  // an object does not flicker out when its mask shrinks for a frame. On KITTI the car ahead
  // at 20-25 m, 450-550 px of mask, fell out in frames 11, 27 and 29 once the outline tracks
  // no longer held the saturated background beside it (`outline`); at 0.5 it is an object in
  // every frame from 7 on, as before. Object F on the 9 synthetic scenes (seed 1, `eval`):
  // mean 0.6078 -> 0.6079 (oncoming and stop-and-go +0.010, reverse -0.021: 7 more false
  // objects). Masks do not change. (0, 1]; 1 = off.
  double object_keep_area_fraction = 0.5;
  // The published mask holds the objects' regions only: a region of the final mask that the two
  // size rules above drop as no object is cleared from FrameResult::mask too, so that every
  // foreground pixel of masks/ belongs to an object of frames.jsonl. The classifier's own state
  // keeps the whole mask (the next frame carries its regions, carry_masks, and a region too small
  // today may grow into an object), so tracks, labels and objects do not change. Measured in
  // session 35 (`compare`, 27 synthetic scenes of seeds 1-3): mean mask F 0.8549 -> 0.8580, up on
  // 19 scenes (straight 0.835 / 0.836 / 0.837 -> 0.840 / 0.854 / 0.849), down on 7, by at most
  // 0.014 (crossing seed 2 0.786 -> 0.772: a far pedestrian that the size rules never make an
  // object loses its mask in frames 1-7 too; at object_metric_max_distance_m 60 it is one); DAVIS
  // 0.633 -> 0.637; the Udacity clip's masks 1.1 % fewer pixels, KITTI's 0.6 %. false = the mask
  // as the cut and the hole filling left it.
  bool mask_objects_only = true;
  // A dense candidate region is kept only if this many moving tracks end in it (>= 1).
  int dense_min_tracks = 2;
  // Region growing from moving tracks: neighbouring pixels join when their dense flow differs
  // by less than this (dense-resolution pixels), up to this far from the track (full-res px).
  double dense_grow_flow_tolerance_px = 0.3;
  double dense_grow_radius_px = 60.0;
  // The flow tolerance grows by this fraction of the seed's own dense flow length (>= 0): an
  // object that comes closer or turns has a flow field that varies across it in proportion to
  // its flow, and DIS's error grows with the displacement too. Measured on the 9 synthetic
  // scenes (run + eval) against 0: mask F mean 0.635 -> 0.647 (stop-and-go 0.540 -> 0.608,
  // oncoming 0.596 -> 0.617, overtake 0.545 -> 0.559, bumpy 0.663 -> 0.673; straight,
  // lead-vehicle and crossing -0.001 to -0.002; 0.1: 0.644, 0.3: 0.649); DAVIS 0.458 -> 0.450
  // (0.3: 0.447); Udacity and KITTI objects unchanged, their mask area +0.3 % and +0.7 %.
  // With session 7's flow-scaled link and support radii: mean 0.674 -> 0.678 (stop-and-go
  // 0.717 -> 0.727, oncoming 0.626 -> 0.638, overtake 0.670 -> 0.681).
  double dense_grow_flow_tolerance_rel = 0.2;
  // Only moving tracks whose flow this frame is at least this many sigmas from a static
  // point's (their single-frame evidence z, not the summed one) seed a region (>= 0; 0 = every
  // moving track). Measured on the 9 synthetic scenes: mean mask F 0.619 -> 0.629, every scene
  // up (4: 0.627, 16: 0.628, oncoming -0.007); DAVIS 0.188 -> 0.204.
  double dense_grow_seed_min_z = 8.0;
  // Grown pixels must themselves have at least this much per-pixel evidence (sigmas, >= 0).
  double dense_grow_min_z = 1.5;
  // ... except textureless pixels, which may join on flow similarity alone.
  bool dense_grow_textureless = true;
  // ... and whose intensity differs from the seed pixel's by at most this (8-bit levels, >= 0).
  int dense_grow_intensity_tolerance = 16;
  // The per-pixel ground bound is skipped where the road's flow exceeds this (full-res px):
  // DIS underestimates large displacements on the near road, which would read as "slower than
  // the road".
  double dense_max_road_flow_px = 16.0;
  // With dense masks, each mask region is re-cut by its appearance (detect/mask_refine.h): the
  // tracks' hulls and discs and the dense regions find the moving object, a colour-based
  // minimum cut draws its outline. On the nine synthetic scenes (960x540, `compare`) mean mask
  // F 0.678 -> 0.786, on the DAVIS clip 0.450 -> 0.589, for 5-8 ms of CPU a frame on the
  // shipped 1280x720 clip (docs/bench.md, session 11). Needs the frame (Classify's `image`,
  // else the gray one); without dense masks the regions are the tracks' and are kept as they are.
  bool refine_masks = true;
  MaskRefineOptions refine;
  // The colour cut takes moving tracks as fixed foreground, except outline tracks
  // (flow/outline_tracks.h): background points beside a moving object whose LK window follows
  // the object's outline. As fixed foreground they pinned background into the cut and pulled
  // its outline outward. Measured with `compare` (27 synthetic scenes, 960x540): mean mask F
  // 0.8172 -> 0.8271, no scene down by more than 0.001 (crossing 0.728 -> 0.755 on seed 1,
  // 0.739 -> 0.797 on seed 2); DAVIS 0.596 -> 0.639; object F (`eval`, seed 1) 0.596 -> 0.608.
  // Ratio 0.9 / 0.8: 0.8251 / 0.8228; as fixed background instead: 0.8262; only tracks whose
  // flow differs from the background's by >= 0.25 / 0.5 px: 0.8252 / 0.8238. Their labels stay
  // moving (their flow is the object's, not a static point's): set static, seed 1's crossing,
  // straight, lead-vehicle and oncoming measured 0.718 / 0.840 / 0.948 / 0.752 against 0.755 /
  // 0.833 / 0.948 / 0.761. patch_radius_px 0 = off.
  OutlineTrackOptions outline;
  // The mask's holes are filled (detect/mask_ops.h, FillHoles): background enclosed by a region
  // is the region's own surface that no test could claim, a car's windows and dark panels (the
  // colour cut gives glass, as dark as the road, to the background). Last, after the colour
  // cut, with dense masks or without. Measured with `compare` on the nine synthetic scenes of
  // seeds 1-3 (27 scenes, 960x540): mean mask F 0.7708 -> 0.7746, no scene down by more than
  // 0.001 (overtake 0.806 -> 0.819, bumpy seed 3 0.662 -> 0.675, curve seed 3 0.591 -> 0.609);
  // DAVIS 0.5785 both. On the Udacity clip 5906 pixels more over its 38 frames (at most 866 a
  // frame), its objects as before; KITTI 51 pixels. The convex hull of each region instead:
  // 0.7617 (oncoming and overtake up 0.02-0.08, straight, lead-vehicle and crossing down
  // 0.05-0.07).
  bool fill_holes = true;
  // Masks carried over frames: each region of the previous frame's final mask whose moving
  // tracks are still moving is moved by their motion from frame t-1 to t (a scale and a
  // translation fitted to them, estimators/scale_translation.h) and added to this frame's
  // regions before the colour cut, which re-cuts it with them. What one frame's evidence misses
  // of a near object that an earlier frame had (a cabin whose corners lost their tracks, the
  // body of a car whose tracks LK lost at 40-100 px per frame) is kept while the object's
  // tracks move. Only with dense masks and the refinement, not in the unobservable-translation
  // fallback nor while a stationary camera turns (carry_still_max_rotation_deg), and only after
  // a frame that had them (no gap).
  bool carry_masks = true;
  // ... only for regions whose moving tracks (after the fit's trim) flow at a median de-rotated
  // rate of at least this, radians per frame (flow / focal length; 0.005 is 3.8 px per frame at
  // 768 px focal, 5.8 at 1162): slower regions are carried with their bleed, which the cut then
  // keeps and spreads, frame after frame (on the Udacity clip, all carried, the two cars ahead
  // grow into one region along the guard rail; their moving tracks flow 0.5 and 1.9 px per
  // frame, per-frame medians, at 1162 px focal; a floor of 3 px still let it happen). >= 0.
  double carry_min_flow_rad = 0.005;
  // ... and at least this many moving tracks in the region at t-1 (>= 2).
  int carry_min_tracks = 3;
  // ... and only when the fitted scale change is within [1 / carry_max_scale, carry_max_scale]
  // (> 1); beyond it the tracks are not one rigid object's. A near car leaving the image beside
  // us grows that fast: on `oncoming` (seed 1, 960x540, 20 frames/s) the last near car's
  // tracks spread from 49 to 72 px between frames 55 and 56 (scale ~1.47); at the former bound
  // of 1.4 it was not carried, and its mask in frame 56 kept 0.13 of the car (0.95 at 2.0).
  // Over the 27 synthetic scenes (`compare`, mean mask F) 1.4: 0.8464, 2.0: 0.8469 (only
  // `oncoming` changed: seed 1 0.830 -> 0.841, seed 3 0.826 -> 0.831), 3.0: as 2.0.
  double carry_max_scale = 2.0;
  // ... and while the vehicle stands still (EgoMotion.stationary), when the camera turns by less
  // than this, degrees per frame (>= 0; 0 = never while stationary): a vehicle standing still
  // does not turn, a panning camera, which the translation test calls stationary too, does (the
  // DAVIS clip's such frames turn 0.66-0.90 degrees a frame, `stop-and-go`'s stop at most 0.015).
  // A car crossing in front of a stopped vehicle enters the image with tracks on its front
  // only; its mask from the frames before keeps its body. Measured with `compare` over the 27
  // synthetic scenes (mean mask F): 0.8469 -> 0.8492; only `stop-and-go` changed (0.934 / 0.936
  // / 0.912 -> 0.960 / 0.933 / 0.950, seeds 1-3); DAVIS 0.6326 either way (0.6305 carrying in
  // its panning frames too).
  double carry_still_max_rotation_deg = 0.1;
  // ... except near the static tracks of the region that moved otherwise: a track labelled
  // static at t whose t-1 end lay in the region and whose flow misses the region's fitted motion
  // by more than the grouping tolerance (cluster_flow_tolerance_px + cluster_flow_tolerance_rel
  // x that motion) shows that the region held background there at t-1. No pixel is carried
  // within this radius (pixels, x the fitted scale) of where the motion takes that track's t-1
  // end. A near car's region that took in the parked car it passes (grey on grey, which the
  // colour cut keeps) otherwise carries the parked car along onto the buildings as the car
  // leaves the image: on `oncoming` (seed 1) frames 56-57 held 16.3k false pixels away from
  // any object, 5.0k with this. 7 px: half the LK window (15 px), the patch whose motion the
  // track measured. Measured with `compare` over the 27 synthetic scenes (mean mask F; 0 =
  // off: 0.8492): 6 / 7 / 9 / 12 / 16 px 0.8500 / 0.8503 / 0.8500 / 0.8503 / 0.8506
  // (`oncoming` seed 1 0.841 -> 0.849-0.850; 16 px costs `curve` seed 3 0.700 -> 0.682). The
  // Udacity and KITTI clips' outputs are unchanged, and DAVIS (which does not carry).
  // >= 0; 0 = off.
  double carry_veto_radius_px = 7.0;

  void Check() const;
};

// A group of moving tracks that the mask counts as one object (see mask_min_tracks).
struct TrackGroup {
  cv::Rect box;                 // bounding box of the tracks' end points, pixels
  Eigen::Vector2d median_flow;  // component-wise median flow of the tracks, pixels per frame
  int num_tracks = 0;
};

// Diagnostics of one frame.
struct GeometricReport {
  EgoMotion ego;
  int num_road_vectors = 0;
  std::optional<double> measured_step_per_height;  // this frame's raw scale measurement
  std::vector<double> z;                           // per-vector evidence score
  // Moving-track groups of at least mask_min_tracks tracks (from the labels alone: the same
  // with and without dense masks).
  std::vector<TrackGroup> track_groups;
  ClassifierTimings timings;  // where Classify spent its time
};

class GeometricClassifier {
 public:
  GeometricClassifier(const Camera& camera, std::optional<double> camera_height_m,
                      std::optional<double> fps, cv::Size image_size,
                      const GeometricClassifierOptions& options);
  ~GeometricClassifier();

  // Classifies one frame pair. `vectors` in input-image pixels; prev_gray / gray the two 8-bit
  // frames (needed only for dense masks; may be empty to skip them). `image` is the current
  // frame in colour (8-bit BGR, gray's size) for the masks' appearance refinement
  // (refine_masks); empty or of another type, it uses gray.
  // `await_prepared`: see PrepareDense.
  FrameResult Classify(int frame_index, const std::vector<FlowVector>& vectors,
                       const cv::Mat& prev_gray, const cv::Mat& gray,
                       GeometricReport* report = nullptr, const cv::Mat& image = cv::Mat(),
                       const std::function<void()>& await_prepared = nullptr);

  // The image-only half of the dense masks (both frames reduced to the dense resolution, DIS
  // flow between them, the first's texture) for the pair the next Classify is given: the same
  // prev_gray and gray buffers, unchanged. That Classify then skips the work; one given another
  // pair does it itself. The results are the same either way (tested in pipeline_test).
  // It depends on the images and, through the flow DIS starts from, on the last Classify: so
  // Pipeline runs it on a helper thread while the ego-motion is estimated (1.5-2 ms a frame at
  // the default downscale). Thread safety: it may run concurrently with the next Classify only
  // if that Classify is given an `await_prepared` that returns once it has finished (or throws
  // its exception); Classify calls it before its dense stage, and always before it returns (a
  // Classify that throws first does not: its caller then waits for the other thread itself, as
  // Pipeline does). Does nothing without options.dense or for images not of the classifier's
  // size. `prev_is_last`: the caller vouches that prev_gray is the `gray` of the last
  // PrepareDense call (since the last Reset), its pixels unchanged; that call's reduction of it
  // is then reused instead of made again (the same pixels: a frame is reduced once, as the
  // current image of one pair and the previous of the next). Pipeline, which owns its gray
  // buffers, does so.
  void PrepareDense(const cv::Mat& prev_gray, const cv::Mat& gray, bool prev_is_last = false);

  // Forgets all temporal state (tracks, scale, objects).
  void Reset();

  // The camera height in use (given, or estimated from a known speed), metres.
  std::optional<double> camera_height_m() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace foeground
