"""How each controller's line looks, so that coincident curves all stay visible.

FLDC and RAFLDC-sat often draw the same curve for seconds on end (their torques agree until
γ̂ grows). Every controller therefore has its own colour, line style *and* marker, and the
wider a line, the lower it is drawn: the widest solid line goes first, the thin dashed ones on
top of it, so a curve hidden under another still shows as a coloured edge around it. The
markers of the controllers sit at different samples, so they never cover each other.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any


@dataclass(frozen=True)
class LineStyle:
    """The look of one controller's lines; ``zorder`` grows as ``width_pt`` shrinks."""

    color: str
    dashes: str | tuple[float, tuple[float, ...]]
    width_pt: float
    marker: str
    zorder: float
    marker_offset: float

    def kwargs(self, n_points: int) -> dict[str, Any]:
        """Keyword arguments for :meth:`matplotlib.axes.Axes.plot` of a line of ``n_points``:
        about :data:`MARKERS` markers, each controller's shifted by its ``marker_offset`` (a
        fraction of the spacing) so that coincident lines show every controller's marker."""
        step = max(1, n_points // MARKERS)
        return {
            "color": self.color,
            "ls": self.dashes,
            "lw": self.width_pt,
            "marker": self.marker,
            "markersize": 4.5,
            "markerfacecolor": "none",
            "markevery": (int(step * self.marker_offset), step),
            "zorder": self.zorder,
        }


#: Markers per line.
MARKERS = 12

_STYLES = {
    "fldc": LineStyle("tab:orange", "-", 3.2, "o", 2.0, 0.00),
    "robust": LineStyle("tab:green", "-.", 2.4, "D", 2.1, 0.25),
    "rafldc": LineStyle("tab:red", ":", 1.8, "s", 2.2, 0.5),
    "rafldc-sat": LineStyle("tab:blue", "--", 1.2, "^", 2.3, 0.75),
}
_OTHER = LineStyle("tab:gray", (0.0, (1.0, 1.0, 4.0, 1.0)), 1.0, "x", 2.4, 0.0)

#: The reference: drawn under every controller, translucent so nothing hides behind it.
REFERENCE: dict[str, Any] = {"color": "k", "lw": 2.0, "alpha": 0.35, "zorder": 1.5}

#: The order runs are listed and drawn in (wide lines first).
ORDER = ("fldc", "robust", "rafldc", "rafldc-sat")


def style(controller: str) -> LineStyle:
    """The style of ``controller``'s lines (grey, dash-dot-dotted for one not known here)."""
    return _STYLES.get(controller, _OTHER)


def rank(controller: str) -> int:
    """Where ``controller`` comes in :data:`ORDER` (unknown ones last)."""
    return ORDER.index(controller) if controller in ORDER else len(ORDER)
