"""Shared fixtures of the vision tests (``ttwr`` is installed, bindings included)."""

from __future__ import annotations

import pytest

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
