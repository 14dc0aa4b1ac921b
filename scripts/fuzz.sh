#!/usr/bin/env bash
# Runs every cargo-fuzz target of fuzz/ for SECONDS each (default 60) on the nightly toolchain,
# growing the committed corpus fuzz/corpus/<target>, and prints each target's number of runs.
# Needs `cargo install --locked cargo-fuzz` and a nightly toolchain; scripts/test.sh does not
# run it.
# Usage: scripts/fuzz.sh [SECONDS] [TARGET...]
set -euo pipefail
cd "$(dirname "$0")/../fuzz"
secs="${1:-60}"
shift || true
targets=("$@")
if [ ${#targets[@]} -eq 0 ]; then
  targets=(scenario_toml mcap_reader controller_update plant_step)
fi
for t in "${targets[@]}"; do
  mkdir -p "corpus/$t"
  # A single allocation over 512 MiB or 2 GiB of memory in all counts as a crash.
  cargo +nightly fuzz run "$t" "corpus/$t" -- \
    -max_total_time="$secs" -max_len=65536 -rss_limit_mb=2048 -malloc_limit_mb=512 \
    -print_final_stats=1 >"/tmp/ttwr-fuzz-$t.log" 2>&1 || { tail -40 "/tmp/ttwr-fuzz-$t.log"; exit 1; }
  runs=$(grep -Eo 'Done [0-9]+ runs in [0-9]+ second' "/tmp/ttwr-fuzz-$t.log" | tail -1)
  echo "$t: ${runs:-?} (corpus: $(ls "corpus/$t" | wc -l) inputs)"
done
