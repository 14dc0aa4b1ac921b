"""Runs of a tractor with N = 1…5 trailers (the Rust core's ``ntrailer`` module, derivation in
``docs/ntrailer.md``): the built-in scenarios and one run with an optional MCAP log.

These scenarios are not :class:`ttwr.Scenario` objects (which describe the single-trailer
robot of the paper): they have their own names, listed by :func:`builtin_names`. Figures of
their logs are in :mod:`ttwr.plot.ntrailer`.
"""

from __future__ import annotations

import json
from pathlib import Path

from ttwr import _ttwr
from ttwr.summary import ChainSummary

__all__ = ["builtin_names", "run"]


def builtin_names() -> list[str]:
    """Names of the built-in N-trailer scenarios (``ntrailer-<N>-lemniscate`` forward,
    ``ntrailer-2-reverse-circle``, ``ntrailer-3-reverse-circle`` and ``ntrailer-2-reverse-park``
    backing up)."""
    return list(_ttwr.ntrailer_builtin_names())


def run(
    name: str,
    mode: str = "continuous",
    mcap: str | Path | None = None,
    controller: str | None = None,
) -> ChainSummary:
    """Runs the built-in N-trailer scenario ``name`` (``mode``: ``continuous`` or ``sampled``,
    33 ms), writing its MCAP log to ``mcap`` when given; returns the run's summary, typed (the
    fields of ``ttwr-sim``'s ``<log>.summary.json``).

    ``controller`` picks the law: ``chain-cascade`` (forward only) or ``chain-lq`` (both
    directions); by default the scenario's own (the cascade forward, the LQ law reversing)."""
    text = _ttwr.run_ntrailer(name, mode, None if mcap is None else str(mcap), controller)
    return ChainSummary.from_dict(json.loads(text))
