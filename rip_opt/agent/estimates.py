"""The other objects as the robot believes them to be: one disk per object at its estimated centre.

Routes, grasp stances, release spots and Fix mode keep the robot off the objects it does not hold through
these disks, ``B(μ_j, ρ_j)`` with ``μ_j`` the belief's mean (docs/concepts/reactive-control.md#fix-mode).
"""

from __future__ import annotations

from collections.abc import Collection, Sequence

import numpy as np

from rip_opt.belief import Belief
from rip_opt.world.shapes import CircleObstacle


def estimated_disks(names: Sequence[str], belief: Belief, radii: np.ndarray,
                    exclude: Collection[int | None] = ()) -> list[CircleObstacle]:
    """``B(μ_j, ρ_j)`` named ``"estimate of <name>"`` for every object ``j`` not in ``exclude``, in index order."""
    return [CircleObstacle(f"estimate of {names[j]}", tuple(belief.mean[j]), float(radii[j]))
            for j in range(len(names)) if j not in exclude]
