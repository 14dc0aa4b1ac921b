"""A y axis that shows adaptive estimates spanning decades (γ̂, ρ̂) without flattening them.

A linear axis fitted to a final spike of γ̂ (10⁵ after 25 s of values near 1) draws the whole
run as a line on zero. When the data span more than :data:`DECADES_RATIO` between their
largest magnitude and a *typical small* one, the axis becomes symlog, linear below that small
magnitude (γ̂ starts at exactly 0, which a log axis cannot show).

The small magnitude is the 5th percentile of the non-zero magnitudes, not their minimum: the
first samples of an estimate that starts at 0 are tiny (10⁻⁶) on every adaptive run, and would
otherwise turn every estimate axis logarithmic, however flat it is afterwards.
"""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np
from matplotlib.axes import Axes

#: Largest over typical-small magnitude beyond which an axis becomes symlog.
DECADES_RATIO = 100.0
_SMALL_PERCENTILE = 5.0


def symlog_threshold(series: Iterable[np.ndarray]) -> float | None:
    """The linear threshold for a symlog axis when ``series`` span decades, else None (a
    linear axis fits). Non-finite values are ignored."""
    parts = [np.abs(np.asarray(s, dtype=float)).ravel() for s in series]
    mags = np.concatenate(parts) if parts else np.zeros(0)
    mags = mags[np.isfinite(mags) & (mags > 0.0)]
    if mags.size == 0:
        return None
    small = float(np.percentile(mags, _SMALL_PERCENTILE))
    if float(mags.max()) <= DECADES_RATIO * small:
        return None
    # a power of ten, so that 0 and the decade ticks above it are evenly spaced
    return float(10.0 ** np.floor(np.log10(small)))


def fit_y_scale(ax: Axes, series: Iterable[np.ndarray]) -> str:
    """Sets ``ax``'s y scale for ``series`` (symlog where they span decades) and returns it."""
    threshold = symlog_threshold(series)
    if threshold is None:
        ax.set_yscale("linear")
        return "linear"
    ax.set_yscale("symlog", linthresh=threshold, linscale=1.0)
    return "symlog"
