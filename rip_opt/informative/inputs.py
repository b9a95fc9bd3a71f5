"""The finite input set U of the tree planner (docs/concepts/informative-planning.md#growing-the-tree)."""

from __future__ import annotations

import numpy as np

from rip_opt.params.planner import TreePlannerParams


def input_set(params: TreePlannerParams) -> tuple[np.ndarray, int | None]:
    """The moves ``δ ∈ U`` as an ``(|U|, 2)`` array and the index of "stay" (the zero move) or None.

    Default: ``step · (cos 2πj/n, sin 2πj/n)`` for ``j = 0..n−1``, then ``(0, 0)`` when ``include_stay``;
    ``params.inputs`` replaces the headings by an explicit list.
    """
    if params.inputs is not None:
        moves: np.ndarray = np.array(params.inputs, dtype=float).reshape(-1, 2)
    else:
        angles = 2.0 * np.pi * np.arange(params.n_headings) / params.n_headings
        moves = params.step * np.column_stack([np.cos(angles), np.sin(angles)])
    zero = np.flatnonzero(np.all(moves == 0.0, axis=1))
    if zero.size:
        stay: int | None = int(zero[0])
    elif params.include_stay:
        moves = np.vstack([moves, np.zeros((1, 2))])
        stay = moves.shape[0] - 1
    else:
        stay = None
    moves.setflags(write=False)
    return moves, stay
