#!/usr/bin/env bash
# Builds the wasm packages: cargo (release, wasm32) -> wasm-bindgen --target web -> wasm-opt -Oz
# (one-caller inlining limited), stripping the producers and target-features sections
# (docs/SIZE.md). Two builds of the same crate:
#   pkg/                          everything (the `authoring` feature, default): `sprite-rig`
#   pkg/runtime/sprite_rig_runtime*  playback only (--no-default-features): `sprite-rig/runtime`
# each with its own cargo target directory, so switching features never rebuilds the other.
set -euo pipefail
cd "$(dirname "$0")/.."

# wasm_package CARGO_TARGET_DIR OUT_DIR OUT_NAME [cargo flags...]
wasm_package() {
  local target=$1 out=$2 name=$3
  shift 3
  cargo build --lib --target wasm32-unknown-unknown --release --target-dir "$target" "$@"
  wasm-bindgen --target web --out-dir "$out" --out-name "$name" "$target/wasm32-unknown-unknown/release/sprite_rig.wasm"
  node scripts/entry-dts.js "$out/$name.d.ts" "$out/index.d.ts"
  local wasm="$out/${name}_bg.wasm"
  # The features Rust's wasm32 target enables by default, so wasm-opt accepts and keeps them.
  # --one-caller-inline-max-function-size=20: a function with one caller is inlined into it only
  # when it is at most 20 bytes (default: any size). 3.6 KB less gzipped (2.0 KB more raw), and no
  # slower: the export shims stay smaller (docs/SIZE.md).
  node_modules/.bin/wasm-opt -Oz --one-caller-inline-max-function-size=20 \
    --strip-producers --strip-target-features \
    --enable-bulk-memory --enable-nontrapping-float-to-int --enable-sign-ext \
    --enable-mutable-globals --enable-reference-types --enable-multivalue \
    "$wasm" -o "$wasm"
  # Nothing but code and data may remain: refuse a .wasm with any custom section (name, producers,
  # target_features, debug info).
  node -e '
const b = require("fs").readFileSync(process.argv[1]);
let i = 8;
const leb = () => { let r = 0, s = 0, x; do { x = b[i++]; r += (x & 0x7f) * 2 ** s; s += 7; } while (x & 0x80); return r; };
while (i < b.length) {
  const id = b[i++], size = leb(), end = i + size;
  if (id === 0) { const n = leb(); console.error(`build: custom section "${b.subarray(i, i + n)}" left in ${process.argv[1]}`); process.exit(1); }
  i = end;
}' "$wasm"
  local raw gz
  raw=$(wc -c < "$wasm")
  gz=$(gzip -9 -c "$wasm" | wc -c)
  printf 'build: %s %d bytes, %d gzipped\n' "$wasm" "$raw" "$gz"
}

# Both builds side by side: each ends in LTO and codegen on one thread (`codegen-units = 1`), so on
# two cores together they take little longer than one. The runtime's output is held back and
# printed after the full package's, so the two do not interleave.
runtime_log=$(mktemp)
trap 'rm -f "$runtime_log"' EXIT
( wasm_package target pkg sprite_rig ) &
full=$!
( wasm_package target/runtime pkg/runtime sprite_rig_runtime --no-default-features ) >"$runtime_log" 2>&1 &
runtime=$!
full_status=0
wait "$full" || full_status=$?
runtime_status=0
wait "$runtime" || runtime_status=$?
cat "$runtime_log"
if [ "$full_status" != 0 ] || [ "$runtime_status" != 0 ]; then
  [ "$full_status" != 0 ] && echo "build: the package build (pkg/) failed" >&2
  [ "$runtime_status" != 0 ] && echo "build: the runtime build (pkg/runtime/) failed" >&2
  exit 1
fi
