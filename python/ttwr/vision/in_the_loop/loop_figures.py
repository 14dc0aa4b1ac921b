"""The figure of vision-in-the-loop comparisons: trajectories, position and heading errors."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any, Protocol

import numpy as np

from ..errors import ConfigError
from ..geometry import wrap_angle
from .config import LoopConfig
from .loop_metrics import tracking_reference
from .plant import ReferenceFn
from .trace import LoopTrace


class ComparisonLike(Protocol):
    """What the figure reads of a comparison (:class:`~.compare.LoopComparison` is one): the
    two runs, the settings, the reference and the table rows (for the labels)."""

    @property
    def perfect(self) -> LoopTrace: ...
    @property
    def vision(self) -> LoopTrace: ...
    @property
    def config(self) -> LoopConfig: ...
    @property
    def reference_fn(self) -> ReferenceFn: ...
    @property
    def rows(self) -> list[dict[str, Any]]: ...


__all__ = ["ComparisonLike", "comparison_figure"]


def comparison_figure(
    comparisons: Sequence[ComparisonLike],
    path: str,
    labels: Sequence[str] | None = None,
    title: str | None = None,
) -> bool:
    """Trajectories, position and heading errors of one perfect-feedback run (the first
    comparison's) and every comparison's vision run, saved to ``path`` (PNG).

    Returns False if matplotlib is missing.
    """
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        return False
    if not comparisons:
        raise ConfigError("no comparison to draw")
    base = comparisons[0]
    labels = list(labels) if labels is not None else [c.rows[1]["feedback"] for c in comparisons]
    runs = [("perfect state", base.perfect, base)] + [
        (lab, c.vision, c) for lab, c in zip(labels, comparisons, strict=True)
    ]
    fig, ax = plt.subplots(1, 3, figsize=(16, 5))
    pa = base.perfect.arrays()
    t_end = max(pa["t_s"][-1] if len(pa["t_s"]) else 0.0, base.config.duration_s)
    tt = np.linspace(0.0, t_end, max(200, int(t_end / 0.02)))
    ref = np.array([base.reference_fn(float(t)) for t in tt])
    if np.isfinite(ref).any():
        ax[0].plot(ref[:, 0], ref[:, 1], "k--", lw=1, label="reference")
    for k, (lab, tr, c) in enumerate(runs):
        a = tr.arrays()
        style = {"lw": 1.6, "color": "k", "alpha": 0.5} if k == 0 else {"lw": 0.9}
        ax[0].plot(a["q_true"][:, 0], a["q_true"][:, 1], label=lab, **style)
        r = tracking_reference(tr, c.reference_fn)
        n = min(len(r), len(a["q_true"]))
        e = np.linalg.norm(a["q_true"][:n, :2] - r[:n, :2], axis=1) * 1e3
        ax[1].semilogy(a["t_s"][:n], np.maximum(e, 1e-3), label=lab, **style)
        e_th = np.degrees(np.abs(wrap_angle(a["q_true"][:n, 2:] - r[:n, 2:])))
        ax[2].semilogy(a["t_s"][:n], np.maximum(e_th[:, 0], 1e-4), label=f"{lab}: θ1", **style)
        if k == 0:
            ax[2].semilogy(
                a["t_s"][:n],
                np.maximum(e_th[:, 1], 1e-4),
                ":",
                color="k",
                lw=1.2,
                label=f"{lab}: θ0",
            )
    y0 = np.array(pa["q_true"][:1])
    if len(y0):
        ax[0].plot(y0[0, 0], y0[0, 1], "ko", ms=4, label="start")
    ax[0].set_xlabel("x [m]")
    ax[0].set_ylabel("y [m]")
    ax[0].axis("equal")
    ax[0].legend(fontsize=7)
    ax[0].set_title("trailer axle midpoint P1")
    ax[1].set_xlabel("t [s]")
    ax[1].set_ylabel("|P1 − P1,ref| [mm]")
    ax[1].set_title("position tracking error")
    ax[1].legend(fontsize=7)
    ax[2].set_xlabel("t [s]")
    ax[2].set_ylabel("|θ − θref| [°]")
    ax[2].set_title("heading tracking error")
    ax[2].legend(fontsize=7)
    for a_ in ax[1:]:
        a_.grid(True, which="both", alpha=0.3)
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    from ttwr.plot import save  # through a temporary name, renamed into place

    save(fig, path, dpi=110)
    plt.close(fig)
    return True
