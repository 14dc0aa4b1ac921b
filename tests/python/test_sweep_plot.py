"""Sweep figures: the map's cells are the aggregated values, random axes are binned, the
histogram counts every finite value per group, a missing column names itself."""

from __future__ import annotations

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
    assert [ax.get_title() for ax in panels] == ["fldc", "rafldc-sat"]
    fldc = panels[0].images[0].get_array()
    rsat = panels[1].images[0].get_array()
    # rows: ts (0.001, 0.01); columns: amp (0, 0.5, 1)
    assert np.array_equal(np.asarray(fldc), [[1, 1, 0], [1, 1, 0]])
    assert np.array_equal(np.asarray(rsat), [[1, 1, 0.5], [1, 1, 0.5]])
    assert [t.get_text() for t in panels[0].get_xticklabels()] == ["0", "0.5", "1"]
    assert fig.get_suptitle() == "survival fraction over amp × ts"


def test_map_of_a_metric_aggregates_the_other_axes_and_bins_draws() -> None:
    df = _table()
    fig = sweep_map(df, "m0", "amp", "0-50/rms_ey", agg="median", by=None)
    image = np.asarray(fig.axes[0].images[0].get_array())
    assert image.shape == (3, 8)  # 3 amplitudes x 8 bins of the 48 distinct masses
    fig = sweep_map(df, "amp", "ts", "0-50/rms_ey", agg="max", by="controller")
    fldc = np.asarray(fig.axes[0].images[0].get_array())
    expected = df[(df.controller == "fldc") & (df.amp == 0.5) & (df.ts == 0.01)]["0-50/rms_ey"]
    assert fldc[1, 1] == pytest.approx(expected.max())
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
    assert labels == [f"fldc ({n_fldc} runs)", f"rafldc-sat ({n_rsat} runs)"]


def test_a_missing_column_is_named() -> None:
    with pytest.raises(KeyError, match="no column \\['plant.m0_kg'\\]"):
        sweep_map(_table(), "plant.m0_kg", "amp")
    with pytest.raises(KeyError, match="no column \\['rms'\\]"):
        sweep_hist(_table(), "rms")
