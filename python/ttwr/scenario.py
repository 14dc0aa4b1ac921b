"""Scenarios: the built-ins of ``ttwr-sim``, TOML files, or objects built in Python.

A :class:`Scenario` is a nested dict in the scenario format of ``ttwr-sim show NAME`` (every
field documented there); Rust fills in the defaults and validates it.
"""

from __future__ import annotations

import copy
import json
import math
import os
from typing import Any

from ttwr import _ttwr
from ttwr.params import ControllerSettings, VehicleParams
from ttwr.trajectories import Trajectory


def builtin_names() -> list[str]:
    """Names of the built-in scenarios (the paper's case studies)."""
    return list(_ttwr.builtin_names())


def _nonfinite(value: Any, path: str) -> str | None:
    """The dotted path of the first NaN or infinity in ``value``, if any."""
    if isinstance(value, float) and not math.isfinite(value):
        return path
    if isinstance(value, dict):
        for k, v in value.items():
            found = _nonfinite(v, f"{path}.{k}" if path else str(k))
            if found is not None:
                return found
    if isinstance(value, (list, tuple)):
        for i, v in enumerate(value):
            found = _nonfinite(v, f"{path}[{i}]")
            if found is not None:
                return found
    return None


def _typed(value: Any, kind: type, name: str) -> Any:
    """``value`` if it is a ``kind``, else a TypeError naming the argument."""
    if not isinstance(value, kind):
        raise TypeError(f"{name} must be a ttwr.{kind.__name__}, not {type(value).__name__}")
    return value


def _dumps(data: dict[str, Any]) -> str:
    """The scenario as JSON for the core; a NaN or infinity (which JSON cannot hold) is an
    error naming its field."""
    bad = _nonfinite(data, "")
    if bad is not None:
        raise _ttwr.TtwrError(f"invalid scenario field `{bad}`: must be finite")
    try:
        return json.dumps(data, allow_nan=False)
    except TypeError as e:
        raise TypeError(f"a scenario field has a value JSON cannot hold: {e}") from e


class Scenario:
    """A validated simulation scenario.

    Build one from a built-in (:meth:`builtin`), a TOML file or text (:meth:`from_toml`), or
    keywords: ``Scenario(name="mine", duration_s=20, trajectory=ttwr.Circle(), plant=
    ttwr.VehicleParams(d0_m=0.04), gains=ttwr.ControllerSettings(phi=0.1), tau_max_nm=1.0)``.
    Any other field of the scenario format may be given as a keyword with its TOML value.
    """

    def __init__(
        self,
        *,
        trajectory: Trajectory | dict[str, Any] | None = None,
        plant: VehicleParams | dict[str, Any] | None = None,
        gains: ControllerSettings | None = None,
        controller_params: VehicleParams | None = None,
        **fields: Any,
    ):
        data: dict[str, Any] = dict(fields)
        if isinstance(trajectory, dict):
            data["trajectory"] = trajectory
        elif trajectory is not None:
            if not hasattr(trajectory, "spec"):
                raise _ttwr.TtwrError(
                    "a scenario takes a built-in trajectory "
                    "(PaperPath, Circle, Line, Lemniscate, Spline); "
                    "pass a FlatFunction to ttwr.simulate(..., trajectory=...) instead"
                )
            data["trajectory"] = trajectory.spec()
        if isinstance(plant, dict):
            data["plant"] = plant
        elif plant is not None:
            data["plant"] = _typed(plant, VehicleParams, "plant").to_dict()
        if gains is not None or controller_params is not None:
            g = _typed(gains or ControllerSettings(), ControllerSettings, "gains")
            cp = (
                None
                if controller_params is None
                else _typed(controller_params, VehicleParams, "controller_params")
            )
            data["controller"] = g.controller_dict(cp)
        self._data: dict[str, Any] = json.loads(_ttwr.normalize_scenario(_dumps(data)))

    @classmethod
    def from_dict(cls, table: dict[str, Any]) -> Scenario:
        """From a nested dict in the scenario format (as :meth:`to_dict` gives it); a field
        that does not fit is a :class:`ttwr.TtwrError` naming its path (``plant.m0_kg``)."""
        return cls._from_json(_dumps(dict(table)))

    @classmethod
    def _from_json(cls, text: str) -> Scenario:
        s = cls.__new__(cls)
        s._data = json.loads(_ttwr.normalize_scenario(text))
        return s

    @classmethod
    def builtin(cls, name: str) -> Scenario:
        """A built-in scenario by name (see :func:`builtin_names`)."""
        return cls._from_json(_ttwr.builtin_scenario(name))

    @classmethod
    def from_toml(cls, text_or_path: str | os.PathLike[str]) -> Scenario:
        """A scenario from TOML text or a ``.toml`` file path."""
        text = str(text_or_path)
        looks_like_path = "\n" not in text and text.endswith(".toml")
        if isinstance(text_or_path, os.PathLike) or looks_like_path:
            if not os.path.exists(text):
                raise _ttwr.TtwrError(f"scenario file not found: {text}")
            with open(text, encoding="utf-8") as f:
                text = f.read()
        return cls._from_json(_ttwr.scenario_from_toml(text))

    @classmethod
    def resolve(cls, scenario: str | os.PathLike[str] | Scenario) -> Scenario:
        """A built-in name, a TOML path or a Scenario, as a Scenario."""
        if isinstance(scenario, Scenario):
            return scenario
        if not isinstance(scenario, (str, os.PathLike)):
            raise TypeError(
                "a scenario is a built-in name, a TOML path or a ttwr.Scenario, "
                f"not {type(scenario).__name__}"
            )
        if isinstance(scenario, str) and scenario in builtin_names():
            return cls.builtin(scenario)
        if isinstance(scenario, os.PathLike) or os.path.isfile(scenario):
            with open(scenario, encoding="utf-8") as f:
                return cls._from_json(_ttwr.scenario_from_toml(f.read()))
        if scenario.endswith(".toml"):
            raise _ttwr.TtwrError(f"scenario file not found: {scenario}")
        chains = list(_ttwr.ntrailer_builtin_names())
        if scenario in chains:
            raise _ttwr.TtwrError(
                f"`{scenario}` is an N-trailer scenario: run it with ttwr.ntrailer.run"
            )
        raise _ttwr.TtwrError(
            f"unknown scenario `{scenario}` (built-ins: {', '.join(builtin_names())}; "
            f"N-trailer built-ins, for ttwr.ntrailer.run: {', '.join(chains)})"
        )

    def replace(self, **changes: Any) -> Scenario:
        """A copy with top-level fields replaced (nested tables are replaced whole)."""
        data = copy.deepcopy(self._data)
        data.update(changes)
        return Scenario._from_json(_dumps(data))

    def to_dict(self) -> dict[str, Any]:
        """A deep copy of the scenario as a nested dict."""
        return copy.deepcopy(self._data)

    def to_json(self) -> str:
        """The scenario as JSON (what crosses into Rust)."""
        return json.dumps(self._data)

    def to_toml(self) -> str:
        """The scenario as TOML, every field written out."""
        return str(_ttwr.scenario_to_toml(self.to_json()))

    @property
    def name(self) -> str:
        """The scenario's name."""
        return str(self._data["name"])

    def __getitem__(self, key: str) -> Any:
        return copy.deepcopy(self._data[key])

    def __repr__(self) -> str:
        return f"Scenario({self.name!r}, duration_s={self._data['duration_s']})"

    def __eq__(self, other: object) -> bool:
        return isinstance(other, Scenario) and self._data == other._data


ScenarioLike = str | os.PathLike[str] | Scenario
"""A scenario as the API takes it: a built-in name, a TOML path or a :class:`Scenario`."""
