"""Every crate's `rust-version` is at least what its locked dependencies declare.

A crate that says `rust-version = "1.85"` while a dependency in Cargo.lock needs 1.89 promises a
toolchain that cannot build it (cargo refuses with "requires rustc 1.89"). Checking this needs no
old toolchain: `cargo metadata --locked` reports each package's declared `rust_version`, and a
crate's floor is the highest one among the dependencies it builds (normal and build
dependencies, every platform, features as the workspace unifies them). Whether the crate's own
code needs more (ttwr-sim uses `File::try_lock`, stable since 1.89) only an old toolchain can say:
`cargo +1.88 check --locked -p CRATE` (see CHANGELOG.md for the run that set today's values).
The fuzz crate declares none: it is built with nightly only.
"""

from __future__ import annotations

import json
import shutil
import subprocess
from pathlib import Path
from typing import Any

import pytest

REPO = Path(__file__).resolve().parents[2]
# Each workspace with its own Cargo.lock whose crates declare a rust-version.
WORKSPACES = ("Cargo.toml", "tests/embedded/Cargo.toml")

Version = tuple[int, ...]


def parse_version(text: str) -> Version:
    """'1.89' and '1.89.0' as comparable tuples (missing parts are 0)."""
    parts = tuple(int(p) for p in text.split("."))
    return parts + (0,) * (3 - len(parts))


def too_low(metadata: dict[str, Any]) -> list[str]:
    """One line per workspace crate whose rust-version is below a dependency's (or missing)."""
    packages = {p["id"]: p for p in metadata["packages"]}
    nodes = {n["id"]: n for n in metadata["resolve"]["nodes"]}
    problems = []
    for member in metadata["workspace_members"]:
        seen: set[str] = set()
        todo = [member]
        while todo:
            node = todo.pop()
            if node in seen:
                continue
            seen.add(node)
            for dep in nodes[node]["deps"]:
                # Dev-dependencies build only the crate's own tests, not the crate.
                if any(kind["kind"] in (None, "build") for kind in dep["dep_kinds"]):
                    todo.append(dep["pkg"])
        seen.discard(member)
        own = packages[member]
        declared = own["rust_version"]
        needs = [
            (parse_version(packages[d]["rust_version"]), packages[d])
            for d in seen
            if packages[d]["rust_version"]
        ]
        if not needs:
            continue
        floor, by = max(needs, key=lambda n: n[0])
        if declared is None or parse_version(declared) < floor:
            problems.append(
                f"{own['name']}: rust-version {declared} but {by['name']} {by['version']} "
                f"(in Cargo.lock) needs {by['rust_version']}"
            )
    return problems


def cargo_metadata(manifest: str) -> dict[str, Any]:
    out = subprocess.run(
        ["cargo", "metadata", "--locked", "--format-version", "1", "--manifest-path", manifest],
        cwd=REPO,
        check=True,
        capture_output=True,
        text=True,
    )
    result: dict[str, Any] = json.loads(out.stdout)
    return result


@pytest.mark.skipif(shutil.which("cargo") is None, reason="needs cargo (the test command has it)")
@pytest.mark.parametrize("manifest", WORKSPACES)
def test_every_crate_declares_at_least_its_dependencies_rust_version(manifest: str) -> None:
    metadata = cargo_metadata(manifest)
    assert metadata["workspace_members"], f"{manifest}: no crates"
    assert too_low(metadata) == []


def synthetic(declared: str | None, dep_version: str | None, kind: str | None) -> dict[str, Any]:
    """Metadata of one crate `a` with one dependency `b` of the given kind."""
    return {
        "workspace_members": ["a"],
        "packages": [
            {"id": "a", "name": "a", "version": "0.1.0", "rust_version": declared},
            {"id": "b", "name": "b", "version": "2.0.0", "rust_version": dep_version},
        ],
        "resolve": {
            "nodes": [
                {"id": "a", "deps": [{"pkg": "b", "dep_kinds": [{"kind": kind}]}]},
                {"id": "b", "deps": []},
            ]
        },
    }


def test_the_check_finds_a_crate_below_its_dependency() -> None:
    assert too_low(synthetic("1.85", "1.89.0", None)) == [
        "a: rust-version 1.85 but b 2.0.0 (in Cargo.lock) needs 1.89.0"
    ]
    assert too_low(synthetic(None, "1.70", "build")) != []
    assert too_low(synthetic("1.89", "1.89.0", None)) == []
    assert too_low(synthetic("1.90", "1.89", None)) == []
    # A dev-dependency does not raise the crate's floor, nor does one that declares nothing.
    assert too_low(synthetic("1.85", "1.89", "dev")) == []
    assert too_low(synthetic("1.85", None, None)) == []
    assert parse_version("1.89") == parse_version("1.89.0") < parse_version("1.100")
