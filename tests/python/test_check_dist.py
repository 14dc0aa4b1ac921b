"""scripts/check_dist.py: what the wheel and the sdist must hold, on archives made here.

The test command runs the script on the real dist/ (scripts/wheel_check.sh); these tests pin
that it finds an oversized or non-abi3 wheel, a missing file in either archive, and that its
list of what a source build needs comes from the tracked files.
"""

from __future__ import annotations

import importlib.util
import io
import tarfile
import zipfile
from pathlib import Path
from types import ModuleType

REPO = Path(__file__).resolve().parents[2]
WHEEL = "ttwr-0.1.0-cp310-abi3-manylinux_2_35_x86_64.whl"


def load_script() -> ModuleType:
    spec = importlib.util.spec_from_file_location("check_dist", REPO / "scripts" / "check_dist.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


check_dist = load_script()


def make_wheel(path: Path, names: list[str], padding: int = 0) -> Path:
    with zipfile.ZipFile(path, "w") as zf:
        for name in names:
            zf.writestr(name, b"x" * padding if name.endswith(".so") else b"")
    return path


def make_sdist(path: Path, names: list[str]) -> Path:
    with tarfile.open(path, "w:gz") as tf:
        for name in names:
            info = tarfile.TarInfo(name)
            tf.addfile(info, io.BytesIO(b""))
    return path


def test_a_complete_wheel_passes_and_each_fault_is_named(tmp_path: Path) -> None:
    modules = ["ttwr/__init__.py", "ttwr/py.typed"]
    good = make_wheel(tmp_path / WHEEL, ["ttwr/_ttwr.abi3.so", *modules])
    assert check_dist.wheel_problems(good, modules) == []

    (tmp_path / "lacking").mkdir()
    lacking = make_wheel(tmp_path / "lacking" / WHEEL, ["ttwr/_ttwr.abi3.so"])
    assert check_dist.wheel_problems(lacking, modules) == [
        f"{WHEEL}: lacks ['ttwr/__init__.py', 'ttwr/py.typed']"
    ]

    (tmp_path / "big").mkdir()
    big = make_wheel(tmp_path / "big" / WHEEL, ["ttwr/_ttwr.abi3.so"], padding=2000)
    (problem,) = check_dist.wheel_problems(big, [], max_bytes=1000)
    assert problem.startswith(f"{WHEEL}: ") and problem.endswith("over the cap of 1000 bytes")
    cp311 = make_wheel(tmp_path / "ttwr-0.1.0-cp311-cp311-linux_x86_64.whl", ["ttwr/_ttwr.abi3.so"])
    assert "not an abi3 wheel" in check_dist.wheel_problems(cp311, [])[0]


def test_an_sdist_lacking_the_lock_file_or_a_source_fails(tmp_path: Path) -> None:
    sources = ["crates/ttwr-core/src/lib.rs", "python/ttwr/__init__.py"]
    required = list(check_dist.SDIST_REQUIRED)
    good = make_sdist(tmp_path / "good.tar.gz", [f"ttwr-0.1.0/{n}" for n in required + sources])
    assert check_dist.sdist_problems(good, sources) == []

    no_lock = [n for n in required if n != "Cargo.lock"] + sources[1:]
    bad = make_sdist(tmp_path / "bad.tar.gz", [f"ttwr-0.1.0/{n}" for n in no_lock])
    assert check_dist.sdist_problems(bad, sources) == [
        "bad.tar.gz: lacks ['Cargo.lock', 'crates/ttwr-core/src/lib.rs']"
    ]
    loose = make_sdist(tmp_path / "loose.tar.gz", ["a/Cargo.toml", "b/Cargo.lock"])
    assert "not one top folder" in check_dist.sdist_problems(loose, [])[0]


def test_a_source_build_needs_every_crate_and_the_package() -> None:
    sources = check_dist.source_files()
    for crate in check_dist.CRATES:
        assert f"crates/{crate}/Cargo.toml" in sources
        assert f"crates/{crate}/src/lib.rs" in sources
    assert {"python/ttwr/__init__.py", "python/ttwr/_ttwr.pyi", "python/ttwr/py.typed"} <= set(
        sources
    )
    # Tests and benchmarks are not needed to build (maturin ships some anyway).
    assert not [s for s in sources if "/tests/" in s or "/benches/" in s]
    assert "Cargo.lock" in check_dist.SDIST_REQUIRED
    assert "ttwr/api.py" in check_dist.package_modules()
