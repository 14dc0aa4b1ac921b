"""Intrinsic calibration from photo files: paths, globs, skipped views, strict mode, pixel
formats and the per-view record."""

from __future__ import annotations

import math

import cv2
import numpy as np
import pytest

from ttwr.vision import (
    CalibrationError,
    CameraIntrinsics,
    ImageFormatError,
    random_board_poses,
    render_chessboard,
)
from ttwr.vision.calibration import (
    calibrate_intrinsics,
    detect_chessboard,
    read_grey_image,
    to_grey_u8,
)

LENS = CameraIntrinsics(640, 480, 560.0, 555.0, 322.0, 236.0, (-0.22, 0.06, 0.0008, -0.0006, 0.0))
PATTERN = (9, 6)
SQUARE_M = 0.03


def _board_views(intr: CameraIntrinsics, n: int, seed: int) -> list[np.ndarray]:
    poses = random_board_poses(intr, n, rng=np.random.default_rng(seed))
    return [
        render_chessboard(intr, p, noise_std_dn=2.0, rng=np.random.default_rng(seed + i))
        for i, p in enumerate(poses)
    ]


@pytest.fixture(scope="module")
def views() -> list[np.ndarray]:
    return _board_views(LENS, 7, seed=5)


@pytest.fixture
def photo_dir(tmp_path, views):
    """The views as lossless PNG files view0.png ... view6.png."""
    for k, img in enumerate(views):
        assert cv2.imwrite(str(tmp_path / f"view{k}.png"), img)
    return tmp_path


def _names(views_record) -> list[str]:
    return [v.name for v in views_record]


def test_glob_paths_and_arrays_give_the_same_calibration(photo_dir, views):
    from_arrays = calibrate_intrinsics(views, PATTERN, SQUARE_M)
    from_glob = calibrate_intrinsics(str(photo_dir / "view*.png"), PATTERN, SQUARE_M)
    paths = sorted(photo_dir.glob("view*.png"))
    from_paths = calibrate_intrinsics(paths, PATTERN, SQUARE_M)
    assert from_glob.intrinsics == from_arrays.intrinsics == from_paths.intrinsics
    assert _names(from_glob.used_views) == [str(p) for p in paths]
    assert _names(from_paths.used_views) == [str(p) for p in paths]
    assert _names(from_arrays.used_views) == [f"array[{k}]" for k in range(len(views))]
    assert from_glob.skipped_views == () and from_glob.image_size_px == (640, 480)


def test_unreadable_wrong_size_and_boardless_files_are_skipped_by_name(photo_dir):
    (photo_dir / "garbage.jpg").write_bytes(b"\xff\xd8 this is no JPEG " * 50)
    (photo_dir / "empty.png").write_bytes(b"")
    (photo_dir / "blank.png").write_bytes(
        cv2.imencode(".png", np.full((480, 640), 128, np.uint8))[1].tobytes()
    )
    # The odd size comes first: the calibration's size is the one most views share.
    other = CameraIntrinsics.from_fov(60.0, 800, 600)
    cv2.imwrite(str(photo_dir / "a_small_sensor.png"), _board_views(other, 1, seed=9)[0])
    inputs = [
        photo_dir / "a_small_sensor.png",
        str(photo_dir / "view*.png"),
        photo_dir / "garbage.jpg",
        photo_dir / "empty.png",
        photo_dir / "missing.jpg",
        photo_dir / "blank.png",
        str(photo_dir / "nothing*.tif"),
        photo_dir / "view0.png",
    ]
    calib = calibrate_intrinsics(inputs, PATTERN, SQUARE_M)
    assert _names(calib.used_views) == [str(photo_dir / f"view{k}.png") for k in range(7)]
    reasons = {v.name: v.reason for v in calib.skipped_views}
    assert list(reasons) == [
        str(photo_dir / n)
        for n in (
            "a_small_sensor.png",
            "garbage.jpg",
            "empty.png",
            "missing.jpg",
            "blank.png",
            "nothing*.tif",
            "view0.png",
        )
    ]
    assert reasons[str(photo_dir / "a_small_sensor.png")] == (
        "size 800x600 differs from the 640x480 of the other views"
    )
    assert "not a readable image" in reasons[str(photo_dir / "garbage.jpg")]
    assert "not a readable image" in reasons[str(photo_dir / "empty.png")]
    assert reasons[str(photo_dir / "missing.jpg")] == "file not found"
    assert reasons[str(photo_dir / "blank.png")] == "no 9x6 chessboard found"
    assert reasons[str(photo_dir / "nothing*.tif")] == "no file matches this pattern"
    assert reasons[str(photo_dir / "view0.png")] == f"same file as {photo_dir / 'view0.png'}"
    # The skipped views did not take part: same result as the seven good views alone.
    alone = calibrate_intrinsics(str(photo_dir / "view*.png"), PATTERN, SQUARE_M)
    assert calib.intrinsics == alone.intrinsics


@pytest.mark.parametrize(
    ("bad_name", "make", "reason"),
    [
        ("garbage.jpg", lambda: b"GIF89a garbage" * 20, "not a readable image"),
        ("blank.png", lambda: cv2.imencode(".png", np.zeros((480, 640), np.uint8))[1], "no 9x6"),
        ("empty.png", lambda: b"", "not a readable image"),
    ],
)
def test_strict_fails_naming_the_file(photo_dir, bad_name, make, reason):
    (photo_dir / bad_name).write_bytes(bytes(make()))
    inputs = [str(photo_dir / "view*.png"), photo_dir / bad_name]
    with pytest.raises(CalibrationError, match=reason) as e:
        calibrate_intrinsics(inputs, PATTERN, SQUARE_M, strict=True)
    assert str(e.value).startswith(f"{photo_dir / bad_name}: ")
    assert calibrate_intrinsics(inputs, PATTERN, SQUARE_M).skipped_views[0].name == str(
        photo_dir / bad_name
    )


def test_strict_fails_on_a_board_of_another_size(photo_dir):
    other = CameraIntrinsics.from_fov(60.0, 800, 600)
    cv2.imwrite(str(photo_dir / "z_other.png"), _board_views(other, 1, seed=9)[0])
    with pytest.raises(CalibrationError, match="size 800x600 differs from 640x480 of") as e:
        calibrate_intrinsics(str(photo_dir / "*.png"), PATTERN, SQUARE_M, strict=True)
    assert str(photo_dir / "z_other.png") in str(e.value)


def test_too_few_views_lists_the_skipped_ones(photo_dir):
    (photo_dir / "bad.jpg").write_bytes(b"junk")
    inputs = [photo_dir / "view0.png", photo_dir / "view1.png", photo_dir / "bad.jpg"]
    with pytest.raises(CalibrationError, match="found in 2 image") as e:
        calibrate_intrinsics(inputs, PATTERN, SQUARE_M, min_views=3)
    assert f"{photo_dir / 'bad.jpg'}: not a readable image" in str(e.value)


def test_input_of_the_wrong_type_is_refused_with_its_position(views):
    with pytest.raises(CalibrationError, match=r"images\[1\]: expected a path, a glob or a numpy"):
        calibrate_intrinsics([views[0], 42], PATTERN, SQUARE_M)


def test_per_view_errors_agree_with_project_points(views):
    calib = calibrate_intrinsics(views, PATTERN, SQUARE_M)
    i = calib.intrinsics
    obj = np.array([[c * SQUARE_M, r * SQUARE_M, 0.0] for r in range(6) for c in range(9)])
    per_view = []
    for img, v in zip(views, calib.used_views, strict=True):
        px = detect_chessboard(img, PATTERN)
        proj, _ = cv2.projectPoints(
            obj, np.array(v.board_pose.rvec), np.array(v.board_pose.tvec_m), i.matrix, i.dist_array
        )
        rms = math.sqrt(np.mean(np.sum((proj.reshape(-1, 2) - px) ** 2, axis=1)))
        assert v.reprojection_rms_px == pytest.approx(rms, rel=1e-4)
        per_view.append(rms)
    # Same number of corners per view: the overall RMS is the RMS of the per-view ones.
    rms_all = math.sqrt(np.mean(np.square(per_view)))
    assert calib.reprojection_rms_px == pytest.approx(rms_all, rel=1e-4)
    assert max(per_view) > 1.2 * min(per_view)  # the per-view numbers really differ


# -- pixel formats --------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def grey_view(views) -> np.ndarray:
    img = views[0].copy()
    img[0, 0] = 255  # full 8-bit range, so that the 16-bit scaling gives back exactly this image
    return img


def test_colour_rgba_and_16_bit_give_the_same_corners_as_grey(grey_view):
    ref = detect_chessboard(grey_view, PATTERN)
    assert ref is not None
    bgr = cv2.cvtColor(grey_view, cv2.COLOR_GRAY2BGR)
    bgra = cv2.cvtColor(grey_view, cv2.COLOR_GRAY2BGRA)
    bgra[:, :, 3] = np.random.default_rng(0).integers(0, 256, grey_view.shape)  # alpha ignored
    for img in (
        bgr,
        bgra,
        grey_view[:, :, None],
        grey_view.astype(np.uint16) * 257,  # 16-bit full range
        grey_view.astype(np.uint16) * 16,  # 12-bit data in a 16-bit container
        cv2.cvtColor(grey_view.astype(np.uint16) * 257, cv2.COLOR_GRAY2BGRA),
    ):
        assert np.array_equal(to_grey_u8(img), grey_view), (img.dtype, img.shape)
        assert np.array_equal(detect_chessboard(img, PATTERN), ref)


def test_16_bit_of_a_dim_image_is_stretched_and_keeps_the_corners(views):
    dim = views[1]  # peaks at ~233 DN, so the stretch re-quantises the grey levels
    assert dim.max() < 250
    out = to_grey_u8(dim.astype(np.uint16) * 257)
    expected = np.round(dim * (255.0 / dim.max())).astype(np.uint8)  # brightest pixel -> 255
    assert np.array_equal(out, expected) and not np.array_equal(out, dim)
    assert np.abs(detect_chessboard(out, PATTERN) - detect_chessboard(dim, PATTERN)).max() < 0.02


def test_rgba_and_16_bit_files_load_as_the_grey_image(tmp_path, grey_view):
    cv2.imwrite(str(tmp_path / "rgba.png"), cv2.cvtColor(grey_view, cv2.COLOR_GRAY2BGRA))
    cv2.imwrite(str(tmp_path / "deep.png"), grey_view.astype(np.uint16) * 257)
    cv2.imwrite(str(tmp_path / "grey.png"), grey_view)
    assert cv2.imread(str(tmp_path / "deep.png"), cv2.IMREAD_UNCHANGED).dtype == np.uint16
    for name in ("rgba.png", "deep.png", "grey.png"):
        assert np.array_equal(read_grey_image(tmp_path / name), grey_view), name
    ref = detect_chessboard(grey_view, PATTERN)
    assert np.array_equal(detect_chessboard(str(tmp_path / "deep.png"), PATTERN), ref)
    assert np.array_equal(detect_chessboard(tmp_path / "rgba.png", PATTERN), ref)


@pytest.mark.parametrize(
    ("image", "match"),
    [
        (np.zeros((48, 64), np.float32), "pixel type float32; expected uint8 or uint16"),
        (np.zeros((48, 64, 2), np.uint8), r"shape \(48, 64, 2\)"),
        (np.zeros((48,), np.uint8), r"shape \(48,\)"),
        ([[0, 1], [2, 3]], "expected a numpy array, got list"),
    ],
)
def test_unsupported_pixel_formats_are_refused_by_name(image, match):
    with pytest.raises(ImageFormatError, match=match) as e:
        to_grey_u8(image, "cam0.png")
    assert str(e.value).startswith("cam0.png: ")


def test_an_unsupported_array_is_skipped_in_a_calibration(views):
    calib = calibrate_intrinsics([np.zeros((480, 640), np.float64), *views], PATTERN, SQUARE_M)
    assert calib.skipped_views[0].name == "array[0]"
    assert "pixel type float64" in calib.skipped_views[0].reason
    assert _names(calib.used_views)[0] == "array[1]"


def test_read_grey_image_names_the_file(tmp_path):
    with pytest.raises(ImageFormatError, match="nope.png: file not found"):
        read_grey_image(tmp_path / "nope.png")
    (tmp_path / "junk.jpg").write_bytes(b"\x00" * 100)
    with pytest.raises(ImageFormatError, match="junk.jpg: not a readable image"):
        read_grey_image(tmp_path / "junk.jpg")
    with pytest.raises(ImageFormatError, match="is a directory"):
        read_grey_image(tmp_path)
