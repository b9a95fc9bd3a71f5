"""Exception type of the sweep engine."""

from __future__ import annotations

from rip_opt.errors import RipOptError


class SweepError(RipOptError, ValueError):
    """A sweep cannot run as asked (bad configuration, unknown trial kind, unreadable result file)."""
