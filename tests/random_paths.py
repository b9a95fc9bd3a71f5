"""Random collision-free paths with moves of at most one step, shared by the lower-bound and chord-tube tests.

Not a test module: imported by ``tests/test_*.py`` (pytest puts ``tests/`` on ``sys.path``).
"""

from __future__ import annotations

import math

import numpy as np


def random_free_path(rng: np.random.Generator, start: np.ndarray, free, step: float, moves: int, *,
                     drift: float | None, shortest: float = 0.0, attempts: int = 40) -> np.ndarray:
    """``moves + 1`` waypoints from ``start``, each move of length ``step √u`` with ``u ~ U(shortest, 1)`` and a
    collision-free segment in ``free`` (redrawn up to ``attempts`` times, else the robot stays).

    ``drift`` ``None``: every direction uniform; otherwise a heading that starts uniform and turns by
    ``N(0, drift²)`` at every draw (smoother paths that run along walls).
    """
    path = [np.asarray(start, dtype=float)]
    heading = rng.uniform(0, 2 * math.pi) if drift is not None else 0.0
    for _ in range(moves):
        for _attempt in range(attempts):
            if drift is None:
                heading = rng.uniform(0, 2 * np.pi)
            else:
                heading += rng.normal(scale=drift)
            length = step * math.sqrt(rng.uniform(shortest, 1.0))
            nxt = path[-1] + length * np.array([math.cos(heading), math.sin(heading)])
            if free.segments_free(path[-1][None], nxt[None])[0]:
                path.append(nxt)
                break
        else:
            path.append(path[-1])
    return np.array(path)
