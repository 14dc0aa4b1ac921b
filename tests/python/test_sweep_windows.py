"""A sweep's windows fit its runs' duration: a 30 s sweep of a 50 s scenario gets 0-30, 15-30
and 24-30 s (not 0-50 and 40-50, which its runs never fill), every window column has values,
a sweep over the duration shares the shortest run's windows, windows the spec gives are kept,
and the figures report the two windows ``ttwr-sim``'s table would."""

from __future__ import annotations

import math

import numpy as np
import pytest

from ttwr.sweep import Axis, SweepSpec, sweep
from ttwr.sweep.batch import WINDOW_METRICS
from ttwr.sweep.schema import table_schema
from ttwr.sweep.windows import fitted_windows, reported_windows, window_label

PAPER = [[0.0, 50.0], [25.0, 50.0], [40.0, 50.0]]


def _windows(spec: SweepSpec) -> list[str]:
    return [n.split("/")[0] for n in table_schema(spec).names if n.endswith("/rms_ey")]


def test_windows_past_the_end_are_scaled_onto_the_duration() -> None:
    assert fitted_windows(PAPER, 30.0) == [[0.0, 30.0], [15.0, 30.0], [24.0, 30.0]]
    assert fitted_windows(PAPER, 50.0) == PAPER  # they fit: unchanged
    assert fitted_windows(PAPER, 80.0) == PAPER  # a longer run still reaches them
    assert fitted_windows([[0.0, 10.0]], 50.0) == [[0.0, 10.0]]  # a transient window stays
    assert fitted_windows(PAPER, 7.0) == [[0.0, 7.0], [3.5, 7.0], [5.6, 7.0]]
    assert fitted_windows([[0.0, 3.0], [1.0, 3.0]], 1.0) == [[0.0, 1.0], [0.333, 1.0]]
    assert fitted_windows([], 30.0) == []
    assert fitted_windows(PAPER, 0.0) == PAPER and fitted_windows(PAPER, -1.0) == PAPER


def test_a_30_s_sweep_has_windows_of_30_s_and_every_window_column_has_values() -> None:
    spec = SweepSpec(
        scenario="paper-case1",
        controllers=("robust",),
        set={"duration_s": 30.0},
        axes=(Axis("disturbance.amplitude", "values", (0.0, 0.3)),),
    )
    assert _windows(spec) == ["0-30", "15-30", "24-30"]
    df = sweep(spec, progress=False, workers=2)
    assert df["survived"].all()
    window_columns = [c for c in df.columns if "/" in c]
    assert len(window_columns) == 3 * (len(WINDOW_METRICS) + 2)
    for c in window_columns:
        if c.endswith("/complete"):
            assert df[c].all(), c  # every run reached every window's end
        else:
            values = df[c].astype(float).to_numpy()
            assert np.isfinite(values).all(), c
    assert reported_windows(_windows(spec)) == ("0-30", "24-30")


def test_a_sweep_over_the_duration_shares_the_shortest_runs_windows() -> None:
    spec = SweepSpec(axes=(Axis("duration_s", "values", (60.0, 20.0, 40.0)),))
    assert spec.shortest_duration_s(spec.base()) == 20.0
    assert _windows(spec) == ["0-20", "10-20", "16-20"]
    relative = SweepSpec(axes=(Axis("duration_s", "values", (0.5, 1.0), relative=True),))
    assert _windows(relative) == ["0-25", "12.5-25", "20-25"]


def test_windows_the_spec_gives_are_kept_as_written() -> None:
    spec = SweepSpec(set={"duration_s": 30.0, "windows": [[0.0, 10.0], [5.0, 40.0]]})
    assert _windows(spec) == ["0-10", "5-40"]
    swept = SweepSpec(
        set={"duration_s": 30.0}, axes=(Axis("windows[0][1]", "values", (45.0, 50.0)),)
    )
    assert "0-45" in _windows(swept)


def test_the_reported_windows_are_the_widest_and_the_latest_as_ttwr_sim_picks_them() -> None:
    # crates/ttwr-sim/src/run/mod.rs: reported_windows (reverse-circle: 0-60 s / 50-60 s).
    assert reported_windows(["0-60", "50-60"]) == ("0-60", "50-60")
    assert reported_windows(["25-50", "0-50", "40-50"]) == ("0-50", "40-50")
    assert reported_windows(["0-10", "0-50", "40-45", "40-50"]) == ("0-50", "40-50")
    assert reported_windows(["survived", "x"]) is None
    assert window_label("0-50") == "0–50 s" and window_label("2.5-10") == "2.5–10 s"
    assert window_label("oops") == "oops"


@pytest.mark.parametrize("duration_s", [math.inf, math.nan, 0.0, -30.0])
def test_a_duration_that_is_not_a_number_is_left_to_the_core_to_name(duration_s: float) -> None:
    with pytest.raises(Exception, match="duration_s"):
        next(SweepSpec(set={"duration_s": duration_s}).iter_runs())
