"""Parameter tables of the planners, the controller and the mission runner.

Each table is a frozen dataclass with the documented defaults (docs/concepts/); :func:`from_table` builds one from
a TOML table and rejects unknown keys and values of the wrong type with a message naming the entry.
The tables live here, apart from the code that uses them, so the scenario loader can validate them
without importing the planners.
"""

from rip_opt.params._table import from_table, table_keys

__all__ = ["from_table", "table_keys"]
