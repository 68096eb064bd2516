"""foeground.Detector on sequences with known answers: synthetic truth and the shipped clip."""
import numpy as np
import pytest

import foeground
from conftest import CALIB, CLIP, HOOD


def process_all(detector, frames):
    return [detector.process(frame) for frame in frames]


@pytest.fixture(scope="module")
def synth_results(synth_straight):
    detector = foeground.Detector(synth_straight["calib"])
    return process_all(detector, synth_straight["frames"])


def test_module_metadata():
    assert foeground.__version__.count(".") == 2
    assert foeground.LABEL_NAMES == ("static", "moving", "outlier")
    assert (foeground.STATIC, foeground.MOVING, foeground.OUTLIER) == (0, 1, 2)


def test_synthetic_foe_and_speed_match_truth(synth_straight, synth_results):
    truth = synth_straight["truth"]
    assert len(synth_results) == len(truth)
    # Frame 0 has no flow; every later frame has an FOE and a speed.
    first = synth_results[0]
    assert first.foe is None and first.speed_kmh is None and not first.success
    assert first.note == "first frame: no flow"
    foe_errors, speed_errors = [], []
    for result, t in zip(synth_results[1:], truth[1:]):
        assert result.success, result.note
        foe_errors.append(np.hypot(*np.subtract(result.foe, t["foe"])))
        speed_errors.append(abs(result.speed_kmh - t["speed_kmh"]))
    # README "Results": geometric mode is within ~1 px and ~0.2 km/h on `straight` (measured
    # here: FOE 0.3-1.2 px, speed within 0.4 km/h of 40 km/h).
    assert np.median(foe_errors) < 1.5 and max(foe_errors) < 3.0, foe_errors
    assert np.median(speed_errors) < 0.5 and max(speed_errors) < 1.0, speed_errors


def test_synthetic_moving_car_is_found(synth_straight, synth_results):
    # The straight scenario has a car ahead pulling away and an oncoming car. Geometric mode's
    # precision there is low (README "Results": 0.06 per pixel), so the test is that moving
    # labels fall on the true objects far more often than vectors in general do.
    def in_boxes(x, y, boxes):
        return any(bx <= x < bx + bw and by <= y < by + bh for bx, by, bw, bh in boxes)

    counts = {"all": [0, 0], "moving": [0, 0]}  # [inside, total]
    for result, t in zip(synth_results[5:], synth_straight["truth"][5:]):
        boxes = [o["box"] for o in t["objects"]]
        for (x, y), label in zip(result.points, result.labels):
            inside = in_boxes(x, y, boxes)
            for key in ("all", "moving") if label == foeground.MOVING else ("all",):
                counts[key][0] += inside
                counts[key][1] += 1
    moving_inside, moving = counts["moving"]
    all_inside, total = counts["all"]
    assert moving > 50 and moving_inside > 20
    assert moving_inside / moving > 5 * all_inside / total


def test_result_arrays_are_consistent(synth_straight, synth_results):
    height, width = synth_straight["frames"][0].shape[:2]
    for r in synth_results:
        n = len(r.labels)
        assert r.mask.shape == (height, width) and r.mask.dtype == np.uint8
        assert set(np.unique(r.mask)) <= {0, 255}
        assert r.points.shape == r.points0.shape == r.flows.shape == (n, 2)
        assert r.points.dtype == np.float64
        assert r.track_ids.shape == r.p_moving.shape == (n,)
        assert r.track_ids.dtype == np.int64 and r.labels.dtype == np.uint8
        np.testing.assert_array_equal(r.flows, r.points - r.points0)
        assert set(np.unique(r.labels)) <= {0, 1, 2}
        assert np.all((r.p_moving >= 0) & (r.p_moving <= 1))
        assert len(np.unique(r.track_ids)) == n
        assert r.label_names == foeground.LABEL_NAMES
        for o in r.objects:
            assert set(o) == {"id", "box", "n_vectors", "distance_m"}
            x, y, w, h = o["box"]
            assert 0 <= x and 0 <= y and x + w <= width and y + h <= height
            assert r.mask[y:y + h, x:x + w].any()
    # Tracks continue: most of frame 10's vectors start where frame 9's ended.
    ends = dict(zip(synth_results[9].track_ids, map(tuple, synth_results[9].points)))
    r = synth_results[10]
    chained = [tuple(p0) == ends[i] for i, p0 in zip(r.track_ids, r.points0) if i in ends]
    assert len(chained) > 0.5 * len(r.labels) and all(chained)


def test_lookahead_gives_the_same_results(clip_frames):
    # process(frame, next=...) tracks the next frame while this one is classified: the results
    # must be those of frame-by-frame processing, also when `next` is not what follows.
    plain = foeground.Detector(CALIB, ignore_mask=HOOD)
    ahead = foeground.Detector(CALIB, ignore_mask=HOOD)
    frames = clip_frames[:12]
    moving = 0
    for i, frame in enumerate(frames):
        nxt = frames[i + 1] if i + 1 < len(frames) else None
        if i == 5:
            nxt = frames[0]  # not the next frame: its work is dropped
        a = plain.process(frame)
        b = ahead.process(frame, next=nxt)
        np.testing.assert_array_equal(a.mask, b.mask)
        np.testing.assert_array_equal(a.track_ids, b.track_ids)
        np.testing.assert_array_equal(a.points, b.points)
        np.testing.assert_array_equal(a.labels, b.labels)
        np.testing.assert_array_equal(a.p_moving, b.p_moving)
        assert a.speed_kmh == b.speed_kmh and a.foe == b.foe
        moving += int((a.labels == foeground.MOVING).sum())
    assert moving > 100


def test_apply_is_process_mask(clip_frames):
    # Detector.apply mirrors cv2.BackgroundSubtractor.apply: same loop, same masks.
    by_process = foeground.Detector(CALIB, ignore_mask=HOOD)
    by_apply = foeground.Detector(CALIB, ignore_mask=HOOD)
    out = np.zeros(clip_frames[0].shape[:2], np.uint8)
    any_moving = False
    for i, frame in enumerate(clip_frames[:12]):
        mask = by_process.process(frame).mask
        if i % 2:
            fgmask = by_apply.apply(frame)
        else:
            fgmask = by_apply.apply(frame, out, 0.01)  # written into out, learningRate ignored
            assert fgmask is out
        np.testing.assert_array_equal(fgmask, mask)
        any_moving = any_moving or mask.any()
    assert any_moving
    assert not foeground.Detector(CALIB).apply(clip_frames[0]).any()  # first frame: all zero


def test_grayscale_strided_and_bgr_inputs(clip_frames):
    frames = clip_frames[:4]
    reference = process_all(foeground.Detector(CALIB), frames)
    # A strided view (here every channel reversed twice) is copied into C order: same result.
    strided = process_all(foeground.Detector(CALIB), [f[:, :, ::-1][:, :, ::-1] for f in frames])
    for a, b in zip(reference, strided):
        np.testing.assert_array_equal(a.points, b.points)
        np.testing.assert_array_equal(a.labels, b.labels)
    # Read-only arrays are read in place.
    frozen = [f.copy() for f in frames]
    for f in frozen:
        f.setflags(write=False)
    for a, b in zip(reference, process_all(foeground.Detector(CALIB), frozen)):
        np.testing.assert_array_equal(a.labels, b.labels)
    # Grayscale HxW and HxWx1 are accepted and give the same vectors as each other.
    gray = [f.mean(axis=2).astype(np.uint8) for f in frames]
    flat = process_all(foeground.Detector(CALIB), gray)
    column = process_all(foeground.Detector(CALIB), [g[:, :, None] for g in gray])
    assert len(flat[-1].labels) > 100
    for a, b in zip(flat, column):
        np.testing.assert_array_equal(a.points, b.points)


def test_udacity_speed_and_objects(clip_frames):
    # README "Real footage": geometric mode reads ~128 km/h (height 1.4 m assumed).
    results = process_all(foeground.Detector(CALIB, ignore_mask=HOOD), clip_frames)
    speeds = [r.speed_kmh for r in results[1:]]
    assert all(s is not None for s in speeds)
    assert 115 < np.median(speeds) < 140
    assert all(r.foe is not None for r in results[1:])
    assert sum(len(r.objects) > 0 for r in results[5:]) >= 25
    assert any(o["distance_m"] is not None and 3 < o["distance_m"] < 60
               for r in results for o in r.objects)


def test_uncalibrated_fallback_has_no_speed(clip_frames):
    results = process_all(foeground.Detector(None), clip_frames[:6])
    assert all(r.speed_kmh is None for r in results)
    assert all(r.foe is not None for r in results[1:])
    assert "height" in results[-1].note
    # A height and a frame rate give the approximate camera a speed.
    results = process_all(foeground.Detector(camera_height=1.4, fps=25), clip_frames[:6])
    assert results[-1].speed_kmh is not None


def test_paper_mode_and_known_speed(clip_frames):
    paper = process_all(foeground.Detector(CALIB, mode="paper", ignore_mask=HOOD),
                        clip_frames[:6])
    assert all(r.foe is not None and r.speed_kmh is not None for r in paper[1:])
    # Paper mode has no probability: p_moving is 1 for moving, 0 otherwise.
    r = paper[-1]
    np.testing.assert_array_equal(r.p_moving, (r.labels == foeground.MOVING).astype(float))
    # A known speed fixes the scale; geometric mode then estimates the camera height instead.
    known = process_all(foeground.Detector(CALIB, speed_kmh=128.0, camera_height=None,
                                           ignore_mask=HOOD), clip_frames[:6])
    assert known[-1].speed_kmh == pytest.approx(128.0)


def test_options_mirror_cpp_defaults():
    # Defaults are a default-constructed C++ struct (values from the headers).
    assert foeground.TrackerOptions().max_features == 1500
    assert foeground.TrackerOptions().detector == "shi-tomasi"
    g = foeground.GeometricOptions()
    assert (g.flow_noise_px, g.dense, g.known_speed_kmh, g.ego.max_rotation_deg) == (
        0.35, True, None, 15.0)
    p = foeground.PaperOptions()
    assert (p.moving_absolute_px, p.model.num_points, p.foe.weighting) == (
        1.5, 2000, "flow-magnitude-squared")
    assert "min_object_area_px=600" in repr(g)
    assert (g.refine_masks, g.refine.max_box_px, g.refine.smoothness) == (True, 4000, 50.0)
    r = foeground.GeometricOptions(refine={"colour_bins": 64})
    with pytest.raises(ValueError, match="colour_bins"):
        r.check()
    assert (g.refine.region_prior, g.refine.region_prior_min_seeds) == (0.7, 5)
    with pytest.raises(ValueError, match="region_prior"):
        foeground.GeometricOptions(refine={"region_prior": -1.0}).check()
    assert (g.outline.patch_radius_px, g.outline.num_neighbors, g.outline.ratio,
            g.object_keep_area_fraction) == (3, 6, 1.0, 0.5)
    with pytest.raises(ValueError, match="ratio"):
        foeground.GeometricOptions(outline={"ratio": 0}).check()
    with pytest.raises(ValueError, match="object_keep_area_fraction"):
        foeground.GeometricOptions(object_keep_area_fraction=0).check()
    assert (g.carry_max_scale, g.carry_min_tracks, g.carry_still_max_rotation_deg) == (
        2.0, 3, 0.1)
    with pytest.raises(ValueError, match="carry_still_max_rotation_deg"):
        foeground.GeometricOptions(carry_still_max_rotation_deg=-1.0).check()
    with pytest.raises(ValueError, match="carry_max_scale"):
        foeground.GeometricOptions(carry_max_scale=1.0).check()
    assert g.carry_veto_radius_px == 7.0
    with pytest.raises(ValueError, match="carry_veto_radius_px"):
        foeground.GeometricOptions(carry_veto_radius_px=-1.0).check()
    assert (g.cluster_bridge_factor, g.cluster_bridge_clear_px,
            g.cluster_bridge_flat_fraction) == (1.5, 6.0, 0.5)
    with pytest.raises(ValueError, match="cluster_bridge_flat_fraction"):
        foeground.GeometricOptions(cluster_bridge_flat_fraction=2.0).check()
    # Keyword construction, nested dicts, and check().
    g = foeground.GeometricOptions(min_object_area_px=100, ego={"min_points": 20})
    assert (g.min_object_area_px, g.ego.min_points, g.ego.max_rotation_deg) == (100, 20, 15.0)
    with pytest.raises(ValueError, match="flow_noise_px"):
        foeground.GeometricOptions(flow_noise_px=-1).check()


def test_options_reach_the_pipeline(clip_frames):
    few = process_all(foeground.Detector(CALIB, tracker={"max_features": 150}), clip_frames[:3])
    many = process_all(foeground.Detector(CALIB, tracker=foeground.TrackerOptions()),
                       clip_frames[:3])
    assert 0 < len(few[-1].labels) <= 150 < len(many[-1].labels)
    # dense=False: masks from the moving tracks only, labels unchanged (README "classify").
    dense = process_all(foeground.Detector(CALIB, ignore_mask=HOOD), clip_frames[:8])
    sparse = process_all(foeground.Detector(CALIB, ignore_mask=HOOD, dense=False),
                         clip_frames[:8])
    for a, b in zip(dense, sparse):
        np.testing.assert_array_equal(a.labels, b.labels)
    assert any((a.mask != b.mask).any() for a, b in zip(dense, sparse))


def test_reset_forgets_the_previous_frame(clip_frames):
    detector = foeground.Detector(CALIB)
    detector.process(clip_frames[0])
    assert detector.process(clip_frames[1]).foe is not None
    detector.reset()
    assert detector.process(clip_frames[2]).note == "first frame: no flow"


def test_frames_reader():
    reader = foeground.frames(CLIP)
    assert reader.fps == pytest.approx(25.0)
    frames = list(reader)
    assert len(frames) == 38
    assert frames[0].shape == (720, 1280, 3) and frames[0].dtype == np.uint8
    assert list(reader) == []  # exhausted


def test_detectors_in_threads_match_sequential_runs(clip_frames):
    # The GIL is released during process(): detectors in other threads run meanwhile and give
    # the results they give alone.
    import concurrent.futures

    frames = clip_frames[:6]

    def run(mode):
        return [r.labels for r in process_all(foeground.Detector(CALIB, mode=mode), frames)]

    alone = {mode: run(mode) for mode in ("geometric", "paper")}
    with concurrent.futures.ThreadPoolExecutor(2) as pool:
        threaded = dict(zip(alone, pool.map(run, alone)))
    for mode in alone:
        for a, b in zip(alone[mode], threaded[mode]):
            np.testing.assert_array_equal(a, b)
