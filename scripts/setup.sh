#!/usr/bin/env bash
# Installs what sprite-rig's build and tests need, skipping whatever is already there.
#   scripts/setup.sh            toolchain + npm dependencies (enough for `npm start`)
#   scripts/setup.sh --browser  also Debian's chromium for the browser tests
# Nothing is downloaded as a prebuilt binary: the wasm-bindgen CLI is built from crates.io,
# wasm-opt comes from the npm package `binaryen`, chromium from Debian's packages.
set -euo pipefail
cd "$(dirname "$0")/.."

want_browser=0
[ "${1:-}" = "--browser" ] && want_browser=1
say() { printf 'setup: %s\n' "$*"; }

# Rust toolchain pieces.
if ! command -v cargo >/dev/null 2>&1; then
  say "cargo is not on the PATH; install Rust with rustup first" >&2
  exit 1
fi
if ! rustup target list --installed 2>/dev/null | grep -qx wasm32-unknown-unknown; then
  say "adding the wasm32-unknown-unknown target"
  rustup target add wasm32-unknown-unknown
fi
for component in rustfmt clippy; do
  if ! rustup component list --installed 2>/dev/null | grep -q "^${component}"; then
    say "adding rustup component ${component}"
    rustup component add "${component}"
  fi
done

# The wasm-bindgen CLI must be exactly the version of the wasm-bindgen crate in Cargo.lock.
wb_version=$(awk '/^name = "wasm-bindgen"$/ { getline; gsub(/version = |"/, ""); print; exit }' Cargo.lock)
if [ -z "${wb_version}" ]; then
  say "could not read the wasm-bindgen version from Cargo.lock" >&2
  exit 1
fi
have_wb=$(wasm-bindgen --version 2>/dev/null | awk '{print $2}' || true)
if [ "${have_wb}" != "${wb_version}" ]; then
  say "installing wasm-bindgen-cli ${wb_version} (found '${have_wb:-none}'; takes a few minutes)"
  # No --locked: a locked dependency is newer than the registry reachable here has.
  cargo install wasm-bindgen-cli --version "${wb_version}"
fi

# npm dependencies, when node_modules is missing or older than the lock file.
if [ ! -f node_modules/.package-lock.json ] || [ package-lock.json -nt node_modules/.package-lock.json ]; then
  say "installing npm dependencies"
  npm install --no-audit --no-fund
fi

# Chromium for the browser tests.
if [ "${want_browser}" = 1 ] && ! command -v chromium >/dev/null 2>&1; then
  if [ "$(id -u)" = 0 ]; then
    say "installing Debian's chromium"
    export DEBIAN_FRONTEND=noninteractive
    apt-get update -qq
    apt-get install -y -qq chromium >/dev/null
  elif command -v sudo >/dev/null 2>&1; then
    say "installing Debian's chromium (sudo)"
    sudo DEBIAN_FRONTEND=noninteractive apt-get update -qq
    sudo DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium >/dev/null
  else
    say "no chromium on the PATH and no root to install it: apt-get install chromium" >&2
    exit 1
  fi
fi
say "ready"
