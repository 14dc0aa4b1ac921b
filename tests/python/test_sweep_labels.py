"""Sweep figures say what they show: axes and colour bars in words with units (no raw dotted
path, no ``0-50/rms_ey``), values converted to the shown unit (e_y in mm, e_θ in °), and a
column nobody described labelled by itself without failing."""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np
import pandas as pd  # type: ignore[import-untyped,unused-ignore]
import pytest

from ttwr.plot import sweep_hist, sweep_map
from ttwr.plot.sweep_labels import METRIC_QUANTITIES, column_quantity, path_quantity
from ttwr.sweep.batch import WINDOW_METRICS

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - Python 3.10
    import tomli as tomllib

EXAMPLES = Path(__file__).resolve().parents[2] / "examples" / "sweeps"


def _table() -> pd.DataFrame:
    rows = []
    for c in ("fldc", "robust"):
        for a in (0.0, 0.5):
            for ts in (0.001, 0.01, 0.033):
                rows.append(
                    {
                        "controller": c,
                        "disturbance.amplitude": a,
                        "controller.sample_period_s": ts,
                        "survived": True,
                        "0-30/rms_ey": 0.002 + a * ts,
                        "24-30/rms_eth0": 0.01 + a,
                    }
                )
    return pd.DataFrame(rows)


def _no_raw_path(text: str) -> None:
    assert "disturbance.amplitude" not in text and "sample_period_s" not in text, text
    assert "/rms" not in text and "0-30" not in text, text


def test_a_rendered_map_has_words_units_and_converted_values() -> None:
    df = _table()
    fig = sweep_map(df, "disturbance.amplitude", "controller.sample_period_s", "0-30/rms_ey")
    panel = fig.axes[0]
    colorbar = fig.axes[-1]
    assert panel.get_xlabel() == "disturbance amplitude A [N·m]"
    assert panel.get_ylabel() == "control sample period [ms]"
    assert colorbar.get_ylabel() == "mean RMS e_y, 0–30 s [mm]"
    for text in (panel.get_xlabel(), panel.get_ylabel(), colorbar.get_ylabel(), fig.get_suptitle()):
        _no_raw_path(text)
    # The ticks and the cells are in the labels' units: ms and mm.
    assert [t.get_text() for t in panel.get_yticklabels()] == ["1", "10", "33"]
    cells = np.asarray(panel.images[0].get_array(), dtype=float)
    assert cells[2, 1] == pytest.approx(1e3 * (0.002 + 0.5 * 0.033))
    angles = sweep_map(df, "disturbance.amplitude", "controller.sample_period_s", "24-30/rms_eth0")
    assert angles.axes[-1].get_ylabel() == "mean RMS e_θ0, 24–30 s [°]"
    degrees = np.asarray(angles.axes[0].images[0].get_array(), dtype=float)
    assert degrees[0, 1] == pytest.approx(math.degrees(0.51))


def test_a_rendered_histogram_is_labelled_in_the_shown_unit() -> None:
    fig = sweep_hist(_table(), "0-30/rms_ey")
    ax = fig.axes[0]
    assert ax.get_xlabel() == "RMS e_y, 0–30 s [mm]"
    lo, hi = ax.get_xlim()
    assert lo < 2.0 + 1e-9 and hi > 18.0  # 2 to 18.5 mm, not 0.002 to 0.0185 m


def test_known_paths_and_metrics_read_as_words_with_units() -> None:
    assert path_quantity("plant.m1_kg").label == "plant trailer mass m1 [kg]"
    assert path_quantity("controller.params.m0_kg").label == "model tractor mass m0 [kg]"
    assert path_quantity("plant.i0_kgm2").label == "plant tractor inertia I0 [kg·m²]"
    assert path_quantity("sensors.camera.seed").label == "camera noise seed"
    assert path_quantity("controller.k_kinematic").label == "kinematic gains k"
    acceleration = {"disturbance": {"level": "acceleration"}}
    assert path_quantity("disturbance.amplitude", acceleration).unit == "m/s², rad/s²"
    assert column_quantity("0-50/frac_saturated").label == "saturated, 0–50 s [%]"
    assert column_quantity("0-50/max_abs_tau_cmd_r").label == "max |τ_cmd| right, 0–50 s [N·m]"
    assert column_quantity("t_end").label == "t_end [s]"
    # Every metric column a sweep's table has is described.
    assert set(WINDOW_METRICS) | {"max_abs_tau_cmd_r", "max_abs_tau_cmd_l"} == set(
        METRIC_QUANTITIES
    )


def test_every_axis_of_the_example_sweeps_has_a_unit_or_is_a_count() -> None:
    for spec in sorted(EXAMPLES.glob("*.toml")):
        for axis in tomllib.loads(spec.read_text(encoding="utf-8")).get("axes", []):
            q = path_quantity(axis["path"])
            assert "." not in q.words and "_" not in q.words, (spec.name, q)
            assert q.unit or axis["path"].endswith("seed"), (spec.name, q)


def test_an_unknown_column_is_itself_readable_and_never_an_error() -> None:
    assert path_quantity("sensors.camera.latency_s").label == "camera latency [ms]"
    assert path_quantity("sensors.imu.gyro_noise_radps").label == "sensors imu gyro noise [rad/s]"
    assert path_quantity("foo.bar").label == "foo bar"
    assert path_quantity("initial.q[2]").label == "initial q[2]"
    assert column_quantity("amp").label == "amp"
    assert column_quantity("0-50/unknown_metric").label == "0-50/unknown metric"
    assert column_quantity("").label == ""
