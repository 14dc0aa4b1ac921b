"""Pose estimation from rendered frames, and the documented statuses."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from ttwr.vision import (
    Camera,
    CameraIntrinsics,
    EstimatorConfig,
    ExtraDisc,
    FrameStatus,
    ImageFormatError,
    PoseEstimator,
    RenderConfig,
    SceneRenderer,
    VehicleGeometry,
    label_positions,
    look_at,
)

NOISY = RenderConfig(noise_std_dn=3.0, blur_sigma_px=0.8, gain=1.1, gain_jitter=0.15, seed=3)


def _wrap(a):
    return (np.asarray(a) + np.pi) % (2 * np.pi) - np.pi


def _err(q_est, q):
    e = np.asarray(q_est) - q
    return float(np.hypot(e[0], e[1])), np.abs(_wrap(e[2:]))


def _q(x, y, th1, psi):
    return np.array([x, y, th1, th1 + psi])


poses = st.tuples(
    st.floats(-0.45, 0.45), st.floats(-0.3, 0.3), st.floats(-math.pi, math.pi), st.floats(-1.2, 1.2)
)
_hyp = settings(
    max_examples=12, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)


@_hyp
@given(poses)
def test_clean_straight_down(cam_down, pose):
    q = _q(*pose)
    img = SceneRenderer(cam_down, config=RenderConfig(floor_texture=False)).render(q)
    res = PoseEstimator(cam_down).estimate(img)
    assert res.status is FrameStatus.OK, res.message
    pos, ang = _err(res.pose.as_array(), q)
    assert pos < 3e-4 and ang.max() < math.radians(0.1)


@_hyp
@given(poses)
def test_clean_tilted_distorted(cam_tilted, pose):
    q = _q(*pose)
    img = SceneRenderer(cam_tilted).render(q)
    res = PoseEstimator(cam_tilted).estimate(img)
    assert res.status is FrameStatus.OK, res.message
    pos, ang = _err(res.pose.as_array(), q)
    assert pos < 5e-4 and ang.max() < math.radians(0.15)


def test_noisy_tilted_rms(cam_tilted):
    rng = np.random.default_rng(11)
    r = SceneRenderer(cam_tilted, config=NOISY)
    est = PoseEstimator(cam_tilted, EstimatorConfig(roi_tracking=False))
    pos, ang = [], []
    for _ in range(20):
        q = _q(
            rng.uniform(-0.45, 0.45), rng.uniform(-0.3, 0.3), rng.uniform(-3, 3), rng.uniform(-1, 1)
        )
        res = est.estimate(r.render(q))
        assert res.ok, res.message
        p, a = _err(res.pose.as_array(), q)
        pos.append(p)
        ang.append(a)
    assert math.sqrt(np.mean(np.square(pos))) < 1.5e-3
    assert math.degrees(math.sqrt(np.mean(np.square(ang)))) < 0.5


def test_label_height_matters(cam_tilted):
    """Mapping labels to the floor instead of their body-top plane would be cm-wrong."""
    q = _q(0.4, 0.25, 0.3, 0.2)
    img = SceneRenderer(cam_tilted).render(q)
    flat = VehicleGeometry(trailer_label_height_m=0.0, tractor_label_height_m=0.0)
    res = PoseEstimator(cam_tilted, EstimatorConfig(geometry=flat)).estimate(img)
    good = PoseEstimator(cam_tilted).estimate(img)
    assert _err(good.pose.as_array(), q)[0] < 5e-4
    assert not res.ok or _err(res.pose.as_array(), q)[0] > 5e-3


def test_pixel_centroids_near_projections(cam_tilted):
    q = _q(0.1, 0.0, 0.5, 0.9)
    res = PoseEstimator(cam_tilted).estimate(SceneRenderer(cam_tilted).render(q))
    lab = label_positions(q, VehicleGeometry())
    for k, b in res.labels.items():
        assert np.linalg.norm(np.subtract(b.pixel_uv, cam_tilted.project(lab[k])[0])) < 0.3


@pytest.mark.parametrize("label", ["red", "white", "blue"])
def test_missing_label(cam_tilted, label):
    r = SceneRenderer(cam_tilted, config=RenderConfig(hidden_labels=(label,)))
    res = PoseEstimator(cam_tilted).estimate(r.render(_q(0.0, 0.0, 0.4, 0.2)))
    assert res.status is FrameStatus.MISSING_LABEL
    assert res.missing == (label,) and res.pose is None and label in res.message


def test_occluded_label_is_missing(cam_down):
    q = _q(0.1, 0.1, 0.0, 0.0)
    red = label_positions(q, VehicleGeometry())["red"]
    occ = np.array(
        [
            [red[0] - 0.04, red[1] - 0.04],
            [red[0] + 0.04, red[1] - 0.04],
            [red[0] + 0.04, red[1] + 0.04],
            [red[0] - 0.04, red[1] + 0.04],
        ]
    )
    r = SceneRenderer(cam_down, config=RenderConfig(occluders=(occ,)))
    res = PoseEstimator(cam_down).estimate(r.render(q))
    assert res.status is FrameStatus.MISSING_LABEL and res.missing == ("red",)


def test_duplicate_label_consistent_with_geometry(cam_down):
    """A second red disc that also fits the geometry: ambiguous, so no pose."""
    q = _q(0.0, 0.0, 0.0, 0.0)
    g = VehicleGeometry()
    p0 = label_positions(q, g)["white"][:2] + [0.0, g.label_offset_m]
    ang = math.radians(150.0)  # another point at distance d1 from P0, hitch angle ~30°
    dup = ExtraDisc(
        "red",
        p0[0] + g.d1_m * math.cos(ang),
        p0[1] + g.d1_m * math.sin(ang),
        g.trailer_label_height_m,
    )
    r = SceneRenderer(cam_down, config=RenderConfig(extra_discs=(dup,)))
    res = PoseEstimator(cam_down).estimate(r.render(q))
    assert res.status is FrameStatus.DUPLICATE_LABEL, res.message
    assert res.duplicates == ("red",) and res.pose is None
    assert len(res.candidates["red"]) == 2


def test_duplicate_label_strict_mode(cam_down):
    dup = ExtraDisc("blue", 0.5, 0.4, 0.0)
    r = SceneRenderer(cam_down, config=RenderConfig(extra_discs=(dup,)))
    est = PoseEstimator(cam_down, EstimatorConfig(resolve_duplicates_by_geometry=False))
    res = est.estimate(r.render(_q(0.0, 0.0, 0.0, 0.0)))
    assert res.status is FrameStatus.DUPLICATE_LABEL and res.duplicates == ("blue",)


def test_distractors_rejected_by_geometry(cam_tilted):
    r = SceneRenderer(cam_tilted, config=RenderConfig(n_distractors=8, noise_std_dn=2.0, seed=5))
    est = PoseEstimator(cam_tilted, EstimatorConfig(roi_tracking=False))
    q = _q(-0.1, 0.05, 1.0, 1.3)
    res = est.estimate(r.render(q))
    assert res.status is FrameStatus.OK, res.message
    assert sum(len(v) for v in res.candidates.values()) > 3
    assert _err(res.pose.as_array(), q)[0] < 1e-3


def test_implausible_wrong_label_spacing(cam_down):
    img = SceneRenderer(cam_down).render(_q(0.0, 0.0, 0.3, 0.3))
    cfg = EstimatorConfig(geometry=VehicleGeometry(label_offset_m=0.05))
    res = PoseEstimator(cam_down, cfg).estimate(img)
    assert res.status is FrameStatus.IMPLAUSIBLE and res.pose is None
    assert "white–blue" in res.message


def test_implausible_hitch_angle(cam_down):
    img = SceneRenderer(cam_down).render(_q(0.0, 0.0, 0.0, 1.2))
    cfg = EstimatorConfig(max_hitch_angle_rad=math.radians(45))
    res = PoseEstimator(cam_down, cfg).estimate(img)
    assert res.status is FrameStatus.IMPLAUSIBLE and "hitch angle" in res.message


def test_roi_tracking_matches_full_search(cam_tilted):
    r = SceneRenderer(cam_tilted, config=NOISY)
    tracked = PoseEstimator(cam_tilted)
    full = PoseEstimator(cam_tilted, EstimatorConfig(roi_tracking=False))
    flags = []
    for k in range(6):
        img = r.render(_q(-0.2 + 0.01 * k, 0.0, 0.2, 0.3))
        a, b = tracked.estimate(img), full.estimate(img)
        assert a.ok and b.ok
        assert a.pose.as_array() == pytest.approx(b.pose.as_array(), abs=1e-9)
        flags.append(a.tracked)
    assert flags[0] is False and all(flags[1:])


def test_tracking_recovers_after_jump(cam_tilted):
    r = SceneRenderer(cam_tilted)
    est = PoseEstimator(cam_tilted)
    assert est.estimate(r.render(_q(-0.4, -0.2, 0.0, 0.0))).ok
    res = est.estimate(r.render(_q(0.4, 0.2, 2.0, 0.2)))
    assert res.ok and not res.tracked


def test_bad_image_rejected(cam_down):
    est = PoseEstimator(cam_down)
    with pytest.raises(ImageFormatError):
        est.estimate(np.zeros((480, 640), np.uint8))
    with pytest.raises(ImageFormatError):
        est.estimate(np.zeros((240, 320, 3), np.uint8))
    with pytest.raises(ImageFormatError):
        est.estimate(np.zeros((480, 640, 3), np.float32))


def test_plane_moments_remove_perspective_bias():
    """Large labels, oblique distorted view: mapping the image centroid to the plane is biased
    by ~0.7 mm; the plane-weighted moments are not."""
    g = VehicleGeometry(
        label_radius_m=0.04, label_offset_m=0.05, tractor_width_m=0.2, tractor_length_m=0.16
    )
    cam = Camera(
        CameraIntrinsics.from_fov(70.0, dist=(-0.25, 0.08, 0, 0, 0)),
        look_at((0.0, -1.2, 1.0), (0.0, 0.0, 0.0)),
    )
    q = np.array([0.35, 0.25, 0.3, 0.4])
    res = PoseEstimator(cam, EstimatorConfig(geometry=g)).estimate(SceneRenderer(cam, g).render(q))
    assert res.ok, res.message
    truth = label_positions(q, g)
    for k, b in res.labels.items():
        ours = np.hypot(*(np.array(b.plane_xy_m) - truth[k][:2]))
        naive_xy = cam.pixels_to_plane(np.array([b.pixel_uv]), truth[k][2])[0]
        naive = np.hypot(*(naive_xy - truth[k][:2]))
        assert ours < 0.15e-3 and naive > 0.4e-3, (k, ours, naive)
