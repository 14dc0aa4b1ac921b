"""Make ``ttwr.vision`` importable from a source checkout, even when ``ttwr`` itself is not.

``ttwr/__init__.py`` may need a compiled module; the vision code does not, so fall back to a
bare package pointing at ``python/ttwr``.
"""

from __future__ import annotations

import sys
import types
from pathlib import Path

_PY = Path(__file__).resolve().parents[3] / "python"
if str(_PY) not in sys.path:
    sys.path.insert(0, str(_PY))
try:
    import ttwr  # noqa: F401
except Exception:  # noqa: BLE001 - native part missing: the bare package is enough here
    for _n in [n for n in sys.modules if n == "ttwr" or n.startswith("ttwr.")]:
        del sys.modules[_n]
    _m = types.ModuleType("ttwr")
    _m.__path__ = [str(_PY / "ttwr")]
    sys.modules["ttwr"] = _m
