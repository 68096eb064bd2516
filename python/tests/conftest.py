"""Shared fixtures of the Python tests.

ctest runs them with PYTHONPATH set to the built module (build/python), FOEGROUND_CLI to the
built `foeground` binary and FOEGROUND_SOURCE_DIR to the repository root
(python/CMakeLists.txt).
"""
import json
import os
import pathlib
import subprocess

import pytest

import foeground

SOURCE_DIR = pathlib.Path(
    os.environ.get("FOEGROUND_SOURCE_DIR", pathlib.Path(__file__).resolve().parents[2]))
CLIP = SOURCE_DIR / "data/udacity-highway/test_video.mp4"
CALIB = SOURCE_DIR / "data/udacity-highway/calib.yaml"
HOOD = SOURCE_DIR / "data/udacity-highway/hood_mask.png"


def cli():
    path = os.environ.get("FOEGROUND_CLI")
    if not path:
        pytest.skip("FOEGROUND_CLI is not set (run the tests through ctest)")
    return path


def run_cli(*args):
    """Runs the `foeground` binary; fails the test with its stderr when it fails."""
    done = subprocess.run([cli(), *map(str, args)], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    return done


@pytest.fixture(scope="session")
def clip_frames():
    """The 38 frames of the shipped clip, read once."""
    return list(foeground.frames(CLIP))


@pytest.fixture(scope="session")
def synth_straight(tmp_path_factory):
    """A short `foeground synth` sequence with exact truth: frames, calib.yaml, truth per frame.

    960x540 like the README's synthetic figures; 24 frames (1.2 s at 20 fps) is enough for the
    speed filter to settle.
    """
    out = tmp_path_factory.mktemp("synth") / "straight"
    run_cli("synth", "--scenario", "straight", "--frames", 24, "--out", out)
    truth = [json.loads(line) for line in (out / "truth.jsonl").read_text().splitlines()]
    return {
        "dir": out,
        "calib": out / "calib.yaml",
        "frames": list(foeground.frames(out / "frames")),
        "truth": truth,
    }
