"""Errors become Python exceptions with the C++ one-line messages.

ValueError: impossible options or frames (C++ std::invalid_argument); RuntimeError: files that
are missing or broken (std::runtime_error); TypeError: wrong types.
"""
import numpy as np
import pytest

import foeground
from conftest import CALIB, CLIP, HOOD


def test_missing_calibration_file(tmp_path):
    path = tmp_path / "nope.yaml"
    with pytest.raises(RuntimeError, match="nope.yaml: "):
        foeground.Detector(path)


def test_broken_calibration_file(tmp_path):
    path = tmp_path / "calib.yaml"
    text = CALIB.read_text().replace("image_height: 720\n", "")
    path.write_text(text)
    with pytest.raises(RuntimeError, match="calib.yaml: missing key image_height"):
        foeground.Detector(str(path))
    path.write_text("")
    with pytest.raises(RuntimeError, match="file is empty"):
        foeground.classify([[0, 1, 2.0, 3.0]], path)


def test_calibration_for_another_size():
    detector = foeground.Detector(CALIB)
    with pytest.raises(ValueError, match="calibration is for 1280x720 images but the frame is "
                                         "640x480"):
        detector.process(np.zeros((480, 640, 3), np.uint8))


def test_calib_of_wrong_type():
    with pytest.raises(TypeError, match="calib"):
        foeground.Detector(42)


@pytest.mark.parametrize("frame, error, message", [
    (np.zeros((720, 1280, 3), np.float32), TypeError, "dtype uint8.*float32"),
    (np.zeros((720, 1280, 3), np.uint16), TypeError, "dtype uint8"),
    ([[0, 1], [2, 3]], TypeError, "numpy uint8 array, got list"),
    (np.zeros((720, 1280, 4), np.uint8), ValueError, "HxW or HxWx3.*720x1280x4"),
    (np.zeros((720,), np.uint8), ValueError, "got 720"),
    (np.zeros((2, 720, 1280, 3), np.uint8), ValueError, "HxW or HxWx3"),
    (np.zeros((0, 1280), np.uint8), ValueError, "empty image"),
])
def test_bad_frames(frame, error, message):
    detector = foeground.Detector(CALIB)
    with pytest.raises(error, match=message):
        detector.process(frame)
    with pytest.raises(error, match=message):
        detector.apply(frame)


def test_frame_size_changes_mid_stream():
    detector = foeground.Detector()
    detector.process(np.zeros((240, 320), np.uint8))
    with pytest.raises(ValueError, match="frame 1 is 160x120, expected 320x240"):
        detector.process(np.zeros((120, 160), np.uint8))


@pytest.mark.parametrize("kwargs, message", [
    ({"mode": "fancy"}, "mode: unknown mode 'fancy' \\(accepted: geometric, paper\\)"),
    ({"camera_height": -1.0}, "camera: camera_height: must be a finite value > 0"),
    ({"fps": 0.0}, "camera: fps: must be a finite value > 0"),
    ({"speed_kmh": -5.0}, "speed_kmh: must be >= 0"),
    ({"mode": "paper", "dense": False}, "dense=False applies to mode='geometric' only"),
    ({"kitti_camera": "2"}, "kitti_camera: must be two digits"),
    ({"tracker": {"max_features": 0}}, "max_features"),
    ({"geometric": {"ground_margin": 2.0}}, "ground_margin"),
    ({"mode": "paper", "paper": {"moving_relative": 0.0}}, "moving_relative"),
])
def test_impossible_options(kwargs, message):
    with pytest.raises(ValueError, match=message):
        foeground.Detector(CALIB, **kwargs)


@pytest.mark.parametrize("kwargs, message", [
    ({"tracker": {"max_featurez": 10}}, "tracker: unknown option 'max_featurez'"),
    ({"geometric": {"ego": {"bogus": 1}}}, "geometric.ego: unknown option 'bogus'"),
    ({"tracker": {"max_features": "many"}}, "tracker.max_features: expected int, got str"),
    ({"geometric": [1, 2]}, "geometric: expected GeometricOptions or a dict, got list"),
    ({"paper": foeground.TrackerOptions()}, "paper: expected PaperOptions"),
    ({"speed": 100}, "speed"),  # not a keyword of Detector at all
])
def test_unknown_or_mistyped_options(kwargs, message):
    with pytest.raises(TypeError, match=message):
        foeground.Detector(CALIB, **kwargs)


def test_enum_option_values():
    with pytest.raises(ValueError, match="detector: unknown value 'harris' \\(accepted: "
                                         "shi-tomasi, fast\\)"):
        foeground.TrackerOptions(detector="harris")


def test_ignore_mask_errors(tmp_path):
    with pytest.raises(RuntimeError, match="missing.png: unreadable mask image"):
        foeground.Detector(CALIB, ignore_mask=tmp_path / "missing.png")
    with pytest.raises(ValueError, match=r"ignore_mask: expected a uint8 array of shape "
                                         r"\(720, 1280\)"):
        foeground.Detector(CALIB, ignore_mask=np.zeros((10, 10), np.uint8))
    # Without a calibration the size is known at the first frame only.
    detector = foeground.Detector(ignore_mask=HOOD)
    with pytest.raises(RuntimeError, match="mask is 1280x720 but frames are 320x240"):
        detector.process(np.zeros((240, 320), np.uint8))


def test_fgmask_must_fit():
    detector = foeground.Detector(CALIB)
    frame = np.zeros((720, 1280, 3), np.uint8)
    with pytest.raises(ValueError, match=r"fgmask: .*\(720, 1280\)"):
        detector.apply(frame, np.zeros((720, 1280), np.float32))


def test_frames_errors(tmp_path):
    with pytest.raises(RuntimeError, match="no such file or directory"):
        foeground.frames(tmp_path / "missing.mp4")
    bad = tmp_path / "bad.mp4"
    bad.write_bytes(b"not a video at all" * 100)
    with pytest.raises(RuntimeError, match="bad.mp4: cannot open as a video"):
        foeground.frames(bad)
    # A video cut short: the frames before the cut, then RuntimeError naming where it stopped.
    cut = tmp_path / "cut.mp4"
    cut.write_bytes(CLIP.read_bytes()[: CLIP.stat().st_size // 2])
    reader = foeground.frames(cut)
    got = 0
    with pytest.raises(RuntimeError, match="cut.mp4: video ends or stops decoding at frame"):
        for _ in reader:
            got += 1
    assert 0 < got < 38


@pytest.mark.parametrize("tracks, message", [
    (np.zeros((3, 3)), "N x 4"),
    (np.zeros((0, 4)), "no tracked points"),
    ([[0.5, 1, 2, 3]], "row 0: frame must be an integer >= 0"),
    ([[-1, 1, 2, 3]], "frame must be an integer >= 0"),
    ([[0, 1.5, 2, 3]], "row 0: track_id must be an integer"),
    ([[0, 1, 2, 3], [0, 1, 4, 5]], "frame 0: track 1 appears twice"),
    ([[0, 1, np.nan, 3]], "frame 0, track 1: position is not finite"),
])
def test_classify_bad_tracks(tracks, message):
    with pytest.raises(ValueError, match=message):
        foeground.classify(tracks, CALIB)


def test_classify_bad_arguments(tmp_path):
    with pytest.raises(ValueError, match="image_size: needed without a calibration"):
        foeground.classify([[0, 1, 2, 3]])
    with pytest.raises(ValueError, match="calibration is for 1280x720 images but the frame is "
                                         "640x480"):
        foeground.classify([[0, 1, 2, 3]], CALIB, image_size=(640, 480))
    bad_csv = tmp_path / "tracks.csv"
    bad_csv.write_text("frame,track_id,x,y\n0,1,2\n")
    with pytest.raises(RuntimeError, match="tracks.csv:2: "):
        foeground.classify(bad_csv, CALIB)
