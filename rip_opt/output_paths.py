"""Output paths of the commands: file names from scenario names, checked folders and formats.

Nothing a command writes leaves the folder it was given: a name taken from a scenario (which a TOML
file chooses freely) is reduced to ``[A-Za-z0-9._-]`` without leading dots and at most
:data:`MAX_STEM` characters.  Problems are :class:`~rip_opt.errors.OutputError` (exit code 2).
"""

from __future__ import annotations

import re
from collections.abc import Iterable, Iterator
from contextlib import contextmanager
from pathlib import Path

from rip_opt.errors import OutputError

#: Longest file name stem derived from a scenario name.
MAX_STEM = 80

_UNSAFE = re.compile(r"[^A-Za-z0-9._-]+")


def safe_stem(name: str, fallback: str = "scenario") -> str:
    """A file name stem made of ``name``: unsafe characters become ``_``, no leading dot, ≤ MAX_STEM chars.

    Parameters
    ----------
    name : str
        Any text (a scenario's name).
    fallback : str
        The stem when nothing usable is left.

    Returns
    -------
    str
        A stem that names a file inside the current folder (never ``..``, no separators).
    """
    stem = _UNSAFE.sub("_", str(name)).lstrip(".")[:MAX_STEM].rstrip(".")
    return stem or fallback


def output_folder(folder: str | Path) -> Path:
    """Create ``folder`` (with its parents) if needed; :class:`OutputError` when that is impossible."""
    path = Path(folder)
    try:
        path.mkdir(parents=True, exist_ok=True)
    except (OSError, ValueError) as exc:
        raise OutputError(f"cannot create the output folder {str(path)!r}: {_reason(exc)}") from None
    if not path.is_dir():
        raise OutputError(f"the output folder {str(path)!r} is not a folder")
    return path


def inside(folder: Path, filename: str) -> Path:
    """``folder / filename``, checked to lie directly inside ``folder``."""
    target = folder / filename
    if target.resolve().parent != folder.resolve():
        raise OutputError(f"refusing to write {str(target)!r} outside the output folder {str(folder)!r}")
    return target


def figure_formats() -> tuple[str, ...]:
    """File extensions matplotlib can write (``png``, ``pdf``, ``svg``, …)."""
    from matplotlib.backend_bases import FigureCanvasBase

    return tuple(sorted(FigureCanvasBase.get_supported_filetypes()))


def check_file(path: str | Path, formats: Iterable[str] | None = None, what: str = "output file") -> Path:
    """Check that ``path`` can be written before any work is done.

    Parameters
    ----------
    path : str or Path
        The file to write.
    formats : iterable of str, optional
        Allowed extensions without the dot (default: any).
    what : str
        What the file is, for the message.

    Returns
    -------
    Path
        ``path`` as a :class:`~pathlib.Path`.

    Raises
    ------
    OutputError
        When the folder does not exist, the path is a folder, or the extension is not allowed.
    """
    target = Path(path)
    allowed = tuple(formats) if formats is not None else None
    if allowed is not None:
        suffix = target.suffix.lower().lstrip(".")
        if suffix not in allowed:
            shown = f"'.{suffix}'" if suffix else "no extension"
            raise OutputError(f"{what} {str(target)!r} has {shown}; use one of: "
                              + ", ".join("." + a for a in allowed))
    try:
        parent = target.parent
        if not parent.is_dir():
            raise OutputError(f"the folder of the {what} {str(target)!r} does not exist; create {str(parent)!r} first")
        if target.is_dir():
            raise OutputError(f"the {what} {str(target)!r} is a folder; give a file name")
    except OSError as exc:
        raise OutputError(f"cannot write the {what} {str(target)!r}: {_reason(exc)}") from None
    return target


def write_text(path: str | Path, text: str, what: str = "output file") -> Path:
    """Write ``text`` to ``path`` (UTF-8); :class:`OutputError` when that fails."""
    target = check_file(path, what=what)
    try:
        target.write_text(text, encoding="utf-8")
    except OSError as exc:
        raise OutputError(f"cannot write the {what} {str(target)!r}: {_reason(exc)}") from None
    return target


@contextmanager
def writing(path: str | Path, what: str = "output file") -> Iterator[None]:
    """Turn an :class:`OSError` raised while writing ``path`` into an :class:`OutputError`."""
    try:
        yield
    except OSError as exc:
        raise OutputError(f"cannot write the {what} {str(path)!r}: {_reason(exc)}") from None


def _reason(exc: BaseException) -> str:
    return getattr(exc, "strerror", None) or str(exc) or type(exc).__name__
