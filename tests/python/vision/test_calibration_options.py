"""Square size units, OpenCV calibration flags, the 8-coefficient rational model and the
calibration file's record of views and flags."""

from __future__ import annotations

import json

import cv2
import numpy as np
import pytest

from ttwr.vision import (
    Calibration,
    CalibrationError,
    CalibrationFileError,
    Camera,
    CameraIntrinsics,
    ConfigError,
    look_at,
    random_board_poses,
    render_chessboard,
)
from ttwr.vision.calibration import (
    CalibrationFlags,
    calibrate_intrinsics,
    floor_points_from_chessboard,
    load_calibration,
    parse_square_size_m,
    save_calibration,
)

LENS = CameraIntrinsics(640, 480, 560.0, 555.0, 322.0, 236.0, (-0.22, 0.06, 0.0008, -0.0006, 0.0))
PATTERN = (9, 6)
RATIONAL = (-0.3, 0.09, 0.0007, -0.0005, -0.01, 0.02, -0.004, 0.001)


@pytest.fixture(scope="module")
def views() -> list[np.ndarray]:
    poses = random_board_poses(LENS, 8, rng=np.random.default_rng(11))
    return [
        render_chessboard(LENS, p, noise_std_dn=2.0, rng=np.random.default_rng(20 + i))
        for i, p in enumerate(poses)
    ]


@pytest.fixture(scope="module")
def free(views) -> Calibration:
    """No flags: the reference every flag's effect is measured against."""
    return calibrate_intrinsics(views, PATTERN, 0.03)


# -- square size ----------------------------------------------------------------------------------
@pytest.mark.parametrize(
    ("text", "metres"),
    [
        ("25mm", 0.025),
        ("2.5cm", 0.025),
        ("0.025m", 0.025),
        ("0.025", 0.025),
        ("25 mm", 0.025),
        (" 25MM ", 0.025),
        (".5cm", 0.005),
        ("1e1mm", 0.01),
        ("999mm", 0.999),
    ],
)
def test_square_size_with_a_unit(text, metres):
    assert parse_square_size_m(text) == metres


@pytest.mark.parametrize(
    ("text", "match"),
    [
        ("25", "write 25mm or 0.025m"),
        ("1", "write 1mm or 0.001m"),
        ("30.5", "no chessboard square is 1 m or more"),
        ("1000mm", "no chessboard square is 1 m or more"),
        ("2m", "no chessboard square"),
        ("", "expected a length with a unit"),
        ("mm", "expected a length with a unit"),
        ("25in", "expected a length with a unit"),
        ("25 m m", "expected a length with a unit"),
        ("nanmm", "expected a length with a unit"),
        ("-25mm", "must be positive"),
        ("0mm", "must be positive"),
        ("0", "positive number of metres"),
    ],
)
def test_square_size_refused(text, match):
    with pytest.raises(CalibrationError, match=match):
        parse_square_size_m(text)


def test_api_square_size_stays_metres_and_refuses_millimetres(views):
    with pytest.raises(CalibrationError, match="square_size_m 25 is metres.*write 25mm or 0.025m"):
        calibrate_intrinsics(views, PATTERN, 25)
    with pytest.raises(CalibrationError, match="not the string '25mm'.*parse_square_size_m"):
        calibrate_intrinsics(views, PATTERN, "25mm")  # type: ignore[arg-type]
    with pytest.raises(CalibrationError, match="square_size_m 40 is metres"):
        floor_points_from_chessboard(views[0], PATTERN, 40)
    assert calibrate_intrinsics(views, PATTERN, parse_square_size_m("30mm")).intrinsics == (
        calibrate_intrinsics(views, PATTERN, 0.03).intrinsics
    )


# -- flags ----------------------------------------------------------------------------------------
def test_flags_map_to_opencv():
    assert CalibrationFlags().opencv_flags == 0
    assert CalibrationFlags(fix_aspect_ratio=1.0).opencv_flags == cv2.CALIB_FIX_ASPECT_RATIO
    assert CalibrationFlags(zero_tangent_dist=True).opencv_flags == cv2.CALIB_ZERO_TANGENT_DIST
    assert CalibrationFlags(fix_k3=True).opencv_flags == cv2.CALIB_FIX_K3
    assert CalibrationFlags(rational_model=True).opencv_flags == cv2.CALIB_RATIONAL_MODEL
    both = CalibrationFlags(fix_k3=True, rational_model=True)
    assert both.opencv_flags == cv2.CALIB_FIX_K3 | cv2.CALIB_RATIONAL_MODEL
    assert both.describe() == "fix_k3, rational_model" and CalibrationFlags().describe() == "none"
    for bad in (0.0, -1.0, float("nan"), True):
        with pytest.raises(CalibrationError, match="fix_aspect_ratio"):
            CalibrationFlags(fix_aspect_ratio=bad)


def test_free_calibration_has_every_term(free):
    """Without flags, what each flag pins is free (else the flag tests prove nothing)."""
    i = free.intrinsics
    assert len(i.dist) == 5
    assert abs(i.fx_px / i.fy_px - 1.0) > 5e-3  # the lens has 560/555
    assert i.dist[2] != 0.0 and i.dist[3] != 0.0 and i.dist[4] != 0.0


@pytest.mark.parametrize("ratio", [1.0, 1.01])
def test_fix_aspect_ratio_holds_fx_over_fy(views, ratio):
    calib = calibrate_intrinsics(views, PATTERN, 0.03, flags=CalibrationFlags(ratio))
    i = calib.intrinsics
    assert i.fx_px / i.fy_px == pytest.approx(ratio, rel=1e-12)
    assert calib.flags == CalibrationFlags(fix_aspect_ratio=ratio)


def test_zero_tangent_dist_and_fix_k3(views, free):
    zt = calibrate_intrinsics(views, PATTERN, 0.03, flags=CalibrationFlags(zero_tangent_dist=True))
    assert zt.intrinsics.dist[2:4] == (0.0, 0.0) and zt.intrinsics.dist[4] != 0.0
    k3 = calibrate_intrinsics(views, PATTERN, 0.03, flags=CalibrationFlags(fix_k3=True))
    assert k3.intrinsics.dist[4] == 0.0 and k3.intrinsics.dist[2] != 0.0
    # Pinning terms the lens has costs residual.
    assert zt.reprojection_rms_px > free.reprojection_rms_px


def test_rational_model_gives_8_coefficients_that_undistort(views, tmp_path):
    calib = calibrate_intrinsics(views, PATTERN, 0.03, flags=CalibrationFlags(rational_model=True))
    d = calib.intrinsics.dist
    assert len(d) == 8 and any(v != 0.0 for v in d[5:])
    # The 8-coefficient model maps the image to the floor like the true 5-coefficient lens.
    grid = np.mgrid[40:600:40, 40:440:40].reshape(2, -1).T.astype(float)
    pose = look_at((0.0, 0.0, 1.0))
    err = Camera(LENS, pose).pixels_to_plane(grid) - Camera(calib.intrinsics, pose).pixels_to_plane(
        grid
    )
    assert np.abs(err).max() < 3e-3
    save_calibration(tmp_path / "r.json", calib)
    assert json.loads((tmp_path / "r.json").read_text())["dist_coeffs"] == list(d)
    assert load_calibration(tmp_path / "r.json") == calib


# -- the camera model with 8 coefficients ---------------------------------------------------------
def test_undistortion_round_trip_with_8_coefficients(cam_tilted):
    intr = CameraIntrinsics(640, 480, 560.0, 556.0, 323.0, 236.5, RATIONAL)
    cam = Camera(intr, cam_tilted.extrinsics)
    world = np.array([[x, y, 0.0] for x in np.linspace(-0.5, 0.5, 9) for y in (-0.35, 0.0, 0.3)])
    px = cam.project(world)
    assert np.isfinite(px).all()
    assert np.abs(cam.pixels_to_plane(px) - world[:, :2]).max() < 1e-7
    # The extra coefficients really change the projection (else the round trip proves nothing).
    five = Camera(
        CameraIntrinsics(640, 480, 560.0, 556.0, 323.0, 236.5, RATIONAL[:5]), cam.extrinsics
    )
    assert np.abs(five.project(world) - px).max() > 0.5
    ideal = cam.undistort_normalized(px)
    cam_pts = world @ cam.extrinsics.rotation.T + np.asarray(cam.extrinsics.tvec_m)
    assert np.abs(ideal - cam_pts[:, :2] / cam_pts[:, 2:]).max() < 1e-9


@pytest.mark.parametrize("n", [0, 4, 6, 14])
def test_other_distortion_lengths_are_refused(n):
    with pytest.raises(ConfigError, match=f"dist has {n} coefficients; expected 5 .* or 8"):
        CameraIntrinsics(dist=(0.0,) * n)


# -- the file -------------------------------------------------------------------------------------
def test_file_keeps_views_flags_and_image_size(tmp_path, views):
    (tmp_path / "bad.jpg").write_bytes(b"junk")
    flags = CalibrationFlags(fix_aspect_ratio=1.0, fix_k3=True)
    calib = calibrate_intrinsics([*views, tmp_path / "bad.jpg"], PATTERN, 0.03, flags=flags)
    save_calibration(tmp_path / "c.json", calib)
    doc = json.loads((tmp_path / "c.json").read_text())
    assert doc["version"] == 1 and doc["image_size"] == [640, 480]
    assert doc["calibration_flags"] == {
        "fix_aspect_ratio": 1.0,
        "zero_tangent_dist": False,
        "fix_k3": True,
        "rational_model": False,
    }
    assert [v["name"] for v in doc["views"]["used"]] == [f"array[{k}]" for k in range(8)]
    assert doc["views"]["used"][3]["reprojection_rms_px"] == calib.used_views[3].reprojection_rms_px
    assert doc["views"]["skipped"] == [
        {"name": str(tmp_path / "bad.jpg"), "reason": calib.skipped_views[0].reason}
    ]
    back = load_calibration(tmp_path / "c.json")
    assert back == calib and back.image_size_px == (640, 480)


def test_a_file_from_before_views_and_flags_still_loads(tmp_path):
    """A version-1 file as the first writer made it: no views, no flags, five coefficients."""
    old = {
        "format": "ttwr.vision.calibration",
        "version": 1,
        "image_size": [640, 480],
        "camera_matrix": [[560.0, 0.0, 322.0], [0.0, 555.0, 236.0], [0.0, 0.0, 1.0]],
        "dist_coeffs": [-0.22, 0.06, 0.0008, -0.0006, 0.0],
        "reprojection_rms_px": 0.07,
        "floor": None,
    }
    (tmp_path / "old.json").write_text(json.dumps(old))
    calib = load_calibration(tmp_path / "old.json")
    assert calib == Calibration(LENS, None, 0.07, None)
    assert calib.used_views == () and calib.skipped_views == () and calib.flags is None


def _edited(tmp_path, views, edit):
    calib = calibrate_intrinsics(views[:5], PATTERN, 0.03)
    save_calibration(tmp_path / "c.json", calib)
    doc = json.loads((tmp_path / "c.json").read_text())
    edit(doc)
    (tmp_path / "c.json").write_text(json.dumps(doc))
    return tmp_path / "c.json"


@pytest.mark.parametrize(
    ("edit", "match"),
    [
        (lambda d: d.update(views=[1, 2]), "field 'views' must be an object or null"),
        (lambda d: d["views"].update(used={}), "views: field 'used' must be a list"),
        (lambda d: d["views"]["used"][1].pop("name"), r"views.used\[1\]: field 'name'"),
        (
            lambda d: d["views"]["used"][0].update(reprojection_rms_px=-1),
            r"views.used\[0\]: field 'reprojection_rms_px' must be a non-negative",
        ),
        (
            lambda d: d["views"]["used"][2].update(board_rvec=[0, 0]),
            r"views.used\[2\]: field 'board_rvec' has shape",
        ),
        (
            lambda d: d["views"]["skipped"].append({"name": "x.jpg"}),
            r"views.skipped\[0\]: field 'reason' must be a string",
        ),
        (lambda d: d.update(calibration_flags={"fix_k4": True}), "unknown flag 'fix_k4'"),
        (
            lambda d: d["calibration_flags"].update(fix_k3="yes"),
            "calibration_flags: fix_k3 must be True or False",
        ),
        (lambda d: d["calibration_flags"].update(rational_model=True), "rational_model=True"),
        (lambda d: d.update(dist_coeffs=[0.0] * 6), r"has shape \(6,\), expected \(5,\) or \(8,\)"),
    ],
)
def test_bad_views_or_flags_in_a_file_are_named(tmp_path, views, edit, match):
    path = _edited(tmp_path, views, edit)
    with pytest.raises(CalibrationFileError, match=match) as e:
        load_calibration(path)
    assert str(e.value).startswith(f"{path}: ")
