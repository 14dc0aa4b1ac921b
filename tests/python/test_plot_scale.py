"""γ̂ and ρ̂ go on a symlog axis where they span decades, on a linear one where they do not."""

from __future__ import annotations

from pathlib import Path

import numpy as np

import ttwr
from ttwr import plot
from ttwr.plot._scale import symlog_threshold


def test_the_threshold_is_set_by_a_typical_small_value_not_the_first_tiny_ones() -> None:
    ramp = np.concatenate(([0.0, 1e-7, 1e-5], np.linspace(0.5, 1.5, 1000)))
    assert symlog_threshold([ramp]) is None, "a flat estimate starting at 0 stays linear"
    spike = np.append(ramp, 2.6e5)
    assert symlog_threshold([spike]) == 0.1, "a power of ten at or below the 5th percentile"
    assert symlog_threshold([np.zeros(10)]) is None
    assert symlog_threshold([]) is None
    # decades across runs count, non-finite values do not
    assert symlog_threshold([np.linspace(1, 2, 100), np.linspace(1e3, 1e4, 100)]) == 1.0
    assert symlog_threshold([np.array([1.0, 2.0, np.inf, np.nan, -3.0])]) is None


def _scales(fig) -> dict[str, str]:  # type: ignore[no-untyped-def]
    return {ax.get_ylabel(): ax.get_yscale() for ax in fig.axes if ax.get_ylabel()}


def test_a_final_spike_of_gamma_hat_gets_a_symlog_axis() -> None:
    # case 1, RAFLDC-sat: γ̂2, γ̂3 near 1 for 25 s, then 10^5..10^6 in the last steps
    spiking = ttwr.simulate("paper-case1", controller="rafldc-sat")
    assert spiking.gamma_hat[-1, 3] > 1e4 * np.median(spiking.gamma_hat[:, 3])
    scales = _scales(plot.estimates([spiking]))
    assert scales["γ̂2 [-]"] == scales["γ̂3 [-]"] == "symlog"
    assert scales["γ̂0 [-]"] == "linear"


def test_flat_estimates_keep_a_linear_axis() -> None:
    flat = ttwr.simulate("paper-ideal", controller="rafldc-sat")
    scales = _scales(plot.estimates([flat]))
    assert set(scales.values()) == {"linear"}, scales
    assert "ρ̂ [-]" not in scales, "simulate() results carry no ρ̂"


def test_rho_hat_from_a_log_is_drawn_and_scaled(tmp_path: Path) -> None:
    log = tmp_path / "case1.mcap"
    ttwr.simulate("paper-case1", controller="rafldc-sat", mcap=log)
    run = ttwr.read_control_log(log)
    fig = plot.estimates([run])
    (rho_ax,) = [ax for ax in fig.axes if ax.get_ylabel() == "ρ̂ [-]"]
    (line,) = [ln for ln in rho_ax.get_lines() if ln.get_gid() is None]
    assert np.array_equal(line.get_ydata(), run.extra["rho"])
    assert rho_ax.get_yscale() == "symlog", "ρ̂ goes from about 10^2 to 10^12"


def test_estimates_leave_out_the_controllers_that_adapt_no_bound() -> None:
    s = ttwr.Scenario.builtin("paper-case1").replace(duration_s=1.0)
    runs = ttwr.simulate_many([(s, c) for c in ("fldc", "robust", "rafldc-sat")])
    assert not runs[1].gamma_hat.any(), "robust keeps γ̂ at zero"
    fig = plot.estimates(runs)
    for ax in fig.axes:
        if ax.get_ylabel():
            assert [str(ln.get_label()) for ln in ax.get_lines()] == ["rafldc-sat"]
    nothing = plot.estimates(runs[:2])
    assert "no adaptive run to draw" in nothing.axes[0].texts[0].get_text()
