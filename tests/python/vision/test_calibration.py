"""Intrinsic and floor calibration from rendered targets; calibration files."""

from __future__ import annotations

import json

import numpy as np
import pytest

from ttwr.vision import (
    Calibration,
    CalibrationError,
    CalibrationFileError,
    Camera,
    CameraExtrinsics,
    CameraIntrinsics,
    PoseEstimator,
    SceneRenderer,
    calibrate_floor,
    calibrate_intrinsics,
    floor_homography,
    floor_points_from_chessboard,
    load_calibration,
    look_at,
    random_board_poses,
    render_chessboard,
    save_calibration,
)

TRUE = CameraIntrinsics(640, 480, 560.0, 555.0, 322.0, 236.0, (-0.22, 0.06, 0.0008, -0.0006, 0.0))


@pytest.fixture(scope="module")
def intrinsic_calib() -> Calibration:
    poses = random_board_poses(TRUE, 14, rng=np.random.default_rng(3))
    imgs = [
        render_chessboard(TRUE, p, noise_std_dn=2.0, rng=np.random.default_rng(i))
        for i, p in enumerate(poses)
    ]
    return calibrate_intrinsics(imgs, (9, 6), 0.03)


def test_recovers_intrinsics(intrinsic_calib):
    i = intrinsic_calib.intrinsics
    assert i.fx_px == pytest.approx(TRUE.fx_px, rel=5e-3)
    assert i.fy_px == pytest.approx(TRUE.fy_px, rel=5e-3)
    assert i.cx_px == pytest.approx(TRUE.cx_px, abs=2.5)
    assert i.cy_px == pytest.approx(TRUE.cy_px, abs=2.5)
    assert i.dist[0] == pytest.approx(TRUE.dist[0], abs=0.03)
    assert intrinsic_calib.reprojection_rms_px < 0.3
    # What matters: the undistortion agrees with the true lens over the image.
    grid = np.mgrid[20:620:40, 20:460:40].reshape(2, -1).T.astype(float)
    cam_t = Camera(TRUE, look_at((0, 0, 1.0)))
    cam_e = Camera(i, look_at((0, 0, 1.0)))
    d = cam_t.pixels_to_plane(grid) - cam_e.pixels_to_plane(grid)
    assert np.abs(d).max() < 2e-3  # < 2 mm at 1 m over the whole view


def test_too_few_views():
    blank = np.full((480, 640), 128, np.uint8)
    with pytest.raises(CalibrationError, match="found in 0 image"):
        calibrate_intrinsics([blank] * 6, (9, 6), 0.03)


def _floor_board_image(cam: Camera, origin, square=0.04):
    r = cam.extrinsics.rotation
    t = r @ np.array([origin[0], origin[1], 0.0]) + np.asarray(cam.extrinsics.tvec_m)
    return render_chessboard(cam.intrinsics, CameraExtrinsics.from_rt(r, t), (9, 6), square)


def test_floor_from_chessboard_and_pose_end_to_end(intrinsic_calib):
    true_cam = Camera(TRUE, look_at((0.1, -0.5, 1.4), (0.0, 0.0, 0.0)))
    img = _floor_board_image(true_cam, (-0.1, -0.1))
    px, world = floor_points_from_chessboard(img, (9, 6), 0.04, origin_m=(-0.1, -0.1))
    ext, rms = calibrate_floor(intrinsic_calib.intrinsics, px, world)
    assert rms < 1e-3
    est_centre = Camera(intrinsic_calib.intrinsics, ext).extrinsics.centre_m
    assert np.linalg.norm(est_centre - true_cam.extrinsics.centre_m) < 0.02
    # The whole chain: estimated calibration, frames from the true camera.
    cam = Camera(intrinsic_calib.intrinsics, ext)
    q = np.array([0.05, 0.02, 0.4, 0.6])
    res = PoseEstimator(cam).estimate(SceneRenderer(true_cam).render(q))
    assert res.ok, res.message
    assert np.hypot(*(res.pose.as_array()[:2] - q[:2])) < 3e-3


def test_floor_from_points_exact(cam_tilted):
    world = np.array([[x, y] for x in (-0.5, 0.0, 0.5) for y in (-0.3, 0.3)])
    px = cam_tilted.project(np.column_stack([world, np.zeros(len(world))]))
    ext, rms = calibrate_floor(cam_tilted.intrinsics, px, world)
    assert rms < 1e-6
    assert np.allclose(ext.centre_m, cam_tilted.extrinsics.centre_m, atol=1e-5)
    h = floor_homography(cam_tilted.intrinsics, ext)
    und = cam_tilted.undistort_normalized(px) @ cam_tilted.intrinsics.matrix[:2, :2].T
    und += cam_tilted.intrinsics.matrix[:2, 2]
    m = np.column_stack([und, np.ones(len(und))]) @ h.T
    assert np.allclose(m[:, :2] / m[:, 2:], world, atol=1e-6)


def test_floor_degenerate_points(cam_down):
    world = np.array([[0.0, 0.0], [0.1, 0.0], [0.2, 0.0], [0.3, 0.0]])
    px = cam_down.project(np.column_stack([world, np.zeros(4)]))
    with pytest.raises(CalibrationError, match="collinear"):
        calibrate_floor(cam_down.intrinsics, px, world)


def test_save_load_round_trip(tmp_path, cam_tilted):
    c = Calibration(cam_tilted.intrinsics, cam_tilted.extrinsics, 0.12, 0.0004)
    save_calibration(tmp_path / "c.json", c)
    assert load_calibration(tmp_path / "c.json") == c
    only = Calibration(cam_tilted.intrinsics)
    save_calibration(tmp_path / "i.json", only)
    loaded = load_calibration(tmp_path / "i.json")
    assert loaded == only
    with pytest.raises(CalibrationError, match="floor"):
        loaded.camera()


def _corrupt(tmp_path, cam, edit):
    save_calibration(tmp_path / "c.json", Calibration(cam.intrinsics, cam.extrinsics, 0.1, 0.0))
    doc = json.loads((tmp_path / "c.json").read_text())
    edit(doc)
    (tmp_path / "c.json").write_text(json.dumps(doc))
    return tmp_path / "c.json"


@pytest.mark.parametrize(
    ("edit", "match"),
    [
        (lambda d: d.update(version=99), "unsupported version 99"),
        (lambda d: d.update(format="other"), "not a ttwr calibration"),
        (lambda d: d.pop("camera_matrix"), "missing field 'camera_matrix'"),
        (lambda d: d.update(dist_coeffs=[0.1, 0.2]), r"'dist_coeffs' has shape \(2,\)"),
        (lambda d: d["camera_matrix"][0].__setitem__(0, -5.0), "positive focal"),
        (lambda d: d.update(image_size=[640.5, 480]), "image_size"),
        (lambda d: d["floor"].update(rvec=["a", 0, 0]), "'rvec' is not numeric"),
        (lambda d: d["floor"]["tvec_m"].__setitem__(2, 0.5), "homography does not match"),
        (lambda d: d.update(reprojection_rms_px="x"), "reprojection_rms_px"),
    ],
)
def test_corrupt_file_clear_error(tmp_path, cam_tilted, edit, match):
    path = _corrupt(tmp_path, cam_tilted, edit)
    with pytest.raises(CalibrationFileError, match=match) as e:
        load_calibration(path)
    assert str(path) in str(e.value)


def test_unreadable_files(tmp_path):
    with pytest.raises(CalibrationFileError, match="not found"):
        load_calibration(tmp_path / "nope.json")
    (tmp_path / "t.json").write_text('{"format": "ttwr.vision.calibration", "vers')
    with pytest.raises(CalibrationFileError, match="not valid JSON"):
        load_calibration(tmp_path / "t.json")
    (tmp_path / "nan.json").write_text("[1, 2]")
    with pytest.raises(CalibrationFileError):
        load_calibration(tmp_path / "nan.json")
    assert issubclass(CalibrationFileError, ValueError)
