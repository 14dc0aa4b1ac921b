"""Make ``ttwr.vision`` importable when the ``ttwr`` package itself cannot be imported.

``python/ttwr/__init__.py`` may import a compiled module that is not built in every test
environment; ``ttwr.vision`` does not need it, so a bare package object pointing at
``python/ttwr`` is installed in that case only.
"""

from __future__ import annotations

import sys
import types
from pathlib import Path

import pytest

_PKG = Path(__file__).resolve().parents[3] / "python" / "ttwr"

try:
    import ttwr  # noqa: F401
except Exception:  # noqa: BLE001 - any failure of the native import means: use the bare package
    for name in [n for n in sys.modules if n == "ttwr" or n.startswith("ttwr.")]:
        del sys.modules[name]
    bare = types.ModuleType("ttwr")
    bare.__path__ = [str(_PKG)]
    bare.__file__ = None
    sys.modules["ttwr"] = bare

from ttwr.vision import Camera, CameraIntrinsics, look_at

DIST = (-0.25, 0.08, 0.001, -0.0005, -0.01)


@pytest.fixture(scope="session")
def cam_down() -> Camera:
    """Straight-down camera at 1.5 m, no distortion."""
    return Camera(CameraIntrinsics.from_fov(60.0), look_at((0.0, 0.0, 1.5)))


@pytest.fixture(scope="session")
def cam_tilted() -> Camera:
    """Tilted (~22°) camera with strong barrel distortion and tangential terms."""
    return Camera(
        CameraIntrinsics(640, 480, 560.0, 556.0, 323.0, 236.5, DIST),
        look_at((0.2, -0.6, 1.5), (0.0, 0.0, 0.0)),
    )
