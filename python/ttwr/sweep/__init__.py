"""Sweeps and Monte Carlo runs at scale: a sweep description (:class:`SweepSpec`, TOML or
Python), :func:`sweep` to run it in-process or on a Dask cluster, results as a Parquet dataset
that an interrupted sweep resumes from (docs/sweeps.md)."""

import sys
import types
from typing import Any

from ttwr.sweep.axes import Axis
from ttwr.sweep.runner import sweep
from ttwr.sweep.spec import SweepRun, SweepSpec, run_key
from ttwr.sweep.store import is_sweep_folder, read_spec, read_table

__all__ = [
    "Axis",
    "SweepRun",
    "SweepSpec",
    "is_sweep_folder",
    "read_spec",
    "read_table",
    "run_key",
    "sweep",
]


class _CallableModule(types.ModuleType):
    """This module, callable as :func:`sweep` (so that ``ttwr.sweep(spec)`` runs a sweep
    while ``ttwr.sweep.SweepSpec`` stays reachable)."""

    def __call__(self, *args: Any, **kwargs: Any) -> Any:
        return sweep(*args, **kwargs)


sys.modules[__name__].__class__ = _CallableModule
