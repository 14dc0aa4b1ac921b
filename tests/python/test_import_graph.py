"""The tree's import graph has no circles, and ttwr-sim's rooms import only the rooms below them
(docs/architecture.md). Arrows are read from the code as text: Rust `crate::…` and `super::…`
paths of each crate (outside comments and test modules), Python imports inside the `ttwr`
package. A module's own ancestors are not arrows (a Rust child names its parent's items, a
Python module its package's), and neither are doc links.
"""

from __future__ import annotations

import re
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
CRATES = ("ttwr-core", "ttwr-sim", "ttwr-py")
# ttwr-sim's rooms from the bottom up: each may import only those before it.
SIM_ROOMS = (
    "error",
    "interrupt",
    "scenario",
    "plant",
    "sensors",
    "record",
    "sim",
    "log",
    "live",
    "run",
    "ntrailer",
    "plan",
)
Graph = dict[str, set[str]]


def rust_graph(src: Path) -> Graph:
    """Module → the modules of its crate it names, for the crate whose `src/` is `src`."""

    def module_of(f: Path) -> list[str]:
        parts = list(f.relative_to(src).with_suffix("").parts)
        return parts[:-1] if parts[-1] in ("mod", "lib") else parts

    def resolve(segs: list[str]) -> str | None:
        for k in range(len(segs), 0, -1):
            c = src.joinpath(*segs[:k])
            if c.with_suffix(".rs").is_file() or (c / "mod.rs").is_file():
                return "::".join(segs[:k])
        return None

    graph: Graph = {}
    for f in sorted(src.rglob("*.rs")):
        # A binary (`src/main.rs`, `src/bin/`) is a crate of its own, read with its own `src`.
        if f.name == "main.rs" or f.relative_to(src).parts[0] == "bin":
            continue
        text = re.split(r"\n#\[cfg\(test\)\]\s*\nmod tests", f.read_text(encoding="utf-8"))[0]
        text = "\n".join(line for line in text.split("\n") if not line.lstrip().startswith("//"))
        me = module_of(f)
        key = "::".join(me)
        for m in re.finditer(r"\b(crate|super)::((?:[a-z_][a-z0-9_]*::)*[a-z_][a-z0-9_]*)", text):
            segs = m.group(2).split("::")
            if m.group(1) == "super":
                segs = me[:-1] + segs
            target = resolve(segs)
            if target is None or target == key or key.startswith(target + "::"):
                continue
            graph.setdefault(key, set()).add(target)
    return graph


def python_graph(package: Path) -> Graph:
    """Module → the modules of the package it imports, for the package folder `package`."""
    top = package.name

    def module_of(f: Path) -> str:
        parts = list(f.relative_to(package.parent).with_suffix("").parts)
        return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)

    modules = {module_of(f) for f in package.rglob("*.py")}
    pattern = re.compile(r"^\s*from\s+(\.*)([\w.]*)\s+import\s+\(?([^)\n]*)", re.M)
    graph: Graph = {}
    for f in sorted(package.rglob("*.py")):
        me = module_of(f)
        pkg = me if f.name == "__init__.py" else me.rpartition(".")[0]
        for dots, name, names in pattern.findall(f.read_text(encoding="utf-8")):
            if dots:
                base = pkg.split(".")[: len(pkg.split(".")) - (len(dots) - 1)]
                target = ".".join(base + ([name] if name else []))
            elif name == top or name.startswith(top + "."):
                target = name
            else:
                continue
            imported = [n.strip().split(" ")[0] for n in names.split(",") if n.strip()]
            for c in [target] + [f"{target}.{n}" for n in imported]:
                while c and c not in modules:
                    c = c.rpartition(".")[0]
                if c and c != me and not me.startswith(c + "."):
                    graph.setdefault(me, set()).add(c)
    return graph


def circles(graph: Graph) -> list[list[str]]:
    """The strongly connected components of more than one module (Tarjan)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    found: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in sorted(graph.get(v, ())):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                found.append(sorted(component))

    limit = sys.getrecursionlimit()
    sys.setrecursionlimit(max(limit, 10_000))
    try:
        for v in sorted(set(graph) | {t for ts in graph.values() for t in ts}):
            if v not in index:
                visit(v)
    finally:
        sys.setrecursionlimit(limit)
    return found


@pytest.mark.parametrize("crate", CRATES)
def test_a_crate_has_no_import_circle(crate: str) -> None:
    graph = rust_graph(REPO / "crates" / crate / "src")
    assert sum(map(len, graph.values())) > 5, f"{crate}: almost no arrows read"
    assert circles(graph) == []


def test_the_command_line_program_has_no_import_circle() -> None:
    graph = rust_graph(REPO / "crates/ttwr-sim/src/bin/ttwr-sim")
    assert sum(map(len, graph.values())) > 5, "almost no arrows read"
    assert circles(graph) == []


def test_the_python_package_has_no_import_circle() -> None:
    graph = python_graph(REPO / "python" / "ttwr")
    assert sum(map(len, graph.values())) > 100, "almost no arrows read"
    assert circles(graph) == []


def test_ttwr_sims_rooms_import_only_the_rooms_below_them() -> None:
    graph = rust_graph(REPO / "crates" / "ttwr-sim" / "src")
    lib = (REPO / "crates/ttwr-sim/src/lib.rs").read_text(encoding="utf-8")
    assert sorted(re.findall(r"^pub mod (\w+);", lib, re.M)) == sorted(SIM_ROOMS)
    upward = [
        (source, target)
        for source, targets in graph.items()
        for target in targets
        if SIM_ROOMS.index(target.split("::")[0]) > SIM_ROOMS.index(source.split("::")[0])
    ]
    assert upward == []


def test_the_checker_finds_circles_and_upward_arrows(tmp_path: Path) -> None:
    src = tmp_path / "src"
    (src / "a").mkdir(parents=True)
    (src / "lib.rs").write_text("pub mod a;\npub mod b;\n")
    (src / "a" / "mod.rs").write_text("mod c;\nuse crate::b::B;\n")
    (src / "a" / "c.rs").write_text("use super::A; // a parent's item: no arrow\n")
    (src / "b.rs").write_text("// use crate::a::X; a comment\nuse crate::a::A;\n")
    assert circles(rust_graph(src)) == [["a", "b"]]
    (src / "b.rs").write_text("// use crate::a::A; only a comment now\nuse crate::a::c::C;\n")
    assert circles(rust_graph(src)) == []
    pkg = tmp_path / "pkg"
    (pkg / "sub").mkdir(parents=True)
    (pkg / "__init__.py").write_text("")
    (pkg / "sub" / "__init__.py").write_text("from ..x import f\n")
    (pkg / "x.py").write_text("def g():\n    from .sub import h\n")
    assert circles(python_graph(pkg)) == [["pkg.sub", "pkg.x"]]
