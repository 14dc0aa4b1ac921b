"""Sweep figures: the map's cells are the aggregated values, random axes are binned, the
histogram counts every finite value per group, the runs that did not survive are marked and
counted (and left out of a metric), a missing column names itself."""

from __future__ import annotations

from typing import Any

import numpy as np
import pandas as pd  # type: ignore[import-untyped,unused-ignore]
import pytest

from ttwr.plot import sweep_hist, sweep_map


def _table() -> pd.DataFrame:
    rows: list[dict[str, object]] = []
    for c in ("fldc", "rafldc-sat"):
        for a in (0.0, 0.5, 1.0):
            for t in (0.001, 0.01):
                for rep in range(4):
                    survived = a < 0.6 or (c == "rafldc-sat" and rep < 2)
                    rms = (a + t) * (2.0 if c == "fldc" else 1.0) + rep
                    rows.append(
                        {
                            "controller": c,
                            "amp": a,
                            "ts": t,
                            "survived": survived,
                            "0-50/rms_ey": rms if survived else np.nan,
                            "m0": 0.7 + 0.01 * len(rows),
                        }
                    )
    return pd.DataFrame(rows)


def test_map_cells_are_survival_fractions_per_controller() -> None:
    fig = sweep_map(_table(), "amp", "ts")
    panels = [ax for ax in fig.axes if ax.get_title()]
    assert [ax.get_title() for ax in panels] == [
        "fldc: 8 of 24 runs failed",
        "rafldc-sat: 4 of 24 runs failed",
    ]
    fldc = panels[0].images[0].get_array()
    rsat = panels[1].images[0].get_array()
    # rows: ts (0.001, 0.01); columns: amp (0, 0.5, 1)
    assert np.array_equal(np.asarray(fldc), [[1, 1, 0], [1, 1, 0]])
    assert np.array_equal(np.asarray(rsat), [[1, 1, 0.5], [1, 1, 0.5]])
    assert [t.get_text() for t in panels[0].get_xticklabels()] == ["0", "0.5", "1"]
    assert fig.get_suptitle() == "survival fraction over amp × ts\n12 of 48 runs failed"


def test_map_of_a_metric_aggregates_the_other_axes_and_bins_draws() -> None:
    df = _table()
    fig = sweep_map(df, "m0", "amp", "0-50/rms_ey", agg="median", by=None)
    image = np.asarray(fig.axes[0].images[0].get_array())
    assert image.shape == (3, 8)  # 3 amplitudes x 8 bins of the 48 distinct masses
    fig = sweep_map(df, "amp", "ts", "0-50/rms_ey", agg="max", by="controller")
    fldc = np.asarray(fig.axes[0].images[0].get_array())
    expected = df[(df.controller == "fldc") & (df.amp == 0.5) & (df.ts == 0.01)]["0-50/rms_ey"]
    assert fldc[1, 1] == pytest.approx(1e3 * expected.max())  # e_y is shown in mm
    assert np.isnan(fldc[0, 2])  # no fldc run survived amplitude 1: no metric there


def test_histogram_counts_finite_values_per_group() -> None:
    df = _table()
    fig = sweep_hist(df, "0-50/rms_ey", bins=10)
    ax = fig.axes[0]
    legend = ax.get_legend()
    assert legend is not None
    labels = [t.get_text() for t in legend.get_texts()]
    n_fldc = int(df[df.controller == "fldc"]["0-50/rms_ey"].notna().sum())
    n_rsat = int(df[df.controller == "rafldc-sat"]["0-50/rms_ey"].notna().sum())
    assert all(float(t).is_integer() for t in ax.get_yticks())  # a count of runs
    assert labels == [
        f"fldc ({n_fldc} runs, 8 failed left out)",
        f"rafldc-sat ({n_rsat} runs, 4 failed left out)",
    ]


def test_a_missing_column_is_named() -> None:
    with pytest.raises(KeyError, match="no column \\['plant.m0_kg'\\]"):
        sweep_map(_table(), "plant.m0_kg", "amp")
    with pytest.raises(KeyError, match="no column \\['rms'\\]"):
        sweep_hist(_table(), "rms")


def _failed_cells(ax: Any) -> set[tuple[float, float]]:
    """The (column, row) of every cell a map panel marks as holding a failed run."""
    marks = [c for c in ax.collections if c.get_label() == "cell with a failed run"]
    return {(float(x), float(y)) for c in marks for x, y in c.get_offsets()}


def test_failed_runs_are_marked_counted_and_left_out_of_a_metric() -> None:
    df = _table()
    df["0-50/rms_ey"] = df["0-50/rms_ey"].fillna(99.0)  # a failed run's partial metric
    fig = sweep_map(df, "amp", "ts", "0-50/rms_ey", agg="max")
    fldc, rsat = (ax for ax in fig.axes if ax.get_title())
    # amp = 1 (column 2) failed in every fldc cell and in half of each rafldc-sat cell.
    assert _failed_cells(fldc) == {(2.0, 0.0), (2.0, 1.0)}
    assert _failed_cells(rsat) == {(2.0, 0.0), (2.0, 1.0)}
    assert fldc.get_title() == "fldc: 8 of 24 runs failed"
    assert rsat.get_title() == "rafldc-sat: 4 of 24 runs failed"
    assert "12 of 48 runs failed" in fig.get_suptitle()
    legend = fldc.get_legend()
    assert legend is not None and [t.get_text() for t in legend.get_texts()] == [
        "cell with a failed run"
    ]
    image = np.asarray(fldc.images[0].get_array(), dtype=float)
    assert np.isnan(image[:, 2]).all()  # no survivor: no value, not the failed runs' 99
    survivors = df[(df.controller == "rafldc-sat") & (df.amp == 1.0) & df.survived]
    shown = np.asarray(rsat.images[0].get_array(), dtype=float)
    assert shown[0, 2] == pytest.approx(1e3 * survivors[survivors.ts == 0.001]["0-50/rms_ey"].max())
    # A sweep where every run survived has no marks.
    calm = df[df.amp < 0.6]
    assert all(not _failed_cells(ax) for ax in sweep_map(calm, "amp", "ts").axes)
    hist = sweep_hist(df, "0-50/rms_ey")
    labels = [t.get_text() for t in hist.axes[0].get_legend().get_texts()]
    assert labels == [
        "fldc (16 runs, 8 failed left out)",
        "rafldc-sat (20 runs, 4 failed left out)",
    ]
