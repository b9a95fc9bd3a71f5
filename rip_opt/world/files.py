"""One check for every input file the library reads: it exists, and it is a regular file.

A folder, a FIFO, a socket or a device given where a scenario or world file is expected is refused with what
it is, not with "does not exist" (a FIFO would block the reader forever).
"""

from __future__ import annotations

import stat
from pathlib import Path

from rip_opt.errors import ScenarioError


def regular_file(path: str | Path, what: str = "scenario file") -> Path:
    """``path`` as a :class:`Path` when it names an existing regular file, else :class:`ScenarioError` saying
    whether it does not exist, is a folder, or is another kind of file (FIFO, socket, device)."""
    p = Path(path)
    shown = repr(str(p)) if len(str(p)) <= 200 else repr(str(p)[:197] + "...")
    try:
        mode = p.stat().st_mode
    except FileNotFoundError:
        raise ScenarioError(f"{what} {shown} does not exist") from None
    except (OSError, ValueError) as exc:
        raise ScenarioError(f"{what} {shown} cannot be read: {getattr(exc, 'strerror', None) or exc}") from None
    if stat.S_ISDIR(mode):
        raise ScenarioError(f"{what} {shown} is a folder, not a regular file; give the path of a file in it")
    if not stat.S_ISREG(mode):
        kind = "FIFO" if stat.S_ISFIFO(mode) else "socket" if stat.S_ISSOCK(mode) else "device or special file"
        raise ScenarioError(f"{what} {shown} is not a regular file (it is a {kind}); give a file")
    return p
