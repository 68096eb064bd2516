#!/usr/bin/env bash
# Regenerates the measurements of docs/compare.md: renders every synthetic scenario (default
# size and length), runs `foeground compare` on each, and on the DAVIS clip of ../shared/data
# when it exists. Tables go to OUT/NAME.txt, full reports to OUT/NAME.json.
#
# Usage: scripts/compare-all.sh [--fresh] [BUILD_DIR [SYNTH_DIR [OUT_DIR]]]
#   BUILD_DIR  build tree holding tools/foeground      (default: build)
#   SYNTH_DIR  where the scenarios are rendered        (default: /tmp/synth)
#   OUT_DIR    where the tables and reports are written (default: /tmp/compare)
#   --fresh    re-render scenarios that already exist (a complete one has truth.jsonl)
set -euo pipefail

fresh=0
if [[ "${1:-}" == "--fresh" ]]; then
  fresh=1
  shift
fi
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${1:-build}"
synth_dir="${2:-/tmp/synth}"
out="${3:-/tmp/compare}"
cli="$build/tools/foeground"
[[ -x "$cli" ]] || { echo "compare-all: $cli not found (build first)" >&2; exit 1; }
mkdir -p "$synth_dir" "$out"

# The scenario list of docs/synth.md, in its order.
scenarios=(straight lead-vehicle oncoming crossing overtake curve bumpy stop-and-go reverse)

for s in "${scenarios[@]}"; do
  seq="$synth_dir/$s"
  if [[ $fresh == 1 || ! -f "$seq/truth.jsonl" ]]; then
    rm -rf "$seq"
    "$cli" synth --scenario "$s" --out "$seq"
  fi
  echo "== $s" >&2
  "$cli" compare "$seq/frames" --calib "$seq/calib.yaml" --gt "$seq" \
    --json "$out/$s.json" | tee "$out/$s.txt"
done

davis="$root/../shared/data/davis-car-shadow"
if [[ -d "$davis" ]]; then
  echo "== davis-car-shadow" >&2
  "$cli" compare "$davis/frames" --gt "$davis/masks" --json "$out/davis-car-shadow.json" |
    tee "$out/davis-car-shadow.txt"
else
  echo "compare-all: $davis not found: DAVIS skipped" >&2
fi
echo "tables in $out/*.txt, reports in $out/*.json" >&2
