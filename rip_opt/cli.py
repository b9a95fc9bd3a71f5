"""The ``rip-opt`` command line: argparse subcommands, one module each under ``rip_opt.commands``.

Each command module exposes ``register(subparsers)``, which adds its parser and sets ``func`` to a
callable ``(args) -> int``.  Command modules import their heavy dependencies lazily so ``rip-opt
--help`` stays fast.

Exit codes: ``0`` done (a mission or plan that succeeded); ``1`` the work failed (a mission or plan
that did not succeed, a task that cannot be done, a solver failure, an internal error); ``2`` bad
input (a scenario, parameter, formula, option or output path to change; argparse's usage errors too).
Errors are one line on stderr, ``rip-opt: error: …``; ``-v`` adds the traceback of internal errors.
No command at all (``rip-opt``, ``python -m rip_opt``) is a usage error too: the usage line and the list of
commands on stderr, exit code ``2``; ``rip-opt --help`` prints the help on stdout and exits ``0``.
"""

from __future__ import annotations

import argparse
import importlib
import logging
import sys
from collections.abc import Sequence

from rip_opt.commands import EXIT_BAD_INPUT, EXIT_FAILED, EXIT_OK
from rip_opt.errors import RipOptError

__all__ = ["EXIT_BAD_INPUT", "EXIT_FAILED", "EXIT_OK", "build_parser", "exit_code", "main"]

COMMAND_MODULES: tuple[str, ...] = (
    "rip_opt.commands.scenario",
    "rip_opt.commands.ltl",
    "rip_opt.commands.plan",
    "rip_opt.commands.run",
    "rip_opt.commands.bench",
)

logger = logging.getLogger(__name__)


def build_parser() -> argparse.ArgumentParser:
    """The top-level parser with every available subcommand registered."""
    from rip_opt import __version__

    parser = argparse.ArgumentParser(
        prog="rip-opt",
        description="Reactive informative planning for mobile manipulation under LTL tasks.",
        epilog="exit codes: 0 done, 1 the mission, plan or task failed, 2 bad input",
    )
    parser.add_argument("--version", action="version", version=f"rip-opt {__version__}")
    parser.add_argument("-v", "--verbose", action="count", default=0, help="more logging (-v, -vv)")
    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND")
    for module_name in COMMAND_MODULES:
        try:
            module = importlib.import_module(module_name)
        except ModuleNotFoundError as exc:
            if exc.name != module_name:
                raise
            continue
        module.register(subparsers)
    parser.set_defaults(commands=tuple(subparsers.choices))
    return parser


def exit_code(exc: BaseException) -> int:
    """The exit code for an error: :data:`EXIT_BAD_INPUT` for our input errors, else :data:`EXIT_FAILED`."""
    return EXIT_BAD_INPUT if isinstance(exc, RipOptError) and isinstance(exc, ValueError) else EXIT_FAILED


def _one_line(exc: BaseException) -> str:
    lines = [line for line in str(exc).splitlines() if line.strip()]
    if len(lines) > 1 and not isinstance(exc, RipOptError):
        return " ".join(" ".join(lines).split())[:500]
    return "\n".join(lines)[:2000] if lines else type(exc).__name__


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of ``rip-opt``; returns the process exit code (module docstring)."""
    parser = build_parser()
    args = parser.parse_args(argv)
    level = logging.WARNING - 10 * min(args.verbose, 2)
    logging.basicConfig(level=level, format="%(levelname)s %(name)s: %(message)s")
    if not getattr(args, "func", None):  # a usage error, as argparse reports them: usage on stderr, exit 2
        parser.print_usage(sys.stderr)
        commands = ", ".join(getattr(args, "commands", ()))
        sys.stderr.write(f"rip-opt: error: give a command ({commands}); rip-opt --help explains each\n")
        return EXIT_BAD_INPUT
    try:
        return int(args.func(args))
    except RipOptError as exc:
        sys.stderr.write(f"rip-opt: error: {_one_line(exc)}\n")
        return exit_code(exc)
    except KeyboardInterrupt:
        sys.stderr.write("rip-opt: interrupted\n")
        return 130
    except Exception as exc:  # no traceback escapes the command line: one line, the traceback with -v
        if args.verbose:
            logger.error("internal error", exc_info=exc)
        hint = "" if args.verbose else " (run with -v for the traceback)"
        sys.stderr.write(f"rip-opt: internal error: {type(exc).__name__}: {_one_line(exc)}{hint}\n")
        return EXIT_FAILED


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
