"""Parking plans (the Rust core's ``plan`` module, docs/planner.md): a manoeuvre for a tractor
with 1 to 3 trailers from a start into a bay among convex obstacles, forward and reverse with
cusps, planned, checked independently at 1 cm and driven through the simulator by the chain's
LQ law. :func:`plan` is ``ttwr.plan``; its figure is :func:`ttwr.plot.plan.plan_figure`.

A plan is given as a built-in name (:func:`plan_names`), a TOML file with a ``[plan]`` table, or
a dict of the same shape (see :func:`plan_spec` for a complete one to edit)::

    spec = ttwr.plan_spec("plan-bay90-2")
    spec["plan"]["goal"]["x_m"] = 0.01
    summary = ttwr.plan(spec, "out/my-bay")
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from ttwr import _ttwr
from ttwr.plan_summary import PlanRunSummary

__all__ = ["plan", "plan_names", "plan_spec"]


def plan_names() -> list[str]:
    """Names of the built-in plans (``plan-parallel-<N>``, ``plan-bay90-<N>``)."""
    return list(_ttwr.plan_builtin_names())


def plan_spec(name_or_path: str | Path) -> dict[str, Any]:
    """A built-in plan or a plan TOML file as a dict (``plan`` and ``track`` tables), every
    field written out."""
    spec: dict[str, Any] = json.loads(_ttwr.plan_spec(str(name_or_path)))
    return spec


def plan(
    spec: str | Path | Mapping[str, Any], out: str | Path, mode: str = "sampled"
) -> PlanRunSummary:
    """Plans ``spec`` (a built-in name, a TOML file or a dict), checks it at 1 cm and drives it
    (``mode``: ``sampled`` at 33 ms or ``continuous``), writing ``out/plan.mcap``,
    ``out/run.mcap`` and ``out/summary.json``; returns the summary, typed
    (:class:`ttwr.PlanRunSummary`: ``plan``, a :class:`ttwr.PlanSummary` of segments, cusps,
    length, expansions, planning time, clearance, hitch angles; ``controller``, ``survived``,
    ``final_position_error_m`` and ``final_heading_error_rad`` from the bay,
    ``run_min_clearance_m``; ``run``: the run's own summary, a :class:`ttwr.ChainSummary` or a
    :class:`ttwr.RunSummary`). The ``track.controller`` entry
    picks the law (``chain-lq`` by default; for one trailer also ``robust``, ``fldc``, …).

    Raises :class:`ttwr.TtwrError` with one line naming the cause when no plan exists (a goal
    inside an obstacle, an unreachable bay, the search budget) or the input is invalid.
    """
    text = json.dumps(dict(spec)) if isinstance(spec, Mapping) else str(spec)
    return PlanRunSummary.from_dict(json.loads(_ttwr.run_plan(text, str(out), mode)))
