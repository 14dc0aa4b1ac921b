"""Figures of a sweep's table (``ttwr.sweep``): robustness maps over two swept axes and
histograms of a metric per controller, labelled in words with units (:mod:`ttwr.plot.
sweep_labels`), over windows that the runs reach, with the runs that did not survive marked.
pandas is imported only when a figure is drawn (it is in the ``sweep`` extra)."""

from __future__ import annotations

import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.figure import Figure
from matplotlib.ticker import MaxNLocator

from ttwr.plot.sweep_labels import column_quantity

MAX_LEVELS = 12
"""A swept column with more distinct values than this (random draws) is binned into
:data:`BINS` equal-width bins on a map."""

BINS = 8
"""Bins of a map axis with many distinct values."""

FAILED_MARKER = {"marker": "x", "color": "red", "s": 70, "linewidths": 2.0, "zorder": 3}
"""How a map marks a cell that holds a run that did not survive: a red cross over the cell."""


def _require(df: Any, *columns: str) -> None:
    missing = [c for c in columns if c not in df.columns]
    if missing:
        raise KeyError(f"the sweep table has no column {missing} (columns: {list(df.columns)})")


def _levels(column: Any) -> Any:
    """A swept column as map levels: its values, or equal-width bins when there are many."""
    import pandas as pd  # type: ignore[import-untyped,unused-ignore]

    if column.nunique() <= MAX_LEVELS or not np.issubdtype(column.dtype, np.number):
        return column
    return pd.cut(column, BINS)


def _label(v: Any, scale: float = 1.0) -> str:
    """A map level as a tick label, in the shown unit (``scale``); a bin by its centre."""
    if hasattr(v, "mid"):  # a bin
        v = v.mid
    if isinstance(v, (int, float, np.integer, np.floating)) and not isinstance(v, bool):
        return f"{float(v) * scale:.3g}"
    return str(v)


def _failed(df: Any) -> Any:
    """Per row, whether the run did not survive (no ``survived`` column: none is known to)."""
    if "survived" not in df.columns:
        return np.zeros(len(df), dtype=bool)
    return ~df["survived"].eq(True).to_numpy(dtype=bool)  # a missing value is not a survivor


def failure_count(df: Any) -> str:
    """``3 of 50 runs failed`` (or ``all 50 runs survived``): what a figure's title says."""
    failed, n = int(_failed(df).sum()), len(df)
    return f"all {n} runs survived" if failed == 0 else f"{failed} of {n} runs failed"


def sweep_map(
    df: Any,
    x: str,
    y: str,
    value: str = "survived",
    *,
    by: str | None = "controller",
    agg: str = "mean",
    scenario: Mapping[str, Any] | None = None,
) -> Figure:
    """A heatmap of ``value`` over the swept columns ``x`` × ``y``, every other axis
    aggregated by ``agg`` (``mean``: for ``survived`` the survival fraction; ``median``,
    ``max``, ...), one panel per value of ``by`` (e.g. each controller). A column with many
    distinct values (random draws) is binned (cells show the bin's centre). Axes and colour bar
    are in words with units and values in the shown unit (e_y in mm: :func:`column_quantity`;
    ``scenario``: the sweep's base document, for a unit that depends on it). A run that did not
    survive is left out of a metric's cell (its metrics cover only the time before it
    stopped); every cell that holds one has a red cross, and the titles count them."""
    _require(df, x, y, value, *(() if by is None else (by,)))
    qx, qy, qv = (column_quantity(c, scenario) for c in (x, y, value))
    failed = _failed(df)
    shown = df[value].astype(float).to_numpy() * qv.scale
    if value != "survived":
        shown = np.where(failed, np.nan, shown)
    data = df.assign(_x=_levels(df[x]), _y=_levels(df[y]), _v=shown, _f=failed)
    groups = [(None, data)] if by is None else list(data.groupby(by, sort=True))
    fig = Figure(figsize=(4.4 * len(groups) + 1.4, 4.2), layout="constrained")
    axes = fig.subplots(1, len(groups), squeeze=False)[0]
    cells = [part.groupby(["_y", "_x"], observed=True) for _, part in groups]
    tables = [c["_v"].agg(agg).unstack("_x") for c in cells]
    fails = [
        c["_f"].sum().unstack("_x").reindex(index=t.index, columns=t.columns).fillna(0)
        for c, t in zip(cells, tables, strict=True)
    ]
    vmin, vmax = _range(value, tables)
    image = None
    for ax, (name, part), table, fail in zip(axes, groups, tables, fails, strict=True):
        image = ax.imshow(
            table.to_numpy(dtype=float),
            origin="lower",
            aspect="auto",
            vmin=vmin,
            vmax=vmax,
            cmap="viridis",
        )
        rows, cols = np.nonzero(fail.to_numpy(dtype=float) > 0)
        if rows.size:
            ax.scatter(cols, rows, label="cell with a failed run", **FAILED_MARKER)
            ax.legend(loc="upper left", bbox_to_anchor=(0.0, -0.22), fontsize="small")
        ax.set_xticks(
            range(len(table.columns)), [_label(v, qx.scale) for v in table.columns], rotation=45
        )
        ax.set_yticks(range(len(table.index)), [_label(v, qy.scale) for v in table.index])
        ax.set_xlabel(qx.label)
        ax.set_ylabel(qy.label)
        if name is not None:
            ax.set_title(f"{name}: {failure_count(part)}", fontsize="medium")
    what = "survival fraction" if value == "survived" and agg == "mean" else f"{agg} {qv.label}"
    if image is not None:
        fig.colorbar(image, ax=list(axes), label=what)
    note = failure_count(df)
    if value != "survived" and failed.any():
        note += " (× marks their cells; their metrics are left out)"
    fig.suptitle(f"{what} over {qx.words} × {qy.words}\n{note}")
    return fig


def _range(value: str, tables: list[Any]) -> tuple[float, float]:
    """The colour range of a map: 0–1 for survival, else the finite cells' extent."""
    finite = [t.to_numpy(dtype=float) for t in tables]
    values = np.concatenate([f[np.isfinite(f)] for f in finite]) if finite else np.array([])
    if value == "survived" or values.size == 0:
        return 0.0, 1.0
    return float(values.min()), float(values.max())


def sweep_hist(
    df: Any,
    value: str,
    *,
    by: str | None = "controller",
    bins: int = 30,
    scenario: Mapping[str, Any] | None = None,
) -> Figure:
    """Histograms of ``value`` in its shown unit (:func:`column_quantity`) over the runs that
    survived (NaN left out: runs without that metric), one per value of ``by`` on shared bins,
    drawn as outlines so that every group stays visible; the legend counts each group's runs and
    the failed runs left out."""
    _require(df, value, *(() if by is None else (by,)))
    q = column_quantity(value, scenario)
    data = df.assign(_v=df[value].astype(float) * q.scale, _f=_failed(df))
    fig = Figure(figsize=(6.4, 4.0), layout="constrained")
    ax = fig.subplots()
    kept = data.loc[~data["_f"], "_v"].to_numpy()
    finite = kept[np.isfinite(kept)]
    edges = np.histogram_bin_edges(finite if finite.size else np.zeros(1), bins=bins)
    groups = [(q.words, data)] if by is None else list(data.groupby(by, sort=True))
    for name, part in groups:
        v = part.loc[~part["_f"], "_v"].to_numpy()
        v = v[np.isfinite(v)]
        failed = int(part["_f"].sum())
        note = f", {failed} failed left out" if failed else ""
        ax.hist(
            v,
            bins=list(edges),
            histtype="step",
            linewidth=1.6,
            label=f"{name} ({v.size} runs{note})",
        )
    ax.set_xlabel(q.label)
    ax.set_ylabel("runs")
    ax.yaxis.set_major_locator(MaxNLocator(integer=True))  # a count: no 0.25 of a run
    ax.set_title(failure_count(df), fontsize="medium")
    ax.legend()
    return fig


def reached_windows(df: Any, metric: str = "rms_ey") -> list[str]:
    """The windows of the table's ``<window>/<metric>`` columns that some surviving run has a
    value of (a window no run reached, all NaN, gets no figure), in column order."""
    kept = df.loc[~_failed(df)]
    names = []
    for c in df.columns:
        window, sep, m = c.rpartition("/")
        if sep and m == metric and np.isfinite(kept[c].astype(float).to_numpy()).any():
            names.append(window)
    return names


def sweep_figures(
    folder: str | os.PathLike[str], out: str | os.PathLike[str] | None = None, dpi: int = 110
) -> list[Path]:
    """Renders a sweep folder's figures to PNG files in ``out`` (default ``FOLDER/figures``):
    over the spec's first two axes (when it has two) the survival map and the maps of the RMS
    lateral error over the widest and the latest window (``map_rms_ey.png``,
    ``map_rms_ey_latest.png``: the two windows ``ttwr-sim``'s table reports, among those the
    runs reached), and the histogram of the widest window's error per controller."""
    from ttwr.plot.paper import save
    from ttwr.sweep.store import read_spec, read_table
    from ttwr.sweep.windows import reported_windows

    df = read_table(folder)
    if not len(df):
        raise ValueError(f"{folder}: the sweep has no stored runs yet")
    spec = read_spec(folder)
    scenario = _base_document(spec)
    columns = [a.get("name") or a["path"] for a in spec.get("axes", [])]
    picked = reported_windows(reached_windows(df))
    target = Path(out) if out is not None else Path(folder) / "figures"
    target.mkdir(parents=True, exist_ok=True)
    written: list[Path] = []
    if len(columns) >= 2:
        x, y = columns[0], columns[1]
        fig = sweep_map(df, x, y, "survived", scenario=scenario)
        written.append(save(fig, target / "map_survived.png", dpi))
        maps = {} if picked is None else {"map_rms_ey.png": picked[0]}
        if picked is not None and picked[1] != picked[0]:
            maps["map_rms_ey_latest.png"] = picked[1]
        for name, window in maps.items():
            fig = sweep_map(df, x, y, f"{window}/rms_ey", agg="median", scenario=scenario)
            written.append(save(fig, target / name, dpi))
    if picked is not None:
        fig = sweep_hist(df, f"{picked[0]}/rms_ey", scenario=scenario)
        written.append(save(fig, target / "hist_rms_ey.png", dpi))
    return written


def _base_document(spec: Mapping[str, Any]) -> dict[str, Any] | None:
    """The base scenario document of a stored spec record, for the units that depend on it;
    None when it cannot be rebuilt here (the labels then take the defaults' units)."""
    from ttwr import TtwrError
    from ttwr.sweep.spec import SweepSpec

    try:
        return SweepSpec.from_dict({k: spec[k] for k in ("scenario", "set") if k in spec}).base()
    except (TtwrError, TypeError, ValueError, KeyError, OSError):
        return None
