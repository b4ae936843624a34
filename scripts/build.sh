#!/usr/bin/env bash
# Builds the wasm package into pkg/: cargo (release, wasm32) -> wasm-bindgen --target web -> wasm-opt -Oz.
set -euo pipefail
cd "$(dirname "$0")/.."

cargo build --lib --target wasm32-unknown-unknown --release
wasm-bindgen --target web --out-dir pkg target/wasm32-unknown-unknown/release/sprite_rig.wasm
# The features Rust's wasm32 target enables by default, so wasm-opt accepts and keeps them.
node_modules/.bin/wasm-opt -Oz \
  --enable-bulk-memory --enable-nontrapping-float-to-int --enable-sign-ext \
  --enable-mutable-globals --enable-reference-types --enable-multivalue \
  pkg/sprite_rig_bg.wasm -o pkg/sprite_rig_bg.wasm
raw=$(wc -c < pkg/sprite_rig_bg.wasm)
gz=$(gzip -9 -c pkg/sprite_rig_bg.wasm | wc -c)
printf 'build: pkg/sprite_rig_bg.wasm %d bytes, %d gzipped\n' "$raw" "$gz"
