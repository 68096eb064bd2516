#!/usr/bin/env bash
# Builds the library, the tool and every test with AddressSanitizer and UndefinedBehaviorSanitizer
# (gcc) in build-asan/ and runs the ctest suite there, all but the whole-scene tests (below).
# Any report fails the run: UBSan does not recover, ASan aborts, LeakSanitizer checks every test
# process at exit.
set -euo pipefail
cd "$(dirname "$0")/.."
flags="-fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer"
# -O1 -g1: fast enough for the image tests, and stack traces with file:line. No NDEBUG, so
# assertions are live too. The benchmarks are left out: they test speed, not correctness.
# The Python module is left out too: an ASan-instrumented extension loads into the
# uninstrumented /usr/bin/python3 only with the ASan runtime LD_PRELOADed, and then reports
# the interpreter's own allocations. The library it calls is covered here; the thin binding
# layer (python/*.cc) is tested by the normal build's pytest run only.
cmake -S . -B build-asan -G Ninja -DCMAKE_BUILD_TYPE=Release \
  -DCMAKE_CXX_FLAGS_RELEASE="-O1 -g1" -DCMAKE_CXX_FLAGS="$flags" \
  -DCMAKE_EXE_LINKER_FLAGS="-fsanitize=address,undefined" -DFOEGROUND_BUILD_BENCH=OFF \
  -DFOEGROUND_BUILD_PYTHON=OFF > /dev/null
cmake --build build-asan -j2
export ASAN_OPTIONS="abort_on_error=1:detect_leaks=1:strict_string_checks=1:detect_stack_use_after_return=1"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1"
# The whole-scene tests are left out here: each renders and runs 960x540 synthetic scenes of
# 20-60 frames, 9-115 s in the Release build, and under ASan+UBSan at -O1 they take 12 to 35
# times as long (measured on a 2-core Intel Xeon VM: Pipeline.ReversingKeepsTheTrackCountBounded
# 58 s -> 711 s, Scenarios/TrackClassifierScenario.MovingVectorFMeasure/crossing 7 s -> 192 s),
# which alone is more than CI's 90 minutes. They run in the Release suite of the README's test
# command; their code (pipeline, classifier, masks, carrying, tracker) runs here under the
# sanitizers in the smaller tests of the same files and in the CLI tests on the shipped clip.
scene_tests='^(Pipeline\.|Scenarios/|CliPipeline\.OutputsAreByteIdentical|CalibrateChessboard\.RecoversKnownIntrinsics|TrackClassifier\.DenserTracks)'
ctest --test-dir build-asan --output-on-failure -j2 -E "$scene_tests"
