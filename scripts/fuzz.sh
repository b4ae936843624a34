#!/usr/bin/env bash
# npm run fuzz [-- SECONDS [TARGET...]]: runs each cargo-fuzz target (fuzz/) for SECONDS
# (default $FUZZ_SECONDS, else 60) one after the other and prints executions per target.
# Seed corpora are built from tests/fixtures first (examples/fuzz_seeds.rs); the corpora
# grow in fuzz/corpus/ and crashes land in fuzz/artifacts/ (both ignored by git).
# Needs the nightly toolchain and cargo-fuzz (installed here when missing). Not part of
# npm test.
set -euo pipefail
cd "$(dirname "$0")/.."

seconds="${1:-${FUZZ_SECONDS:-60}}"
if ! [[ "$seconds" =~ ^[0-9]+$ ]] || [ "$seconds" -lt 1 ]; then
  echo "usage: npm run fuzz -- [SECONDS] [TARGET...] (SECONDS a whole number >= 1, got '$seconds')" >&2
  exit 2
fi
shift || true
all=(png_mesh rgba_mesh_weights skeleton_weights document pose_clip)
targets=("$@")
[ "${#targets[@]}" -eq 0 ] && targets=("${all[@]}")
for t in "${targets[@]}"; do
  [[ " ${all[*]} " == *" $t "* ]] || { echo "unknown fuzz target '$t' (one of: ${all[*]})" >&2; exit 2; }
done

rustup toolchain list | grep -q '^nightly' || rustup toolchain install nightly --profile minimal
command -v cargo-fuzz >/dev/null || cargo install cargo-fuzz

# Builds compete with other work for the cores: one job, many codegen units. No sanitizer:
# the crate is safe Rust (panics, overflow checks and debug assertions are what the
# targets look for), and without AddressSanitizer each target runs 2-3x more inputs.
export CARGO_BUILD_JOBS="${CARGO_BUILD_JOBS:-1}"
cargo run --quiet --example fuzz_seeds -- fuzz/corpus
(cd fuzz && cargo +nightly fuzz build --sanitizer none --codegen-units 16)

summary=()
failed=0
for t in "${targets[@]}"; do
  mkdir -p "fuzz/corpus/$t" "fuzz/artifacts/$t"
  log="fuzz/artifacts/$t/last-run.log"
  echo "== $t: ${seconds}s"
  status=0
  (cd fuzz && cargo +nightly fuzz run --sanitizer none --codegen-units 16 "$t" "corpus/$t" -- \
      -max_total_time="$seconds" -timeout=30 -rss_limit_mb=2048 -print_final_stats=1) >"$log" 2>&1 || status=$?
  runs=$(grep -Eo 'Done [0-9]+ runs in [0-9]+ second' "$log" | tail -1 | awk '{print $2, $5}' || true)
  execs=${runs% *}
  secs=${runs#* }
  if [ -z "$runs" ]; then
    # Stopped early (a crash): the last status line has the count so far.
    execs=$(grep -Eo '^#[0-9]+' "$log" | tail -1 | tr -d '#' || true)
    secs="$seconds"
  fi
  execs=${execs:-0}
  rate=$(( execs / (secs > 0 ? secs : 1) ))
  crashes=$(find "fuzz/artifacts/$t" -type f \( -name 'crash-*' -o -name 'timeout-*' -o -name 'oom-*' -o -name 'leak-*' \) | wc -l)
  if [ "$status" -ne 0 ]; then
    failed=1
    echo "   $t stopped with status $status; see $log" >&2
    grep -E 'panicked at|ERROR: libFuzzer|SUMMARY' "$log" | head -5 >&2 || true
  fi
  summary+=("$(printf '%-18s %12s execs %8s exec/s %3s artifacts' "$t" "$execs" "$rate" "$crashes")")
done
echo
echo "target             executions           rate      crashes/timeouts kept in fuzz/artifacts"
printf '%s\n' "${summary[@]}"
exit "$failed"
