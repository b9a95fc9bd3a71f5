"""Subcommands of ``rip-opt``, one module each (see :mod:`rip_opt.cli`), and the exit codes they return."""

#: Exit code of a run whose work succeeded.
EXIT_OK = 0
#: Exit code of a run whose work failed (mission or plan not successful, task infeasible, internal error).
EXIT_FAILED = 1
#: Exit code of bad input (scenario, parameters, formula, options, output paths).
EXIT_BAD_INPUT = 2
