"""The three replanning checks made on reaching waypoint w(k) (docs/concepts/reactive-control.md#replanning-conditions,
paper §VI-B).

(i)   ``det Σ_i,online(k) > det Σ_i,offline(k) + ε_Σ``  — "uncertainty": the robot expected to see
      more of the object (typically an unknown obstacle blocked the view);
(ii)  ``‖μ_i,online(k) − μ_i,offline(k)‖ > ε_μ``         — "mean_shift";
(iii) ``w(k+1)`` lies inside a sensed obstacle dilated by the robot radius — "invalid_waypoint".

The checks run in that order and the first that holds is reported.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from shapely.geometry import Point
from shapely.geometry.base import BaseGeometry

from rip_opt.errors import BeliefError, GeometryError
from rip_opt.params.controller import ControllerParams

CONDITIONS = ("uncertainty", "mean_shift", "invalid_waypoint")


@dataclass(frozen=True)
class ReplanDecision:
    """``condition`` is None (keep going) or the name of the check that fired; ``detail`` holds the
    compared quantities."""

    condition: str | None
    detail: dict[str, Any] = field(default_factory=dict)

    @property
    def replan(self) -> bool:
        return self.condition is not None


def _geometry(obj: object) -> BaseGeometry:
    geom = obj if isinstance(obj, BaseGeometry) else getattr(obj, "geometry", None)
    if not isinstance(geom, BaseGeometry):
        raise GeometryError(f"sensed obstacle must be a shapely geometry or have .geometry, got {obj!r}")
    return geom


def check_replanning(
    k: int,
    online_belief: Any,
    offline_mean_i: object,
    offline_det_i: float,
    next_waypoint: object | None,
    sensed_obstacles: Sequence[object],
    robot_radius: float,
    params: ControllerParams | None = None,
    *,
    obj: str | int = 0,
) -> ReplanDecision:
    """Checks (i)–(iii) at waypoint ``k`` for object ``obj`` of ``online_belief`` (a Belief with
    ``marginal_det``, ``marginal_mean`` or ``mean``/``index``); ``next_waypoint`` is ``w(k+1)`` or
    None at the last waypoint.

    (i)  ``det Σ_i,online(k) > det Σ_i,offline(k) + ε_Σ``  → ``"uncertainty"``;
    (ii) ``‖μ_i,online(k) − μ_i,offline(k)‖ > ε_μ``        → ``"mean_shift"``;
    (iii) ``w(k+1)`` lies in a sensed obstacle dilated by the robot radius → ``"invalid_waypoint"``.
    """
    prm = params or ControllerParams()
    if not (isinstance(k, (int, np.integer)) and k >= 0):
        raise BeliefError(f"waypoint index k must be a non-negative integer, got {k!r}")
    idx = online_belief.index(obj) if hasattr(online_belief, "index") else int(obj)
    det_on = float(online_belief.marginal_det(idx))
    if hasattr(online_belief, "marginal_mean"):
        mu_on = np.asarray(online_belief.marginal_mean(idx), dtype=float)
    else:
        mu_on = np.asarray(online_belief.mean, dtype=float)[idx]
    mu_off = np.asarray(offline_mean_i, dtype=float).reshape(-1)
    if mu_off.shape != (2,) or not np.all(np.isfinite(mu_off)):
        raise BeliefError(f"offline mean must be a finite 2-vector, got {offline_mean_i!r}")
    det_off = float(offline_det_i)
    if not (math.isfinite(det_off) and det_off >= 0 and math.isfinite(det_on)):
        raise BeliefError(f"determinants must be finite and non-negative, got offline {offline_det_i!r}")
    shift = float(np.linalg.norm(mu_on - mu_off))
    detail: dict[str, Any] = {
        "k": int(k), "det_online": det_on, "det_offline": det_off, "eps_sigma": prm.eps_sigma,
        "mean_shift": shift, "eps_mu": prm.eps_mu,
    }
    if det_on > det_off + prm.eps_sigma:
        return ReplanDecision("uncertainty", detail)
    if shift > prm.eps_mu:
        return ReplanDecision("mean_shift", detail)
    if next_waypoint is not None:
        w = np.asarray(next_waypoint, dtype=float).reshape(-1)
        if w.shape != (2,) or not np.all(np.isfinite(w)):
            raise GeometryError(f"next waypoint must be a finite 2-vector, got {next_waypoint!r}")
        p = Point(w)
        for j, o in enumerate(sensed_obstacles):
            g = _geometry(o)
            if g.distance(p) < robot_radius or g.contains(p):
                detail.update(obstacle=j, obstacle_name=getattr(o, "name", None), waypoint=w.tolist())
                return ReplanDecision("invalid_waypoint", detail)
    return ReplanDecision(None, detail)
