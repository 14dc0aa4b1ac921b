"""A run that stopped early says on every figure where and why; a complete run says nothing."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from pathlib import Path

import numpy as np
import pytest
from matplotlib.figure import Figure

import ttwr
from ttwr import plot
from ttwr.plot._stopped import EMPTY_GID, LAST_POSE_GID, NOTE_GID, T_END_GID

FIGURES: list[Callable[[Sequence[ttwr.SimResult]], Figure]] = [
    plot.overview,
    plot.path,
    plot.tracking,
    plot.errors,
    plot.torques,
    plot.estimates,
]


@pytest.fixture(scope="module")
def stopped_run() -> ttwr.SimResult:
    """RAFLDC (sgn) on case 1: stops at t = 11.056 s (heading error at its limit)."""
    r = ttwr.simulate("paper-case1", controller="rafldc")
    assert not r.survived and r.failure and 10.0 < r.metrics["t_end"] < 12.0
    return r


@pytest.fixture(scope="module")
def complete_runs() -> list[ttwr.SimResult]:
    """FLDC and RAFLDC-sat on the ideal plant for 3 s: both reach their end."""
    s = ttwr.Scenario.builtin("paper-ideal").replace(duration_s=3.0)
    runs = ttwr.simulate_many([(s, "fldc"), (s, "rafldc-sat")])
    assert all(r.survived for r in runs)
    return runs


def _notes(fig: Figure) -> list[str]:
    return [t.get_text() for t in fig.texts if t.get_gid() == NOTE_GID]


@pytest.mark.parametrize("make", FIGURES, ids=lambda f: f.__name__)
def test_every_figure_of_a_stopped_run_says_when_and_why(
    make: Callable[[Sequence[ttwr.SimResult]], Figure],
    stopped_run: ttwr.SimResult,
    complete_runs: list[ttwr.SimResult],
) -> None:
    fig = make([*complete_runs, stopped_run])
    (note,) = _notes(fig)
    flat = " ".join(note.split())  # the box is wrapped to the figure's width
    assert flat.startswith(f"rafldc stopped at {stopped_run.failure}")
    assert note.count("stopped") == 1, "the complete runs are not listed"
    t_end = stopped_run.metrics["t_end"]
    time_axes = [a for a in fig.axes if a.get_xlabel() == "t [s]"]
    for ax in time_axes:
        lines = [ln for ln in ax.get_lines() if ln.get_gid() == T_END_GID]
        assert len(lines) == 1, ax.get_title()
        assert np.allclose(lines[0].get_xdata(), t_end)
    assert time_axes or make is plot.path


@pytest.mark.parametrize("make", FIGURES, ids=lambda f: f.__name__)
def test_a_complete_run_has_no_failure_note(
    make: Callable[[Sequence[ttwr.SimResult]], Figure], complete_runs: list[ttwr.SimResult]
) -> None:
    fig = make(complete_runs)
    assert _notes(fig) == []
    for ax in fig.axes:
        assert not [ln for ln in ax.get_lines() if ln.get_gid() in (T_END_GID, LAST_POSE_GID)]
        assert not [t for t in ax.texts if t.get_gid() == EMPTY_GID]


def test_the_path_marks_the_last_pose_of_a_stopped_run(stopped_run: ttwr.SimResult) -> None:
    fig = plot.path([stopped_run])
    (marker,) = [ln for ln in fig.axes[0].get_lines() if ln.get_gid() == LAST_POSE_GID]
    assert np.asarray(marker.get_xdata())[0] == stopped_run.q[-1, 0]
    assert np.asarray(marker.get_ydata())[0] == stopped_run.q[-1, 1]


def test_runs_that_stopped_at_t0_say_so_on_otherwise_empty_axes() -> None:
    runs = ttwr.simulate_many([("paper-case2", c) for c in ("fldc", "rafldc", "rafldc-sat")])
    assert all(len(r) == 0 and r.metrics["t_end"] == 0.0 for r in runs)
    fig = plot.tracking(runs)
    (note,) = _notes(fig)
    assert note.count("stopped before its first sample") == 3
    assert "reached its limit near pi/2" in note
    for ax in fig.axes:
        assert [t for t in ax.texts if t.get_gid() == EMPTY_GID], ax.get_title()
    # no sample, but the scenario's initial pose is known: the cross is there
    path = plot.path(runs)
    crosses = [ln for ln in path.axes[0].get_lines() if ln.get_gid() == LAST_POSE_GID]
    initial = ttwr.Scenario.builtin("paper-case2")["initial"]["q"]
    assert len(crosses) == 3
    for c in crosses:
        assert np.asarray(c.get_xdata())[0] == initial[0]
        assert np.asarray(c.get_ydata())[0] == initial[1]


def test_a_log_of_a_run_stopped_at_t0_is_annotated_from_its_own_metadata(tmp_path: Path) -> None:
    log = tmp_path / "case2.mcap"
    ttwr.simulate("paper-case2", controller="fldc", mcap=log)
    back = ttwr.read_control_log(log)
    assert len(back) == 0
    fig = plot.errors([back])
    (note,) = _notes(fig)
    assert back.failure is not None
    assert "fldc stopped before its first sample" in note and back.failure in " ".join(note.split())
