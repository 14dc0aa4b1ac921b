"""Sweeps and Monte Carlo runs at scale: a sweep description (:class:`SweepSpec`, TOML or
Python), :func:`sweep` to run it in-process or on a Dask cluster, results as a Parquet dataset
that an interrupted sweep resumes from (docs/sweeps.md).

This module is callable: ``ttwr.sweep(spec, ...)`` is :func:`sweep`. Its names load on first
use, so that ``import ttwr`` and ``python -m ttwr plot`` work without the ``sweep`` extra
(pandas, pyarrow, dask).
"""

from __future__ import annotations

import importlib
import sys
import types
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from ttwr.sweep.axes import Axis as Axis
    from ttwr.sweep.cluster import SWEEP_DASK_CONFIG as SWEEP_DASK_CONFIG
    from ttwr.sweep.cluster import local_cluster as local_cluster
    from ttwr.sweep.distributed import LostBatches as LostBatches
    from ttwr.sweep.folder import is_sweep_folder as is_sweep_folder
    from ttwr.sweep.notice import SweepWarning as SweepWarning
    from ttwr.sweep.runner import plan as plan
    from ttwr.sweep.runner import sweep as sweep
    from ttwr.sweep.sizing import MAX_RUNS as MAX_RUNS
    from ttwr.sweep.sizing import SweepPlan as SweepPlan
    from ttwr.sweep.spec import SweepRun as SweepRun
    from ttwr.sweep.spec import SweepSpec as SweepSpec
    from ttwr.sweep.spec import run_key as run_key
    from ttwr.sweep.store import read_spec as read_spec
    from ttwr.sweep.store import read_table as read_table

_HOMES = {
    "Axis": "ttwr.sweep.axes",
    "SWEEP_DASK_CONFIG": "ttwr.sweep.cluster",
    "local_cluster": "ttwr.sweep.cluster",
    "SweepRun": "ttwr.sweep.spec",
    "SweepSpec": "ttwr.sweep.spec",
    "run_key": "ttwr.sweep.spec",
    "sweep": "ttwr.sweep.runner",
    "plan": "ttwr.sweep.runner",
    "SweepPlan": "ttwr.sweep.sizing",
    "MAX_RUNS": "ttwr.sweep.sizing",
    "SweepWarning": "ttwr.sweep.notice",
    "LostBatches": "ttwr.sweep.distributed",
    "is_sweep_folder": "ttwr.sweep.folder",
    "read_spec": "ttwr.sweep.store",
    "read_table": "ttwr.sweep.store",
}

__all__ = sorted(_HOMES)


def __getattr__(name: str) -> Any:
    """Loads a public name from its module on first use."""
    home = _HOMES.get(name)
    if home is None:
        raise AttributeError(f"module 'ttwr.sweep' has no attribute {name!r}")
    return getattr(importlib.import_module(home), name)


class _CallableModule(types.ModuleType):
    """This module, callable as :func:`sweep` (so that ``ttwr.sweep(spec)`` runs a sweep
    while ``ttwr.sweep.SweepSpec`` stays reachable)."""

    def __call__(self, *args: Any, **kwargs: Any) -> Any:
        from ttwr.sweep.runner import sweep as sweep

        return sweep(*args, **kwargs)


sys.modules[__name__].__class__ = _CallableModule
