"""A team in IR-SIM: several robots in one IR-SIM environment (docs/concepts/teams.md#the-team-world).

IR-SIM simulates several robots natively: the team's robots are IR-SIM differential-drive circles in one
environment, each with its own 2-D lidar, and one ``env.step`` moves them all.  Each robot has a view
(:class:`~rip_opt.sim.irsim_world.IrSimWorld` over the scenario with that robot) that shares the environment:
its gripper, camera, audit and observation are the single-robot world's, and its lidar sees the other robots
(IR-SIM objects, recognised as kind ``robot``).  A carried object is out of IR-SIM's sight and collisions (as
for one robot); a teammate's carried object within the sensing range is reported to the others as part of
that teammate (kind ``robot``), without beams.  The team world checks every pair of robot disks with
shapely at every sample; IR-SIM's own flags (robot against robot included) count as collisions.
"""

from __future__ import annotations

import contextlib
import dataclasses
import io
import math
import os
import shutil
import tempfile
from typing import Any

import numpy as np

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
from rip_opt.errors import RipOptError
from rip_opt.reactive.gripping import held_object_center
from rip_opt.sim.irsim_world import IrSimWorld, _import_irsim, _safe
from rip_opt.sim.result import Collision
from rip_opt.sim.team_world import check_robot_pairs, first_collision
from rip_opt.sim.trace import TraceRecorder
from rip_opt.sim.world import WorldAudit
from rip_opt.world.geometry import SightChecker
from rip_opt.world.scenario import Scenario
from rip_opt.world.shapes import CircleObstacle


class _IrView(IrSimWorld):
    """One robot's part of the IR-SIM team world."""

    def __init__(self, scenario: Scenario, index: int, team: IrSimTeamWorld) -> None:
        super().__init__(scenario)
        self.index = index
        self.team = team
        self.holding: int | None = None

    def start(self) -> Observation:
        """The per-robot state of a reset (the environment is the team's, built already)."""
        self.time = 0.0
        self.holding = None
        self.gripper = GripperResult.NONE
        self.events = []
        self.flagged = None
        self.recorder = TraceRecorder(self.names, self.radii, self.robot.radius,
                                      self.scenario.workspace.boundary_geometry, [o.name for o, _ in self._static],
                                      [obj.geometry for obj in self._statics])
        self.recorder.record(self.time, self._pose(), self.holding, self._positions())
        self._check_flags()
        return self._observe(())

    def close(self) -> None:
        """The team world ends the environment."""
        self.env = None

    def _gripper(self, request: Grasp | Release) -> None:
        if isinstance(request, Grasp) and request.name in self.names:
            obj = self.names.index(request.name)
            if any(v.holding == obj for v in self.team.views if v is not self):
                self.gripper = GripperResult.REFUSED  # a teammate holds it
                return
        super()._gripper(request)

    def _observe(self, readings: tuple[CameraReading, ...]) -> Observation:
        """:meth:`IrSimWorld._observe` with the other robots (and what they carry) recognised as kind ``robot``."""
        lidar = self._robot.lidar
        ranges = np.array(lidar.range_data, dtype=float)
        angles = float(lidar.lidar_origin[2, 0]) + np.asarray(lidar.angle_list, dtype=float)
        ids = self._hit_ids()
        recognised: list[RecognisedObstacle] = []
        slot: dict[int, int] = {}
        positions = self._positions()
        for ident in sorted({int(i) for i in ids if i >= 0}):
            k = self._by_id.get(ident)
            if k is None:
                continue
            if k < 0:
                other = self.team.views[-1 - k]
                p = other._pose()
                recognised.append(RecognisedObstacle(ident, self.team.names[other.index], ObstacleKind.ROBOT,
                                                     CircleObstacle(self.team.names[other.index],
                                                                    (float(p[0]), float(p[1])),
                                                                    float(other.robot.radius))))
            else:
                seen = self._recognise(ident, k, positions)
                if seen is None:
                    continue
                recognised.append(seen)
            slot[ident] = len(recognised) - 1
        hit = np.array([slot.get(int(i), -1) for i in ids], dtype=int)
        ranges = np.where(hit >= 0, ranges, float(self.robot.sensing_range))
        me = self._pose()
        for other in self.team.views:  # what a teammate carries is out of the lidars' sight: reported with it
            if other is self or other.holding is None:
                continue
            c = positions[other.holding]
            if float(np.hypot(c[0] - me[0], c[1] - me[1])) <= self.robot.sensing_range:
                recognised.append(RecognisedObstacle(int(self._movables[other.holding].id),
                                                     self.names[other.holding], ObstacleKind.ROBOT,
                                                     CircleObstacle(self.names[other.holding],
                                                                    (float(c[0]), float(c[1])),
                                                                    float(self.radii[other.holding]))))
        holding = None if self.holding is None else self.names[self.holding]
        return Observation(self.time, me, Scan(angles, ranges, hit, float(self.robot.sensing_range)),
                           tuple(recognised), readings, holding, self.gripper)


class IrSimTeamWorld:
    """The team in IR-SIM (module docstring).

    Parameters
    ----------
    scenario : Scenario
        The truth and the team (:attr:`Scenario.team`).
    """

    name = "irsim"

    def __init__(self, scenario: Scenario) -> None:
        self._irsim = _import_irsim()
        self.scenario = scenario
        self.names = tuple(m.name for m in scenario.team)
        self.views = [_IrView(dataclasses.replace(scenario, robot=m.spec, robots=(), team_size=None), k, self)
                      for k, m in enumerate(scenario.team)]
        self.env: Any = None
        self.pair_clearance: dict[tuple[str, str], float] = {}
        self.collision: Collision | None = None

    def _build(self) -> None:
        irsim = self._irsim
        scenario = self.scenario
        dt = float(scenario.mission.dt)
        x0, y0, x1, y1 = scenario.workspace.boundary_geometry.bounds
        folder = tempfile.mkdtemp(prefix="rip_opt_irsim_team_")
        try:
            path = os.path.join(folder, f"{_safe(scenario.name)}.yaml")
            import yaml

            with open(path, "w", encoding="utf-8") as handle:
                yaml.safe_dump({"world": {"width": float(x1 - x0) + 2.0, "height": float(y1 - y0) + 2.0,
                                          "offset": [float(x0) - 1.0, float(y0) - 1.0], "step_time": dt,
                                          "collision_mode": "unobstructed", "control_mode": "auto"}}, handle)
            with contextlib.redirect_stdout(io.StringIO()):
                env = irsim.make(path, headless=True, log_level="ERROR", save_ani=False, display=False)
        finally:
            shutil.rmtree(folder, ignore_errors=True)
        n = int(scenario.controller.n_rays)
        robots = []
        for member in scenario.team:
            spec = member.spec
            lidar = {"type": "lidar2d", "range_min": 0.0, "range_max": float(spec.sensing_range), "number": n,
                     "angle_range": 2.0 * math.pi * (n - 1) / n, "noise": False}
            robots.append(env.create_robot(name=member.name, kinematics={"name": "diff"},
                                           shape={"name": "circle", "radius": float(spec.radius)},
                                           state=[float(v) for v in spec.start_pose],
                                           vel_max=[float(spec.v_max), float(spec.omega_max)],
                                           vel_min=[-float(spec.v_max), -float(spec.omega_max)],
                                           acce=[math.inf, math.inf], sensors=[lidar], goal=None))
        first = self.views[0]
        outline = np.asarray(scenario.workspace.boundary_geometry.exterior.coords).tolist()
        boundary = env.create_obstacle(name="boundary", kinematics={"name": "static"}, state=[0.0, 0.0, 0.0],
                                       shape={"name": "linestring", "vertices": outline})
        statics = [first._static_object(env, obstacle) for obstacle, _ in first._static]
        movables = [env.create_obstacle(name=o.name, state=[float(o.true_position[0]), float(o.true_position[1]),
                                                             0.0], shape={"name": "circle", "radius": float(o.radius)})
                    for o in scenario.objects]
        with contextlib.redirect_stdout(io.StringIO()):
            env.add_objects([*robots, boundary, *statics, *movables])
            env.refresh()
        self.env = env
        self._robots = robots
        shapes = {obj.id: first._shape_of(obstacle, obj, kind)
                  for (obstacle, kind), obj in zip(first._static, statics, strict=True)}
        sight = SightChecker([obj.geometry for obj in statics])
        for k, view in enumerate(self.views):
            view.env = env
            view._robot = robots[k]
            view._boundary = boundary
            view._statics = statics
            view._movables = movables
            by_id = {o.id: 2 + j for j, o in enumerate([*statics, *movables])}
            by_id[boundary.id] = 1
            by_id[robots[k].id] = 0
            for j, other in enumerate(robots):
                if j != k:
                    by_id[other.id] = -1 - j
            view._by_id = by_id
            view._shapes = shapes
            view._sight = sight

    def reset(self, seed: int | np.random.Generator) -> list[Observation]:
        self.close()
        rng = seed if isinstance(seed, np.random.Generator) else np.random.default_rng(int(seed))
        self._build()
        for view in self.views:
            view._rng = rng
        observations = [view.start() for view in self.views]
        self._check_pairs()
        return observations

    def request(self, k: int, command: Command) -> Observation:
        """Robot ``k``'s instantaneous request (gripper, camera)."""
        return self.views[k].step(command, 0.0)

    def advance(self, commands: dict[int, Command], dt: float) -> list[Observation]:
        """One IR-SIM step of every robot: ``commands[k]`` for robot ``k`` (a robot without one stands still)."""
        if not math.isclose(dt, self.env.step_time, rel_tol=1e-9):
            raise RipOptError(f"IR-SIM steps by its step time {self.env.step_time} s; the command asked for {dt} s")
        still = Command(0.0, 0.0, dt)
        chosen = [commands.get(k, still) for k in range(len(self.views))]
        readings: list[tuple[CameraReading, ...]] = []
        for view, command in zip(self.views, chosen, strict=True):
            if command.gripper is not None:
                view._gripper(command.gripper)
            readings.append(view._camera() if command.read_camera else ())
            if view.holding is not None:  # the carried object is where the gripper will be after the step
                pose = view._predicted(command.v, command.omega, dt)
                c = held_object_center(pose, view.robot.radius, float(view.radii[view.holding]))
                view._movables[view.holding].set_state([float(c[0]), float(c[1]), 0.0])
        actions = [np.array([[c.v], [c.omega]]) for c in chosen]
        with contextlib.redirect_stdout(io.StringIO()):
            self.env.step(actions, action_id=[r.id for r in self._robots])
        for view in self.views:
            view.time += dt
            view.recorder.record(view.time, view._pose(), view.holding, view._positions())
            view._check_flags()
        self._check_pairs()
        return [view._observe(readings[k]) for k, view in enumerate(self.views)]

    def _check_pairs(self) -> None:
        self.collision = check_robot_pairs(self.names, [v._pose() for v in self.views],
                                           [v.robot.radius for v in self.views], self.views[0].time,
                                           self.pair_clearance, self.collision)

    def first_collision(self) -> Collision | None:
        return first_collision(self.collision, [v.collision() for v in self.views])

    def audits(self) -> list[WorldAudit]:
        return [view.audit() for view in self.views]

    def close(self) -> None:
        """End the IR-SIM environment."""
        if self.env is not None:
            with contextlib.suppress(Exception), contextlib.redirect_stdout(io.StringIO()):
                self.env.end(0)
            self.env = None
        for view in self.views:
            view.env = None
