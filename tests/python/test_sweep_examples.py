"""The sweep examples: their specs expand to the runs they describe, and the script runs them
(shortened) to a table and figures."""

from __future__ import annotations

import importlib.util
from pathlib import Path
from types import ModuleType

import numpy as np
import pytest

from ttwr.sweep import SweepSpec, read_table

EXAMPLES = Path(__file__).resolve().parents[2] / "examples" / "sweeps"


def _script() -> ModuleType:
    spec = importlib.util.spec_from_file_location("run_sweep", EXAMPLES / "run_sweep.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_robustness_map_is_every_controller_over_amplitude_and_sampling_period() -> None:
    runs = SweepSpec.from_toml(EXAMPLES / "robustness_map.toml").runs()
    assert len(runs) == 4 * 7 * 7
    assert {r.controller for r in runs} == {"fldc", "rafldc", "rafldc-sat", "robust"}
    assert {r.mode for r in runs} == {"sampled"}
    amps = sorted({r.values["disturbance.amplitude"] for r in runs})
    periods = sorted({r.values["controller.sample_period_s"] for r in runs})
    assert amps[0] == 0.0 and amps[-1] == pytest.approx(1.2)
    assert periods[0] == 0.001 and periods[-1] == 0.05
    assert all(r.scenario["controller"]["sample_period_s"] in periods for r in runs)


def test_monte_carlo_is_10000_draws_within_the_stated_uncertainty() -> None:
    runs = SweepSpec.from_toml(EXAMPLES / "monte_carlo.toml").runs()
    assert len(runs) == 10_000 and len({r.key for r in runs}) == 10_000
    plant = {
        k: np.array([r.scenario["plant"][k] for r in runs])
        for k in ("m0_kg", "m1_kg", "i0_kgm2", "i1_kgm2", "d0_m")
    }
    nominal = {"m0_kg": 0.9, "m1_kg": 0.33, "i0_kgm2": 0.0035, "i1_kgm2": 0.00078}
    for k, v in nominal.items():
        ratio = plant[k] / v
        assert ratio.min() >= 0.7 and ratio.max() <= 1.3 and np.ptp(ratio) > 0.59, k
    assert plant["d0_m"].min() >= 0.0 and plant["d0_m"].max() <= 0.04
    amp = np.array([r.scenario["disturbance"]["amplitude"] for r in runs])
    assert amp.min() >= 0.0 and amp.max() <= 1.0
    # Zipped axes drawn independently: no two parameters move together.
    assert abs(np.corrcoef(plant["m0_kg"], plant["m1_kg"])[0, 1]) < 0.05
    assert all(r.scenario["controller"]["params"]["m0_kg"] == 0.9 for r in runs[:50])


def test_camera_seeds_is_a_thousand_noise_seeds_through_the_camera() -> None:
    runs = SweepSpec.from_toml(EXAMPLES / "camera_seeds.toml").runs()
    assert len(runs) == 1000 and len({r.key for r in runs}) == 1000
    seeds = sorted(r.scenario["sensors"]["camera"]["seed"] for r in runs)
    assert seeds == list(range(1, 1001))
    assert all(r.scenario["sensors"]["camera"]["latency_s"] == 0.033 for r in runs)
    assert {(r.controller, r.mode) for r in runs} == {("robust", "sampled")}


@pytest.mark.parametrize(
    ("name", "samples", "rows"), [("robustness_map", None, 196), ("monte_carlo", 6, 6)]
)
def test_the_script_runs_a_shortened_example_to_a_table_and_figures(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], name: str, samples: int | None, rows: int
) -> None:
    argv = [
        str(EXAMPLES / f"{name}.toml"),
        "--out",
        str(tmp_path),
        "--duration-s",
        "0.5",
        "--quiet",
    ]
    if samples is not None:
        argv += ["--samples", str(samples)]
    assert _script().main(argv) == 0
    out = capsys.readouterr().out
    assert f"{rows} runs ({rows} ran)" in out
    df = read_table(tmp_path)
    assert len(df) == rows and (df["t_end"] <= 0.5).all()
    assert (tmp_path / "figures" / "hist_rms_ey.png").is_file()


def test_plants_is_a_thousand_plants_drawn_together_in_both_modes() -> None:
    runs = SweepSpec.from_toml(EXAMPLES / "plants.toml").runs()
    assert len(runs) == 2000 and {r.mode for r in runs} == {"continuous", "sampled"}
    assert {r.controller for r in runs} == {"robust"}
    cont = [r for r in runs if r.mode == "continuous"]
    nominal = {
        "m0_kg": (0.9, 0.5),
        "m1_kg": (0.33, 0.5),
        "i0_kgm2": (0.0035, 0.5),
        "i1_kgm2": (0.00078, 0.5),
        "r_m": (0.026, 0.03),
        "b_m": (0.0595, 0.03),
    }
    for k, (v, spread) in nominal.items():
        ratio = np.array([r.scenario["plant"][k] for r in cont]) / v
        assert ratio.min() >= 1 - spread - 1e-12 and ratio.max() <= 1 + spread + 1e-12, k
        assert np.ptp(ratio) > 1.9 * spread, k
    d0 = np.array([r.scenario["plant"]["d0_m"] for r in cont])
    amp = np.array([r.scenario["disturbance"]["amplitude"] for r in cont])
    assert d0.min() >= 0 and d0.max() <= 0.04 and amp.min() >= 0 and amp.max() <= 0.65
    # The controller keeps the nominal model.
    assert all(r.scenario["controller"]["params"]["m0_kg"] == 0.9 for r in runs)
    # Both modes see the same 1,000 plants.
    samp = [r for r in runs if r.mode == "sampled"]
    assert sorted(r.scenario["plant"]["m0_kg"] for r in cont) == sorted(
        r.scenario["plant"]["m0_kg"] for r in samp
    )


def test_plants_adaptive_is_the_same_plants_learning_the_inertia() -> None:
    plain = SweepSpec.from_toml(EXAMPLES / "plants.toml").runs()
    adaptive = SweepSpec.from_toml(EXAMPLES / "plants_adaptive.toml").runs()
    assert len(adaptive) == len(plain) == 2000
    for a, b in zip(plain[:200], adaptive[:200], strict=True):
        assert a.values == b.values and a.mode == b.mode
        assert b.scenario["controller"]["robust"]["inertia_adaptation_s"] == 0.5
        assert a.scenario["controller"]["robust"]["inertia_adaptation_s"] == 0.0
        assert b.scenario["controller"]["robust"]["supervisor"]["exit_abs_psi_rad"] == 1.35
        assert b.scenario["controller"]["robust"]["supervisor"]["enter_abs_psi_rad"] == 1.45
        assert a.scenario["controller"]["robust"]["supervisor"]["exit_abs_psi_rad"] == 0.5


def test_plants_camera_is_the_same_plants_through_the_camera() -> None:
    plain = SweepSpec.from_toml(EXAMPLES / "plants.toml").runs()
    camera = SweepSpec.from_toml(EXAMPLES / "plants_camera.toml").runs()
    assert len(camera) == 2000
    for a, b in zip(plain[:200], camera[:200], strict=True):
        assert a.values == b.values and a.mode == b.mode
        assert b.scenario["sensors"]["camera"]["latency_s"] == 0.033
        assert "sensors" not in a.scenario or not a.scenario["sensors"]
