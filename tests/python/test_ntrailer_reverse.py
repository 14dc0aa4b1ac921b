"""Backing up with two and three trailers from Python (docs/ntrailer.md, "Reversing"): the
reversing built-ins run with the LQ law and meet their goals, and a law that cannot reverse is
refused with a one-line error."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

import ttwr
from ttwr import ntrailer


def test_the_reversing_builtins_are_listed() -> None:
    names = ntrailer.builtin_names()
    for name in (
        "ntrailer-2-reverse-circle",
        "ntrailer-3-reverse-circle",
        "ntrailer-2-reverse-park",
    ):
        assert name in names


def test_two_trailers_back_into_the_bay(tmp_path: Path) -> None:
    log = tmp_path / "park.mcap"
    summary = ntrailer.run("ntrailer-2-reverse-park", "sampled", mcap=log)
    assert summary.survived and summary.controller == "chain-lq"
    assert summary.final_position_error_m <= 0.02
    assert abs(summary.final_heading_error_rad) <= math.radians(2.0)
    assert log.exists() and log.stat().st_size > 0


def test_two_trailers_back_around_the_circle() -> None:
    summary = ntrailer.run("ntrailer-2-reverse-circle", "sampled")
    assert summary.survived and summary.tail_s == 10.0
    assert summary.rms_lateral_tail_m <= 0.010
    assert summary.max_abs_hitch_rad <= 0.7


def test_the_cascade_cannot_reverse_and_unknown_laws_are_refused() -> None:
    with pytest.raises(ttwr.TtwrError, match="chain-lq") as info:
        ntrailer.run("ntrailer-2-reverse-circle", controller="chain-cascade")
    assert "\n" not in str(info.value)
    with pytest.raises(ttwr.TtwrError, match="invalid controller `fldc`"):
        ntrailer.run("ntrailer-2-lemniscate", controller="fldc")
