"""The summary of a run, typed: what ``summary.json`` holds for each run (``ttwr-sim run``,
``ttwr-sim paper``, :func:`ttwr.simulate`; an N-trailer run's in :class:`ChainSummary`), as
frozen dataclasses read field by field.

A field of the wrong type or a missing one is a :class:`ttwr.TtwrError` naming it as the file
writes it (``windows.25-50.rms_ey``), never a position in the JSON text.
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from dataclasses import dataclass, fields
from typing import Any

from ttwr._summary_fields import (
    _as_written,
    _field,
    _fields_of,
    _load,
    _metric,
    _numbers,
    _optional_str,
    _scalars,
    _table,
)
from ttwr._ttwr import TtwrError

__all__ = ["ChainSummary", "EstimatorSummary", "RunSummary", "WindowMetrics"]


@dataclass(frozen=True, slots=True)
class WindowMetrics:
    """The metrics of one time window of a run (``WindowMetrics`` in ``ttwr-sim``): RMS and
    largest tracking errors e = (e_x, e_y, e_θ1, e_θ0) [m, m, rad, rad], the largest commanded
    torque per wheel (right, left) [N·m], the fraction of saturated samples."""

    rms_ex: float
    """RMS of e_x [m]."""
    max_ex: float
    """max |e_x| [m]."""
    rms_ey: float
    """RMS of e_y [m]."""
    max_ey: float
    """max |e_y| [m]."""
    rms_eth1: float
    """RMS of e_θ1 (wrapped) [rad]."""
    max_eth1: float
    """max |e_θ1| [rad]."""
    rms_eth0: float
    """RMS of e_θ0 (wrapped) [rad]."""
    max_eth0: float
    """max |e_θ0| [rad]."""
    max_abs_tau_cmd: tuple[float, float]
    """max |τ_cmd| per wheel (right, left) [N·m]."""
    frac_saturated: float
    """Fraction of the samples with at least one wheel saturated."""
    samples: int
    """Samples in the window."""
    complete: bool
    """Whether the run reached the window's end (False: the metrics cover only its start)."""

    @classmethod
    def from_dict(cls, table: Mapping[str, Any], where: str = "window") -> WindowMetrics:
        """From one window's table of ``summary.json``."""
        table = _fields_of(table, cls, where)
        right, left = _numbers(table, "max_abs_tau_cmd", 2, where)
        metrics = [f.name for f in fields(cls) if f.type == "float"]
        return cls(
            **{name: _metric(table, name, where) for name in metrics},
            max_abs_tau_cmd=(right, left),
            samples=_field(table, "samples", int, where),
            complete=_field(table, "complete", bool, where),
        )

    def to_dict(self) -> dict[str, Any]:
        """As ``summary.json`` writes it."""
        return _as_written(self, max_abs_tau_cmd=list(self.max_abs_tau_cmd))


@dataclass(frozen=True, slots=True)
class EstimatorSummary:
    """The state estimator's errors against the truth, its consistency and its counts, for a
    run through sensors (docs/estimator.md)."""

    samples: int
    """Samples with an estimate."""
    rms_position_error_m: float
    """RMS of the position error |p̂1 − p1| [m]."""
    rms_theta1_error_rad: float
    """RMS of the θ1 error [rad]."""
    rms_theta0_error_rad: float
    """RMS of the θ0 error [rad]."""
    rms_v0_error_mps: float
    """RMS of the v0 error [m/s]."""
    rms_omega0_error_radps: float
    """RMS of the ω0 error [rad/s]."""
    nees_inside_95: float
    """Fraction of the samples from 1 s on whose NEES of (q, ν) lies inside its 95 % bounds."""
    mean_nees: float
    """Mean NEES of (q, ν) from 1 s on (6 for a consistent filter)."""
    nees_undefined: int
    """Samples from 1 s on whose covariance was not positive definite (no NEES)."""
    frames_exposed: int
    """Camera frames exposed."""
    frames_dropped: int
    """Camera frames lost."""
    poses_fused: int
    """Poses fused."""
    poses_gated: int
    """Poses rejected by the gate."""
    poses_too_old: int
    """Poses older than the history."""
    disturbance_steps: int
    """Gated poses fused after all as a disturbance step."""
    reacquisitions: int
    """Poses fused without the gate after a lockout."""

    @classmethod
    def from_dict(cls, table: Mapping[str, Any], where: str = "estimator") -> EstimatorSummary:
        """From the ``estimator`` table of ``summary.json``."""
        table = _fields_of(table, cls, where)
        # The annotations are strings here (``from __future__ import annotations``).
        values: dict[str, Any] = {
            f.name: _field(table, f.name, int, where)
            if f.type == "int"
            else _field(table, f.name, float, where)
            for f in fields(cls)
        }
        return cls(**values)

    def to_dict(self) -> dict[str, Any]:
        """As ``summary.json`` writes it."""
        return {f.name: getattr(self, f.name) for f in fields(self)}


@dataclass(frozen=True, slots=True)
class RunSummary:
    """One run's entry of ``summary.json``: what ran, whether it reached its end, the final γ̂,
    the metrics per window (keyed ``"start-end"`` in seconds; None for a window whose start the
    run did not reach) and, through sensors, the estimator's summary."""

    scenario: str
    """The scenario's name."""
    controller: str
    """The controller's name (``ttwr.ControllerName``)."""
    mode: str
    """``continuous`` or ``sampled``."""
    survived: bool
    """Whether the run reached its end."""
    t_end: float
    """Time of the last sample [s]."""
    failure: str | None
    """Why the run stopped early, or None."""
    gamma_hat: tuple[float, float, float, float]
    """The final adaptive estimates γ̂."""
    windows: Mapping[str, WindowMetrics | None]
    """The metrics of each window, in the file's order."""
    estimator: EstimatorSummary | None = None
    """The state estimator's summary for a run through sensors; None on perfect feedback."""

    @classmethod
    def from_dict(cls, table: Mapping[str, Any], where: str = "") -> RunSummary:
        """From one entry of ``summary.json`` (as ``json.load`` gives it)."""
        table = _fields_of(table, cls, where)
        at = f"{where}." if where else ""
        g = _numbers(table, "gamma_hat", 4, where)
        failure = _optional_str(table, "failure", where)
        if "windows" not in table:
            raise TtwrError(f"summary field `{at}windows` is missing")
        windows = _table(table["windows"], f"{at}windows")
        estimator = table.get("estimator")
        return cls(
            scenario=_field(table, "scenario", str, where),
            controller=_field(table, "controller", str, where),
            mode=_field(table, "mode", str, where),
            survived=_field(table, "survived", bool, where),
            t_end=_field(table, "t_end", float, where),
            failure=failure,
            gamma_hat=(g[0], g[1], g[2], g[3]),
            windows={
                str(k): None if w is None else WindowMetrics.from_dict(w, f"{at}windows.{k}")
                for k, w in windows.items()
            },
            estimator=None
            if estimator is None
            else EstimatorSummary.from_dict(estimator, f"{at}estimator"),
        )

    @classmethod
    def read(cls, path: str | os.PathLike[str]) -> list[RunSummary]:
        """Every run of a ``summary.json`` file of single-trailer runs: ``ttwr-sim paper``'s
        list, or one run's object (``ttwr-sim run``'s ``<log>.summary.json``). An N-trailer
        run's and a plan's summaries have fields of their own and are refused by name. A file
        that is not such JSON is a :class:`ttwr.TtwrError` naming it."""
        data = _load(path)
        try:
            if isinstance(data, list):
                return [cls.from_dict(run, f"[{i}]") for i, run in enumerate(data)]
            return [cls.from_dict(data)]
        except TtwrError as e:
            raise TtwrError(f"{os.fspath(path)}: {e}") from e

    def window(self, key: str = "0-50") -> WindowMetrics | None:
        """The metrics of one window (``"0-50"``, ``"25-50"``, ``"40-50"``); None if the run did
        not reach its start. An unknown key is a :class:`ttwr.TtwrError` listing the known."""
        if key not in self.windows:
            raise TtwrError(f"no window `{key}` in the summary: it has {list(self.windows)}")
        return self.windows[key]

    def to_dict(self) -> dict[str, Any]:
        """As ``summary.json`` writes it (``json.dumps`` of it reads back to an equal summary)."""
        out: dict[str, Any] = {
            "scenario": self.scenario,
            "controller": self.controller,
            "mode": self.mode,
            "survived": self.survived,
            "t_end": self.t_end,
            "failure": self.failure,
            "gamma_hat": list(self.gamma_hat),
            "windows": {k: None if w is None else w.to_dict() for k, w in self.windows.items()},
        }
        if self.estimator is not None:
            out["estimator"] = self.estimator.to_dict()
        return out

    def to_pandas(self) -> Any:
        """A pandas DataFrame with one row per window reached (indexed by its key), one column
        per metric; the torque's two wheels are ``max_abs_tau_cmd_r`` and ``_l``."""
        import importlib

        pd: Any = importlib.import_module("pandas")  # optional: the ``test`` extra has it

        rows = {}
        for key, w in self.windows.items():
            if w is None:
                continue
            row = w.to_dict()
            right, left = row.pop("max_abs_tau_cmd")
            rows[key] = {**row, "max_abs_tau_cmd_r": right, "max_abs_tau_cmd_l": left}
        return pd.DataFrame.from_dict(rows, orient="index").rename_axis("window")


@dataclass(frozen=True, slots=True)
class ChainSummary:
    """An N-trailer run's summary (``ttwr-sim run ntrailer-*``'s ``<log>.summary.json``,
    :func:`ttwr.ntrailer.run`; ``ChainSummary`` in ``ttwr-sim``): what ran, whether it reached
    its end, and the last trailer's tracking (docs/ntrailer.md). A metric the run had no sample
    for is NaN (null in the file)."""

    scenario: str
    """The scenario's name."""
    trailers: int
    """N, the number of trailers."""
    controller: str
    """The law: ``chain-cascade`` or ``chain-lq``."""
    mode: str
    """``continuous`` or ``sampled``."""
    survived: bool
    """Whether the run reached its end."""
    failure: str | None
    """Why the run stopped early (``t = … s: …``, as a single trailer's), or None."""
    t_end: float
    """Time of the last sample [s]."""
    rms_lateral_last_half_m: float
    """RMS lateral error of the last trailer over the run's second half [m]."""
    max_abs_lateral_last_half_m: float
    """Largest |lateral error| of the last trailer over the second half [m]."""
    tail_s: float
    """The tail window [s] (the scenario's ``tail_s``)."""
    rms_lateral_tail_m: float
    """RMS lateral error of the last trailer over the last ``tail_s`` [m]."""
    final_position_error_m: float
    """At the last sample, the last trailer's distance from its reference position [m]."""
    final_heading_error_rad: float
    """At the last sample, the last trailer's heading error [rad]."""
    max_abs_hitch_rad: float
    """Largest |ψ_i| over the run [rad]."""
    max_abs_tau_nm: float
    """Largest |τ| applied [N·m]."""
    steps: int
    """RK4 steps integrated."""

    @classmethod
    def from_dict(cls, table: Mapping[str, Any], where: str = "") -> ChainSummary:
        """From an N-trailer run's summary (as ``json.load`` gives it): every field present and
        of its type, no other (a single trailer's summary is refused by its fields' names)."""
        return cls(**_scalars(cls, _fields_of(table, cls, where), where))

    @classmethod
    def read(cls, path: str | os.PathLike[str]) -> ChainSummary:
        """The summary file of one N-trailer run (``ttwr-sim run ntrailer-* --out X.mcap`` writes
        ``X.summary.json``); a file that is not one is a :class:`ttwr.TtwrError` naming it."""
        data = _load(path)
        try:
            return cls.from_dict(data)
        except TtwrError as e:
            raise TtwrError(f"{os.fspath(path)}: {e}") from e

    def to_dict(self) -> dict[str, Any]:
        """As ``summary.json`` writes it (NaN as None; ``json.dumps`` of it reads back to an
        equal summary)."""
        return _as_written(self)
