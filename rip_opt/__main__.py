"""``python -m rip_opt``: the same command line as ``rip-opt``."""

from rip_opt.cli import main

raise SystemExit(main())
