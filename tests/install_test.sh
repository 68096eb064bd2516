#!/usr/bin/env bash
# Installs the built tree into a temporary prefix and builds tests/consumer against it with
# find_package(foeground): the exported package works for another project.
set -euo pipefail
build_dir="$1"
source_dir="$2"
prefix=$(mktemp -d)
trap 'rm -rf "$prefix"' EXIT
cmake --install "$build_dir" --prefix "$prefix" > /dev/null
test -x "$prefix/bin/foeground"
"$prefix/bin/foeground" --version
# The consumer is compiled like the library (e.g. the sanitizer build's flags), else an
# instrumented static library would not link into it.
cache_value() { sed -n "s/^$1:[A-Z]*=//p" "$build_dir/CMakeCache.txt"; }
cmake -S "$source_dir/tests/consumer" -B "$prefix/consumer-build" -G Ninja \
  -DCMAKE_PREFIX_PATH="$prefix" -DCMAKE_BUILD_TYPE=Release \
  -DCMAKE_CXX_FLAGS="$(cache_value CMAKE_CXX_FLAGS)" \
  -DCMAKE_EXE_LINKER_FLAGS="$(cache_value CMAKE_EXE_LINKER_FLAGS)" > /dev/null
cmake --build "$prefix/consumer-build" > /dev/null
"$prefix/consumer-build/consumer"
