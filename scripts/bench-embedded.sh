#!/usr/bin/env bash
# Benchmark of the Cortex-M4F firmware (a measurement, not a test; docs/embedded.md), for the
# paper-ideal RAFLDC loop (bench, footprint-f32/-f64) and the robust paper-case1 loop at 33 ms
# (bench-robust, footprint-robust-f32/-f64):
# - instructions per controller update and per plant step, f32 and f64, under QEMU with
#   -icount shift=0 (1 ns of virtual time per instruction, read through SysTick and calibrated
#   against a loop of known length);
# - flash and static RAM of the controller: section sizes of footprint-f32/-f64 minus those of
#   footprint-none, which has the same inputs and output but no controller;
# - stack depth of a controller update and of a whole run (painted stack).
# Installs the Rust target, QEMU and readelf when missing, like scripts/embedded.sh.
#
# Usage: scripts/bench-embedded.sh
set -euo pipefail
cd "$(dirname "$0")/.."

EMB=tests/embedded
MANIFEST=$EMB/Cargo.toml
TARGET=${CARGO_TARGET_DIR:-$EMB/target}
OUT=$TARGET/embedded-bench
FIRMWARE=$TARGET/thumbv7em-none-eabihf/release
CHECK=$TARGET/release/check-firmware

step() { printf '\n==> %s\n' "$*"; }
die() {
    printf 'bench-embedded: %s\n' "$*" >&2
    exit 1
}

step "Setup"
rustup target add thumbv7em-none-eabihf >/dev/null
missing=()
command -v qemu-system-arm >/dev/null || missing+=(qemu-system-arm)
command -v readelf >/dev/null || missing+=(binutils)
if [ "${#missing[@]}" -gt 0 ]; then
    sudo=""
    [ "$(id -u)" -eq 0 ] || sudo=sudo
    echo "installing ${missing[*]} with apt-get"
    $sudo apt-get update -qq
    DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
fi
qemu-system-arm --version | head -n 1
mkdir -p "$OUT"

step "Build (release)"
cargo build --manifest-path "$MANIFEST" --release -p ttwr-firmware --target thumbv7em-none-eabihf \
    --bin bench --bin paper-ideal --bin footprint-none --bin footprint-f32 --bin footprint-f64 \
    --bin bench-robust --bin paper-case1-robust --bin footprint-robust-f32 --bin footprint-robust-f64
cargo build --manifest-path "$MANIFEST" --release -p ttwr-embedded-loop --bin check-firmware

# Runs benchmark firmware $1 twice under -icount shift=0, prints its lines and whether the counts
# repeat, and checks its final states against the host with check-firmware checks $2 and $3.
bench_run() {
    local bin=$1 run start
    for run in 1 2; do
        start=$SECONDS
        timeout 300 qemu-system-arm -machine mps2-an386 -cpu cortex-m4 -nographic \
            -semihosting-config enable=on,target=native -icount shift=0 -kernel "$FIRMWARE/$bin" \
            </dev/null >"$OUT/$bin-$run.out" 2>&1 || die "$bin firmware failed (run $run): $(tail -n 3 "$OUT/$bin-$run.out")"
        echo "($bin run $run: $((SECONDS - start)) s under QEMU -icount)"
    done
    grep -E '^(calibration|bench) ' "$OUT/$bin-1.out"
    if diff <(grep '^bench ' "$OUT/$bin-1.out") <(grep '^bench ' "$OUT/$bin-2.out") >/dev/null; then
        echo "(the second run gave the same counts)"
    else
        echo "the second run's counts differ:"
        diff <(grep '^bench ' "$OUT/$bin-1.out") <(grep '^bench ' "$OUT/$bin-2.out") || true
    fi
    # The timed loop must be the tested computation: its final states equal the host's bit for bit.
    "$CHECK" "$OUT/$bin-1.out" "$2" "$3" | grep -E '^(PASS|FAIL)' || die "the benchmarked loop is not the tested one"
}

step "Instructions and stack (qemu -icount shift=0), twice to show the counts repeat"
bench_run bench f32-exact f64-exact

step "The robust loop (paper-case1, Ts = 33 ms): instructions and stack, twice"
bench_run bench-robust robust-f32-exact robust-f64-exact

step "Flash and static RAM (readelf section sizes, bytes)"
# Flash: allocated sections below the RAM base (0x2000_0000) plus .data's load image; RAM: the
# allocated sections at or above it.
sizes() {
    local flash=0 ram=0 name addr size flags
    while read -r name addr size flags; do
        [[ $flags == *A* ]] || continue
        if [ $((16#$addr)) -lt $((0x20000000)) ]; then
            flash=$((flash + 16#$size))
        else
            ram=$((ram + 16#$size))
        fi
        [ "$name" != .data ] || flash=$((flash + 16#$size))
    done < <(readelf -SW "$1" | sed -n 's/^ *\[ *[0-9]*\] //p' | awk 'NF >= 7 { print $1, $3, $5, $7 }')
    echo "$flash $ram"
}
read -r base_flash base_ram < <(sizes "$FIRMWARE/footprint-none")
printf '%-20s %10s %10s %16s %14s\n' binary flash ram "flash - none" "ram - none"
for bin in footprint-none footprint-f32 footprint-f64 footprint-robust-f32 footprint-robust-f64 \
    paper-ideal paper-case1-robust bench bench-robust; do
    read -r flash ram < <(sizes "$FIRMWARE/$bin")
    printf '%-20s %10d %10d %16d %14d\n' "$bin" "$flash" "$ram" $((flash - base_flash)) $((ram - base_ram))
done
