"""The summary of a planned and driven manoeuvre, typed: what :func:`ttwr.plan` returns and
``ttwr-sim plan`` writes to ``summary.json`` (docs/planner.md), as frozen dataclasses read
field by field; the run's own summary inside it is a :class:`ttwr.ChainSummary` (N trailers) or
a :class:`ttwr.RunSummary` (one trailer driven by a single-trailer controller).
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from ttwr._summary_fields import (
    _as_written,
    _fields_of,
    _load,
    _numbers,
    _scalars,
    _table,
    _value,
)
from ttwr._ttwr import TtwrError
from ttwr.summary import ChainSummary, RunSummary

__all__ = ["PlanRunSummary", "PlanSummary"]


@dataclass(frozen=True, slots=True)
class PlanSummary:
    """What the plan was: its size, the search's effort and the plan's own check at 1 cm."""

    trailers: int
    """N."""
    segments: int
    """Segments (cusps + 1)."""
    cusps: int
    """Direction changes."""
    length_m: float
    """Length of the last axle's path [m]."""
    expansions: int
    """States the search expanded."""
    planning_s: float
    """Wall time of the search on the machine that ran it [s] (informative)."""
    min_clearance_m: float
    """The smallest footprint–obstacle distance along the dense plan [m]."""
    max_abs_hitch_rad: float
    """The largest |ψ_i| along the dense plan [rad]."""
    goal_error: tuple[float, float]
    """The plan's end against the bay: position [m] and heading [rad]."""

    @classmethod
    def from_dict(cls, table: Mapping[str, Any], where: str = "plan") -> PlanSummary:
        """From the ``plan`` table of a plan's summary."""
        table = _fields_of(table, cls, where)
        position, heading = _numbers(table, "goal_error", 2, where)
        return cls(**_scalars(cls, table, where), goal_error=(position, heading))

    def to_dict(self) -> dict[str, Any]:
        """As ``summary.json`` writes it."""
        return _as_written(self, goal_error=list(self.goal_error))


@dataclass(frozen=True, slots=True)
class PlanRunSummary:
    """A plan and the run that drove it: how the run ended at the bay and how close the driven
    chain came to an obstacle."""

    name: str
    """The plan's name."""
    plan: PlanSummary
    """The plan."""
    controller: str
    """The law that drove it (``chain-lq``, or a single-trailer controller for one trailer)."""
    mode: str
    """``continuous`` or ``sampled``."""
    survived: bool
    """Whether the run reached its end."""
    failure: str | None
    """Why it stopped early, or None."""
    final_position_error_m: float
    """At the end, the last trailer's distance from the bay [m]."""
    final_heading_error_rad: float
    """At the end, the last trailer's heading error against the bay [rad]."""
    run_min_clearance_m: float
    """The smallest footprint–obstacle distance of the driven chain, every 20 ms [m]."""
    run_min_clearance_at: tuple[float, int, int]
    """Where that was: time [s], body (0 the tractor) and obstacle (indexes)."""
    run: ChainSummary | RunSummary
    """The run's own summary."""

    @classmethod
    def from_dict(cls, table: Mapping[str, Any], where: str = "") -> PlanRunSummary:
        """From a plan's summary (as ``json.load`` gives it)."""
        table = _fields_of(table, cls, where)
        at = f"{where}." if where else ""
        place = table.get("run_min_clearance_at")
        name = f"{at}run_min_clearance_at"
        if not (isinstance(place, list | tuple) and len(place) == 3):
            raise TtwrError(f"summary field `{name}`: expected [time, body, obstacle]")
        if "run" not in table:
            raise TtwrError(f"summary field `{at}run` is missing")
        run = _table(table["run"], f"{at}run")
        # A chain run's summary counts its trailers; a single trailer's has γ̂ and windows.
        kind = ChainSummary if "trailers" in run else RunSummary
        if "plan" not in table:
            raise TtwrError(f"summary field `{at}plan` is missing")
        return cls(
            **_scalars(cls, table, where),
            plan=PlanSummary.from_dict(_table(table["plan"], f"{at}plan"), f"{at}plan"),
            run_min_clearance_at=(
                _value(place[0], float, f"{name}[0]"),
                _value(place[1], int, f"{name}[1]"),
                _value(place[2], int, f"{name}[2]"),
            ),
            run=kind.from_dict(run, f"{at}run"),
        )

    @classmethod
    def read(cls, path: str | os.PathLike[str]) -> PlanRunSummary:
        """The ``summary.json`` that ``ttwr-sim plan`` and :func:`ttwr.plan` write; a file that is
        not one is a :class:`ttwr.TtwrError` naming it."""
        data = _load(path)
        try:
            return cls.from_dict(_table(data, "summary"))
        except TtwrError as e:
            raise TtwrError(f"{os.fspath(path)}: {e}") from e

    def to_dict(self) -> dict[str, Any]:
        """As ``summary.json`` writes it (``json.dumps`` of it reads back to an equal summary)."""
        return _as_written(
            self,
            plan=self.plan.to_dict(),
            run_min_clearance_at=list(self.run_min_clearance_at),
            run=self.run.to_dict(),
        )
