"""Parking plans from Python (docs/planner.md): ``ttwr.plan`` plans, checks and drives a built-in
or an edited plan, refuses an impossible one with one line naming the cause, and the figure
draws the plan and the driven chain."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from matplotlib.image import imread

import ttwr
from ttwr.plot.plan import plan_figure, read_plan_log


def test_the_builtin_plans_are_listed() -> None:
    names = ttwr.plan_names()
    assert {"plan-parallel-1", "plan-parallel-2", "plan-bay90-1", "plan-bay90-2"} <= set(names)


def test_a_bay_is_planned_and_driven(tmp_path: Path) -> None:
    summary = ttwr.plan("plan-bay90-2", tmp_path)
    assert summary.plan.trailers == 2 and summary.plan.cusps >= 1
    assert summary.plan.min_clearance_m >= 0.05
    assert summary.survived and summary.controller == "chain-lq"
    assert summary.run_min_clearance_m >= 0.02
    assert summary.final_position_error_m <= 0.03
    assert isinstance(summary.run, ttwr.ChainSummary) and summary.run.trailers == 2
    assert json.loads((tmp_path / "summary.json").read_text()) == summary.to_dict()
    assert ttwr.PlanRunSummary.read(tmp_path / "summary.json") == summary
    log = read_plan_log(tmp_path / "plan.mcap")
    assert log.trailers == 2 and log.bodies.shape[1:] == (3, 3) and len(log.obstacles) == 3
    fig = plan_figure(tmp_path)
    image = tmp_path / "plan.png"
    fig.savefig(image, dpi=80)
    rgb = np.asarray(imread(image))[..., :3]
    # A blank figure is one colour; the plan has obstacles, footprints and paths in several.
    assert len(np.unique(rgb.reshape(-1, 3), axis=0)) > 50


def test_an_edited_plan_is_planned(tmp_path: Path) -> None:
    spec = ttwr.plan_spec("plan-bay90-1")
    spec["plan"]["name"] = "shifted"
    spec["plan"]["goal"]["x_m"] = 0.01
    summary = ttwr.plan(spec, tmp_path)
    assert summary.name == "shifted" and summary.plan.goal_error[0] < 1e-3


def test_one_trailer_plan_summary_holds_a_single_trailer_run(tmp_path: Path) -> None:
    """``plan-parallel-1`` is driven by ``robust``: its run's summary is a ``RunSummary`` (γ̂,
    windows); the file reads back equal; bad fields are named by their path."""
    summary = ttwr.plan("plan-parallel-1", tmp_path)
    assert isinstance(summary.run, ttwr.RunSummary) and summary.controller == "robust"
    assert summary.run.survived and summary.run_min_clearance_at[1] in range(2)
    table = json.loads((tmp_path / "summary.json").read_text())
    assert table == summary.to_dict()
    for path, value, match in [
        (("plan", "cusps"), 1.5, r"summary field `plan.cusps`: expected int, not float"),
        (("plan", "goal_error"), [0.0], r"summary field `plan.goal_error`: expected 2 numbers"),
        (("run_min_clearance_at",), [1.0, 0], r"`run_min_clearance_at`: expected \[time, body"),
        (("run", "windows"), 3, r"summary field `run.windows`: expected a table, not int"),
        (("survived",), "yes", r"summary field `survived`: expected bool, not str"),
    ]:
        bad = json.loads(json.dumps(table))
        at = bad
        for key in path[:-1]:
            at = at[key]
        at[path[-1]] = value
        with pytest.raises(ttwr.TtwrError, match=match):
            ttwr.PlanRunSummary.from_dict(bad)
    with pytest.raises(ttwr.TtwrError, match=r"unknown summary field\(s\) \['rms'\]"):
        ttwr.PlanRunSummary.from_dict({**table, "rms": 0.0})


def test_an_impossible_plan_gets_one_line(tmp_path: Path) -> None:
    spec = ttwr.plan_spec("plan-bay90-1")
    # The bay inside the left box.
    spec["plan"]["goal"].update(x_m=-0.3, y_m=0.15)
    with pytest.raises(ttwr.TtwrError, match="no plan: goal inside obstacle 0") as info:
        ttwr.plan(spec, tmp_path)
    assert "\n" not in str(info.value)
    spec = ttwr.plan_spec("plan-bay90-1")
    spec["plan"]["trailers"] = 4
    with pytest.raises(ttwr.TtwrError, match="more than 3 trailers"):
        ttwr.plan(spec, tmp_path)
    with pytest.raises(ttwr.TtwrError, match="unknown scenario `plan-nowhere`"):
        ttwr.plan("plan-nowhere", tmp_path)


def test_a_damaged_plan_log_is_an_error(tmp_path: Path) -> None:
    bad = tmp_path / "plan.mcap"
    bad.write_bytes(b"\x89MCAP0\r\n garbage")
    with pytest.raises(ValueError, match="plan.mcap"):
        read_plan_log(bad)
