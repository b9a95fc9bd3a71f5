"""The ``rip-opt`` command line: argparse subcommands, one module each under ``rip_opt.commands``.

Each command module exposes ``register(subparsers)``, which adds its parser and sets ``func`` to a
callable ``(args) -> int``.  Command modules import their heavy dependencies lazily so ``rip-opt
--help`` stays fast.
"""

from __future__ import annotations

import argparse
import importlib
import logging
import sys
from collections.abc import Sequence

from rip_opt.errors import RipOptError

COMMAND_MODULES: tuple[str, ...] = (
    "rip_opt.commands.scenario",
    "rip_opt.commands.ltl",
    "rip_opt.commands.plan",
    "rip_opt.commands.run",
    "rip_opt.commands.bench",
)


def build_parser() -> argparse.ArgumentParser:
    """The top-level parser with every available subcommand registered."""
    parser = argparse.ArgumentParser(
        prog="rip-opt",
        description="Reactive informative planning for mobile manipulation under LTL tasks.",
    )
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
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of ``rip-opt``; returns the process exit code."""
    parser = build_parser()
    args = parser.parse_args(argv)
    level = logging.WARNING - 10 * min(args.verbose, 2)
    logging.basicConfig(level=level, format="%(levelname)s %(name)s: %(message)s")
    if not getattr(args, "func", None):
        parser.print_help()
        return 2
    try:
        return int(args.func(args))
    except RipOptError as exc:
        sys.stderr.write(f"rip-opt: error: {exc}\n")
        return 1


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
