"""What a sweep trial is and what it returns: :class:`TrialConfig`, :class:`Measured`, :class:`TrialResult`.

These value types are the bottom of the sweep package: the studies (:mod:`rip_opt.sweep.studies`)
and the engine (:mod:`rip_opt.sweep.engine`) import them, they import neither.
"""

from __future__ import annotations

import dataclasses
import enum
import json
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

from rip_opt.sweep.errors import SweepError
from rip_opt.sweep.results_file import RowKey

Scalar = bool | int | float | str
TIMING_PREFIX = "wall_"
"""Prefix of the timing columns (excluded from determinism comparisons)."""


class TrialStatus(str, enum.Enum):
    """Whether a trial ran to the end (``ok``) or raised (``failed``, the text in ``error``)."""

    OK = "ok"
    FAILED = "failed"


STATUS_OK = TrialStatus.OK.value
STATUS_FAILED = TrialStatus.FAILED.value


@dataclass(frozen=True)
class TrialConfig:
    """What to run: trial ``kind``, a ``config_id`` naming this setting, parameters as sorted JSON."""

    kind: str
    config_id: str
    params_json: str = "{}"

    @classmethod
    def of(cls, kind: str, config_id: str, **params: Any) -> TrialConfig:
        """A config from keyword parameters (they must be JSON values: numbers, strings, lists, dicts)."""
        try:
            text = json.dumps(params, sort_keys=True, allow_nan=False)
        except (TypeError, ValueError) as exc:
            raise SweepError(f"parameters of {kind}/{config_id} must be finite JSON values: {exc}") from exc
        return cls(kind=str(kind), config_id=str(config_id), params_json=text)

    @property
    def params(self) -> dict[str, Any]:
        """The parameters as a fresh dict."""
        value = json.loads(self.params_json)
        if not isinstance(value, dict):
            raise SweepError(f"params_json of {self.kind}/{self.config_id} must encode an object")
        return value


@dataclass(frozen=True)
class Measured:
    """What a trial function returns: deterministic ``values`` and wall-clock ``timings`` (s)."""

    values: Mapping[str, Scalar]
    timings: Mapping[str, float] = dataclasses.field(default_factory=dict)


@dataclass(frozen=True)
class TrialResult:
    """One trial's outcome (only primitive fields, so it pickles across processes)."""

    kind: str
    config_id: str
    seed: int
    status: TrialStatus
    error: str
    values: tuple[tuple[str, Scalar], ...]
    timings: tuple[tuple[str, float], ...]

    @property
    def key(self) -> RowKey:
        return self.kind, self.config_id, self.seed

    @property
    def ok(self) -> bool:
        return self.status is TrialStatus.OK

    def row(self) -> dict[str, Scalar]:
        """The CSV row: key, status, error, values, then ``wall_*`` timings."""
        row: dict[str, Scalar] = {"kind": self.kind, "config_id": self.config_id, "seed": self.seed,
                                  "status": TrialStatus(self.status).value, "error": self.error}
        row.update(self.values)
        row.update({TIMING_PREFIX + name: value for name, value in self.timings})
        return row


TrialFunction = Callable[[Mapping[str, Any], int], Measured]
"""A trial kind: ``function(params, seed) -> Measured``, a module-level function (so it pickles)."""

__all__ = ["STATUS_FAILED", "STATUS_OK", "TIMING_PREFIX", "Measured", "Scalar", "TrialConfig", "TrialFunction",
           "TrialResult", "TrialStatus"]
