"""Subcommands of the rip-opt command line (one module each)."""
