"""Label geometry (eq. (68)) and the camera model."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import ttwr
from ttwr.vision import (
    Camera,
    CameraIntrinsics,
    ConfigError,
    VehicleGeometry,
    label_positions,
    look_at,
    pose_from_labels,
    wrap_angle,
)

angles = st.floats(-math.pi, math.pi - 1e-9)
coords = st.floats(-2.0, 2.0)


def _wrap(a):
    return (np.asarray(a) + np.pi) % (2 * np.pi) - np.pi


@given(coords, coords, angles, angles, st.sampled_from([0.0, 0.03, -0.02]))
def test_pose_from_labels_inverts_label_positions(x, y, th1, th0, d0):
    g = VehicleGeometry(d0_m=d0)
    lab = label_positions(np.array([x, y, th1, th0]), g)
    q = pose_from_labels(lab["red"], lab["white"], lab["blue"], d0)
    assert q[:2] == pytest.approx([x, y], abs=1e-12)
    assert np.abs(_wrap(q[2:] - [th1, th0])).max() < 1e-9


def test_white_is_right_of_tractor():
    lab = label_positions(np.array([0.0, 0.0, 0.0, 0.0]), VehicleGeometry())
    # Heading +X: right is -Y.
    assert lab["white"][1] < 0 < lab["blue"][1]
    assert lab["white"][0] == pytest.approx(0.17)


def test_ignoring_d0_biases_theta1():
    g = VehicleGeometry(d0_m=0.04)
    q = np.array([0.0, 0.0, 0.0, 0.6])
    lab = label_positions(q, g)
    biased = pose_from_labels(lab["red"], lab["white"], lab["blue"], 0.0)
    assert abs(biased[2]) > 0.05


def test_geometry_validation():
    with pytest.raises(ConfigError):
        VehicleGeometry(label_radius_m=0.05, label_offset_m=0.035)
    with pytest.raises(ConfigError):
        VehicleGeometry(d1_m=float("nan"))


def test_from_params_takes_the_vehicle_params_field_names():
    p = ttwr.VehicleParams(d1_m=0.2, d0_m=0.01, r_m=0.03, b_m=0.06, m0_kg=1.0)
    g = VehicleGeometry.from_params(p)
    assert (g.d1_m, g.d0_m, g.r_m, g.b_m) == (0.2, 0.01, 0.03, 0.06)
    assert VehicleGeometry.from_params(p.to_dict()) == g
    assert VehicleGeometry() == VehicleGeometry.from_params(ttwr.VehicleParams())


def test_look_at_down_is_map_view():
    cam = Camera(CameraIntrinsics.from_fov(60.0), look_at((0.0, 0.0, 2.0)))
    c, x, y = cam.project(np.array([[0, 0, 0], [0.1, 0, 0], [0, 0.1, 0]], dtype=float))
    assert c == pytest.approx([319.5, 239.5])
    assert x[0] > c[0] and y[1] < c[1]  # +X to the right, +Y up


@settings(max_examples=30, deadline=None)
@given(st.floats(5, 635), st.floats(5, 475), st.floats(0.0, 0.1))
def test_pixel_plane_round_trip(cam_tilted, u, v, h):
    xy = cam_tilted.pixels_to_plane(np.array([[u, v]]), h)[0]
    back = cam_tilted.project(np.array([[xy[0], xy[1], h]]))[0]
    assert back == pytest.approx([u, v], abs=1e-6)


def test_plane_map_area_matches_footprint(cam_down):
    pm = cam_down.plane_map(0.0)
    # Straight down, no distortion: footprint (Z/f)^2 at the centre.
    assert pm.area_m2[240, 320] == pytest.approx((1.5 / cam_down.intrinsics.fx_px) ** 2, rel=1e-3)
    assert pm.valid.all()


def test_points_behind_camera_are_nan(cam_down):
    assert np.isnan(cam_down.project(np.array([[0.0, 0.0, 2.0]]))).all()


def test_intrinsics_validation():
    with pytest.raises(ConfigError):
        CameraIntrinsics(fx_px=-1.0)
    with pytest.raises(ConfigError):
        CameraIntrinsics(dist=(0.0, 0.0, 0.0))
    with pytest.raises(ConfigError):
        look_at((0, 0, 1), (0, 0, 1))


@pytest.mark.parametrize(
    ("angle", "wrapped"),
    [(math.pi, math.pi), (-math.pi, math.pi), (3 * math.pi, math.pi), (-3 * math.pi, math.pi)]
    + [(2 * math.pi, 0.0), (0.5, 0.5), (-0.5, -0.5), (1.5 * math.pi, -0.5 * math.pi)],
)
def test_wrap_angle_is_minus_pi_exclusive_plus_pi_inclusive_like_rust(
    angle: float, wrapped: float
) -> None:
    w = wrap_angle(angle)
    assert isinstance(w, float) and w == pytest.approx(wrapped, abs=1e-12)
    arr = wrap_angle(np.array([angle, angle]))
    assert arr.shape == (2,) and np.all(arr == w)
    assert -math.pi < w <= math.pi


def test_vision_errors_are_ttwr_errors() -> None:
    from ttwr.vision import errors

    for name in errors.__all__:
        cls = getattr(errors, name)
        assert issubclass(cls, ttwr.TtwrError) and issubclass(cls, ValueError), name
    with pytest.raises(ttwr.TtwrError, match="d1_m must be positive"):
        VehicleGeometry(d1_m=0.0)
