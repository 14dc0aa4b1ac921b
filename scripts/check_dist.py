"""Checks the wheel and the sdist that `maturin build` / `maturin sdist` left in a folder.

Usage: python scripts/check_dist.py DIST   (exit 1 with one line per problem)

- the wheel: exactly one `ttwr-*-abi3-*.whl` (one wheel for every CPython >= 3.10), at most
  10 MB, holding the extension module, its type stub, `py.typed` and every module of
  python/ttwr;
- the sdist: exactly one `ttwr-*.tar.gz` holding what `pip install ttwr-*.tar.gz` compiles from:
  the root Cargo.toml and Cargo.lock (a source build is `--locked` to the tested versions),
  pyproject.toml, README.md (the package's long description) and every tracked file of the
  three crates' manifests and src/ and of python/ttwr.
"""

from __future__ import annotations

import subprocess
import sys
import tarfile
import zipfile
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
MAX_WHEEL_BYTES = 10 * 1000 * 1000
CRATES = ("ttwr-core", "ttwr-sim", "ttwr-py")
# The extension module; the stub and py.typed are tracked files of python/ttwr.
WHEEL_REQUIRED = ("ttwr/_ttwr.abi3.so",)
SDIST_REQUIRED = ("Cargo.toml", "Cargo.lock", "pyproject.toml", "README.md", "PKG-INFO")


def tracked(*pathspecs: str) -> list[str]:
    """The git-tracked files under `pathspecs`, relative to the repository root."""
    out = subprocess.run(
        ["git", "ls-files", "--", *pathspecs], cwd=REPO, check=True, capture_output=True, text=True
    )
    return out.stdout.split()


def package_modules() -> list[str]:
    """Every tracked file of python/ttwr, as its path inside the wheel (ttwr/...)."""
    return [p.removeprefix("python/") for p in tracked("python/ttwr")]


def source_files() -> list[str]:
    """What a source build reads: the three crates' manifests and sources, the package."""
    crates = [f"crates/{c}/Cargo.toml" for c in CRATES] + [f"crates/{c}/src" for c in CRATES]
    return tracked(*crates, "python/ttwr")


def one(dist: Path, pattern: str, problems: list[str]) -> Path | None:
    found = sorted(dist.glob(pattern))
    if len(found) != 1:
        problems.append(f"{dist}: expected one {pattern}, found {[p.name for p in found]}")
        return None
    return found[0]


def wheel_problems(wheel: Path, modules: list[str], max_bytes: int = MAX_WHEEL_BYTES) -> list[str]:
    """What is wrong with `wheel`: its size, its tag, the files it lacks."""
    problems = []
    size = wheel.stat().st_size
    if size > max_bytes:
        problems.append(f"{wheel.name}: {size} bytes, over the cap of {max_bytes} bytes")
    if "-abi3-" not in wheel.name:
        problems.append(f"{wheel.name}: not an abi3 wheel (pyo3's abi3-py310 feature is off?)")
    with zipfile.ZipFile(wheel) as zf:
        names = set(zf.namelist())
    missing = [f for f in (*WHEEL_REQUIRED, *modules) if f not in names]
    if missing:
        problems.append(f"{wheel.name}: lacks {missing}")
    return problems


def sdist_problems(sdist: Path, sources: list[str]) -> list[str]:
    """What is wrong with `sdist`: the files a source build needs that it lacks."""
    with tarfile.open(sdist) as tf:
        names = tf.getnames()
    # Every member sits under one folder, ttwr-VERSION/.
    tops = {n.split("/", 1)[0] for n in names}
    if len(tops) != 1:
        return [f"{sdist.name}: members under {sorted(tops)}, not one top folder"]
    inside = {n.split("/", 1)[1] for n in names if "/" in n}
    missing = [f for f in (*SDIST_REQUIRED, *sources) if f not in inside]
    return [f"{sdist.name}: lacks {missing}"] if missing else []


def main(argv: list[str]) -> int:
    if len(argv) != 1:
        print("usage: check_dist.py DIST", file=sys.stderr)
        return 2
    dist = Path(argv[0])
    problems: list[str] = []
    wheel = one(dist, "ttwr-*.whl", problems)
    sdist = one(dist, "ttwr-*.tar.gz", problems)
    try:
        modules, sources = package_modules(), source_files()
    except (OSError, subprocess.CalledProcessError) as e:
        print(f"error: check_dist.py needs a git checkout (git ls-files): {e}", file=sys.stderr)
        return 1
    if wheel is not None:
        problems += wheel_problems(wheel, modules)
    if sdist is not None:
        problems += sdist_problems(sdist, sources)
    for p in problems:
        print(f"error: {p}", file=sys.stderr)
    if problems:
        return 1
    assert wheel is not None and sdist is not None
    print(f"{wheel.name}: {wheel.stat().st_size / 1e6:.1f} MB; {sdist.name}: complete")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
