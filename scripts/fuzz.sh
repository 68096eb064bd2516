#!/usr/bin/env bash
# Builds the libFuzzer targets of fuzz/ in build-fuzz/ with clang and runs each for a bounded
# time, starting from the committed seeds in fuzz/corpus/<target>/. Fails when any target
# finds a crash, a sanitizer report, a leak or a broken contract; the input that did it is
# left in build-fuzz/artifacts/ (reproduce: build-fuzz/fuzz/<target> <file>).
#
#   scripts/fuzz.sh            # 60 s per target
#   scripts/fuzz.sh 600        # longer, locally
#   FUZZ_TARGETS="fuzz_calibration_kitti" scripts/fuzz.sh 30
set -euo pipefail
cd "$(dirname "$0")/.."
seconds="${1:-60}"
cxx="${FUZZ_CXX:-clang++}"
if ! command -v "$cxx" > /dev/null; then
  echo "scripts/fuzz.sh: $cxx not found (scripts/install-deps.sh installs clang)" >&2
  exit 1
fi
targets="${FUZZ_TARGETS:-fuzz_calibration_opencv_yaml fuzz_calibration_opencv_xml fuzz_calibration_kitti fuzz_calibration_ros fuzz_tracks_csv}"

cmake -S . -B build-fuzz -G Ninja -DCMAKE_BUILD_TYPE=Release -DCMAKE_CXX_COMPILER="$cxx" \
  -DFOEGROUND_BUILD_FUZZERS=ON -DFOEGROUND_BUILD_TESTS=OFF -DFOEGROUND_BUILD_BENCH=OFF > /dev/null
cmake --build build-fuzz -j2 --target fuzzers

mkdir -p build-fuzz/artifacts
failed=()
for target in $targets; do
  seeds="fuzz/corpus/${target#fuzz_}"
  # New inputs go to a scratch corpus in the build folder; the committed seeds stay small.
  work="build-fuzz/corpus/${target#fuzz_}"
  mkdir -p "$work"
  echo "+ $target for ${seconds} s (seeds: $seeds)"
  # A fixed seed (FUZZ_SEED, default 1) makes a run repeatable: CI explores what a local run
  # with the same seed and time explored, so a green local run predicts a green CI run.
  if ! build-fuzz/fuzz/"$target" -seed="${FUZZ_SEED:-1}" -max_total_time="$seconds" \
      -max_len=16384 -timeout=10 \
      -rss_limit_mb=2048 -print_final_stats=1 -artifact_prefix="build-fuzz/artifacts/$target-" \
      "$work" "$seeds" 2> "build-fuzz/$target.log"; then
    tail -n 60 "build-fuzz/$target.log" >&2
    failed+=("$target")
  else
    grep -E "^stat::(number_of_executed_units|new_units_added)|Done [0-9]+ runs" \
      "build-fuzz/$target.log" || true
  fi
done
if [ "${#failed[@]}" -gt 0 ]; then
  echo "scripts/fuzz.sh: findings in ${failed[*]}; inputs in build-fuzz/artifacts/" >&2
  exit 1
fi
echo "scripts/fuzz.sh: no findings ($seconds s per target)"
