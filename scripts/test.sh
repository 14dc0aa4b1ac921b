#!/usr/bin/env bash
# The one test command (README, CI): installs everything it needs on a fresh machine, then runs
# every check and test of ttwr. Usage: scripts/test.sh
set -euo pipefail
cd "$(dirname "$0")/.."

step() { printf '\n==> %s\n' "$*"; }

# A fresh run writes about 3.5 GB (Rust build folders 2.1 GB, the venv 0.9 GB, rustup targets):
# say so up front, since a full disk otherwise shows up minutes later as a failed compile.
# What the checkout is before the run (tracked files' contents, and every untracked file that
# .gitignore does not cover): the run must leave it so (checked at the end), so that a fresh
# clone stays clean and every output the run writes is ignored.
repo_state() { git diff HEAD 2>/dev/null | sha256sum; git status --porcelain --untracked-files=all 2>/dev/null; }
in_git=false
if git rev-parse --is-inside-work-tree >/dev/null 2>&1; then
  in_git=true
  state_before=$(repo_state)
fi

step "Disk space"
free_kb=$(df -Pk . | awk 'NR == 2 {print $4}')
echo "free here: $((free_kb / 1024)) MiB (a run from a fresh clone writes about 3.5 GB)"
if [ "$free_kb" -lt $((4 * 1024 * 1024)) ]; then
  echo "warning: less than 4 GiB free; the build may fail with 'No space left on device'" >&2
fi

step "Rust toolchain components and targets"
rustup component add rustfmt clippy >/dev/null
rustup target add thumbv7em-none-eabihf thumbv6m-none-eabi >/dev/null

step "cargo fmt --check"
cargo fmt --all -- --check

step "cargo clippy --all-targets -D warnings"
cargo clippy --workspace --all-targets -- -D warnings

step "cargo doc --no-deps -D warnings (every public item's docs resolve)"
RUSTDOCFLAGS="-D warnings" cargo doc --no-deps --workspace

step "cargo test (release: the simulation tests integrate whole runs)"
cargo test --workspace --release

step "no_std core for Cortex-M4F and Cortex-M0"
cargo build -p ttwr-core --no-default-features --features libm --target thumbv7em-none-eabihf --release
cargo build -p ttwr-core --no-default-features --features libm --target thumbv6m-none-eabi --release

step "fuzz targets still compile against the API (cargo check; fuzzing itself needs nightly: scripts/fuzz.sh)"
# libfuzzer-sys's build script compiles libFuzzer (C++) even for a check.
if ! command -v c++ >/dev/null; then
  sudo=""
  [ "$(id -u)" -eq 0 ] || sudo=sudo
  echo "c++ not found: installing g++ with apt-get (libfuzzer-sys builds libFuzzer)"
  $sudo apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends g++ >/dev/null
fi
cargo check --manifest-path fuzz/Cargo.toml --bins

step "embedded: Cortex-M4F firmware under QEMU against the host, core for Cortex-M0"
scripts/embedded.sh

step "Python: virtual environment, the ttwr package (maturin) and its test dependencies"
if [ ! -x .venv/bin/python ]; then
  python3 -m venv .venv
fi
export VIRTUAL_ENV="$PWD/.venv"
export PATH="$VIRTUAL_ENV/bin:$PATH"
python -m pip install -q --upgrade pip
python -m pip install -q "maturin>=1.16,<2"
maturin develop --release -E test

step "ruff (lint and format)"
ruff check python tests/python benches/python benches/peers examples
ruff format --check python tests/python benches/python benches/peers examples

step "mypy --strict (the Python package)"
python -m mypy --strict python/ttwr

step "Python API reference (pdoc into target/api; a pdoc warning fails)"
python scripts/api_docs.py

step "Wheel (abi3) and sdist into dist/; the wheel in a fresh venv without Rust runs the README example"
scripts/wheel_check.sh

step "pytest (API, parity with the binary, MCAP read back, figures, stub, README, vision)"
python -m pytest tests/python

step "Disk used by this run's build folders"
du -sh target tests/embedded/target fuzz/target .venv 2>/dev/null || true

step "The run changed no tracked file and left no file that .gitignore does not cover"
if $in_git; then
  state_after=$(repo_state)
  if [ "$state_after" != "$state_before" ]; then
    echo "error: the test command changed tracked files or left unignored ones (a stale lock file, a generated file?):" >&2
    diff <(printf '%s\n' "$state_before") <(printf '%s\n' "$state_after") | grep '^[<>]' >&2 || true
    exit 1
  fi
  echo "none changed"
else
  echo "not a git checkout: nothing to compare"
fi
