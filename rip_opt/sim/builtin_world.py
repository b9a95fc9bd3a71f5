"""The built-in world: the scenario's truth, exact-arc integration, the range sensor, camera draws, the gripper.

It implements :class:`~rip_opt.sim.world.World` over a :class:`~rip_opt.world.scenario.Scenario`'s truth
(docs/concepts/agent-and-worlds.md#the-built-in-world):

* motion: the unicycle's exact arc over each control period (:func:`~rip_opt.reactive.integrate_unicycle`),
  the heading wrapped to ``(−π, π]``; a held object follows the gripper, ``c = x + (r + ρ) e(ψ)``;
* range sensing: ``n_rays`` beams (``[controller] n_rays``) out to the sensing range against every true
  obstacle — known, familiar and strongly convex — and the objects not held as exact disks
  (:class:`~rip_opt.reactive.range_sensor.RangeSensor`); the recognised obstacles are those a beam hit,
  numbered known, familiar, convex, then the objects, in the scenario's order;
* camera: on request, :meth:`Camera.measure` over the true centres with sight blocked by every true
  obstacle, noise drawn from the world's generator (the held object is read too, and its reading dropped);
* gripper: a grasp closes on the named object when its true centre is within ``grasp_tolerance`` of the
  contact point ``x + (r + ρ) e(ψ)``; a release leaves the object where it is;
* audit: every sample (the start, then each control period) is checked against the true geometry
  (:class:`~rip_opt.sim.trace.TraceRecorder`); the first negative clearance is the collision.
"""

from __future__ import annotations

import logging
import math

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
from rip_opt.belief import Camera
from rip_opt.params.mission import MissionParams
from rip_opt.reactive import integrate_unicycle
from rip_opt.reactive.gripping import held_object_center
from rip_opt.reactive.range_sensor import RangeSensor
from rip_opt.sim.result import Collision
from rip_opt.sim.trace import TraceRecorder
from rip_opt.sim.world import GripperEvent, WorldAudit, gripper_rule
from rip_opt.world.geometry import SightChecker
from rip_opt.world.scenario import Scenario
from rip_opt.world.shapes import CircleObstacle, Obstacle

logger = logging.getLogger(__name__)


class BuiltinWorld:
    """The scenario's truth behind the world interface (module docstring).

    Parameters
    ----------
    scenario : Scenario
        The truth and the robot.
    params : MissionParams, optional
        The gripper's ``grasp_tolerance`` (default ``scenario.mission``).
    """

    name = "sim"

    def __init__(self, scenario: Scenario, params: MissionParams | None = None) -> None:
        self.scenario = scenario
        self.robot = scenario.robot
        self.grasp_tolerance = (params or scenario.mission).grasp_tolerance
        self.camera = Camera.for_robot(scenario.robot)
        self.n_rays = scenario.controller.n_rays
        self.names = scenario.object_names
        self.radii = np.array([o.radius for o in scenario.objects])
        known = list(scenario.workspace.obstacles)
        familiar = [o for o in scenario.unknown_obstacles if o.familiar]
        convex = [o for o in scenario.unknown_obstacles if not o.familiar]
        self._static: list[tuple[Obstacle, ObstacleKind]] = [
            *((o, ObstacleKind.KNOWN) for o in known), *((o, ObstacleKind.FAMILIAR) for o in familiar),
            *((o, ObstacleKind.CONVEX) for o in convex)]
        # The true static world never changes: its edges are stacked once for every scan.
        self._sensor = RangeSensor([o.geometry for o, _ in self._static])
        self._sight = SightChecker([o.geometry for o in scenario.all_obstacles])
        self._rng = np.random.default_rng(0)
        self._reset_state()

    def _reset_state(self) -> None:
        self.pose = np.array(self.robot.start_pose, dtype=float)
        self.time = 0.0
        self.true_positions = np.array([o.true_position for o in self.scenario.objects], dtype=float)
        self.holding: int | None = None
        self.gripper = GripperResult.NONE
        self.events: list[GripperEvent] = []
        self._disks: dict[int, CircleObstacle] = {}
        # the last scan's recognised obstacles and beam-to-entry table, kept while the same geometries are hit
        self._recognised: tuple[tuple[object, ...], tuple[RecognisedObstacle, ...], np.ndarray] | None = None
        scenario = self.scenario
        self.recorder = TraceRecorder(self.names, self.radii, self.robot.radius,
                                      scenario.workspace.boundary_geometry, [o.name for o in scenario.all_obstacles],
                                      [o.geometry for o in scenario.all_obstacles])

    # ------------------------------------------------------------------ the interface
    def reset(self, seed: int | np.random.Generator) -> Observation:
        """Back to the scenario's start; the camera's noise is drawn from ``seed`` (or that generator)."""
        self._rng = seed if isinstance(seed, np.random.Generator) else np.random.default_rng(int(seed))
        self._reset_state()
        self.recorder.record(self.time, self.pose, self.holding, self.true_positions)
        return self._observe(())

    def step(self, command: Command, dt: float) -> Observation:
        """Apply ``command``: the gripper request, the camera request, then ``(v, ω)`` for ``dt`` seconds."""
        if command.gripper is not None:
            self._gripper(command.gripper)
            if dt <= 0 and isinstance(command.gripper, Grasp):
                # the state after a grasp is a sample too (same time), so a trace ends in the state the word
                # claims; a release is followed by the back-off's periods, which show it
                self.recorder.record(self.time, self.pose, self.holding, self.true_positions)
        readings: tuple[CameraReading, ...] = ()
        if command.read_camera:
            readings = self._camera()
        if dt > 0:
            new_pose = integrate_unicycle(self.pose, (command.v, command.omega), dt)
            new_pose[2] = math.atan2(math.sin(new_pose[2]), math.cos(new_pose[2]))
            self.pose = new_pose
            self.time += dt
            if self.holding is not None:
                self.true_positions[self.holding] = held_object_center(self.pose, self.robot.radius,
                                                                       float(self.radii[self.holding]))
            self.recorder.record(self.time, self.pose, self.holding, self.true_positions)
        if not command.scan:
            holding = None if self.holding is None else self.names[self.holding]
            return Observation(self.time, self.pose.copy(), None, (), readings, holding, self.gripper)
        return self._observe(readings)

    def collision(self) -> Collision | None:
        return self.recorder.collision

    def audit(self) -> WorldAudit:
        rec = self.recorder
        return WorldAudit(self.name, rec.collision, dict(rec.min_clearance), *rec.samples(), self.names,
                          tuple(self.events))

    def close(self) -> None:
        """Nothing to release (no threads, no files)."""

    # ------------------------------------------------------------------ the parts
    def _gripper(self, request: Grasp | Release) -> None:
        answer = gripper_rule(request, self.time, self.pose, self.true_positions, self.holding, self.names,
                              self.radii, self.robot.radius, self.grasp_tolerance, self.scenario.workspace)
        if answer.result is GripperResult.MISSED:
            logger.debug("grasp of %s missed: its true centre is beyond the tolerance %.3f m of the gripper",
                         getattr(request, "name", "?"), self.grasp_tolerance)
        if answer.contact is not None and answer.holding is not None:
            self.true_positions[answer.holding] = answer.contact
        self.holding, self.gripper = answer.holding, answer.result
        if answer.event is not None:
            self.events.append(answer.event)

    def _camera(self) -> tuple[CameraReading, ...]:
        readings = self.camera.measure(self.pose, self.true_positions, self._sight, self._rng)
        return tuple(CameraReading(self.names[m.object_index], m.value) for m in readings
                     if m.object_index != self.holding)

    def _disk(self, obj: int) -> CircleObstacle:
        """Object ``obj`` as the obstacle its true disk is (made again only when the object has moved)."""
        c = (float(self.true_positions[obj][0]), float(self.true_positions[obj][1]))
        cached = self._disks.get(obj)
        if cached is None or cached.center != c:
            cached = self._disks[obj] = CircleObstacle(self.names[obj], c, float(self.radii[obj]))
        return cached

    def _observe(self, readings: tuple[CameraReading, ...]) -> Observation:
        keep = [j for j in range(len(self.names)) if j != self.holding]
        centers, radii = self.true_positions[keep], self.radii[keep]
        scan = self._sensor.scan(self.pose, self.n_rays, self.robot.sensing_range, centers, radii)
        n_static = len(self._static)
        hit_ids = scan.hit_geometries
        # what was hit: static ids, and per movable hit its id, object and disk (equal values: the same entry)
        key = (len(keep), *(ident if ident < n_static else (ident, keep[ident - n_static],
                                                            self._disk(keep[ident - n_static]))
                            for ident in hit_ids))
        last = self._recognised
        if last is not None and last[0] == key:
            recognised, slot = last[1], last[2]
        else:
            entries: list[RecognisedObstacle] = []
            for hit_entry in key[1:]:
                if isinstance(hit_entry, int):
                    shape, kind = self._static[hit_entry]
                    entries.append(RecognisedObstacle(hit_entry, shape.name, kind, shape))
                else:
                    _ident, obj, disk = hit_entry
                    entries.append(RecognisedObstacle(n_static + obj, self.names[obj], ObstacleKind.MOVABLE, disk))
            recognised = tuple(entries)
            slot = np.full(n_static + len(keep) + 1, -1, dtype=int)  # the last entry answers hit_index −1 (no hit)
            slot[list(hit_ids)] = np.arange(len(hit_ids))
            self._recognised = (key, recognised, slot)
        hit = slot[scan.hit_index]
        holding = None if self.holding is None else self.names[self.holding]
        sweep = Scan(scan.angles, scan.ranges, hit, scan.max_range, scan.points)
        return Observation(self.time, self.pose.copy(), sweep, recognised, readings, holding, self.gripper)
