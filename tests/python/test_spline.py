"""``ttwr.Spline``: sampling, the scenario table, runs, and refusals naming the field."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
import pytest

import ttwr
from ttwr.trajectories import trajectory_from_spec

S_CURVE = ((0.0, 0.0, 0.0), (0.5, 0.0), (1.0, 0.2), (1.4, 0.5))
# Values of the wrong type, as a caller might pass them (typed Any to get past the checker).
NOT_A_NUMBER: Any = "a"
NOT_AN_INDEX: Any = 1.5


def paper_samples(every_s: float = 2.0, duration_s: float = 50.0) -> ttwr.Spline:
    """The paper path's own samples every ``every_s``: position, heading, speed and time."""
    path = ttwr.PaperPath()
    times = np.arange(0.0, duration_s + 1e-9, every_s)
    rows = []
    for t in times:
        ref = ttwr.reference(float(t), trajectory=path)
        rows.append((ref.xr, ref.yr, ref.th1r, ref.u1r))
    return ttwr.Spline(tuple(rows), times_s=tuple(times), max_speed_mps=0.06)


def test_samples_are_derivatives_of_each_other() -> None:
    s = ttwr.Spline(S_CURVE, max_speed_mps=0.08)
    knots = s.knot_times_s()
    assert knots[0] == 0.0 and np.all(np.diff(knots) > 0) and len(knots) == 4
    t = np.linspace(0.5, knots[-1] - 0.5, 40)
    h = 1e-4
    x, y = s.sample(t)
    xp, yp = s.sample(t + h)
    xm, ym = s.sample(t - h)
    for k in range(4):
        scale = 1.0 + np.abs(x[:, k + 1]).max()
        assert np.allclose((xp[:, k] - xm[:, k]) / (2 * h), x[:, k + 1], atol=1e-5 * scale), k
        assert np.allclose((yp[:, k] - ym[:, k]) / (2 * h), y[:, k + 1], atol=1e-5 * scale), k
    # Through every waypoint at its knot time, with the given heading at the first.
    xk, yk = s.sample(knots)
    assert np.allclose(xk[:, 0], [w[0] for w in S_CURVE]) and np.allclose(
        yk[:, 0], [w[1] for w in S_CURVE]
    )
    assert abs(yk[0, 1]) < 1e-12 and xk[0, 1] > 0


def test_the_table_round_trips_through_a_scenario() -> None:
    s = ttwr.Spline(S_CURVE, max_speed_mps=0.08, stops=(), max_curvature_1pm=5.0)
    scenario = ttwr.Scenario(duration_s=19.0, trajectory=s, initial={"q": [0.0, 0.0, 0.0, 0.0]})
    back = ttwr.Scenario.from_toml(scenario.to_toml())
    assert back.to_dict()["trajectory"] == s.spec()
    assert trajectory_from_spec(s.spec()) == s
    assert "spline-paper" in ttwr.builtin_names() and "spline-s-curve" in ttwr.builtin_names()


def test_tracking_the_spline_through_the_paper_samples_matches_the_analytic_path() -> None:
    analytic = ttwr.simulate("paper-ideal", controller="fldc")
    spline = ttwr.simulate("paper-ideal", controller="fldc", trajectory=paper_samples())
    diff = analytic.q[:, :2] - spline.q[:, :2]
    rms = float(np.sqrt(np.mean(np.sum(diff**2, axis=1))))
    ref = float(np.abs(analytic.q_ref[:, :2] - spline.q_ref[:, :2]).max())
    print(f"RMS trailer-position difference {rms:.3e} m, largest reference difference {ref:.3e} m")
    assert rms <= 1e-3
    assert ref <= 1e-3


@pytest.mark.parametrize(
    ("spline", "expected"),
    [
        (lambda: ttwr.Spline(((0.0, 0.0), (1.0,), (2.0, 0.0))), "waypoints[1] has 1 numbers"),
        (lambda: ttwr.Spline(((0.0, NOT_A_NUMBER), (1.0, 0.0))), "waypoints[0] must be numbers"),
        (lambda: ttwr.Spline(S_CURVE, stops=(NOT_AN_INDEX,)), "stops must be waypoint indices"),
        (lambda: ttwr.Spline(S_CURVE, max_curvature_1pm=0.5), "segment"),
        (lambda: ttwr.Spline(((0.0, 0.0), (0.0, 0.0))), "segment 0: waypoints 0 and 1 coincide"),
        (lambda: ttwr.Spline(S_CURVE, times_s=(0.0, 1.0)), "trajectory.times_s"),
        (lambda: ttwr.Spline(S_CURVE, stops=(9,)), "trajectory.stops"),
    ],
)
def test_bad_splines_are_refused_with_one_line_naming_the_field(
    spline: Callable[[], ttwr.Spline], expected: str
) -> None:
    with pytest.raises(ttwr.TtwrError) as e:
        spline().sample(0.0)
    assert expected in str(e.value)
    assert len(str(e.value).splitlines()) == 1
