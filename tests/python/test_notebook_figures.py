"""The figures of the notebooks are readable: no text of a panel is drawn over another (tick
labels, axis labels, titles, legends), checked on the figure the notebook itself builds.

The notebook's code cells run in this process (IPython magics left out) up to the cell that
draws the figure, so the test reads the matplotlib objects, not a picture of them.
"""

from __future__ import annotations

import itertools
import json
from pathlib import Path
from typing import Any

import matplotlib
import pytest
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.transforms import Bbox

ROOT = Path(__file__).resolve().parents[2]

OVERLAP_PX2 = 1.0
"""Area two texts may share [px²] before they count as drawn over each other (anti-aliased
edges that touch)."""


def _figure_of(notebook: Path, marker: str) -> Figure:
    """The ``fig`` of ``notebook`` once its cell containing ``marker`` has run."""
    pytest.importorskip("ttwr.vision")
    matplotlib.use("Agg")
    cells = json.loads(notebook.read_text(encoding="utf-8"))["cells"]
    namespace: dict[str, Any] = {}
    for cell in cells:
        if cell["cell_type"] != "code":
            continue
        source = "".join(cell["source"])
        code = "\n".join(line for line in source.splitlines() if not line.startswith("%"))
        exec(compile(code, f"{notebook.name} cell", "exec"), namespace)
        if marker in source:
            fig = namespace["fig"]
            assert isinstance(fig, Figure)
            return fig
    raise AssertionError(f"{notebook.name} has no code cell with {marker!r}")


def _texts(ax: Any, renderer: Any) -> list[tuple[str, Bbox]]:
    """Every text a panel draws, as (what, box in pixels): the tick labels inside its view,
    its axis labels, its title and its legend."""
    out: list[tuple[str, Bbox]] = []
    for name, axis in (("x", ax.xaxis), ("y", ax.yaxis)):
        lo, hi = sorted(axis.get_view_interval())
        for label, loc in zip(axis.get_ticklabels(), axis.get_ticklocs(), strict=True):
            if lo <= loc <= hi and label.get_visible() and label.get_text():
                out.append((f"{name} tick {label.get_text()}", label.get_window_extent(renderer)))
        if axis.label.get_text():
            out.append((f"{name} label", axis.label.get_window_extent(renderer)))
    if ax.get_title():
        out.append(("title", ax.title.get_window_extent(renderer)))
    legend = ax.get_legend()
    if legend is not None:
        out.append(("legend", legend.get_window_extent(renderer)))
    return out


def _overlaps(texts: list[tuple[str, Bbox]]) -> list[str]:
    """The pairs of ``texts`` whose boxes share more than :data:`OVERLAP_PX2`."""
    found = []
    for (a, box_a), (b, box_b) in itertools.combinations(texts, 2):
        inter = Bbox.intersection(box_a, box_b)
        if inter is not None and inter.width * inter.height > OVERLAP_PX2:
            found.append(f"{a} / {b}")
    return found


def test_notebook_03_p1_panel_texts_do_not_overlap() -> None:
    fig = _figure_of(ROOT / "examples" / "03_camera_pipeline.ipynb", "P1 during the clip")
    canvas = FigureCanvasAgg(fig)  # a Figure made directly has no renderer of its own
    canvas.draw()
    renderer = canvas.get_renderer()
    (panel,) = [ax for ax in fig.axes if ax.get_title() == "P1 during the clip"]
    texts = _texts(panel, renderer)
    assert sum(what.startswith("y tick") for what, _ in texts) >= 3, texts
    assert _overlaps(texts) == []
    # The panel is a panel, not a sliver: at least half the figure's height.
    box = panel.get_window_extent(renderer)
    assert box.height > 0.5 * fig.bbox.height
    for ax in fig.axes:
        assert _overlaps(_texts(ax, renderer)) == [], ax.get_title()
