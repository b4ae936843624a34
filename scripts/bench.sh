#!/usr/bin/env bash
# `npm run bench`: setup, then the wasm packages (scripts/build.sh) and the native benchmarks
# built side by side (each build ends in LTO and codegen on one thread, so on two cores the
# pair takes little longer than the longer one), then bench/run.js, which runs and reports.
set -euo pipefail
cd "$(dirname "$0")/.."

bash scripts/setup.sh
native_log=$(mktemp)
trap 'rm -f "$native_log"' EXIT
# The same command bench/run.js runs first (then a no-op): keep the two alike. Its own target
# directory: cargo locks a target directory while it builds, and in `target/` the two builds
# took turns (the wasm build waited 3.5 minutes for this one). The wasm builds are niced: this
# one has the most work (about half the CPU time of the three builds) and the longest tail on
# one thread (the crate, then LTO of the benchmark binary), so it gets the cores first.
( cargo bench --bench native --target-dir target/bench --no-run ) >"$native_log" 2>&1 &
native=$!
wasm_status=0
nice -n 10 bash scripts/build.sh || wasm_status=$?
native_status=0
wait "$native" || native_status=$?
cat "$native_log"
if [ "$wasm_status" != 0 ]; then
  echo "bench: the wasm build failed" >&2
  exit 1
fi
if [ "$native_status" != 0 ]; then
  echo "bench: the native bench build (cargo bench --no-run) failed" >&2
  exit 1
fi
SPRITE_RIG_NATIVE_BUILT=1 exec node bench/run.js
