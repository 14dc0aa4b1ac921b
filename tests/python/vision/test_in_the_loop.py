"""Vision-in-the-loop logic with a fake plant, and a short run with the real ttwr.Stepper."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

import ttwr
from ttwr.vision import ConfigError, RenderConfig, VehicleGeometry, label_positions
from ttwr.vision.in_the_loop import (
    LoopConfig,
    LoopMetrics,
    auto_camera,
    compare_feedback,
    default_stepper_factory,
    frame_camera,
    run_loop,
    scenario_reference_fn,
)


def _wrap(a):
    return (a + math.pi) % (2 * math.pi) - math.pi


class FakeStepper:
    """Kinematic tractor–trailer (d0 = 0) whose 'torque' is a velocity command, tracking a
    straight reference at 0.1 m/s with a simple steering law; records every control call.
    A :class:`VisionPlant` without being a ``ttwr.Stepper``."""

    dt_s = 0.001

    def __init__(self) -> None:
        self.t = 0.0
        self.q = np.array([-0.3, -0.04, 0.0, 0.1])
        self.u = np.zeros(2)
        self.params = ttwr.VehicleParams(m0_kg=1.0, m1_kg=0.5, i0_kgm2=0.01, i1_kgm2=0.005)
        self.failure: str | None = None
        self._cmd = np.zeros(2)
        self.calls: list[tuple[float, np.ndarray, np.ndarray, np.ndarray]] = []

    def reference(self, t_s: float) -> np.ndarray:
        return np.array([-0.3 + 0.1 * t_s, 0.0, 0.0, 0.0])

    def control(self, q_meas, u_meas) -> ttwr.StepperControl:
        q_meas, u_meas = np.asarray(q_meas, float), np.asarray(u_meas, float)
        self.calls.append((self.t, q_meas.copy(), u_meas.copy(), self.q.copy()))
        r = self.reference(self.t)
        u1 = 0.1 + 1.0 * (r[0] - q_meas[0])
        th0_des = -math.atan(4.0 * (q_meas[1] - r[1])) - 0.5 * q_meas[2]
        self._cmd = np.array([u1, 4.0 * _wrap(th0_des - q_meas[3])])
        none = dict.fromkeys(("tau_cmd", "u_c", "eps", "e", "rho", "gamma_hat"))
        return ttwr.StepperControl(tau=self._cmd.copy(), q_ref=r, failure=None, **none)

    def advance(self, duration_s: float) -> None:
        n = round(duration_s / self.dt_s)
        assert abs(n * self.dt_s - duration_s) < 1e-9, "duration not a multiple of dt"
        for _ in range(n):
            u1, u2 = self._cmd
            th1, th0 = self.q[2:]
            self.q = self.q + self.dt_s * np.array(
                [u1 * math.cos(th1), u1 * math.sin(th1), u1 * math.tan(th0 - th1) / 0.17, u2]
            )
            self.u = self._cmd.copy()
            self.t += self.dt_s


CAM = auto_camera(np.array([[-0.5, -0.25], [0.2, 0.25]]))
CFG = LoopConfig(frames=20, render=RenderConfig(noise_std_dn=2.0))


def test_vision_loop_timing_and_latency():
    steppers: list[FakeStepper] = []

    def make():
        steppers.append(FakeStepper())
        return steppers[-1]

    tr = run_loop(make, CFG, "vision", camera=CAM)
    st = steppers[0]
    assert len(st.calls) == 20 and tr.dropped_frames == 0
    times = np.array([c[0] for c in st.calls])
    assert times == pytest.approx(0.033 * np.arange(20) + 0.010, abs=1e-9)
    assert st.t == pytest.approx(20 * 0.033)
    for k, (_, q_meas, _, q_at_control) in enumerate(st.calls):
        # The measurement is of the frame instant, i.e. 10 ms old when the controller uses it.
        assert np.hypot(*(q_meas[:2] - tr.frame_q_true[k][:2])) < 3e-4
        if k > 0:  # from rest, the first latency interval has no motion
            assert np.hypot(*(q_meas[:2] - q_at_control[:2])) > 5e-4
    assert st.calls[0][2] == pytest.approx([0.0, 0.0])  # no velocity before two frames
    u1_meas = [c[2][0] for c in st.calls[5:]]
    assert u1_meas == pytest.approx([tr.frame_u_true[k][0] for k in range(5, 20)], abs=0.02)


def test_perfect_loop_uses_true_state():
    steppers: list[FakeStepper] = []

    def make():
        steppers.append(FakeStepper())
        return steppers[-1]

    run_loop(make, CFG, "perfect")
    for _, q_meas, _, q_true in steppers[0].calls:
        assert np.array_equal(q_meas, q_true)


def test_delayed_loop_uses_frame_state():
    steppers: list[FakeStepper] = []

    def make():
        steppers.append(FakeStepper())
        return steppers[-1]

    tr = run_loop(make, CFG, "delayed")
    for k, (t, q_meas, _, _) in enumerate(steppers[0].calls):
        assert t == pytest.approx(tr.frame_t_s[k] + 0.010)
        assert np.array_equal(q_meas, tr.frame_q_true[k])
    with pytest.raises(ConfigError, match="mode"):
        run_loop(make, CFG, "psychic")


def test_dropped_frames_hold_torque():
    steppers: list[FakeStepper] = []

    def make():
        steppers.append(FakeStepper())
        return steppers[-1]

    cfg = LoopConfig(frames=5, render=RenderConfig(hidden_labels=("white",)))
    tr = run_loop(make, cfg, "vision", camera=CAM)
    assert tr.dropped_frames == 5 and steppers[0].calls == []
    assert all(e is None for e in tr.frame_q_est)


def test_compare_feedback_table_and_figure(tmp_path):
    cmp = compare_feedback(FakeStepper, LoopConfig(frames=30))
    assert [r["frames"] for r in cmp.rows] == [30, 30]
    perfect, vision = cmp.rows
    assert cmp.reference == "the plant's reference"
    # The metrics are frozen dataclasses with the columns of the table.
    assert isinstance(cmp.metrics[1], LoopMetrics) and cmp.rows[1]["frames"] == 30
    with pytest.raises(dataclasses.FrozenInstanceError):
        cmp.metrics[1].frames = 0  # type: ignore[misc]
    for k in ("pos_rms_mm", "pos_max_mm", "th1_rms_deg", "th0_max_deg"):
        assert math.isfinite(perfect[k]) and math.isfinite(vision[k])
    assert vision["est_pos_rms_mm"] < 1.0 and vision["dropped"] == 0
    # Same plant, same reference: vision feedback is close to, not better than, perfect.
    assert abs(vision["pos_rms_mm"] - perfect["pos_rms_mm"]) < 5.0
    md = cmp.markdown()
    assert md.count("\n|") >= 3 and "vision (33 ms, 10 ms late)" in md
    pytest.importorskip("matplotlib")
    assert cmp.figure(str(tmp_path / "f.png")) and (tmp_path / "f.png").stat().st_size > 1000


def test_timing_validation():
    with pytest.raises(ConfigError, match="multiple"):
        run_loop(FakeStepper, LoopConfig(frames=1, latency_s=0.0105), "perfect")
    with pytest.raises(ConfigError):
        LoopConfig(latency_s=0.05, period_s=0.033)


def _paper(controller: str):
    return default_stepper_factory("paper-ideal", controller)


def test_scenario_reference_matches_controller():
    st = ttwr.Stepper("paper-ideal", controller="fldc")
    ref = scenario_reference_fn(st)
    assert ref is not None
    for _ in range(60):
        out = st.control(st.q, st.u)
        assert out.failure is None and out.q_ref is not None
        assert np.abs(out.q_ref - ref(st.t)).max() < 1e-12
        st.advance(0.033)
    fake = FakeStepper()
    assert scenario_reference_fn(fake)(2.0) == pytest.approx(fake.reference(2.0))


def test_camera_sees_start_and_whole_reference():
    """The auto camera frames the initial condition (0.58 m off the path) and the full lap."""
    cfg = LoopConfig.for_duration(50.0)
    make = _paper("fldc")
    st0 = make()
    ref = scenario_reference_fn(st0)
    perfect = run_loop(make, LoopConfig(frames=3), "perfect", reference_fn=ref)
    cam = frame_camera(cfg, st0, perfect, ref)
    geom = VehicleGeometry.from_params(st0.params)
    qs = [np.asarray(st0.q)] + [ref(t) for t in np.arange(0.0, 50.0, 0.25)]
    for q in qs:
        for p in label_positions(q, geom).values():
            u, v = cam.project(p[None, :])[0]
            assert 20 < u < 620 and 20 < v < 460, (q, u, v)


def test_real_stepper_fldc_short_run():
    """FLDC sampled at 33 ms with the camera in the loop stays close to perfect feedback."""
    cmp = compare_feedback(_paper("fldc"), LoopConfig(frames=60, latency_s=0.010))
    perfect, vision = cmp.rows
    assert cmp.reference == "the plant's reference"
    assert perfect["frames"] == vision["frames"] == 60, cmp.markdown()
    assert perfect["failure"] == "-" and vision["failure"] == "-", cmp.markdown()
    assert vision["dropped"] == 0, cmp.markdown()
    assert vision["est_pos_rms_mm"] < 1.0 and vision["est_heading_rms_deg"] < 0.2
    # The initial error is 0.58 m; 2 s later both are on their way in, a few mm apart.
    assert perfect["pos_max_mm"] == pytest.approx(584.1, abs=1.0)
    assert vision["ss_pos_max_mm"] < 0.8 * perfect["pos_max_mm"]
    assert vision["dev_pos_rms_mm"] < 15.0 and vision["dev_th1_rms_deg"] < 2.0


def test_real_stepper_rafldc_sat_diverges_when_sampled():
    """Documented finding (ERRATA): rafldc-sat with the printed gains, sampled at 33 ms,
    diverges within ~0.15 s with perfect feedback and with the camera alike; the loop stops
    and reports why instead of running on."""
    cmp = compare_feedback(_paper("rafldc-sat"), LoopConfig(frames=30))
    perfect, vision = cmp.rows
    assert perfect["frames"] < 10 and vision["frames"] < 10
    assert "diverged" in perfect["failure"] and "diverged" in vision["failure"]
    # Since the Stepper stops at the core's divergence limits (|v0| > 20 m/s, t ≈ 0.11 s) the
    # error it reaches is 585 mm (it ran on past 600 mm before).
    assert perfect["pos_max_mm"] > 500.0


def test_loop_cli(tmp_path):
    from ttwr.vision.cli import main

    md = tmp_path / "loop.md"
    fig = tmp_path / "loop.png"
    rc = main(["loop", "--duration", "0.2", "--markdown", str(md), "--figure", str(fig)])
    text = md.read_text()
    assert rc == 0 and "perfect state" in text and "controller fldc" in text
    assert "| 6 | 0 | - |" in text and fig.stat().st_size > 1000


class OffsetReferencePlant(FakeStepper):
    """The fake plant with its reference 2 cm to the left of the line its controller tracks."""

    def reference(self, t_s: float) -> np.ndarray:
        return super().reference(t_s) + np.array([0.0, 0.02, 0.0, 0.0])

    def control(self, q_meas, u_meas) -> ttwr.StepperControl:
        out = super().control(q_meas, u_meas)
        return dataclasses.replace(out, q_ref=super().reference(self.t))


def test_the_loop_measures_against_the_plants_reference_not_the_controller_output():
    plants: list[OffsetReferencePlant] = []

    def make() -> OffsetReferencePlant:
        plants.append(OffsetReferencePlant())
        return plants[-1]

    tr = run_loop(make, LoopConfig(frames=10), "perfect")
    expected = [plants[0].reference(t) for t in tr.t_s]
    np.testing.assert_allclose(np.array(tr.q_ref), np.array(expected), rtol=0, atol=0)
    cmp = compare_feedback(make, LoopConfig(frames=30))
    # the controller holds y near 0, the plant's reference is at 2 cm: the error says so
    assert cmp.metrics[0].ss_pos_rms_mm > 10.0
