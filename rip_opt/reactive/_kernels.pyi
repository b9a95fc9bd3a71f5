"""Types of the compiled loops (``_kernels.c``; :mod:`rip_opt.reactive.kernels` says when they run)."""

from typing import Any

def ray_hits(u: Any, a_x: Any, a_y: Any, minus_ex: Any, minus_ey: Any, owner: Any, uw: Any, c: Any, max_range: float,
             n_polygons: int, origin_x: float, origin_y: float, out_ranges: Any, out_hit_index: Any,
             out_points: Any) -> None: ...
def polygon_distances(points: Any, a_x: Any, a_y: Any, ab_x: Any, ab_y: Any, b_y: Any, denom: Any, dy: Any,
                      starts: Any, out_sd: Any, out_grad: Any, out_near: Any) -> None: ...
def clip_convex(vertices: Any, s: Any, out: Any) -> int: ...
