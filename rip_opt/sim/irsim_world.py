"""IR-SIM as a world nobody here wrote, behind :class:`~rip_opt.sim.world.World` (extra ``irsim``).

The scenario becomes an IR-SIM environment (docs/concepts/agent-and-worlds.md#ir-sim): the workspace's
outline as a closed wall, every known and unknown obstacle as an IR-SIM polygon or circle (ellipses as
the polygons of their outline), every movable object as an IR-SIM circle, and the robot as IR-SIM's
differential-drive circle with the scenario's radius, its limits as ``vel_max``/``vel_min``, no
acceleration limit, and a 2-D lidar of ``n_rays`` beams out to the sensing range.  IR-SIM integrates the
motion (its own forward-Euler differential drive) and casts the beams; the recognised obstacles are the
IR-SIM objects the beams hit, with IR-SIM's geometry; the camera readings come from the camera model over
IR-SIM's true object states, with sight blocked by IR-SIM's geometry; a carried object follows the gripper
in IR-SIM (placed at the contact point of the pose IR-SIM will reach, before the step) and its collisions
count.  Collisions are IR-SIM's own flags (``collision_obj`` of the robot and of the carried object); the
world also recomputes every clearance exactly with shapely from the poses IR-SIM reports
(:class:`~rip_opt.sim.trace.TraceRecorder`), a second opinion that counts too.

IR-SIM 2.x traps handled here: ``import irsim`` switches matplotlib's backend and prints to stdout (the
import is silenced and the backend restored); the default collision mode ``stop`` freezes the robot
(``unobstructed`` keeps it moving and still flags); a lidar sweep of exactly 2π repeats one beam (the
sweep is ``2π (N − 1)/N``); commands are clipped to ``vel_max`` (set from the robot spec, so nothing the
agent sends is clipped); object states set after a step are seen only at the next one (the carried object
is placed before it); its renderer writes under the script's folder (the environment is headless and
renders nothing).  Its lidar computes which object each beam hit and keeps only the ranges: the per-beam
object ids are recovered by wrapping its ray caster (:func:`_install_hit_ids`, a recording wrapper that
changes no result), else by matching each beam's end point to the nearest object outline.

A gripper or camera request does not advance IR-SIM: the observation that answers it carries the last
period's scan.  Differences from the built-in world that a user meets: Euler integration against exact
arcs (0.5 mm per period at v = 0.5 m/s, ω = 0.8 rad/s, 2 cm after 100 periods), circles as 64-gons (ranges
and contacts off by up to 0.12 % of a radius), the outline seen by the lidar (the built-in sensor does not
see the boundary), and the lidar's beam angles (symmetric about the heading instead of starting at it).
"""

from __future__ import annotations

import contextlib
import io
import logging
import math
import os
import shutil
import tempfile
from collections.abc import Sequence
from typing import Any

import numpy as np
import shapely
from shapely.geometry.base import BaseGeometry

from rip_opt.agent.messages import (
    CameraReading,
    Command,
    Grasp,
    GripperResult,
    Observation,
    ObstacleKind,
    RecognisedObstacle,
    Release,
    Scan,
)
from rip_opt.belief import Camera
from rip_opt.errors import RipOptError
from rip_opt.params.mission import MissionParams
from rip_opt.reactive.gripping import held_object_center
from rip_opt.sim.result import Collision
from rip_opt.sim.trace import TraceRecorder
from rip_opt.sim.world import GripperEvent, WorldAudit, gripper_rule
from rip_opt.world.geometry import SightChecker
from rip_opt.world.scenario import Scenario
from rip_opt.world.shapes import CircleObstacle, Obstacle, PolygonObstacle

logger = logging.getLogger(__name__)


class IrSimUnavailable(RipOptError):
    """IR-SIM is not installed (``pip install 'rip_opt[irsim]'``) or its interface is not the one expected."""


def _import_irsim() -> Any:
    """``import irsim`` without its side effects on matplotlib's backend and stdout."""
    import matplotlib

    backend = matplotlib.get_backend()
    try:
        with contextlib.redirect_stdout(io.StringIO()):
            import irsim
    except ImportError as exc:
        raise IrSimUnavailable("IR-SIM is not installed: pip install 'rip_opt[irsim]'") from exc
    finally:
        with contextlib.suppress(Exception):
            matplotlib.use(backend)
    _install_hit_ids()
    return irsim


def _install_hit_ids() -> None:
    """Keep, on each lidar, the object id every beam hit (``lidar.hit_ids``, −1 for none).

    IR-SIM's ``Lidar2D.step`` calls the module's ``cast_rays``, which returns the ranges and the index of
    the object each beam hit among those it was given, and keeps only the ranges.  The wrapper records the
    ids as a side value; the ranges and everything else IR-SIM computes are unchanged.  Installed once.
    """
    try:
        from irsim.world.sensors import lidar2d
    except ImportError:  # pragma: no cover - another IR-SIM layout: the geometric fallback serves
        return
    if getattr(lidar2d, "_rip_opt_hit_ids", False) or not hasattr(lidar2d, "cast_rays"):
        return
    cast = lidar2d.cast_rays
    step = lidar2d.Lidar2D.step
    last: dict[str, np.ndarray] = {}

    def recording_cast(geometry: Any, objects: Sequence[Any], max_range: float) -> Any:
        out = cast(geometry, objects, max_range)
        index = np.asarray(out[1])
        ids = np.full(index.shape, -1, dtype=int)
        hit = index >= 0
        if hit.any():
            ids[hit] = np.array([o.id for o in objects], dtype=int)[index[hit]]
        last["ids"] = ids
        return out

    def recording_step(self: Any, state: Any) -> None:
        last.pop("ids", None)
        step(self, state)
        self.hit_ids = last.pop("ids", None)

    lidar2d.cast_rays = recording_cast
    lidar2d.Lidar2D.step = recording_step
    lidar2d._rip_opt_hit_ids = True


def _vertices(geometry: BaseGeometry) -> list[list[float]]:
    coords = np.asarray(geometry.exterior.coords)[:-1]
    return [[float(x), float(y)] for x, y in coords]


class IrSimWorld:
    """IR-SIM behind the world interface (module docstring).

    Parameters
    ----------
    scenario : Scenario
        The truth and the robot.
    params : MissionParams, optional
        The control period ``dt`` (IR-SIM's step time) and the gripper's ``grasp_tolerance``
        (default ``scenario.mission``).
    """

    name = "irsim"

    def __init__(self, scenario: Scenario, params: MissionParams | None = None) -> None:
        self._irsim = _import_irsim()
        self.scenario = scenario
        self.params = params or scenario.mission
        self.robot = scenario.robot
        self.camera = Camera.for_robot(scenario.robot)
        self.n_rays = scenario.controller.n_rays
        self.names = scenario.object_names
        self.radii = np.array([o.radius for o in scenario.objects])
        known = list(scenario.workspace.obstacles)
        self._static: list[tuple[Obstacle, ObstacleKind]] = [
            *((o, ObstacleKind.KNOWN) for o in known),
            *((o, ObstacleKind.FAMILIAR if o.familiar else ObstacleKind.CONVEX) for o in scenario.unknown_obstacles)]
        for obstacle, _ in self._static:
            if not obstacle.geometry.is_valid:
                raise RipOptError(f"obstacle {obstacle.name!r} is not a valid polygon; IR-SIM would replace it by "
                                  "its bounding box")
        self._rng = np.random.default_rng(0)
        self.env: Any = None

    # ------------------------------------------------------------------ building the environment
    def _build(self) -> None:
        irsim = self._irsim
        scenario = self.scenario
        x0, y0, x1, y1 = scenario.workspace.boundary_geometry.bounds
        folder = tempfile.mkdtemp(prefix="rip_opt_irsim_")
        try:
            path = os.path.join(folder, f"{_safe(scenario.name)}.yaml")
            import yaml

            with open(path, "w", encoding="utf-8") as handle:
                yaml.safe_dump({"world": {"width": float(x1 - x0) + 2.0, "height": float(y1 - y0) + 2.0,
                                          "offset": [float(x0) - 1.0, float(y0) - 1.0],
                                          "step_time": float(self.params.dt), "collision_mode": "unobstructed",
                                          "control_mode": "auto"}}, handle)
            with contextlib.redirect_stdout(io.StringIO()):
                env = irsim.make(path, headless=True, log_level="ERROR", save_ani=False, display=False)
        finally:
            shutil.rmtree(folder, ignore_errors=True)
        robot = self.robot
        n = int(self.n_rays)
        lidar = {"type": "lidar2d", "range_min": 0.0, "range_max": float(robot.sensing_range), "number": n,
                 "angle_range": 2.0 * math.pi * (n - 1) / n, "noise": False}
        objects = [env.create_robot(name="robot", kinematics={"name": "diff"},
                                    shape={"name": "circle", "radius": float(robot.radius)},
                                    state=[float(v) for v in robot.start_pose],
                                    vel_max=[float(robot.v_max), float(robot.omega_max)],
                                    vel_min=[-float(robot.v_max), -float(robot.omega_max)],
                                    acce=[math.inf, math.inf], sensors=[lidar], goal=None)]
        outline = np.asarray(scenario.workspace.boundary_geometry.exterior.coords).tolist()
        objects.append(env.create_obstacle(name="boundary", kinematics={"name": "static"}, state=[0.0, 0.0, 0.0],
                                           shape={"name": "linestring", "vertices": outline}))
        for obstacle, _ in self._static:
            objects.append(self._static_object(env, obstacle))
        for o in scenario.objects:
            objects.append(env.create_obstacle(name=o.name, state=[float(o.true_position[0]),
                                                                   float(o.true_position[1]), 0.0],
                                               shape={"name": "circle", "radius": float(o.radius)}))
        with contextlib.redirect_stdout(io.StringIO()):
            env.add_objects(objects)
            env.refresh()
        self.env = env
        self._robot = objects[0]
        self._boundary = objects[1]
        self._statics = objects[2:2 + len(self._static)]
        self._movables = objects[2 + len(self._static):]
        self._by_id = {o.id: k for k, o in enumerate(objects)}
        # what the robot's perception makes of each IR-SIM object: its kind and shape (IR-SIM's geometry)
        self._shapes: dict[int, Obstacle] = {}
        for (obstacle, kind), obj in zip(self._static, self._statics, strict=True):
            self._shapes[obj.id] = self._shape_of(obstacle, obj, kind)
        self._sight = SightChecker([obj.geometry for obj in self._statics])

    @staticmethod
    def _static_object(env: Any, obstacle: Obstacle) -> Any:
        if isinstance(obstacle, CircleObstacle):
            return env.create_obstacle(name=obstacle.name, kinematics={"name": "static"},
                                       state=[obstacle.center[0], obstacle.center[1], 0.0],
                                       shape={"name": "circle", "radius": float(obstacle.radius)})
        geometry = obstacle.geometry
        if geometry.geom_type != "Polygon":
            geometry = geometry.convex_hull
        return env.create_obstacle(name=obstacle.name, kinematics={"name": "static"}, state=[0.0, 0.0, 0.0],
                                   shape={"name": "polygon", "vertices": _vertices(geometry)})

    @staticmethod
    def _shape_of(obstacle: Obstacle, obj: Any, kind: ObstacleKind) -> Obstacle:
        """The obstacle as IR-SIM holds it: a circle from its state and radius, else its polygon."""
        if isinstance(obstacle, CircleObstacle):
            return CircleObstacle(obstacle.name, (float(obj.state[0, 0]), float(obj.state[1, 0])),
                                  float(obstacle.radius))
        return PolygonObstacle(obstacle.name, tuple((x, y) for x, y in _vertices(obj.geometry)),
                               familiar=kind is ObstacleKind.FAMILIAR)

    # ------------------------------------------------------------------ the interface
    def reset(self, seed: int | np.random.Generator) -> Observation:
        """A fresh IR-SIM environment at the scenario's start; camera noise from ``seed`` (or that generator)."""
        self.close()
        self._rng = seed if isinstance(seed, np.random.Generator) else np.random.default_rng(int(seed))
        self._build()
        self.time = 0.0
        self.holding: int | None = None
        self.gripper = GripperResult.NONE
        self.events: list[GripperEvent] = []
        self.flagged: Collision | None = None
        scenario = self.scenario
        self.recorder = TraceRecorder(self.names, self.radii, self.robot.radius,
                                      scenario.workspace.boundary_geometry, [o.name for o, _ in self._static],
                                      [obj.geometry for obj in self._statics])
        self.recorder.record(self.time, self._pose(), self.holding, self._positions())
        self._check_flags()
        return self._observe(())

    def step(self, command: Command, dt: float) -> Observation:
        """Apply ``command``: the gripper request, the camera request, then one IR-SIM step of ``(v, ω)``."""
        if command.gripper is not None:
            self._gripper(command.gripper)
            if dt <= 0 and isinstance(command.gripper, Grasp):
                # the state after a grasp is a sample too (same time), so a trace ends in the state the word
                # claims; a release is followed by the back-off's periods, which show it
                self.recorder.record(self.time, self._pose(), self.holding, self._positions())
        readings: tuple[CameraReading, ...] = ()
        if command.read_camera:
            readings = self._camera()
        if dt > 0:
            if not math.isclose(dt, self.env.step_time, rel_tol=1e-9):
                raise RipOptError(f"IR-SIM steps by its step time {self.env.step_time} s; the command asked for {dt} s")
            if self.holding is not None:  # the carried object is where the gripper will be after the step
                pose = self._predicted(command.v, command.omega, dt)
                c = held_object_center(pose, self.robot.radius, float(self.radii[self.holding]))
                self._movables[self.holding].set_state([float(c[0]), float(c[1]), 0.0])
            with contextlib.redirect_stdout(io.StringIO()):
                self.env.step(np.array([[command.v], [command.omega]]))
            self.time += dt
            self.recorder.record(self.time, self._pose(), self.holding, self._positions())
            self._check_flags()
        return self._observe(readings)

    def collision(self) -> Collision | None:
        return self.flagged if self.flagged is not None else self.recorder.collision

    def audit(self) -> WorldAudit:
        rec = self.recorder
        return WorldAudit(self.name, self.collision(), dict(rec.min_clearance), *rec.samples(), self.names,
                          tuple(self.events))

    def close(self) -> None:
        """End the IR-SIM environment (no window, no thread is left)."""
        if self.env is not None:
            with contextlib.suppress(Exception), contextlib.redirect_stdout(io.StringIO()):
                self.env.end(0)
            self.env = None

    # ------------------------------------------------------------------ the parts
    def _pose(self) -> np.ndarray:
        s = self._robot.state
        return np.array([float(s[0, 0]), float(s[1, 0]), math.atan2(math.sin(float(s[2, 0])),
                                                                   math.cos(float(s[2, 0])))])

    def _positions(self) -> np.ndarray:
        return np.array([[float(o.state[0, 0]), float(o.state[1, 0])] for o in self._movables]).reshape(-1, 2)

    def _predicted(self, v: float, omega: float, dt: float) -> np.ndarray:
        """The pose IR-SIM's differential drive reaches: the command clipped to the limits, one Euler step."""
        x, y, psi = self._pose()
        v = float(np.clip(v, -self.robot.v_max, self.robot.v_max))
        omega = float(np.clip(omega, -self.robot.omega_max, self.robot.omega_max))
        return np.array([x + v * dt * math.cos(psi), y + v * dt * math.sin(psi), psi + omega * dt])

    def _check_flags(self) -> None:
        """IR-SIM's collision flags of the robot and of the carried object (the pair itself excepted)."""
        if self.flagged is not None:
            return
        held = None if self.holding is None else self._movables[self.holding]
        bodies = [("robot", self._robot, held)]
        if held is not None and self.holding is not None:
            bodies.append((self.names[self.holding], held, self._robot))
        for body, obj, partner in bodies:
            others = [o for o in obj.collision_obj if partner is None or o.id != partner.id]
            if others:
                hit = others[0]
                centre = np.array([float(obj.state[0, 0]), float(obj.state[1, 0])])
                value = float(self.recorder.min_clearance.get(hit.name, 0.0))
                self.flagged = Collision(self.time, body, str(hit.name), min(value, 0.0),
                                         (float(centre[0]), float(centre[1])))
                return

    def _gripper(self, request: Grasp | Release) -> None:
        held = self.holding
        answer = gripper_rule(request, self.time, self._pose(), self._positions(), held, self.names, self.radii,
                              self.robot.radius, self.params.grasp_tolerance, self.scenario.workspace)
        if answer.contact is not None and answer.holding is not None:
            mover = self._movables[answer.holding]
            mover.unobstructed = True  # carried: out of the lidar's sight and no collision with its carrier
            mover.set_state([float(answer.contact[0]), float(answer.contact[1]), 0.0])
        elif answer.result is GripperResult.RELEASED and held is not None:
            self._movables[held].unobstructed = False
        self.holding, self.gripper = answer.holding, answer.result
        if answer.event is not None:
            self.events.append(answer.event)

    def _camera(self) -> tuple[CameraReading, ...]:
        readings = self.camera.measure(self._pose(), self._positions(), self._sight, self._rng)
        return tuple(CameraReading(self.names[m.object_index], m.value) for m in readings
                     if m.object_index != self.holding)

    def _hit_ids(self) -> np.ndarray:
        lidar = self._robot.lidar
        ids = getattr(lidar, "hit_ids", None)
        if ids is not None and len(ids) == lidar.number:
            return np.asarray(ids, dtype=int)
        return self._hit_ids_from_geometry()

    def _hit_ids_from_geometry(self) -> np.ndarray:
        """The object each beam's end point lies on (nearest outline), for an IR-SIM without the wrapper."""
        lidar = self._robot.lidar
        x, y, psi = (float(v) for v in lidar.lidar_origin[:3, 0])
        angles = psi + lidar.angle_list
        ranges = np.asarray(lidar.range_data, dtype=float)
        points = shapely.points(x + ranges * np.cos(angles), y + ranges * np.sin(angles))
        candidates = [o for o in self.env.objects if o.id != self._robot.id and not o.unobstructed]
        outlines = np.array([o.geometry.boundary if o.geometry.geom_type in ("Polygon", "MultiPolygon")
                             else o.geometry for o in candidates], dtype=object)
        distance = shapely.distance(points[:, None], outlines[None, :])
        ids = np.array([o.id for o in candidates])[np.argmin(distance, axis=1)]
        return np.where(np.asarray(lidar.valid, dtype=bool), ids, -1)

    def _recognise(self, ident: int, k: int, positions: np.ndarray) -> RecognisedObstacle | None:
        """What perception names for IR-SIM object ``ident`` (entry ``k`` of the id map): the boundary, a known
        or unknown obstacle with its shape, or a movable object's disk at its true centre; None for the object
        in the gripper (out of the lidar's sight)."""
        if k == 1:
            return RecognisedObstacle(ident, "boundary", ObstacleKind.KNOWN, None)
        if k < 2 + len(self._static):
            shape = self._shapes[ident]
            return RecognisedObstacle(ident, shape.name, self._static[k - 2][1], shape)
        obj = k - 2 - len(self._static)
        if obj == self.holding:
            return None
        c = positions[obj]
        return RecognisedObstacle(ident, self.names[obj], ObstacleKind.MOVABLE,
                                  CircleObstacle(self.names[obj], (float(c[0]), float(c[1])), float(self.radii[obj])))

    def _observe(self, readings: tuple[CameraReading, ...]) -> Observation:
        lidar = self._robot.lidar
        ranges = np.array(lidar.range_data, dtype=float)
        angles = float(lidar.lidar_origin[2, 0]) + np.asarray(lidar.angle_list, dtype=float)
        ids = self._hit_ids()
        hit_ids = sorted({int(i) for i in ids if i >= 0})
        recognised: list[RecognisedObstacle] = []
        slot: dict[int, int] = {}
        positions = self._positions()
        for ident in hit_ids:
            k = self._by_id.get(ident)
            if k is None:
                continue
            seen = self._recognise(ident, k, positions)
            if seen is None:
                continue
            recognised.append(seen)
            slot[ident] = len(recognised) - 1
        hit = np.array([slot.get(int(i), -1) for i in ids], dtype=int)
        ranges = np.where(hit >= 0, ranges, float(self.robot.sensing_range))
        holding = None if self.holding is None else self.names[self.holding]
        return Observation(self.time, self._pose(), Scan(angles, ranges, hit, float(self.robot.sensing_range)),
                           tuple(recognised), readings, holding, self.gripper)


def _safe(name: str) -> str:
    return "".join(c if c.isalnum() or c in "._-" else "_" for c in name)[:60] or "world"
