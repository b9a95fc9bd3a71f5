"""The base of rip_opt's text-valued statuses.

A :class:`TextEnum` member compares equal to its string value (it is a ``str``) and prints as it, in
``str()`` and in f-strings alike: ``str(FilterStatus.OPTIMAL) == f"{FilterStatus.OPTIMAL}" ==
"optimal"``.  (``enum.StrEnum`` does the same but needs Python 3.11.)  Derive a status from it instead
of repeating ``__str__`` in every enum.
"""

from __future__ import annotations

import enum

__all__ = ["TextEnum"]


class TextEnum(str, enum.Enum):
    """A ``str`` enum whose ``str()`` and ``format()`` are its value."""

    def __str__(self) -> str:
        return str(self.value)

    def __format__(self, spec: str) -> str:
        return format(str(self.value), spec)
