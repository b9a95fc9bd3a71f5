"""Greedy shortcutting of a polyline in free space (the refinement's second start, the simulator's routes).

From each kept vertex ``w(i)`` the next kept vertex is the farthest later ``w(j)`` in reach, else
``w(i+1)``.  ``w(i) → w(j)`` is in reach when the disk swept along the segment stays in the free
space (:meth:`~rip_opt.world.workspace.FreeSpace.segments_free`) and, with a ``clearance``, the
segment also keeps more than that distance from the free space's boundary (so a convex cell can be
grown around it).  The first and last vertices are kept; the result is never longer than the input
(each jump replaces a sub-path by its chord, triangle inequality).
"""

from __future__ import annotations

import numpy as np
import shapely

from rip_opt.world.geometry import segments
from rip_opt.world.workspace import FreeSpace


def shortcut_path(path: np.ndarray, free_space: FreeSpace, clearance: float | None = None) -> np.ndarray:
    """The greedy shortcut of ``path`` (n, 2) in ``free_space`` (module docstring); ``clearance`` in metres."""
    w = np.asarray(path, dtype=float)
    boundary = None
    if clearance is not None:
        boundary = free_space.region.boundary
        shapely.prepare(boundary)
    kept = [0]
    i, last = 0, w.shape[0] - 1
    while i < last:
        later = np.arange(last, i, -1)
        ends = w[later]
        starts = np.repeat(w[i:i + 1], later.size, axis=0)
        ok = free_space.segments_free(starts, ends)
        if boundary is not None:
            ok &= shapely.distance(boundary, segments(starts, ends)) > clearance
        i = int(later[np.flatnonzero(ok)[0]]) if ok.any() else i + 1
        kept.append(i)
    return w[kept]


__all__ = ["shortcut_path"]
