"""Pose logs (CSV, NumPy, MCAP), video sources and the command line."""

from __future__ import annotations

import base64
import csv
import json
import math

import cv2
import numpy as np
import pytest

from ttwr.vision import (
    CameraExtrinsics,
    PoseEstimator,
    RenderConfig,
    SceneRenderer,
    VelocityFilter,
    VideoSourceError,
    random_board_poses,
    render_chessboard,
)
from ttwr.vision.calibration import (
    Calibration,
    CalibrationFlags,
    load_calibration,
    save_calibration,
)
from ttwr.vision.cli import main
from ttwr.vision.io import (
    POSE_COLUMNS,
    PoseCsvWriter,
    VideoSource,
    pose_row,
    read_poses_csv,
    save_poses_npz,
)
from ttwr.vision.mcap_log import IMAGE_TOPIC, POSE_TOPIC, McapLogger, read_vision_log


@pytest.fixture
def results(cam_tilted):
    r = SceneRenderer(cam_tilted, config=RenderConfig(noise_std_dn=2.0))
    hidden = SceneRenderer(cam_tilted, config=RenderConfig(hidden_labels=("blue",)))
    est, vf = PoseEstimator(cam_tilted), VelocityFilter()
    out = []
    for k in range(5):
        q = np.array([0.01 * k, 0.0, 0.3, 0.4])
        img = (hidden if k == 3 else r).render(q)
        res = est.estimate(img, k / 30)
        out.append((img, res, vf.update(k / 30, res.pose.as_array() if res.ok else None)))
    return out


def test_csv_and_npz_round_trip(tmp_path, results):
    rows = [pose_row(k, res, vel) for k, (_, res, vel) in enumerate(results)]
    with PoseCsvWriter(tmp_path / "p.csv") as w:
        for row in rows:
            w.write(row)
    back = read_poses_csv(tmp_path / "p.csv")
    assert list(back["frame"]) == [0, 1, 2, 3, 4]
    assert list(back["status"]) == ["ok", "ok", "ok", "missing_label", "ok"]
    assert back["x_m"][2] == rows[2]["x_m"]  # repr() keeps full precision
    assert math.isnan(back["x_m"][3]) and back["u_valid"][0] == 0 and back["u_valid"][2] == 1
    save_poses_npz(tmp_path / "p.npz", rows)
    z = np.load(tmp_path / "p.npz")
    assert set(z.files) == set(POSE_COLUMNS)
    assert z["theta0_rad"][4] == rows[4]["theta0_rad"]


def test_mcap_round_trip(tmp_path, results):
    start = 1_700_000_000_123_456_789
    with McapLogger(tmp_path / "log.mcap", start_ns=start) as log:
        for k, (img, res, vel) in enumerate(results):
            log.log_pose(pose_row(k, res, vel))
            log.log_image(res.t_s, img)
    msgs = read_vision_log(tmp_path / "log.mcap")
    poses = [m for m in msgs if m[0] == POSE_TOPIC]
    images = [m for m in msgs if m[0] == IMAGE_TOPIC]
    assert len(poses) == len(images) == 5
    expect = [start + round(k / 30 * 1e9) for k in range(5)]
    assert [m[1] for m in poses] == expect and [m[1] for m in images] == expect
    assert poses[3][2]["status"] == "missing_label" and poses[3][2]["x_m"] is None
    assert poses[0][2]["x_m"] == pytest.approx(0.0, abs=1e-3)
    img = images[1][2]
    assert img["format"] == "jpeg" and img["frame_id"] == "camera"
    assert img["timestamp"]["sec"] * 10**9 + img["timestamp"]["nsec"] == expect[1]
    jpg = cv2.imdecode(np.frombuffer(base64.b64decode(img["data"]), np.uint8), cv2.IMREAD_COLOR)
    assert jpg.shape == (480, 640, 3)


def test_video_source_errors(tmp_path):
    with pytest.raises(VideoSourceError, match="not found"):
        VideoSource(tmp_path / "missing.mp4")


def test_video_file_timestamps(tmp_path, cam_down):
    path = str(tmp_path / "v.avi")
    w = cv2.VideoWriter(path, cv2.VideoWriter_fourcc(*"MJPG"), 30.0, (640, 480))
    r = SceneRenderer(cam_down)
    for k in range(4):
        w.write(r.render(np.array([0.01 * k, 0, 0, 0])))
    w.release()
    with VideoSource(path) as src:
        frames = list(src)
    assert len(frames) == 4
    assert [f.t_s for f in frames] == pytest.approx([0, 1 / 30, 2 / 30, 3 / 30], abs=1e-3)


def test_cli_synth_estimate_mcap(tmp_path, capsys):
    d = tmp_path / "synth"
    assert main(["synth", str(d), "--frames", "12"]) == 0
    out = tmp_path / "poses.csv"
    mc = tmp_path / "poses.mcap"
    rc = main(
        [
            "estimate",
            str(d / "frame_%05d.png"),
            "--calib",
            str(d / "calib.json"),
            "--out",
            str(out),
            "--mcap",
            str(mc),
            "--npz",
            str(tmp_path / "p.npz"),
        ]
    )
    assert rc == 0, capsys.readouterr().err
    got = read_poses_csv(out)
    with open(d / "truth.csv", newline="") as f:
        truth = list(csv.DictReader(f))
    assert len(got["frame"]) == 12 and (got["status"] == "ok").all()
    err = [
        math.hypot(got["x_m"][k] - float(t["x_m"]), got["y_m"][k] - float(t["y_m"]))
        for k, t in enumerate(truth)
    ]
    assert max(err) < 2e-3
    assert got["t_s"] == pytest.approx([k / 30 for k in range(12)])
    # Every number of truth.csv reads as a float (numpy 2 once wrote `np.float64(0.0)`).
    assert [float(t["t_s"]) for t in truth] == pytest.approx([k / 30 for k in range(12)])
    msgs = read_vision_log(mc)
    assert sum(m[0] == POSE_TOPIC for m in msgs) == 12
    assert sum(m[0] == IMAGE_TOPIC for m in msgs) == 12


def test_cli_calibrate_and_floor(tmp_path, cam_tilted, capsys):
    intr = cam_tilted.intrinsics
    paths = []
    for i, p in enumerate(random_board_poses(intr, 8, rng=np.random.default_rng(2))):
        paths.append(str(tmp_path / f"b{i}.png"))
        cv2.imwrite(paths[-1], render_chessboard(intr, p))
    calib = tmp_path / "c.json"
    assert (
        main(["calibrate", *paths, "--pattern", "9x6", "--square", "0.03", "--out", str(calib)])
        == 0
    )
    world = np.array([[x, y, 0.0] for x in (-0.5, 0.0, 0.5) for y in (-0.3, 0.3)])
    px = cam_tilted.project(world)
    pts = tmp_path / "pts.csv"
    with open(pts, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["u", "v", "X", "Y"])
        w.writerows([[*a, *b[:2]] for a, b in zip(px, world, strict=True)])
    assert main(["floor", "--calib", str(calib), "--points", str(pts)]) == 0
    assert "floor residual" in capsys.readouterr().out
    (tmp_path / "bad.json").write_text("{")
    assert main(["floor", "--calib", str(tmp_path / "bad.json"), "--points", str(pts)]) == 2
    assert "not valid JSON" in capsys.readouterr().err


def _board_photos(tmp_path, intr, n, seed=2):
    paths = []
    for i, p in enumerate(random_board_poses(intr, n, rng=np.random.default_rng(seed))):
        paths.append(tmp_path / f"board{i:02d}.png")
        cv2.imwrite(str(paths[-1]), render_chessboard(intr, p, noise_std_dn=2.0))
    return paths


def test_cli_calibrate_reports_used_and_skipped_views_by_name(tmp_path, cam_tilted, capsys):
    photos = _board_photos(tmp_path, cam_tilted.intrinsics, 6)
    (tmp_path / "board99.png").write_bytes(b"\x89PNG truncated")
    blank = tmp_path / "wall.png"
    cv2.imwrite(str(blank), np.full((480, 640, 3), 200, np.uint8))
    calib = tmp_path / "c.json"
    args = [str(tmp_path / "board*.png"), str(blank), "--pattern", "9x6", "--square", "30mm"]
    assert main(["calibrate", *args, "--out", str(calib)]) == 0
    cap = capsys.readouterr()
    assert "used 6 of 8 views" in cap.out
    for p in photos:
        assert f"  {p}: " in cap.out
    assert f"skipped 2 views: {tmp_path / 'board99.png'}, {blank}" in cap.out
    assert f"warning: skipped {tmp_path / 'board99.png'}: not a readable image" in cap.err
    assert f"warning: skipped {blank}: no 9x6 chessboard found" in cap.err
    doc = json.loads(calib.read_text())
    assert [v["name"] for v in doc["views"]["used"]] == [str(p) for p in photos]
    assert len(doc["views"]["skipped"]) == 2
    assert main(["calibrate", *args, "--out", str(calib), "--strict"]) == 2
    err = capsys.readouterr().err
    assert f"error: {tmp_path / 'board99.png'}: not a readable image" in err


def test_cli_calibrate_flags(tmp_path, cam_tilted, capsys):
    _board_photos(tmp_path, cam_tilted.intrinsics, 6)
    calib = tmp_path / "c.json"
    base = ["calibrate", str(tmp_path / "board*.png"), "--pattern", "9x6", "--out", str(calib)]
    flags = ["--fix-aspect-ratio", "--zero-tangent-dist", "--fix-k3", "--square", "0.03m"]
    assert main([*base, *flags]) == 0
    assert "flags: fix_aspect_ratio=1, zero_tangent_dist, fix_k3" in capsys.readouterr().out
    c = load_calibration(calib)
    assert c.intrinsics.fx_px == pytest.approx(c.intrinsics.fy_px, rel=1e-12)
    assert c.intrinsics.dist[2:] == (0.0, 0.0, 0.0)
    assert main([*base, "--rational-model", "--fix-aspect-ratio", "1.01", "--square", "3cm"]) == 0
    c = load_calibration(calib)
    assert len(c.intrinsics.dist) == 8 and c.flags == CalibrationFlags(1.01, rational_model=True)
    assert c.intrinsics.fx_px / c.intrinsics.fy_px == pytest.approx(1.01, rel=1e-12)
    assert main([*base, "--fix-aspect-ratio", "-1", "--square", "3cm"]) == 2
    assert "error: fix_aspect_ratio must be a positive ratio fx/fy, got -1.0" in (
        capsys.readouterr().err
    )


def test_cli_floor_from_a_16_bit_photo_with_square_in_mm(tmp_path, cam_tilted, capsys):
    intr, ext = cam_tilted.intrinsics, cam_tilted.extrinsics
    board = CameraExtrinsics.from_rt(ext.rotation, ext.rotation @ [-0.1, -0.1, 0.0] + ext.tvec_m)
    photo = tmp_path / "floor.png"
    cv2.imwrite(str(photo), render_chessboard(intr, board, (9, 6), 0.04).astype(np.uint16) * 64)
    save_calibration(tmp_path / "c.json", Calibration(intr))
    args = ["floor", "--calib", str(tmp_path / "c.json"), "--image", str(photo)]
    assert main([*args, "--pattern", "9x6", "--square", "40mm", "--origin=-0.1,-0.1"]) == 0
    assert "floor residual" in capsys.readouterr().out
    c = load_calibration(tmp_path / "c.json")
    assert np.linalg.norm(c.camera().extrinsics.centre_m - ext.centre_m) < 2e-3
    (tmp_path / "broken.png").write_bytes(b"\x89PNG")
    args[-1] = str(tmp_path / "broken.png")
    assert main([*args, "--pattern", "9x6", "--square", "40mm"]) == 2
    assert f"error: {tmp_path / 'broken.png'}: not a readable image" in capsys.readouterr().err


@pytest.mark.parametrize(
    ("square", "message"),
    [
        ("30", "square size 30 is metres, and no chessboard square is 1 m or more: write 30mm"),
        ("30in", "expected a length with a unit"),
    ],
)
def test_cli_square_without_a_plausible_unit_is_refused(tmp_path, capsys, square, message):
    out = tmp_path / "c.json"
    args = ["calibrate", "x.png", "--pattern", "9x6", "--square", square, "--out", str(out)]
    with pytest.raises(SystemExit) as e:
        main(args)
    assert e.value.code == 2
    assert message in capsys.readouterr().err
    assert not out.exists()


def test_cli_estimate_reports_unreadable_frames(tmp_path, capsys):
    d = tmp_path / "synth"
    assert main(["synth", str(d), "--frames", "6"]) == 0
    (d / "frame_00002.png").write_bytes(b"")
    png = (d / "frame_00004.png").read_bytes()
    (d / "frame_00004.png").write_bytes(png[: len(png) // 3])
    args = ["estimate", str(d / "frame_%05d.png"), "--calib", str(d / "calib.json")]
    out = tmp_path / "poses.csv"
    capsys.readouterr()
    assert main([*args, "--out", str(out)]) == 1
    err = capsys.readouterr().err
    assert "error: frame 2:" in err and "frame_00002.png: not a readable image" in err
    assert "error: frame 4:" in err
    assert len(read_poses_csv(out)["frame"]) == 4
    assert main([*args, "--out", str(out), "--skip-unreadable"]) == 0
    cap = capsys.readouterr()
    assert "warning: frame 2:" in cap.err and "2 unreadable frames skipped" in cap.out
    text = tmp_path / "notes.txt"
    text.write_text("not a video\n" * 100)
    assert main(["estimate", str(text), "--calib", str(d / "calib.json"), "--out", str(out)]) == 2
    assert "error:" in capsys.readouterr().err


class _Stop(Exception):
    pass


def test_an_interrupted_stream_never_replaces_a_complete_output(tmp_path, results):
    """CSV and MCAP streams go through a temporary name: a complete earlier file survives a
    run that fails half-way, which is kept beside it as ``.partial``; nothing is left behind
    under the temporary name."""
    rows = [pose_row(k, res, vel) for k, (_, res, vel) in enumerate(results)]
    csv_path, mcap_path = tmp_path / "p.csv", tmp_path / "log.mcap"
    with PoseCsvWriter(csv_path) as w, McapLogger(mcap_path) as log:
        for k, row in enumerate(rows):
            w.write(row)
            log.log_pose(row)
            log.log_image(row["t_s"], results[k][0])
    before = (csv_path.read_bytes(), mcap_path.read_bytes())
    with pytest.raises(_Stop):
        with PoseCsvWriter(csv_path) as w, McapLogger(mcap_path) as log:
            w.write(rows[0])
            log.log_pose(rows[0])
            raise _Stop
    assert (csv_path.read_bytes(), mcap_path.read_bytes()) == before
    assert len(read_poses_csv(tmp_path / "p.partial.csv")["frame"]) == 1
    assert [m[0] for m in read_vision_log(tmp_path / "log.partial.mcap")] == [POSE_TOPIC]
    assert not list(tmp_path.glob("*.incomplete*"))
    save_poses_npz(tmp_path / "p.npz", rows)
    assert (tmp_path / "p.npz").exists() and not list(tmp_path.glob("*.incomplete*"))
