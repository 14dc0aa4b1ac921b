"""The paper's figures (Figs. 4–9) from :class:`SimResult` objects or MCAP logs (matplotlib).

Every figure function takes the runs to compare (FLDC against RAFLDC, as the paper does) and
returns the :class:`matplotlib.figure.Figure`; :func:`paper_figures` renders all of them, and
a one-page :func:`overview` per scenario, for a whole ``ttwr-sim paper`` output folder.

Every figure of a run that stopped early says where and why (a line at ``t_end``, a box with
the recorded failure, a cross at the last pose); each controller has its own colour, line
style and marker, drawn so that coincident curves stay visible; the estimates γ̂, ρ̂ go on a
symlog axis where they span decades.
"""

from ttwr.plot.figures import errors, estimates, overview, path, torques, tracking
from ttwr.plot.paper import KINDS, load_runs, paper_figures, save
from ttwr.plot.sweep import sweep_figures, sweep_hist, sweep_map

__all__ = [
    "KINDS",
    "errors",
    "estimates",
    "load_runs",
    "overview",
    "paper_figures",
    "path",
    "save",
    "sweep_figures",
    "sweep_hist",
    "sweep_map",
    "torques",
    "tracking",
]
