"""The Python example of README.md runs as printed there and prints what it claims."""
import os
import re
import subprocess
import sys

from conftest import SOURCE_DIR


def readme_example():
    """The ```python block right after the <!-- python-example --> marker."""
    text = (SOURCE_DIR / "README.md").read_text()
    match = re.search(r"<!-- python-example -->\n```python\n(.*?)\n```", text, re.S)
    assert match, "README.md: no ```python block after <!-- python-example -->"
    return match.group(1)


def test_example_is_at_most_ten_lines():
    assert len(readme_example().splitlines()) <= 10


def test_example_prints_the_speed_of_every_frame(tmp_path):
    script = tmp_path / "example.py"
    script.write_text(readme_example() + "\n")
    # From the repository root, as the README says; PYTHONPATH is the build tree's (ctest).
    done = subprocess.run([sys.executable, str(script)], cwd=SOURCE_DIR, env=os.environ,
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    lines = done.stdout.splitlines()
    assert len(lines) == 38  # one per frame of the shipped clip
    assert lines[0] == "0 - 0 objects"  # frame 0 has no flow
    speeds = {}
    for line in lines[1:]:
        frame, speed, unit, count, objects = line.split()
        assert (unit, objects) == ("km/h", "objects") and int(count) >= 0
        speeds[int(frame)] = float(speed)
    assert sorted(speeds) == list(range(1, 38))
    # README "Output formats": frame 17 reads 128.303 km/h (printed to 0.1 km/h).
    assert abs(speeds[17] - 128.303) < 0.06
