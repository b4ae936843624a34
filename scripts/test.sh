#!/usr/bin/env bash
# `npm test`: sets up what is missing, then runs every suite. Stops at the first failure.
set -euo pipefail
cd "$(dirname "$0")/.."

started=$(date +%s)
last=$started
# Each step's heading also says how long the one before it took, so a slow CI run shows where
# its time went.
step() {
  local now
  now=$(date +%s)
  if [ -n "${current:-}" ]; then printf '(%s: %ss)\n' "$current" "$(( now - last ))"; fi
  current=$1
  last=$now
  printf '\n=== %s\n' "$*"
}

step "setup"
bash scripts/setup.sh --browser

step "cargo fmt --check"
cargo fmt --check

step "cargo clippy (native, all targets; wasm32 library and binding layer, also without the authoring feature)"
cargo clippy --all-targets -- -D warnings
cargo clippy --target wasm32-unknown-unknown --lib --tests -- -D warnings
cargo clippy --target wasm32-unknown-unknown --lib --no-default-features -- -D warnings

step "cargo test (native)"
cargo test

step "cargo test --target wasm32-unknown-unknown (wasm-bindgen-test in node)"
cargo test --target wasm32-unknown-unknown

step "build the wasm packages (pkg/, and the playback runtime in pkg/runtime/)"
bash scripts/build.sh

step "node tests (tests/js)"
node --test tests/js/

step "browser tests (tests/browser, headless chromium)"
node --test tests/browser/

step "done"
printf 'all suites passed in %ss\n' "$(( $(date +%s) - started ))"
