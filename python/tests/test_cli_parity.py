"""The Python module and the `foeground` CLI give the same answers for the same input."""
import csv
import json

import numpy as np
import pytest

import foeground
from conftest import CALIB, CLIP, HOOD, run_cli


@pytest.fixture(scope="module")
def cli_run(tmp_path_factory):
    """`foeground run` on the shipped clip: per frame, the vectors.csv rows and frames.jsonl."""
    out = tmp_path_factory.mktemp("run")
    run_cli("run", CLIP, "--calib", CALIB, "--ignore-mask", HOOD, "--out", out, "--overwrite",
            "--no-video")
    vectors = {}
    with open(out / "vectors.csv", newline="") as f:
        for row in csv.DictReader(f):
            vectors.setdefault(int(row["frame"]), []).append(row)
    frames = {}
    for line in (out / "frames.jsonl").read_text().splitlines():
        frame = json.loads(line)
        frames[frame["frame"]] = frame
    return {"dir": out, "vectors": vectors, "frames": frames}


@pytest.fixture(scope="module")
def python_run(clip_frames):
    detector = foeground.Detector(CALIB, ignore_mask=HOOD)
    return [detector.process(frame) for frame in clip_frames]


def test_same_vectors_and_labels(cli_run, python_run):
    assert sorted(cli_run["vectors"]) == list(range(1, 38))
    for r in python_run[1:]:
        rows = cli_run["vectors"][r.frame]
        assert len(rows) == len(r.labels)
        # vectors.csv writes coordinates in the shortest form that reads back exactly.
        np.testing.assert_array_equal([int(x["track_id"]) for x in rows], r.track_ids)
        np.testing.assert_array_equal([[float(x["x0"]), float(x["y0"])] for x in rows], r.points0)
        np.testing.assert_array_equal([[float(x["x1"]), float(x["y1"])] for x in rows], r.points)
        assert [x["label"] for x in rows] == [foeground.LABEL_NAMES[l] for l in r.labels]


def test_same_foe_speed_and_objects(cli_run, python_run):
    for r in python_run[1:]:
        j = cli_run["frames"][r.frame]
        assert j["foe"] == pytest.approx(list(r.foe), abs=5e-4)  # frames.jsonl rounds to 1e-3
        assert j["speed_kmh"] == pytest.approx(r.speed_kmh, abs=5e-4)
        assert j["n_moving"] == int(np.sum(r.labels == foeground.MOVING))
        assert [o["box"] for o in j["objects"]] == [list(o["box"]) for o in r.objects]
        assert [o["id"] for o in j["objects"]] == [o["id"] for o in r.objects]


def test_same_masks(cli_run, python_run):
    masks = list(foeground.frames(cli_run["dir"] / "masks"))  # PNGs, read as 3-channel images
    assert len(masks) == len(python_run)
    for mask, r in zip(masks, python_run):
        np.testing.assert_array_equal(mask[:, :, 0], r.mask)


def tracks_of(vectors):
    """Run's vectors as tracked points (frame, track_id, x, y), each point once, frame order."""
    points = {}
    for frame, rows in vectors.items():
        for x in rows:
            points[(frame - 1, int(x["track_id"]))] = (float(x["x0"]), float(x["y0"]))
            points[(frame, int(x["track_id"]))] = (float(x["x1"]), float(x["y1"]))
    return [(f, i, *p) for (f, i), p in sorted(points.items())]


@pytest.mark.parametrize("mode, offline", [("geometric", False), ("paper", False),
                                           ("geometric", True)])
def test_classify_matches_cli_classify(cli_run, tmp_path, mode, offline):
    tracks = tracks_of(cli_run["vectors"])
    tracks_csv = tmp_path / "tracks.csv"
    with open(tracks_csv, "w") as f:
        f.write("frame,track_id,x,y\n")
        f.writelines(f"{fr},{i},{x!r},{y!r}\n" for fr, i, x, y in tracks)
    labels_csv = tmp_path / "labels.csv"
    run_cli("classify", "--tracks", tracks_csv, "--calib", CALIB, "--mode", mode,
            *(["--offline"] if offline else []), "--out", labels_csv)
    with open(labels_csv, newline="") as f:
        cli_rows = list(csv.DictReader(f))
    from_array = foeground.classify(np.array(tracks), CALIB, mode=mode, offline=offline)
    from_csv = foeground.classify(tracks_csv, CALIB, mode=mode, offline=offline)
    for c in (from_array, from_csv):
        assert len(c) == len(cli_rows) > 1000
        np.testing.assert_array_equal(c.frame, [int(x["frame"]) for x in cli_rows])
        np.testing.assert_array_equal(c.track_id, [int(x["track_id"]) for x in cli_rows])
        assert [foeground.LABEL_NAMES[l] for l in c.labels] == [x["label"] for x in cli_rows]
        np.testing.assert_allclose(c.p_moving, [float(x["p_moving"]) for x in cli_rows],
                                   atol=5e-7)
    assert len(from_array.results) == 38 and from_array.results[0].note == "first frame: no flow"


def test_classify_reproduces_the_detectors_labels(python_run):
    # One classifier, two front doors (detect/track_classifier.h): the Detector's own tracks,
    # fed to classify, get the Detector's labels and speeds (geometric mode; its dense flow
    # shapes the masks, never the labels). Each frame's points go in the order of the
    # Detector's vectors (RANSAC sees the vectors in that order), then the points whose track
    # starts there.
    # Each point carries the aperture of the vector that ends at it (the identity for a new
    # feature): without them the geometric labels differ.
    rows, seen = [], set()
    identity = np.array([[1.0, 0.0, 1.0]])

    def add(frame, ids, points, apertures):
        for i, p, a in zip(ids, points, apertures):
            if (frame, i) not in seen:
                seen.add((frame, i))
                rows.append((frame, i, *p, *a))

    for r, after in zip(python_run[1:], python_run[2:] + [None]):
        if r.frame == 1:
            add(0, r.track_ids, r.points0, identity.repeat(len(r.track_ids), 0))
        add(r.frame, r.track_ids, r.points, r.apertures)
        if after is not None:
            add(r.frame, after.track_ids, after.points0,
                identity.repeat(len(after.track_ids), 0))
    # Rows need not be sorted: they are taken in frame order, each frame's in the given order.
    rows.sort(key=lambda row: -row[0])
    c = foeground.classify(np.array(rows), CALIB)
    start = 0
    for r in python_run[1:]:
        rows_of_frame = slice(start, start + len(r.labels))
        assert np.all(c.frame[rows_of_frame] == r.frame)
        np.testing.assert_array_equal(c.track_id[rows_of_frame], r.track_ids)
        np.testing.assert_array_equal(c.labels[rows_of_frame], r.labels)
        np.testing.assert_array_equal(c.p_moving[rows_of_frame], r.p_moving)
        start += len(r.labels)
    assert start == len(c)
    speeds = [res.speed_kmh for res in c.results[1:]]
    assert speeds == pytest.approx([r.speed_kmh for r in python_run[1:]])
