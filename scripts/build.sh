#!/usr/bin/env bash
# Builds the wasm package into pkg/: cargo (release, wasm32) -> wasm-bindgen --target web
# -> wasm-opt -Oz (one-caller inlining limited), stripping the producers and target-features
# sections (docs/SIZE.md).
set -euo pipefail
cd "$(dirname "$0")/.."

cargo build --lib --target wasm32-unknown-unknown --release
wasm-bindgen --target web --out-dir pkg target/wasm32-unknown-unknown/release/sprite_rig.wasm
# The features Rust's wasm32 target enables by default, so wasm-opt accepts and keeps them.
# --one-caller-inline-max-function-size=20: a function with one caller is inlined into it only
# when it is at most 20 bytes (default: any size). 3.6 KB less gzipped (2.0 KB more raw), and no
# slower: the export shims stay smaller (docs/SIZE.md).
node_modules/.bin/wasm-opt -Oz --one-caller-inline-max-function-size=20 \
  --strip-producers --strip-target-features \
  --enable-bulk-memory --enable-nontrapping-float-to-int --enable-sign-ext \
  --enable-mutable-globals --enable-reference-types --enable-multivalue \
  pkg/sprite_rig_bg.wasm -o pkg/sprite_rig_bg.wasm
# Nothing but code and data may remain: refuse a .wasm with any custom section (name, producers,
# target_features, debug info).
node -e '
const b = require("fs").readFileSync("pkg/sprite_rig_bg.wasm");
let i = 8;
const leb = () => { let r = 0, s = 0, x; do { x = b[i++]; r += (x & 0x7f) * 2 ** s; s += 7; } while (x & 0x80); return r; };
while (i < b.length) {
  const id = b[i++], size = leb(), end = i + size;
  if (id === 0) { const n = leb(); console.error(`build: custom section "${b.subarray(i, i + n)}" left in pkg/sprite_rig_bg.wasm`); process.exit(1); }
  i = end;
}'
raw=$(wc -c < pkg/sprite_rig_bg.wasm)
gz=$(gzip -9 -c pkg/sprite_rig_bg.wasm | wc -c)
printf 'build: pkg/sprite_rig_bg.wasm %d bytes, %d gzipped\n' "$raw" "$gz"
