#!/usr/bin/env bash
# Runs every cargo-fuzz target of fuzz/ for SECONDS each (default 60) on the nightly toolchain,
# growing the committed corpus fuzz/corpus/<target>, then minimises it: `cargo fuzz cmin`
# counting edges only (`-use_counters=0`), the smallest set of inputs that reaches every code
# edge the corpus reaches, so that the committed corpus stays small (with hit counts as well it
# kept 2,542 of 2,566 TOML inputs; edges only, 592). Prints each target's runs and inputs.
# `--cmin` only minimises.
# Needs `cargo install --locked cargo-fuzz` and a nightly toolchain; scripts/test.sh does not
# run it (tests/python/test_fuzz_corpus.py checks that the committed corpus stays small).
# Usage: scripts/fuzz.sh [--cmin] [SECONDS] [TARGET...]
set -euo pipefail
cd "$(dirname "$0")/../fuzz"
cmin_only=0
if [ "${1:-}" = "--cmin" ]; then
  cmin_only=1
  shift
fi
secs=0
if [ "$cmin_only" = 0 ]; then
  secs="${1:-60}"
  shift || true
fi
targets=("$@")
if [ ${#targets[@]} -eq 0 ]; then
  targets=(scenario_toml mcap_reader controller_update plant_step)
fi
for t in "${targets[@]}"; do
  mkdir -p "corpus/$t"
  if [ "$cmin_only" = 1 ]; then
    before=$(ls "corpus/$t" | wc -l)
    cargo +nightly fuzz cmin "$t" "corpus/$t" -- -use_counters=0 >"/tmp/ttwr-fuzz-cmin-$t.log" 2>&1 || { tail -40 "/tmp/ttwr-fuzz-cmin-$t.log"; exit 1; }
    echo "$t: corpus minimised from $before to $(ls "corpus/$t" | wc -l) inputs"
    continue
  fi
  # A single allocation over 512 MiB or 2 GiB of memory in all counts as a crash.
  cargo +nightly fuzz run "$t" "corpus/$t" -- \
    -max_total_time="$secs" -max_len=65536 -rss_limit_mb=2048 -malloc_limit_mb=512 \
    -print_final_stats=1 >"/tmp/ttwr-fuzz-$t.log" 2>&1 || { tail -40 "/tmp/ttwr-fuzz-$t.log"; exit 1; }
  runs=$(grep -Eo 'Done [0-9]+ runs in [0-9]+ second' "/tmp/ttwr-fuzz-$t.log" | tail -1)
  cargo +nightly fuzz cmin "$t" "corpus/$t" -- -use_counters=0 >"/tmp/ttwr-fuzz-cmin-$t.log" 2>&1 || { tail -40 "/tmp/ttwr-fuzz-cmin-$t.log"; exit 1; }
  echo "$t: ${runs:-?} (corpus: $(ls "corpus/$t" | wc -l) inputs)"
done
