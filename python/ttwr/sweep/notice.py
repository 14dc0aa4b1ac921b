"""How a sweep says what it found and did without stopping (a damaged part moved aside,
duplicated rows dropped, a worker lost): a :class:`SweepWarning`, one line each, which the
command line prints as ``warning: ...`` and a script can filter, log or turn into errors
(``warnings.simplefilter("error", SweepWarning)``)."""

from __future__ import annotations

import warnings


class SweepWarning(UserWarning):
    """Something a sweep found and dealt with (the message says what, and what it did)."""


def notice(message: str) -> None:
    """Says ``message`` as a :class:`SweepWarning`."""
    warnings.warn(message, SweepWarning, stacklevel=3)
