"""The figure of a parking plan (``ttwr-sim plan`` / ``ttwr.plan``): the obstacles, every body's
planned footprint along the path (forward segments green, reverse ones orange) and the paths
the driven chain's axles took, from the plan's and the run's MCAP logs."""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure
from matplotlib.patches import Polygon
from mcap.reader import make_reader

from ttwr.plot.ntrailer import read_chain_log

__all__ = ["PlanLog", "plan_figure", "read_plan_log"]

#: The topic of the plan's data in ``plan.mcap``.
PLAN_TOPIC = "/ttwr/plan"


@dataclass(frozen=True)
class PlanLog:
    """A plan read back from ``plan.mcap``."""

    #: N.
    trailers: int
    #: Each obstacle's vertices [m], shape (k, 2).
    obstacles: tuple[np.ndarray, ...]
    #: Each body's (front, rear, half width) [m], tractor first.
    footprints: np.ndarray
    #: Each sample's body poses (x, y, θ), shape (n, N + 1, 3), tractor first.
    bodies: np.ndarray
    #: Whether each sample is on a reverse segment, shape (n,).
    reverse: np.ndarray
    #: The bay: the last trailer's (x, y, θ).
    goal: tuple[float, float, float]
    #: The smallest footprint–obstacle distance of the plan [m].
    min_clearance_m: float


def read_plan_log(path: str | Path) -> PlanLog:
    """Reads ``plan.mcap``; raises :class:`ValueError` naming the file when it holds no plan."""
    path = Path(path)
    data = None
    try:
        with path.open("rb") as f:
            for _, _, message in make_reader(f).iter_messages(topics=[PLAN_TOPIC]):
                data = json.loads(message.data)
    except (OSError, ValueError, KeyError) as e:
        raise ValueError(f"{path}: not a readable plan log: {e}") from e
    except Exception as e:  # the mcap reader raises its own types on damaged input
        raise ValueError(f"{path}: not a readable MCAP file: {e}") from e
    if data is None:
        raise ValueError(f"{path}: no {PLAN_TOPIC} message (not a plan log)")
    samples = data["samples"]
    return PlanLog(
        trailers=int(data["trailers"]),
        obstacles=tuple(np.asarray(o, dtype=float) for o in data["obstacles"]),
        footprints=np.asarray(data["footprints"], dtype=float),
        bodies=np.asarray([s["bodies"] for s in samples], dtype=float),
        reverse=np.asarray([bool(s["reverse"]) for s in samples]),
        goal=(float(data["goal"][0]), float(data["goal"][1]), float(data["goal"][2])),
        min_clearance_m=float(data["min_clearance_m"]),
    )


def _rectangle(pose: np.ndarray, footprint: np.ndarray) -> np.ndarray:
    x, y, th = pose
    front, rear, half = footprint
    c, s = np.cos(th), np.sin(th)
    local = np.array([[front, half], [-rear, half], [-rear, -half], [front, -half], [front, half]])
    return np.column_stack(
        (x + c * local[:, 0] - s * local[:, 1], y + s * local[:, 0] + c * local[:, 1])
    )


def plan_figure(out: str | Path, every: int = 5) -> Figure:
    """The plan in ``out/plan.mcap`` with the driven chain of ``out/run.mcap`` (when present):
    obstacles, the planned footprints every ``every`` samples (2 cm each) and the axle paths."""
    out = Path(out)
    p = read_plan_log(out / "plan.mcap")
    fig = Figure(figsize=(7.0, 6.0))
    ax = fig.add_subplot(1, 1, 1)
    for o in p.obstacles:
        ax.add_patch(Polygon(o, closed=True, facecolor="0.6", edgecolor="0.3", zorder=1))
    for i in range(0, len(p.bodies), max(1, every)):
        color = "tab:orange" if p.reverse[i] else "tab:green"
        for b in range(p.trailers + 1):
            r = _rectangle(p.bodies[i, b], p.footprints[b])
            ax.plot(r[:, 0], r[:, 1], color=color, lw=0.5, alpha=0.5, zorder=2)
    ax.plot(
        p.bodies[:, -1, 0], p.bodies[:, -1, 1], color="tab:blue", lw=1.2, label="plan (last axle)"
    )
    run = out / "run.mcap"
    if run.exists():
        log = read_chain_log(run)
        for name in log.frames:
            if name != "reference":
                xy = log.xy_m[name]
                ax.plot(xy[:, 0], xy[:, 1], lw=0.8, ls="--", label=f"driven {name}")
    gx, gy, gth = p.goal
    ax.annotate(
        "",
        (gx + 0.08 * np.cos(gth), gy + 0.08 * np.sin(gth)),
        (gx, gy),
        arrowprops={"arrowstyle": "->", "color": "k"},
    )
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_title(
        f"{out.name}: N = {p.trailers}, clearance {p.min_clearance_m * 100:.1f} cm "
        "(green forward, orange reverse)"
    )
    ax.legend(fontsize=7, loc="best")
    fig.tight_layout()
    return fig
