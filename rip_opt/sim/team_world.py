"""The built-in world for a team: one truth, several robots (docs/concepts/teams.md#the-team-world).

Each robot has a view (:class:`~rip_opt.sim.builtin_world.BuiltinWorld` over the scenario with that robot)
and every view shares one array of true object positions, so an object one robot carries is where the others
see it.  A control period moves every robot first (exact arcs), then observes every robot: each range scan
sees the other robots as disks (recognised obstacles of kind ``robot``, ids after the objects'), and the
objects they carry as part of them (kind ``robot``, the object's name and disk).  A grasp of an object a
teammate holds is refused.

Audit: every view's recorder checks its robot and carried object against the true obstacles, the boundary
and every object (teammates' carried objects included); the team world checks every pair of robot disks
with shapely at every sample.  The first negative clearance anywhere is the collision.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence

import numpy as np
from shapely.geometry import Point

from rip_opt.agent.messages import (
    CameraReading,
    Command,
    Grasp,
    GripperResult,
    Observation,
    ObstacleKind,
    RecognisedObstacle,
    Scan,
)
from rip_opt.reactive import integrate_unicycle
from rip_opt.reactive.gripping import held_object_center
from rip_opt.sim.builtin_world import BuiltinWorld
from rip_opt.sim.result import Collision
from rip_opt.sim.trace import COLLISION_TOLERANCE
from rip_opt.sim.world import WorldAudit
from rip_opt.world.scenario import Scenario
from rip_opt.world.shapes import CircleObstacle


class _View(BuiltinWorld):
    """One robot's part of the team world."""

    def __init__(self, scenario: Scenario, index: int, team: TeamWorld) -> None:
        self.index = index
        self.team = team
        super().__init__(scenario)

    def _gripper(self, request: Grasp | object) -> None:
        if isinstance(request, Grasp) and request.name in self.names:
            obj = self.names.index(request.name)
            if any(v.holding == obj for v in self.team.views if v is not self):
                self.gripper = GripperResult.REFUSED  # a teammate holds it
                return
        super()._gripper(request)  # type: ignore[arg-type]

    def request(self, command: Command) -> Observation:
        """An instantaneous request (duration 0): gripper and camera."""
        return self.step(command, 0.0)

    def move(self, command: Command, dt: float) -> tuple[CameraReading, ...]:
        """The motion part of a period (requests first, as :meth:`BuiltinWorld.step`); returns camera readings."""
        if command.gripper is not None:
            self._gripper(command.gripper)
        readings: tuple[CameraReading, ...] = self._camera() if command.read_camera else ()
        new_pose = integrate_unicycle(self.pose, (command.v, command.omega), dt)
        new_pose[2] = math.atan2(math.sin(new_pose[2]), math.cos(new_pose[2]))
        self.pose = new_pose
        self.time += dt
        if self.holding is not None:
            self.true_positions[self.holding] = held_object_center(self.pose, self.robot.radius,
                                                                   float(self.radii[self.holding]))
        return readings

    def record(self) -> None:
        self.recorder.record(self.time, self.pose, self.holding, self.true_positions)

    def observe_now(self, readings: tuple[CameraReading, ...], scan: bool) -> Observation:
        if not scan:
            holding = None if self.holding is None else self.names[self.holding]
            return Observation(self.time, self.pose.copy(), None, (), readings, holding, self.gripper)
        return self._observe(readings)

    def _observe(self, readings: tuple[CameraReading, ...]) -> Observation:
        """:meth:`BuiltinWorld._observe` with the teammates as disks the beams hit."""
        others = [v for v in self.team.views if v is not self]
        keep = [j for j in range(len(self.names)) if j != self.holding]
        centers = np.vstack([self.true_positions[keep], *(v.pose[None, :2] for v in others)]) if others else \
            self.true_positions[keep]
        radii = np.concatenate([self.radii[keep], [v.robot.radius for v in others]])
        scan = self._sensor.scan(self.pose, self.n_rays, self.robot.sensing_range, centers, radii)
        n_static = len(self._static)
        n_objects = len(self.names)
        recognised: list[RecognisedObstacle] = []
        for ident in scan.hit_geometries:
            if ident < n_static:
                shape, kind = self._static[ident]
                recognised.append(RecognisedObstacle(ident, shape.name, kind, shape))
            elif ident < n_static + len(keep):
                obj = keep[ident - n_static]
                # an object a teammate carries is seen as part of that teammate: it moves with it
                kind = ObstacleKind.ROBOT if any(v.holding == obj for v in others) else ObstacleKind.MOVABLE
                recognised.append(RecognisedObstacle(n_static + obj, self.names[obj], kind, self._disk(obj)))
            else:
                other = others[ident - n_static - len(keep)]
                disk = CircleObstacle(other.team.names[other.index],
                                      (float(other.pose[0]), float(other.pose[1])), float(other.robot.radius))
                recognised.append(RecognisedObstacle(n_static + n_objects + other.index,
                                                     other.team.names[other.index], ObstacleKind.ROBOT, disk))
        slot = np.full(n_static + len(keep) + len(others) + 1, -1, dtype=int)
        slot[list(scan.hit_geometries)] = np.arange(len(scan.hit_geometries))
        hit = slot[scan.hit_index]
        holding = None if self.holding is None else self.names[self.holding]
        sweep = Scan(scan.angles, scan.ranges, hit, scan.max_range, scan.points)
        return Observation(self.time, self.pose.copy(), sweep, tuple(recognised), readings, holding, self.gripper)


def check_robot_pairs(names: Sequence[str], poses: Sequence[np.ndarray], radii: Sequence[float], time: float,
                      clearance: dict[tuple[str, str], float], collision: Collision | None) -> Collision | None:
    """Every pair of robot disks of a team world, with shapely (exact distance of the centres, minus the radii):
    ``clearance`` keeps the smallest gap of each pair; returns ``collision`` if there was one already, else the
    first pair overlapping by more than the touching tolerance now, else None."""
    for i in range(len(poses)):
        for j in range(i + 1, len(poses)):
            a, b = poses[i], poses[j]
            gap = float(Point(float(a[0]), float(a[1])).distance(Point(float(b[0]), float(b[1])))) - radii[i] - radii[j]
            key = (names[i], names[j])
            clearance[key] = min(clearance.get(key, math.inf), gap)
            if gap < -COLLISION_TOLERANCE and collision is None:
                collision = Collision(time, f"robot {key[0]}", f"robot {key[1]}", gap, (float(a[0]), float(a[1])))
    return collision


def first_collision(pairs: Collision | None, views: Sequence[Collision | None]) -> Collision | None:
    """The first collision of a team world: between robots (``pairs``) or of one robot's view against the world."""
    found = [c for c in (pairs, *views) if c is not None]
    return min(found, key=lambda c: c.time) if found else None


class TeamWorld:
    """The team's built-in world (module docstring).

    Parameters
    ----------
    scenario : Scenario
        The truth and the team (:attr:`Scenario.team`).
    """

    name = "sim"

    def __init__(self, scenario: Scenario) -> None:
        self.scenario = scenario
        self.names = tuple(m.name for m in scenario.team)
        self.views = [_View(dataclasses.replace(scenario, robot=m.spec, robots=(), team_size=None), k, self)
                      for k, m in enumerate(scenario.team)]
        self.pair_clearance: dict[tuple[str, str], float] = {}
        self.collision: Collision | None = None

    def reset(self, seed: int | np.random.Generator) -> list[Observation]:
        rng = seed if isinstance(seed, np.random.Generator) else np.random.default_rng(int(seed))
        for view in self.views:
            view._rng = rng
            view._reset_state()
        shared = self.views[0].true_positions
        for view in self.views:
            view.true_positions = shared  # one truth: a carried object moves for everyone
            view.record()
        self._check_pairs()
        return [view._observe(()) for view in self.views]

    def request(self, k: int, command: Command) -> Observation:
        """Robot ``k``'s instantaneous request (gripper, camera)."""
        return self.views[k].request(command)

    def advance(self, commands: dict[int, Command], dt: float) -> list[Observation]:
        """One control period: robot ``k`` applies ``commands[k]`` (a robot without one stands still)."""
        readings = {k: self.views[k].move(commands.get(k, Command(0.0, 0.0, dt)), dt) for k in range(len(self.views))}
        for view in self.views:
            view.record()
        self._check_pairs()
        return [view.observe_now(readings[k], commands.get(k, Command(0.0, 0.0, dt)).scan)
                for k, view in enumerate(self.views)]

    def _check_pairs(self) -> None:
        self.collision = check_robot_pairs(self.names, [v.pose for v in self.views],
                                           [v.robot.radius for v in self.views], self.views[0].time,
                                           self.pair_clearance, self.collision)

    def first_collision(self) -> Collision | None:
        """The first collision anywhere: a robot pair, or a robot or carried object against the world."""
        return first_collision(self.collision, [v.collision() for v in self.views])

    def audits(self) -> list[WorldAudit]:
        return [view.audit() for view in self.views]

    def close(self) -> None:
        """Nothing to release."""
