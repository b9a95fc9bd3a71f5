"""Benchmark of the shared models: Riccati-map updates and swept-disk segment checks per second.

Targets (issue 2): ≥ 1e5 Riccati updates per second (1 and 10 objects, vectorised) and ≥ 1e5 segment
checks per second against 20 polygons, on this machine.  Reports the median of repeats.
"""

from __future__ import annotations

import argparse
import sys
import time
from functools import partial
from pathlib import Path

import numpy as np
from shapely.geometry import MultiPoint

sys.path.insert(0, str(Path(__file__).resolve().parent))

from _report import markdown_table, run_header, write_csv, write_markdown

from rip_opt.belief import Belief, Camera, riccati_map, riccati_map_blocks
from rip_opt.world import PolygonObstacle, SightChecker, Workspace


def random_polygons(rng: np.random.Generator, count: int) -> list[PolygonObstacle]:
    out = []
    for k in range(count):
        c = rng.uniform(1, 19, 2)
        angles = np.sort(rng.uniform(0, 2 * np.pi, 6))
        pts = c + np.c_[np.cos(angles), np.sin(angles)] * rng.uniform(0.2, 0.6, (6, 1))
        hull = MultiPoint(pts).convex_hull
        out.append(PolygonObstacle(f"p{k}", tuple((float(x), float(y)) for x, y in hull.exterior.coords[:-1])))
    return out


def median_rate(fn, count: int, repeats: int) -> tuple[float, float]:
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    med = float(np.median(times))
    return count / med, med


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--quick", action="store_true", help="small sizes, seconds")
    parser.add_argument("--out", default=str(Path(__file__).resolve().parent / "results"))
    args = parser.parse_args(argv)
    batch = 2_000 if args.quick else 50_000
    repeats = 3 if args.quick else 7
    rng = np.random.default_rng(0)
    rows = []
    polygons = random_polygons(rng, 20)
    camera = Camera(sensing_range=4.0)
    sight = SightChecker([p.geometry for p in polygons])
    for n_obj in (1, 10):
        belief = Belief.from_priors([f"m{k}" for k in range(n_obj)], rng.uniform(0, 20, (n_obj, 2)),
                                    [0.3 * np.eye(2)] * n_obj)
        waypoints = rng.uniform(0, 20, (batch, 2))
        blocks = np.broadcast_to(belief.blocks(), (batch, n_obj, 2, 2)).copy()
        for label, fn, use_sight in (
            ("riccati_blocks", partial(riccati_map_blocks, waypoints, blocks, belief.mean, camera), False),
            ("riccati_blocks_los20", partial(riccati_map_blocks, waypoints, blocks, belief.mean, camera, sight), True),
            ("riccati_joint", partial(riccati_map, waypoints[: batch // 4], belief.covariance, belief.mean, camera),
             False),
        ):
            count = batch // 4 if label == "riccati_joint" else batch
            rate, med = median_rate(fn, count, repeats)
            rows.append({"benchmark": label, "objects": n_obj, "polygons": 20 if use_sight else 0,
                         "batch": count, "median_s": med, "per_second": rate, "target_per_second": 1e5})
    workspace = Workspace(((0.0, 0.0), (20.0, 0.0), (20.0, 20.0), (0.0, 20.0)), tuple(polygons))
    free = workspace.free_space(0.25)
    a = rng.uniform(0, 20, (batch, 2))
    b = a + rng.normal(0, 0.5, (batch, 2))
    rate, med = median_rate(lambda: free.segments_free(a, b), batch, repeats)
    rows.append({"benchmark": "segments_free", "objects": 0, "polygons": 20, "batch": batch, "median_s": med,
                 "per_second": rate, "target_per_second": 1e5})
    rate, med = median_rate(lambda: free.contains(a), batch, repeats)
    rows.append({"benchmark": "point_free", "objects": 0, "polygons": 20, "batch": batch, "median_s": med,
                 "per_second": rate, "target_per_second": 1e5})
    out = Path(args.out)
    columns = ["benchmark", "objects", "polygons", "batch", "median_s", "per_second", "target_per_second"]
    write_csv(out / "bench_models.csv", rows, columns)
    table = markdown_table(["benchmark", "objects", "polygons", "batch", "median [s]", "per second", "target"],
                           [[r[c] for c in columns] for r in rows])
    write_markdown(out / "bench_models.md", "Shared models: Riccati map and collision checks",
                   {**run_header(("numpy", "shapely")), "mode": "quick" if args.quick else "full"}, [table])
    for row in rows:
        sys.stdout.write(f"{row['benchmark']:22s} objects={row['objects']:2d} {row['per_second']:12.0f}/s\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
