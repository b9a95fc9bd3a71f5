"""The budget of a control period (docs/concepts/agent-and-worlds.md#latency-and-pauses), in work units.

No wall clock decides anything here: the map work of every call is counted in the unit the budget is set in
(mapped polygons the field's diffeomorphism (re)builds, ``DiffeomorphismCache.work_done``), so the verdicts are
the same on any machine and under any load.
"""

from __future__ import annotations

import numpy as np
import pytest
from shapely.geometry import box

from rip_opt.agent import Agent, Command, Knowledge, Observation
from rip_opt.agent.messages import MessageError, ObstacleKind, RecognisedObstacle, Scan
from rip_opt.reactive import ReactiveController
from rip_opt.reactive.sensed import SensedWorld
from rip_opt.sim.builtin_world import BuiltinWorld
from rip_opt.sim.loop import run_agent
from rip_opt.sim.result import Collision
from rip_opt.sim.world import WorldAudit
from rip_opt.world.scenario import loads_scenario
from rip_opt.world.shapes import PolygonObstacle

SHELF = 0.3  # side of the small familiar polygons (m)


def _shelves(n: int, x0: float, pitch: float, y: float) -> list[str]:
    """TOML lines of ``n`` unknown familiar ``SHELF`` squares in a row from ``(x0, y)``, ``pitch`` apart."""
    lines = []
    for k in range(n):
        x = x0 + pitch * k
        lines += ["[[unknown_obstacles]]", f'name = "shelf{k}"', 'type = "polygon"',
                  f"vertices = [[{x}, {y}], [{x + SHELF}, {y}], [{x + SHELF}, {y + SHELF}], [{x}, {y + SHELF}]]"]
    return lines


def _room(n_polygons: int) -> str:
    """A 12 × 8 m room; ``n_polygons`` small familiar squares in a row along the north wall, away from the way
    from the start to the object and to the region."""
    lines = ['name = "burst"', "[workspace]", "boundary = [[0.0, 0.0], [12.0, 0.0], [12.0, 8.0], [0.0, 8.0]]",
             *_shelves(n_polygons, 0.8, 0.75, 6.6)]
    lines += ["[[regions]]", 'name = "l1"', "vertices = [[10.4, 0.4], [11.6, 0.4], [11.6, 1.6], [10.4, 1.6]]",
              "[[objects]]", 'name = "m1"', "radius = 0.2", "position = [6.0, 3.0]", "prior_mean = [6.2, 2.8]",
              "prior_cov = [[0.1, 0.0], [0.0, 0.1]]",
              "[robot]", "start = [1.0, 1.0, 0.0]", "radius = 0.25", "v_max = 0.5", "omega_max = 1.5",
              "sensing_range = 3.0",
              "[task]", 'ltl = "F(grasp(m1) & F release(m1, l1))"', "[mission]", "time_limit = 300.0"]
    return "\n".join(lines) + "\n"


class BurstWorld:
    """The built-in world whose perception recognises every familiar polygon at once at time ``at`` (as if a
    map arrived), and none before; it records, for each command it is given, the agent's map work so far and
    its pauses so far (``log``)."""

    name = "burst"

    def __init__(self, world: BuiltinWorld, at: float) -> None:
        self.world, self.at = world, at
        scenario = world.scenario
        first = len(scenario.workspace.obstacles)  # worlds number known, then familiar obstacles
        self.familiar = [RecognisedObstacle(first + k, o.name, ObstacleKind.FAMILIAR, o)
                         for k, o in enumerate(o for o in scenario.unknown_obstacles if o.familiar)]
        self.agent: Agent | None = None
        self.log: list[tuple[Command, float, int, int]] = []  # command, time, work done, pauses so far

    def _filter(self, obs: Observation) -> Observation:
        if obs.scan is None:
            return obs
        keep = [k for k, r in enumerate(obs.recognised) if r.kind is not ObstacleKind.FAMILIAR]
        slot = np.full(len(obs.recognised) + 1, -1, dtype=int)
        slot[keep] = np.arange(len(keep))
        recognised = [obs.recognised[k] for k in keep]
        if obs.time >= self.at:
            recognised += self.familiar
        scan = Scan(obs.scan.angles, obs.scan.ranges, slot[obs.scan.hit], obs.scan.max_range)
        return Observation(obs.time, obs.pose, scan, tuple(recognised), obs.camera, obs.holding, obs.gripper)

    def reset(self, seed: int | np.random.Generator) -> Observation:
        return self._filter(self.world.reset(seed))

    def step(self, command: Command, dt: float) -> Observation:
        assert self.agent is not None
        self.log.append((command, self.world.time, self.agent.controller.cache.work_done, len(self.agent.pauses)))
        return self._filter(self.world.step(command, dt))

    def collision(self) -> Collision | None:
        return self.world.collision()

    def audit(self) -> WorldAudit:
        return self.world.audit()

    def close(self) -> None:
        self.world.close()


@pytest.mark.slow
def test_obstacles_recognised_at_once_are_mapped_over_periods_and_no_moving_period_exceeds_the_budget() -> None:
    scenario = loads_scenario(_room(14))
    agent = Agent(Knowledge.from_scenario(scenario), seed=0)
    world = BurstWorld(BuiltinWorld(scenario), at=3.0)
    world.agent = agent
    result = run_agent(agent, world, 0, "burst", 0)
    assert result.success, result.reason
    budget = agent.params.map_work_budget
    log = world.log
    moving_calls = 0
    # the call that produced command k ran between log entries k - 1 and k; no call, moving or not, paused or
    # not, does more map work than the budget (the full build for a new body radius after the grasp included)
    for k in range(1, len(log)):
        previous, (_, _, work, pauses) = log[k - 1], log[k]
        assert work - previous[2] <= budget, f"a call did {work - previous[2]} polygons of map work"
        moving_calls += previous[0].moves and pauses == previous[3]
    assert moving_calls > 100
    # no pause for the map: the 14 polygons came while the robot drove, and it drove on, the field's map
    # catching up two polygons a period (nearest first) while the safety filter kept every sensed polygon clear
    assert not [p for p in result.pauses if "map" in p.what], [p.what for p in result.pauses]
    reveal = next(k for k, entry in enumerate(log) if entry[1] >= 3.0)
    assert all(c.mode != "pausing" for c, _, _, _ in log[reveal:reveal + 3])
    staging = agent.map_staging
    assert staging.spread_updates >= 1 and staging.lagging_periods >= 14 // budget - 1
    assert any("14 polygons of map work spread" in note for note in result.notes), result.notes
    assert result.collision is None and min(result.min_clearance.values()) >= 0.0
    # caught up: the field's last map was the sensed map itself
    assert not staging.lagging
    assert result.latency is not None and result.latency.periods > 100


def test_map_work_counts_the_polygons_a_step_would_rebuild() -> None:
    square = [(0.0, 0.0), (0.4, 0.0), (0.4, 0.4), (0.0, 0.4)]
    shapes = [PolygonObstacle(f"p{k}", [(x + 1.0 + 1.2 * k, y + 3.0) for x, y in square]).geometry for k in range(5)]
    controller = ReactiveController(box(0.0, 0.0, 10.0, 6.0), 0.25, 0.5, 1.5, 3.0)
    pose, goal = np.array([1.0, 1.0, 0.0]), np.array([8.0, 1.0])

    def sensed(n: int) -> SensedWorld:
        return SensedWorld(mapped_polygons=tuple(shapes[:n]))

    assert controller.map_work(sensed(3)) == 3  # nothing built yet: every polygon
    world = sensed(3)
    controller.step(pose, world, goal)
    assert controller.map_work(world) == 0  # ready
    assert controller.map_work(sensed(5)) == 2  # an update from the stored map: the two added
    assert controller.map_work(sensed(1)) == 2  # the two removed
    assert controller.map_work(world, holding=0.2) == 3  # another body radius: a full build
    before = controller.cache.work_done
    controller.step(pose, sensed(5), goal)
    assert controller.cache.work_done - before == 2


def test_a_pausing_command_asks_for_nothing_else() -> None:
    assert Command(pausing=True).mode == "pausing"
    assert Command(0.1, 0.0, 0.05).mode == "moving"
    assert Command(read_camera=True).mode == "request"
    for bad in ({"v": 0.1}, {"duration": 0.05}, {"read_camera": True}):
        try:
            Command(pausing=True, **bad)
        except MessageError:
            continue
        raise AssertionError(f"a pausing command with {bad} was accepted")


def _team_room(n_shelves: int) -> str:
    """Two robots side by side (closer than a teammate may stay) and ``n_shelves`` familiar squares in a row to the
    south, all in the first scan of ``r1``."""
    lines = ['name = "team_burst"', "[workspace]", "boundary = [[0.0, 0.0], [7.0, 0.0], [7.0, 4.0], [0.0, 4.0]]",
             *_shelves(n_shelves, 0.4, 0.5, 0.4)]
    lines += ["[[regions]]", 'name = "A"', "vertices = [[5.5, 2.5], [6.5, 2.5], [6.5, 3.5], [5.5, 3.5]]",
              "[[objects]]", 'name = "m1"', "radius = 0.1", "position = [5.0, 2.0]", "prior_mean = [5.1, 2.1]",
              "prior_cov = [[0.01, 0.0], [0.0, 0.01]]"]
    for name, y in (("r1", 2.0), ("r2", 2.6)):
        lines += ["[[robots]]", f'name = "{name}"', f"start = [3.0, {y}, 0.0]", "radius = 0.2", "v_max = 0.5",
                  "omega_max = 1.0", "sensing_range = 6.0"]
    lines += ["[task]", 'ltl = "F(grasp(m1) & F release(m1, A))"', "[mission]", "time_limit = 120.0"]
    return "\n".join(lines) + "\n"


def test_a_team_member_backing_away_from_a_teammate_keeps_to_the_budget() -> None:
    from rip_opt.agent.team import TeamCoordinator, TeamMember
    from rip_opt.sim.team_loop import team_controller
    from rip_opt.sim.team_world import TeamWorld

    shelves = 12
    scenario = loads_scenario(_team_room(shelves))
    knowledge = Knowledge.from_scenario(scenario)
    coordinator = TeamCoordinator(team_controller(scenario), knowledge.prior_belief())
    rng = np.random.default_rng(0)
    r1 = TeamMember("r1", knowledge, coordinator, rng)
    coordinator.join(r1)
    coordinator.join(TeamMember("r2", knowledge, coordinator, rng))
    first = TeamWorld(scenario).reset(0)[0]
    r1._take(first)  # the first scan: every shelf recognised at once, the teammate 0.2 m away
    assert len(r1.sense().mapped_polygons) == shelves and r1.teammate_disks
    budget = r1.params.map_work_budget
    assert budget < shelves
    before = r1.controller.cache.work_done
    command = next(r1._wait())  # the period it backs away in
    assert command.moves and command.mode == "moving" and (command.v, command.omega) != (0.0, 0.0)
    assert r1.controller.cache.work_done - before <= budget
    assert r1.map_staging.lagging  # the rest of the map comes over the next periods
