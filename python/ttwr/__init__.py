"""ttwr: tractor–trailer wheeled robots, scripted from Python over a Rust core.

The numerics (model, flatness reference, kinematic law, FLDC/RAFLDC, RK4 simulator, MCAP logs)
live in Rust (`ttwr._ttwr`); this package adapts them to numpy, matplotlib and plain Python.

>>> import ttwr
>>> res = ttwr.simulate("paper-ideal", controller="fldc")
>>> res.survived, round(res.metrics["windows"]["40-50"]["rms_ey"] * 1e3, 1)  # doctest: +SKIP
(True, 1.8)
"""

from typing import Any

from ttwr import _ttwr, ntrailer, plot
from ttwr._ttwr import TtwrError
from ttwr.api import simulate, simulate_many
from ttwr.control_log import read_control_log, recover_mcap
from ttwr.control_step import ControlEvaluation, ReferenceState, StepperControl
from ttwr.evaluation import evaluate, reference
from ttwr.names import Controller, ControllerName, Mode, ModeName
from ttwr.params import ControllerSettings, VehicleParams
from ttwr.plan_summary import PlanRunSummary, PlanSummary
from ttwr.planning import plan, plan_names, plan_spec
from ttwr.result import SimResult
from ttwr.scenario import Scenario, builtin_names
from ttwr.spline import Spline
from ttwr.state_estimator import Estimate, StateEstimator
from ttwr.stepper import Stepper
from ttwr.summary import ChainSummary, EstimatorSummary, RunSummary, WindowMetrics
from ttwr.trajectories import Circle, FlatFunction, Lemniscate, Line, PaperPath

# Assigned here rather than imported so that each has a docstring in the API reference
# (scripts/api_docs.py): pdoc reads a variable's docstring from the module that assigns it.
FIELDS: list[str] = _ttwr.FIELDS
"""Field names of the ``/ttwr/control`` log message ``ttwr.ControlLoop``, in field-number order:
the names that ``read_control_log(path, columns=...)`` takes and a log read back has in
``SimResult.extra``."""

__version__: str = _ttwr.__version__
"""The version of ttwr (the package and the Rust core it was built with)."""

__all__ = [
    "FIELDS",
    "ChainSummary",
    "Circle",
    "Estimate",
    "EstimatorSummary",
    "ControlEvaluation",
    "Controller",
    "ControllerName",
    "ControllerSettings",
    "FlatFunction",
    "Lemniscate",
    "Line",
    "Mode",
    "ModeName",
    "PaperPath",
    "PlanRunSummary",
    "PlanSummary",
    "ReferenceState",
    "RunSummary",
    "Scenario",
    "SimResult",
    "Spline",
    "StateEstimator",
    "Stepper",
    "StepperControl",
    "TtwrError",
    "VehicleParams",
    "WindowMetrics",
    "__version__",
    "builtin_names",
    "evaluate",
    "ntrailer",
    "plan",
    "plan_names",
    "plan_spec",
    "plot",
    "read_control_log",
    "recover_mcap",
    "reference",
    "simulate",
    "simulate_many",
]


def __getattr__(name: str) -> Any:
    """``ttwr.sweep`` on first use (PEP 562): it needs pandas, pyarrow and dask (``ttwr[sweep]``),
    which ``import ttwr`` does not."""
    if name == "sweep":
        import importlib

        return importlib.import_module("ttwr.sweep")
    raise AttributeError(f"module 'ttwr' has no attribute {name!r}")
