"""scripts/plants_report.py: the criterion, the summary and the maps on tables whose answer is
known, and one line for a folder that is not a sweep."""

from __future__ import annotations

import importlib.util
from pathlib import Path
from types import ModuleType

import numpy as np
import pandas as pd  # type: ignore[import-untyped,unused-ignore]
import pytest

ROOT = Path(__file__).resolve().parents[2]


def _script() -> ModuleType:
    spec = importlib.util.spec_from_file_location(
        "plants_report", ROOT / "scripts" / "plants_report.py"
    )
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _table() -> pd.DataFrame:
    # Four continuous runs: one tracks, one is 11 mm off in e_x only, one died, one tracks;
    # two sampled runs: one tracks, one is 2 m off.
    return pd.DataFrame(
        {
            "controller": ["robust"] * 6,
            "mode": ["continuous"] * 4 + ["sampled"] * 2,
            "survived": [True, True, False, True, True, True],
            "40-50/rms_ex": [0.004, 0.011, np.nan, 0.002, 0.003, 2.0],
            "40-50/rms_ey": [0.005, 0.004, np.nan, 0.009, 0.002, 1.5],
            "disturbance.amplitude": [0.1, 0.5, 0.5, 0.2, 0.1, 0.6],
            "plant.d0_m": [0.005, 0.035, 0.035, 0.015, 0.005, 0.035],
            "plant.m0_kg": [0.9, 0.9, 0.5, 1.2, 0.9, 0.5],
            "plant.i0_kgm2": [0.0035] * 6,
        }
    )


def test_tracking_needs_survival_and_both_errors_below_10_mm() -> None:
    assert _script().tracks(_table()).tolist() == [True, False, False, True, True, False]


def test_the_summary_counts_and_percentiles() -> None:
    rows = {r["mode"]: r for r in _script().summary_rows(_table())}
    c, s = rows["continuous"], rows["sampled"]
    assert (c["runs"], c["survive_pct"], c["track_pct"]) == (4, 75.0, 50.0)
    assert c["median_ey_mm"] == pytest.approx(5.0)  # of 5, 4, 9 mm (the dead run has none)
    assert (s["runs"], s["track_pct"]) == (2, 50.0)
    assert s["p99_ey_mm"] == pytest.approx(2 + 0.99 * 1498, rel=1e-9)


def test_the_maps_put_each_run_in_its_bin() -> None:
    m = _script()
    g = _table()[lambda t: t["mode"] == "continuous"]
    fraction, count = m.track_map(
        g,
        "plant.d0_m",
        [0.0, 0.01, 0.02, 0.03, 0.04],
        "disturbance.amplitude",
        [0.0, 0.15, 0.3, 0.45, 0.65],
    )
    assert fraction.loc[0, 0] == 1.0 and count.loc[0, 0] == 1
    assert fraction.loc[1, 1] == 1.0
    assert fraction.loc[3, 3] == 0.0 and count.loc[3, 3] == 2
    text = m.report(_table())
    assert "| robust | continuous | 4 | 75.0 % | **50.0 %** |" in text
    assert "0 % (2)" in text


def test_a_folder_that_is_not_a_sweep_is_one_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    assert _script().main([str(tmp_path / "nothing")]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "nothing" in err[0]
