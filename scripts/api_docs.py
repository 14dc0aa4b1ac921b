"""Builds the Python API reference of ttwr from its docstrings with pdoc (HTML, one page per
public module) and fails on any warning pdoc gives (an unresolvable name, a module that does
not import, a docstring it cannot parse).

Usage: python scripts/api_docs.py [OUT]   (default target/api; open OUT/index.html)

Needs the package installed with its test extra (`maturin develop -E test`, as the test command
does): pdoc imports every module it documents, and ttwr.sweep needs the sweep extra's packages.
"""

from __future__ import annotations

import importlib
import os
import sys
import warnings
from pathlib import Path
from types import ModuleType

REPO = Path(__file__).resolve().parents[1]
# The public API: the package (its __all__ re-exports the classes and functions of its private
# implementation modules, documented there once) and the subpackages a user imports by name.
# Every other module is an implementation detail reached through these.
PUBLIC = (
    "ttwr",
    "ttwr.ntrailer",
    "ttwr.plot",
    "ttwr.sweep",
    "ttwr.vision",
    "ttwr.vision.calibration",
    "ttwr.vision.in_the_loop",
)


def resolve_lazy_names(module: ModuleType) -> None:
    """Puts each name of `module.__all__` into the module's namespace.

    ttwr.sweep and ttwr.vision load their names on first use (PEP 562 `__getattr__`, so that
    `import ttwr` does not need the extras); pdoc only sees what the namespace holds and would
    report the others as unresolvable.
    """
    namespace = vars(module)
    for name in getattr(module, "__all__", ()):
        if name not in namespace:
            try:
                namespace[name] = getattr(module, name)
            except AttributeError:
                pass  # not a lazy name: pdoc tries it as a submodule, and warns if it is none


def build(out: Path, public: tuple[str, ...] = PUBLIC) -> list[str]:
    """Renders the reference of the modules `public` into `out`; returns pdoc's warnings, one
    line each."""
    os.environ.setdefault("MPLBACKEND", "Agg")
    import pdoc
    import pdoc.render

    modules = {name: importlib.import_module(name) for name in public}
    for module in modules.values():
        resolve_lazy_names(module)
    # pdoc documents a submodule that its parent's __all__ names by itself (ttwr.plot, ...):
    # naming it again would be a duplicate page.
    specs = [
        name
        for name in public
        if not (
            (parent := name.rpartition(".")[0]) in modules
            and name.rpartition(".")[2] in getattr(modules[parent], "__all__", ())
        )
    ]
    pdoc.render.configure(
        docformat="restructuredtext",
        footer_text="ttwr: built by scripts/api_docs.py",
        search=True,
        show_source=False,
    )
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        pdoc.pdoc(*specs, output_directory=out)
    return [" ".join(str(w.message).split()) for w in caught]


def main(argv: list[str]) -> int:
    if len(argv) > 1:
        print("usage: api_docs.py [OUT]", file=sys.stderr)
        return 2
    out = Path(argv[0]) if argv else REPO / "target" / "api"
    problems = build(out)
    for line in problems:
        print(f"error: pdoc: {line}", file=sys.stderr)
    if problems:
        print(f"error: {len(problems)} pdoc warning(s): fix the docstrings above", file=sys.stderr)
        return 1
    pages = sorted(p.relative_to(out) for p in out.rglob("*.html"))
    print(f"API reference: {out / 'index.html'} ({len(pages)} pages)")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
