#!/usr/bin/env bash
# The embedded checks of ttwr (docs/embedded.md): builds the core for Cortex-M0 (no FPU), builds
# the Cortex-M4F firmware in tests/embedded, runs it under QEMU (mps2-an386) and checks what it
# printed against the same computation on the host: the paper-ideal RAFLDC loop (Ts = 1 ms) and the
# robust loop on paper-case1 (Ts = 33 ms). Installs the Rust targets and QEMU when they
# are missing (apt-get; run as root on a fresh Debian machine).
#
# Usage: scripts/embedded.sh
# Ends with a line "N passed, M failed" (19 checks); exits non-zero if anything failed.
set -uo pipefail
cd "$(dirname "$0")/.."

EMB=tests/embedded
MANIFEST=$EMB/Cargo.toml
TARGET=${CARGO_TARGET_DIR:-$EMB/target}
OUT=$TARGET/embedded-check
FIRMWARE=$TARGET/thumbv7em-none-eabihf/release
CHECK=$TARGET/release/check-firmware

passed=0
failed=0
step() { printf '\n==> %s\n' "$*"; }
pass() { passed=$((passed + 1)); printf 'ok: %s\n' "$*"; }
fail() { failed=$((failed + 1)); printf 'FAILED: %s\n' "$*" >&2; }
finish() {
    printf '\n%s\n' "$passed passed, $failed failed"
    [ "$failed" -eq 0 ]
    exit
}
# A check that runs a command: passes on status 0.
check() {
    local name=$1
    shift
    if "$@"; then pass "$name"; else fail "$name"; fi
}

# Runs firmware $1 under QEMU; its console goes to $OUT/$1.out. Sets qemu_status and
# qemu_seconds (wall time).
qemu_run() {
    local bin=$1 start=$SECONDS
    timeout 120 qemu-system-arm -machine mps2-an386 -cpu cortex-m4 -nographic \
        -semihosting-config enable=on,target=native -kernel "$FIRMWARE/$bin" \
        </dev/null >"$OUT/$bin.out" 2>&1
    qemu_status=$?
    qemu_seconds=$((SECONDS - start))
    sed 's/^/    /' "$OUT/$bin.out"
    if [ "$qemu_status" -eq 124 ]; then
        printf '%s: QEMU timed out after 120 s (the firmware hung)\n' "$bin" >&2
    fi
}

step "Setup: Rust targets and QEMU"
if ! rustup target add thumbv7em-none-eabihf thumbv6m-none-eabi >/dev/null; then
    fail "rustup target add thumbv7em-none-eabihf thumbv6m-none-eabi"
    finish
fi
if ! command -v qemu-system-arm >/dev/null; then
    sudo=""
    [ "$(id -u)" -eq 0 ] || sudo=sudo
    echo "qemu-system-arm not found: installing it with apt-get"
    if ! { $sudo apt-get update -qq && DEBIAN_FRONTEND=noninteractive \
        $sudo apt-get install -y -qq --no-install-recommends qemu-system-arm >/dev/null; }; then
        fail "install qemu-system-arm (apt-get)"
        finish
    fi
fi
qemu-system-arm --version | head -n 1
mkdir -p "$OUT"

step "Lints of the embedded crates"
# -p, not --all: with --all cargo fmt would also reach the path dependency's whole workspace.
if rustup component add rustfmt clippy >/dev/null 2>&1; then
    check "cargo fmt --check (embedded crates)" \
        cargo fmt --manifest-path "$MANIFEST" -p ttwr-embedded-loop -p ttwr-firmware --check
    check "cargo clippy -D warnings (embedded crates)" sh -c "
        cargo clippy --manifest-path '$MANIFEST' --release -p ttwr-embedded-loop --all-targets -- -D warnings &&
        cargo clippy --manifest-path '$MANIFEST' --release -p ttwr-firmware --target thumbv7em-none-eabihf \
            --all-targets -- -D warnings"
else
    fail "rustup component add rustfmt clippy"
fi

step "ttwr-core for Cortex-M0 (thumbv6m-none-eabi: no FPU, no atomics)"
check "ttwr-core builds for thumbv6m-none-eabi" \
    cargo build --manifest-path "$MANIFEST" --release -p ttwr-core --target thumbv6m-none-eabi

step "Firmware for Cortex-M4F (thumbv7em-none-eabihf, release)"
if cargo build --manifest-path "$MANIFEST" --release -p ttwr-firmware --target thumbv7em-none-eabihf \
    --bin paper-ideal --bin paper-case1-robust --bin fault-error --bin fault-panic; then
    pass "firmware builds"
else
    fail "firmware builds"
    finish
fi

step "Host side: the loop crate's tests and the checker"
check "loop crate host tests" cargo test --manifest-path "$MANIFEST" --release -p ttwr-embedded-loop
if ! cargo build --manifest-path "$MANIFEST" --release -p ttwr-embedded-loop --bin check-firmware; then
    fail "check-firmware builds"
    finish
fi

step "paper-ideal firmware under QEMU"
qemu_run paper-ideal
if [ "$qemu_status" -eq 0 ]; then
    pass "paper-ideal exits with status 0"
else
    fail "paper-ideal exits with status 0 (got $qemu_status)"
    finish
fi

step "Firmware output vs host"
for what in status f32-exact f64-exact f32-vs-f64; do
    check "firmware vs host: $what" "$CHECK" "$OUT/paper-ideal.out" "$what"
done

step "robust paper-case1 firmware under QEMU (Ts = 33 ms, 1515 periods, f32 and f64)"
qemu_run paper-case1-robust
echo "(QEMU ran paper-case1-robust for ${qemu_seconds} s)"
if [ "$qemu_status" -eq 0 ]; then
    pass "paper-case1-robust exits with status 0"
    for what in status robust-f32-exact robust-f64-exact robust-f32-vs-f64; do
        check "robust firmware vs host: $what" "$CHECK" "$OUT/paper-case1-robust.out" "$what"
    done
else
    fail "paper-case1-robust exits with status 0 (got $qemu_status)"
fi

step "The checks can fail"
# Flips the lowest bit of the second value (x) of the `$1 f32` line of $2 into $3.
perturb() {
    awk -v keyword="$1" '$1 == keyword && $2 == "f32" { split($0, p, "bits="); n = split(p[2], v, ",");
             hex = "0123456789abcdef"; d = index(hex, substr(v[2], 8, 1)) - 1;
             d = (d % 2 == 0) ? d + 1 : d - 1;
             v[2] = substr(v[2], 1, 7) substr(hex, d + 1, 1); line = p[1] "bits=" v[1];
             for (i = 2; i <= n; i++) line = line "," v[i]; print line; next } { print }' "$2" >"$3"
}
# One bit of the f32 x flipped: the exact comparison must reject it (status 1, not a usage error).
perturbation_rejected() {
    local name=$1 keyword=$2 source=$3 what=$4 status
    perturb "$keyword" "$source" "$OUT/perturbed-$keyword.out"
    if cmp -s "$source" "$OUT/perturbed-$keyword.out"; then
        fail "$name (nothing changed)"
        return
    fi
    "$CHECK" "$OUT/perturbed-$keyword.out" "$what"
    status=$?
    if [ "$status" -eq 1 ]; then
        pass "$name"
    else
        fail "$name (checker status $status)"
    fi
}
perturbation_rejected "a one-bit perturbation of the firmware output is rejected" \
    state "$OUT/paper-ideal.out" f32-exact
if [ -f "$OUT/paper-case1-robust.out" ]; then
    perturbation_rejected "a one-bit perturbation of the robust firmware output is rejected" \
        state-robust "$OUT/paper-case1-robust.out" robust-f32-exact
else
    fail "a one-bit perturbation of the robust firmware output is rejected (no output)"
fi

qemu_run fault-error
if [ "$qemu_status" -ne 0 ] && [ "$qemu_status" -ne 124 ] && grep -q '^status error (f32)' "$OUT/fault-error.out"; then
    pass "an error value ends the firmware with a non-zero status ($qemu_status)"
else
    fail "an error value ends the firmware with a non-zero status (got $qemu_status)"
fi

qemu_run fault-panic
if [ "$qemu_status" -ne 0 ] && [ "$qemu_status" -ne 124 ] && grep -q '^panic: ' "$OUT/fault-panic.out"; then
    pass "a panic ends the firmware with a non-zero status ($qemu_status)"
else
    fail "a panic ends the firmware with a non-zero status (got $qemu_status)"
fi

finish
