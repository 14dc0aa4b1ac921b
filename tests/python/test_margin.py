"""The disturbance-margin search of ``scripts/margin.py`` on a small grid (issue #15)."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import pytest

import ttwr

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def margin():
    spec = importlib.util.spec_from_file_location("margin_script", ROOT / "scripts" / "margin.py")
    assert spec is not None and spec.loader is not None
    mod = importlib.util.module_from_spec(spec)
    sys.modules["margin_script"] = mod
    spec.loader.exec_module(mod)
    return mod


@pytest.fixture(scope="module")
def found(margin):
    pairs = [("fldc", "continuous"), ("robust", "continuous"), ("robust", "sampled")]
    cache: dict = {}
    res = margin.search(pairs, [0.0, 0.65, 1.9], tol=0.2, workers=2, cache=cache)
    return res, cache


def test_case1_amplitude(found, margin):
    res, _ = found
    for mode in ("continuous", "sampled"):
        p = res[("robust", mode)].point(margin.CASE1_AMPLITUDE)
        assert p is not None and p.survived, (mode, p)
        assert p.rms_ey_40_50 is not None and p.rms_ey_40_50 < 0.01 and p.window_complete
    p = res[("fldc", "continuous")].point(0.65)
    assert p is not None and not p.survived and "jackknife" in (p.failure or "")


def test_margin_is_consistent(found, margin):
    """Survived at the returned margin, failed within tol above it: checked by fresh runs."""
    res, _ = found
    for (c, m), mg in res.items():
        assert mg.margin is not None and mg.failed_above is not None, (c, m)
        assert 0 < mg.failed_above - mg.margin <= 0.2 + 1e-9
        assert mg.margin < 0.65 if c == "fldc" else mg.margin >= 0.65
        at = ttwr.simulate(margin.scenario_at(mg.margin), controller=c, mode=m)
        above = ttwr.simulate(margin.scenario_at(mg.failed_above), controller=c, mode=m)
        assert at.survived and not above.survived, (c, m, mg.margin, mg.failed_above)
        # every grid point below the margin survived (it is the first failure's neighbour)
        assert all(p.survived for p in mg.points if p.amplitude <= mg.margin)


def test_tracking_criterion_reuses_runs(found, margin):
    res, cache = found
    n = len(cache)
    tr = margin.search(
        [("robust", "continuous")], [0.0, 0.65, 1.9], tol=0.2, ok=margin.tracks(0.01), cache=cache
    )
    mg = tr[("robust", "continuous")]
    assert mg.margin is not None and 0.65 <= mg.margin <= res[("robust", "continuous")].margin
    assert len(cache) >= n
    md = margin.table(tr, 1.9, ok=margin.tracks(0.01))
    assert md.count("\n") == 3 and "| robust | continuous |" in md


def test_scenario_at_changes_only_the_amplitude(margin):
    base = ttwr.Scenario.builtin("paper-case1").to_dict()
    s = margin.scenario_at(0.3).to_dict()
    assert s["disturbance"]["amplitude"] == 0.3
    s["disturbance"]["amplitude"] = base["disturbance"]["amplitude"]
    s["name"] = base["name"]
    assert s == base
    assert margin.grid(0.05, 2.0)[13] == 0.65 and len(margin.grid(0.05, 2.0)) == 41


def test_short_failure(margin):
    msg = "t = 25.056 s (inside the RK4 step): controller: hitch angle ... (jackknife)"
    assert margin.short_failure(msg).startswith("t = 25.06 s: jackknife")
    assert margin.short_failure(None) == "–"


def test_regenerating_keeps_the_sections_other_scripts_wrote(margin):
    generated = "# Disturbance margin of case 1\n\n## Survival: the run reaches 50 s\n\nnew table\n"
    existing = (
        "# Disturbance margin of case 1\n\n## Survival: the run reaches 50 s\n\nold table\n\n"
        "## Through the camera\n\ncamera text\n\n## Plants\n\nplants text\n"
    )
    kept = margin.kept_sections(existing, generated)
    assert "old table" not in kept
    assert kept.index("## Through the camera") < kept.index("camera text") < kept.index("## Plants")
    assert "plants text" in kept
    assert margin.kept_sections(generated, generated) == ""
