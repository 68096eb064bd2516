#!/usr/bin/env bash
# Builds the library, the tool and every test with AddressSanitizer and UndefinedBehaviorSanitizer
# (gcc) in build-asan/ and runs the whole ctest suite there. Any report fails the run: UBSan
# does not recover, ASan aborts, LeakSanitizer checks every test process at exit.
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
ctest --test-dir build-asan --output-on-failure -j2
