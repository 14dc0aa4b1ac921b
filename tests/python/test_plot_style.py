"""Every controller's line can be told apart, and one curve drawn on another stays visible."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from matplotlib.colors import to_rgb
from matplotlib.figure import Figure
from matplotlib.lines import Line2D

import ttwr
from test_plot import rendered_rgb
from ttwr import plot
from ttwr.plot._style import style

CONTROLLERS = ("fldc", "rafldc", "rafldc-sat", "robust")


@pytest.fixture(scope="module")
def runs() -> list[ttwr.SimResult]:
    s = ttwr.Scenario.builtin("paper-case1").replace(duration_s=4.0)
    return ttwr.simulate_many([(s, c) for c in CONTROLLERS])


def _controller_lines(ax) -> dict[str, Line2D]:  # type: ignore[no-untyped-def]
    out = {}
    for ln in ax.get_lines():
        name = str(ln.get_label()).split(" ")[0]
        if name in CONTROLLERS and ln.get_gid() is None:
            out[name] = ln
    return out


def test_each_controller_has_its_own_line_style_marker_and_colour(
    runs: list[ttwr.SimResult],
) -> None:
    for fig in (plot.path(runs), plot.errors(runs), plot.torques(runs), plot.overview(runs)):
        for ax in fig.axes:
            lines = _controller_lines(ax)
            assert set(lines) == set(CONTROLLERS), ax.get_title()
            for prop in ("get_linestyle", "get_marker", "get_color"):
                values = [getattr(ln, prop)() for ln in lines.values()]
                assert len(set(values)) == len(values), (ax.get_title(), prop, values)


def test_wider_lines_are_drawn_first(runs: list[ttwr.SimResult]) -> None:
    for ax in plot.tracking(runs).axes:
        lines = sorted(_controller_lines(ax).values(), key=lambda ln: ln.get_zorder())
        widths = [ln.get_linewidth() for ln in lines]
        assert widths == sorted(widths, reverse=True) and len(set(widths)) == len(widths)


def _pixels_of(fig: Figure, colour: str) -> int:
    img = rendered_rgb(fig, dpi=100).astype(float) / 255.0
    return int((np.abs(img - np.asarray(to_rgb(colour))).max(axis=-1) < 0.08).sum())


def test_fldc_stays_visible_under_an_identical_rafldc_sat_curve(
    runs: list[ttwr.SimResult],
) -> None:
    sat = runs[2]
    # exactly the same curve twice: RAFLDC-sat's data under FLDC's name (so in FLDC's style)
    twin = dataclasses.replace(sat, metrics={**sat.metrics, "controller": "fldc"})
    fldc_colour = style("fldc").color
    alone = _pixels_of(plot.torques([twin], title=""), fldc_colour)
    under = _pixels_of(plot.torques([twin, sat], title=""), fldc_colour)
    assert alone > 500
    # a thin line of the same width on top leaves about a quarter (its dash gaps); a wider line
    # under a thinner one keeps its rims, about 40 % (antialiased edges do not count)
    assert under > 0.3 * alone, (under, alone)
