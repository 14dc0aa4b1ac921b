"""What a sweep figure calls each column of the sweep's table, in which unit, and the factor
from the stored value to the shown one.

The units come from where the project states them: a scenario field's unit is the SI suffix of
its name (``m0_kg``, ``sample_period_s``, ``i0_kgm2``: docs/sweeps.md, the scenario format), a
metric's is documented on ``WindowMetrics`` in ``crates/ttwr-sim/src/record/summary.rs`` (metres,
radians, N·m, a fraction), and a metric is shown as ``ttwr-sim``'s summary table shows it
(``crates/ttwr-sim/src/run/table.rs``: e_y in mm, e_θ in °, saturation in %). The words are the
symbols of the Rust docs (``e_y``, ``e_θ0``, ``τ_cmd``, Table I's m0 … a1). A column this module
does not know is labelled by itself, dots read as spaces, without a unit.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from ttwr.sweep.windows import window_label


@dataclass(frozen=True)
class Quantity:
    """A column as a figure shows it: ``words``, ``unit`` ("" for none) and ``scale``: shown
    value = stored value × scale (0.0123 m of e_y is shown as 12.3 mm)."""

    words: str
    unit: str = ""
    scale: float = 1.0

    @property
    def label(self) -> str:
        """``words [unit]``, or the words alone without a unit."""
        return f"{self.words} [{self.unit}]" if self.unit else self.words


SUFFIX_UNITS: tuple[tuple[str, str], ...] = (
    ("_kgm2", "kg·m²"),
    ("_radps", "rad/s"),
    ("_per_s", "1/s"),
    ("_mps", "m/s"),
    ("_nm", "N·m"),
    ("_rad", "rad"),
    ("_kg", "kg"),
    ("_s", "s"),
    ("_m", "m"),
)
"""The SI suffixes of the scenario's field names and their units, longest first (``_kgm2``
before ``_m``, ``_per_s`` before ``_s``)."""

FIELD_WORDS: dict[str, str] = {
    "m0_kg": "tractor mass m0",
    "m1_kg": "trailer mass m1",
    "i0_kgm2": "tractor inertia I0",
    "i1_kgm2": "trailer inertia I1",
    "d1_m": "trailer length d1",
    "d0_m": "hitch offset d0",
    "r_m": "wheel radius r",
    "b_m": "half track b",
    "a0_m": "tractor offset a0",
    "a1_m": "trailer offset a1",
}
"""Table I's parameters (``VehicleParams`` in ``crates/ttwr-core/src/params.rs``) in words."""

GROUP_WORDS: dict[str, str] = {"plant": "plant", "controller.params": "model"}
"""The tables that hold Table I's parameters: the simulated plant, the controller's nominal
model."""

PATH_QUANTITIES: dict[str, Quantity] = {
    "duration_s": Quantity("run duration", "s"),
    "tau_max_nm": Quantity("torque limit |τ|max", "N·m"),
    "disturbance.amplitude": Quantity("disturbance amplitude A", "N·m"),
    "disturbance.onset_s": Quantity("disturbance onset", "s"),
    "disturbance.rates_radps": Quantity("disturbance rates (ω_a, ω_b)", "rad/s"),
    "controller.sample_period_s": Quantity("control sample period", "ms", 1e3),
    "controller.k_kinematic": Quantity("kinematic gains k"),
    "controller.k_dynamic": Quantity("dynamic gains k_d"),
    "controller.beta": Quantity("adaptation gains β"),
    "controller.phi": Quantity("boundary layer φ"),
    "controller.gamma_hat0": Quantity("initial bound γ̂(0)"),
    "sensors.camera.seed": Quantity("camera noise seed"),
    "sensors.camera.latency_s": Quantity("camera latency", "ms", 1e3),
}
"""Swept paths whose words (or unit: ``disturbance.amplitude`` has no suffix; it is N·m at the
default torque level) a suffix does not give."""

ACCELERATION_UNIT = "m/s², rad/s²"
"""The unit of ``disturbance.amplitude`` at ``level = "acceleration"`` (scenario.rs)."""

_DEG = 180.0 / math.pi

METRIC_QUANTITIES: dict[str, Quantity] = {
    "rms_ex": Quantity("RMS e_x", "mm", 1e3),
    "max_ex": Quantity("max |e_x|", "mm", 1e3),
    "rms_ey": Quantity("RMS e_y", "mm", 1e3),
    "max_ey": Quantity("max |e_y|", "mm", 1e3),
    "rms_eth1": Quantity("RMS e_θ1", "°", _DEG),
    "max_eth1": Quantity("max |e_θ1|", "°", _DEG),
    "rms_eth0": Quantity("RMS e_θ0", "°", _DEG),
    "max_eth0": Quantity("max |e_θ0|", "°", _DEG),
    "max_abs_tau_cmd_r": Quantity("max |τ_cmd| right", "N·m"),
    "max_abs_tau_cmd_l": Quantity("max |τ_cmd| left", "N·m"),
    "frac_saturated": Quantity("saturated", "%", 100.0),
    "samples": Quantity("samples"),
    "complete": Quantity("window complete"),
}
"""The window metrics of ``summary.json`` (``ttwr.sweep.batch.WINDOW_METRICS``) as the
``ttwr-sim`` table shows them."""

RESULT_QUANTITIES: dict[str, Quantity] = {
    "survived": Quantity("survived"),
    "t_end": Quantity("t_end", "s"),
    **{f"gamma_hat_{i}": Quantity(f"γ̂{i} at t_end") for i in range(4)},
}
"""The per-run columns of a sweep's table that are not swept and not in a window."""


def column_quantity(column: str, scenario: Mapping[str, Any] | None = None) -> Quantity:
    """How a figure shows the sweep table's ``column``: a window metric (``0-50/rms_ey`` →
    ``RMS e_y, 0–50 s [mm]`` ×1000), a result column, or a swept path (``plant.m0_kg`` →
    ``plant tractor mass m0 [kg]``). ``scenario``: the sweep's base document, where a unit
    depends on it (the disturbance's level). Never fails: an unknown column is itself."""
    window, sep, metric = column.rpartition("/")
    if sep and metric in METRIC_QUANTITIES:
        q = METRIC_QUANTITIES[metric]
        return Quantity(f"{q.words}, {window_label(window)}", q.unit, q.scale)
    if column in RESULT_QUANTITIES:
        return RESULT_QUANTITIES[column]
    return path_quantity(column, scenario)


def path_quantity(path: str, scenario: Mapping[str, Any] | None = None) -> Quantity:
    """A scenario field's dotted path in words with its unit: from :data:`PATH_QUANTITIES`, or
    Table I's words under their table, or the path with dots as spaces and the unit of its SI
    suffix (``sensors.camera.latency_s``: ``sensors camera latency [s]``)."""
    known = PATH_QUANTITIES.get(path)
    if known is not None:
        if path == "disturbance.amplitude" and _level(scenario) == "acceleration":
            return Quantity(known.words, ACCELERATION_UNIT, known.scale)
        return known
    group, _, field = path.rpartition(".")
    if group in GROUP_WORDS and field in FIELD_WORDS:
        return Quantity(f"{GROUP_WORDS[group]} {FIELD_WORDS[field]}", _suffix(field)[1])
    words, unit = _suffix(path)
    return Quantity(words.replace(".", " ").replace("_", " ").strip() or path, unit)


def _suffix(name: str) -> tuple[str, str]:
    """``name`` without its SI suffix, and that suffix's unit ("" when it has none)."""
    for suffix, unit in SUFFIX_UNITS:
        if name.endswith(suffix) and len(name) > len(suffix):
            return name[: -len(suffix)], unit
    return name, ""


def _level(scenario: Mapping[str, Any] | None) -> str:
    """The disturbance's level in ``scenario`` (``torque`` when not given)."""
    disturbance = (scenario or {}).get("disturbance") or {}
    return str(disturbance.get("level", "torque")) if isinstance(disturbance, Mapping) else "torque"
