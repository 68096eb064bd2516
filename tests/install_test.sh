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
cmake -S "$source_dir/tests/consumer" -B "$prefix/consumer-build" -G Ninja \
  -DCMAKE_PREFIX_PATH="$prefix" -DCMAKE_BUILD_TYPE=Release > /dev/null
cmake --build "$prefix/consumer-build" > /dev/null
"$prefix/consumer-build/consumer"
