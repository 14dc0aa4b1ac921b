"""scripts/api_docs.py: the pdoc reference covers the public API and fails on pdoc's warnings.

The test command builds the real reference (a warning there fails the run); these tests pin
what the builder does with lazily loaded names, a name that does not resolve, and which modules
it documents.
"""

from __future__ import annotations

import importlib.util
import sys
from collections.abc import Iterator
from pathlib import Path
from types import ModuleType

import pytest

REPO = Path(__file__).resolve().parents[2]


def load_script() -> ModuleType:
    spec = importlib.util.spec_from_file_location("api_docs", REPO / "scripts" / "api_docs.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


api_docs = load_script()

LAZY_PACKAGE = '''"""A package whose names load on first use, as ttwr.sweep's do."""

__all__ = ["Thing", "sub"]


def __getattr__(name):
    if name == "Thing":
        from apidemo_lazy.impl import Thing

        return Thing
    raise AttributeError(name)
'''


@pytest.fixture
def packages(tmp_path: Path) -> Iterator[Path]:
    """Two throwaway packages on sys.path: one lazy and sound, one naming nothing real."""
    lazy = tmp_path / "apidemo_lazy"
    lazy.mkdir()
    (lazy / "__init__.py").write_text(LAZY_PACKAGE, encoding="utf-8")
    (lazy / "impl.py").write_text('class Thing:\n    """A documented thing."""\n', encoding="utf-8")
    (lazy / "sub.py").write_text('"""A submodule named in __all__."""\n', encoding="utf-8")
    broken = tmp_path / "apidemo_broken"
    broken.mkdir()
    (broken / "__init__.py").write_text(
        '"""Names a member it lacks."""\n__all__ = ["nowhere"]\n', encoding="utf-8"
    )
    sys.path.insert(0, str(tmp_path))
    try:
        yield tmp_path
    finally:
        sys.path.remove(str(tmp_path))
        for name in [m for m in sys.modules if m.startswith("apidemo_")]:
            del sys.modules[name]


def test_lazy_names_are_documented_without_a_warning(packages: Path) -> None:
    out = packages / "out"
    # The submodule is named in its parent's __all__: documented once, not a duplicate page.
    assert api_docs.build(out, ("apidemo_lazy", "apidemo_lazy.sub")) == []
    page = (out / "apidemo_lazy.html").read_text(encoding="utf-8")
    assert "A documented thing." in page
    assert (out / "apidemo_lazy" / "sub.html").is_file()


def test_a_name_that_does_not_resolve_is_reported(packages: Path) -> None:
    warnings = api_docs.build(packages / "out", ("apidemo_broken",))
    assert len(warnings) == 1 and "'nowhere'" in warnings[0], warnings


def test_every_public_subpackage_is_in_the_reference() -> None:
    """A new subpackage of python/ttwr is either in PUBLIC or private (`_name`)."""
    root = REPO / "python" / "ttwr"
    subpackages = {
        "ttwr." + ".".join(init.parent.relative_to(root).parts)
        for init in root.glob("*/**/__init__.py")
        if not any(part.startswith("_") for part in init.parent.relative_to(root).parts)
    }
    assert subpackages, "python/ttwr has no subpackage?"
    assert subpackages <= set(api_docs.PUBLIC), subpackages - set(api_docs.PUBLIC)
