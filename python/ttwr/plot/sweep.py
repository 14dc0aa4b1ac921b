"""Figures of a sweep's table (``ttwr.sweep``): robustness maps over two swept axes and
histograms of a metric per controller. pandas is imported only when a figure is drawn (it is
in the ``sweep`` extra)."""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.figure import Figure

MAX_LEVELS = 12
"""A swept column with more distinct values than this (random draws) is binned into
:data:`BINS` equal-width bins on a map."""

BINS = 8
"""Bins of a map axis with many distinct values."""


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


def _label(v: Any) -> str:
    if isinstance(v, (float, np.floating)):
        return f"{v:.3g}"
    if hasattr(v, "mid"):  # a bin
        return f"{v.mid:.3g}"
    return str(v)


def sweep_map(
    df: Any,
    x: str,
    y: str,
    value: str = "survived",
    *,
    by: str | None = "controller",
    agg: str = "mean",
) -> Figure:
    """A heatmap of ``value`` over the swept columns ``x`` × ``y``, every other axis
    aggregated by ``agg`` (``mean``: for ``survived`` the survival fraction; ``median``,
    ``max``, ...), one panel per value of ``by`` (e.g. each controller). A column with many
    distinct values (random draws) is binned (cells show the bin's centre)."""
    _require(df, x, y, value, *(() if by is None else (by,)))
    groups = [(None, df)] if by is None else list(df.groupby(by, sort=True))
    fig = Figure(figsize=(4.2 * len(groups) + 1.2, 3.8), layout="constrained")
    axes = fig.subplots(1, len(groups), squeeze=False)[0]
    data = df.assign(_x=_levels(df[x]), _y=_levels(df[y]), _v=df[value].astype(float))
    tables = []
    for name, _ in groups:
        part = data if by is None else data[data[by] == name]
        tables.append(part.groupby(["_y", "_x"], observed=True)["_v"].agg(agg).unstack("_x"))
    finite = [t.to_numpy(dtype=float) for t in tables]
    values = np.concatenate([f[np.isfinite(f)] for f in finite]) if finite else np.array([])
    vmin, vmax = (
        (0.0, 1.0)
        if value == "survived" or values.size == 0
        else (float(values.min()), float(values.max()))
    )
    image = None
    for ax, (name, _), table in zip(axes, groups, tables, strict=True):
        image = ax.imshow(
            table.to_numpy(dtype=float),
            origin="lower",
            aspect="auto",
            vmin=vmin,
            vmax=vmax,
            cmap="viridis",
        )
        ax.set_xticks(range(len(table.columns)), [_label(v) for v in table.columns], rotation=45)
        ax.set_yticks(range(len(table.index)), [_label(v) for v in table.index])
        ax.set_xlabel(x)
        ax.set_ylabel(y)
        if name is not None:
            ax.set_title(str(name))
    what = "survival fraction" if value == "survived" and agg == "mean" else f"{agg} of {value}"
    if image is not None:
        fig.colorbar(image, ax=list(axes), label=what)
    fig.suptitle(f"{what} over {x} × {y}")
    return fig


def sweep_hist(df: Any, value: str, *, by: str | None = "controller", bins: int = 30) -> Figure:
    """Histograms of ``value`` (NaN left out: runs without that metric), one per value of
    ``by`` on shared bins, drawn as outlines so that every group stays visible."""
    _require(df, value, *(() if by is None else (by,)))
    fig = Figure(figsize=(6.4, 4.0), layout="constrained")
    ax = fig.subplots()
    all_values = df[value].astype(float).to_numpy()
    finite = all_values[np.isfinite(all_values)]
    edges = np.histogram_bin_edges(finite if finite.size else np.zeros(1), bins=bins)
    groups = [(value, df)] if by is None else list(df.groupby(by, sort=True))
    for name, part in groups:
        v = part[value].astype(float).to_numpy()
        v = v[np.isfinite(v)]
        ax.hist(
            v, bins=list(edges), histtype="step", linewidth=1.6, label=f"{name} ({v.size} runs)"
        )
    ax.set_xlabel(value)
    ax.set_ylabel("runs")
    ax.legend()
    return fig


def sweep_figures(
    folder: str | os.PathLike[str], out: str | os.PathLike[str] | None = None, dpi: int = 110
) -> list[Path]:
    """Renders a sweep folder's figures to PNG files in ``out`` (default ``FOLDER/figures``):
    the survival map and the map of the first window's RMS lateral error over the spec's first
    two axes (when it has two), and the histogram of that error per controller."""
    from ttwr.plot.paper import save
    from ttwr.sweep.store import read_spec, read_table

    df = read_table(folder)
    if not len(df):
        raise ValueError(f"{folder}: the sweep has no stored runs yet")
    spec = read_spec(folder)
    columns = [a.get("name") or a["path"] for a in spec.get("axes", [])]
    rms = next((c for c in df.columns if c.endswith("/rms_ey")), None)
    target = Path(out) if out is not None else Path(folder) / "figures"
    target.mkdir(parents=True, exist_ok=True)
    written: list[Path] = []
    if len(columns) >= 2:
        x, y = columns[0], columns[1]
        written.append(save(sweep_map(df, x, y, "survived"), target / "map_survived.png", dpi))
        if rms is not None:
            fig = sweep_map(df, x, y, rms, agg="median")
            written.append(save(fig, target / "map_rms_ey.png", dpi))
    if rms is not None:
        written.append(save(sweep_hist(df, rms), target / "hist_rms_ey.png", dpi))
    return written
