#!/usr/bin/env bash
# Builds the abi3 wheel and the sdist into dist/, checks what they hold (scripts/check_dist.py),
# then installs the wheel into a fresh virtual environment with no Rust toolchain on PATH and runs
# the README's Python example there: a user of the wheel compiles nothing.
# Usage: scripts/wheel_check.sh   (maturin and python on PATH: the test command's .venv)
# Run after `maturin develop --release`, the wheel build reuses its target/ (seconds, not minutes).
set -euo pipefail
cd "$(dirname "$0")/.."
repo=$PWD

rm -rf dist
maturin build --release --locked --out dist
maturin sdist --out dist
python scripts/check_dist.py dist

scratch=$(mktemp -d "${TMPDIR:-/tmp}/ttwr-wheel.XXXXXX")
trap 'rm -rf "$scratch"' EXIT

# The sdist is a complete workspace whose Cargo.lock is current: cargo resolves it offline and
# locked (a missing member crate or a stale lock fails here; compiling it is `pip install .`).
tar -xzf dist/ttwr-*.tar.gz -C "$scratch"
cargo metadata --locked --offline --format-version 1 --no-deps \
  --manifest-path "$(echo "$scratch"/ttwr-*/Cargo.toml)" >/dev/null
echo "sdist: its workspace resolves with --locked --offline"

# PATH without rustup's and cargo's folders, so that a wheel needing a compile fails here.
no_rust_path=$(printf '%s' "$PATH" | tr ':' '\n' | grep -Ev '(/\.cargo/bin|rustup)' | paste -sd: -)
for tool in cargo rustc; do
  if found=$(PATH=$no_rust_path && command -v "$tool"); then
    echo "error: $tool is still on PATH without ~/.cargo/bin ($found): cannot show the wheel needs no Rust" >&2
    exit 1
  fi
done

start=$(date +%s.%N)
python -m venv "$scratch/venv"
# --only-binary: pip may not build anything from source, ttwr's dependencies included.
PATH=$no_rust_path "$scratch/venv/bin/python" -m pip install -q --disable-pip-version-check \
  --only-binary :all: "$repo"/dist/ttwr-*.whl
installed=$(date +%s.%N)
# Outside the checkout, so that `import ttwr` can only find the installed wheel.
(cd "$scratch" && PATH=$no_rust_path MPLBACKEND=Agg "$scratch/venv/bin/python" - "$repo/README.md" <<'EOF'
import re
import sys
from pathlib import Path

import ttwr

assert Path(ttwr.__file__).is_relative_to(sys.prefix), f"ttwr from {ttwr.__file__}, not the venv"
text = Path(sys.argv[1]).read_text(encoding="utf-8")
blocks = re.findall(r"<!-- python-example -->\s*```python\n(.*?)```", text, re.S)
assert blocks, "README.md has no <!-- python-example --> block"
exec(compile(blocks[0], "README.md", "exec"), {})
res = ttwr.simulate("paper-ideal", controller="fldc")
rms_ey = res.window("40-50")["rms_ey"]
# The README's FLDC paper-ideal run: survives, lateral RMS error about 1.8 mm over 40-50 s.
assert res.survived and 0.0 < rms_ey < 5e-3, (res.survived, rms_ey)
print(f"wheel in a fresh venv: paper-ideal survived, rms_ey(40-50 s) = {rms_ey * 1e3:.2f} mm")
EOF
)
done=$(date +%s.%N)
awk -v a="$start" -v b="$installed" -v c="$done" \
  'BEGIN { printf "fresh venv + pip install of the wheel: %.1f s; the README example: %.1f s\n", b - a, c - b }'
