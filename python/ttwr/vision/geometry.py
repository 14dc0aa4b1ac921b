"""Vehicle and label geometry, and the label → state map of the paper's eq. (68).

State ``q = (x, y, θ1, θ0)``: ``(x, y)`` is P1, the trailer axle midpoint; ``θ1`` the trailer and
``θ0`` the tractor heading. The hitch is ``H = P1 + d1·e(θ1)`` and the tractor axle midpoint
``P0 = H + d0·e(θ0)``. Labels (Sec. VII.A): red at P1 on the trailer, white and blue on the
tractor at ``P0 ± ℓ·(sin θ0, −cos θ0)`` (white on the right, blue on the left).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING, overload

import numpy as np
from numpy.typing import NDArray

from ttwr._defaults import vehicle_params

from .errors import ConfigError

if TYPE_CHECKING:
    from ttwr.params import VehicleParams

#: Table I as the Rust core has it (``VehicleParams::paper()``).
_TABLE_I = vehicle_params()

__all__ = ["LABELS", "VehicleGeometry", "label_positions", "pose_from_labels", "wrap_angle"]

#: Label names in the order used throughout the package.
LABELS: tuple[str, str, str] = ("red", "white", "blue")


@overload
def wrap_angle(a: float) -> float: ...


@overload
def wrap_angle(a: NDArray[np.float64]) -> NDArray[np.float64]: ...


def wrap_angle(a: float | NDArray[np.float64]) -> float | NDArray[np.float64]:
    """Wrap an angle (or array of angles) to ``(-π, π]``, the range of the Rust core's
    ``math::wrap_angle`` (so ±π and 3π all give π)."""
    w = (np.asarray(a, dtype=np.float64) + math.pi) % (2.0 * math.pi) - math.pi
    # The modulo gives [-π, π); only its lower end moves, so every other value is unchanged.
    w = np.where(w <= -math.pi, w + 2.0 * math.pi, w)
    return float(w) if w.ndim == 0 else w


@dataclass(frozen=True)
class VehicleGeometry:
    """Geometry of the tractor–trailer and its labels (defaults: paper Table I, d1 = 0.17 m).

    The vehicle's own dimensions carry the field names of ``ttwr.VehicleParams`` (``d1_m``,
    ``d0_m``, ``a0_m``, ``a1_m``, ``r_m`` the wheel radius, ``b_m`` the half track); the rest
    describe the labels and the bodies.

    Label heights are the heights of the body tops the discs are stuck on: labels are not on the
    floor, so the estimator intersects their rays with ``Z = height`` planes rather than the floor
    (ignoring this would bias positions by up to ``height·(offset from nadir)/camera height``).
    Body sizes only matter for rendering.
    """

    d1_m: float = _TABLE_I["d1_m"]
    d0_m: float = _TABLE_I["d0_m"]
    a0_m: float = _TABLE_I["a0_m"]
    a1_m: float = _TABLE_I["a1_m"]
    r_m: float = _TABLE_I["r_m"]
    b_m: float = _TABLE_I["b_m"]
    label_offset_m: float = 0.035
    label_radius_m: float = 0.015
    trailer_label_height_m: float = 0.05
    tractor_label_height_m: float = 0.06
    tractor_length_m: float = 0.15
    tractor_width_m: float = 0.13
    trailer_length_m: float = 0.12
    trailer_width_m: float = 0.11
    wheel_width_m: float = 0.014

    def __post_init__(self) -> None:
        for name, v in self.__dict__.items():
            if not math.isfinite(float(v)):
                raise ConfigError(f"VehicleGeometry.{name} must be finite, got {v!r}")
        for name in ("d1_m", "label_offset_m", "label_radius_m", "r_m"):
            if getattr(self, name) <= 0:
                raise ConfigError(f"VehicleGeometry.{name} must be positive")
        if self.label_radius_m >= self.label_offset_m:
            raise ConfigError("white and blue labels overlap: label_radius_m >= label_offset_m")

    def label_height_m(self, label: str) -> float:
        """Height of the plane a label lies on."""
        return self.trailer_label_height_m if label == "red" else self.tractor_label_height_m

    @classmethod
    def from_params(
        cls, params: VehicleParams | Mapping[str, float], **overrides: float
    ) -> VehicleGeometry:
        """Geometry of a vehicle: its ``ttwr.VehicleParams`` (or a mapping with those field
        names, e.g. a scenario's ``[plant]`` table; masses and inertias are ignored), with
        ``overrides`` by field name."""
        table = params if isinstance(params, Mapping) else params.to_dict()
        kw = {k: float(table[k]) for k in _VEHICLE_FIELDS if table.get(k) is not None}
        kw.update(overrides)
        return cls(**kw)


#: The fields shared with ``ttwr.VehicleParams``.
_VEHICLE_FIELDS = ("d1_m", "d0_m", "a0_m", "a1_m", "r_m", "b_m")


def label_positions(q: np.ndarray, geom: VehicleGeometry) -> dict[str, np.ndarray]:
    """World positions (3,) of the red, white and blue label centres for state ``q`` (eq. (68))."""
    x, y, th1, th0 = (float(v) for v in np.asarray(q, dtype=np.float64).ravel()[:4])
    p1 = np.array([x, y])
    p0 = (
        p1
        + geom.d1_m * np.array([math.cos(th1), math.sin(th1)])
        + geom.d0_m * np.array([math.cos(th0), math.sin(th0)])
    )
    right = np.array([math.sin(th0), -math.cos(th0)])
    white = p0 + geom.label_offset_m * right
    blue = p0 - geom.label_offset_m * right
    return {
        "red": np.array([*p1, geom.trailer_label_height_m]),
        "white": np.array([*white, geom.tractor_label_height_m]),
        "blue": np.array([*blue, geom.tractor_label_height_m]),
    }


def pose_from_labels(
    red_xy: np.ndarray, white_xy: np.ndarray, blue_xy: np.ndarray, d0_m: float = 0.0
) -> np.ndarray:
    """State ``(x, y, θ1, θ0)`` from the label centres on the floor plane — eq. (68).

    ``P0 = (white + blue)/2``, ``(x, y) = red``, ``θ0 = atan2(x_w − x_b, y_b − y_w)`` and
    ``θ1 = atan2(y_P0 − y_red, x_P0 − x_red)``. With an off-axle hitch (``d0 ≠ 0``) the vector
    P1→P0 is ``d1·e(θ1) + d0·e(θ0)``, so the known ``d0·e(θ0)`` term is removed before taking
    its direction; passing ``d0_m=0`` for a vehicle with ``d0 ≠ 0`` biases θ1 by up to
    ``asin(d0/d1)``.
    """
    red = np.asarray(red_xy, dtype=np.float64)[:2]
    white = np.asarray(white_xy, dtype=np.float64)[:2]
    blue = np.asarray(blue_xy, dtype=np.float64)[:2]
    p0 = 0.5 * (white + blue)
    th0 = math.atan2(white[0] - blue[0], blue[1] - white[1])
    v = p0 - red - d0_m * np.array([math.cos(th0), math.sin(th0)])
    th1 = math.atan2(v[1], v[0])
    return np.array([red[0], red[1], th1, th0])
