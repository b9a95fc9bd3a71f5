"""One simulated mission as a single object: an :class:`~rip_opt.agent.Agent` in the built-in world.

:class:`MissionRunner` keeps the shape of the single-process runner (``MissionRunner(scenario, seed).run()``)
for scripts and tests that want to reach into the agent before the run (e.g. to replace its controller's
step); the agent and the world are its attributes.  :func:`rip_opt.run_mission` is the entry point.
"""

from __future__ import annotations

import numpy as np

from rip_opt.agent import Agent, Knowledge
from rip_opt.params.mission import MissionParams
from rip_opt.sim.builtin_world import BuiltinWorld
from rip_opt.sim.loop import run_agent
from rip_opt.sim.result import MissionResult
from rip_opt.world.scenario import Scenario


class MissionRunner:
    """The agent (``.agent``) and the built-in world (``.world``) of one run, sharing one generator."""

    def __init__(self, scenario: Scenario, seed: int = 0, params: MissionParams | None = None) -> None:
        self.scenario = scenario
        self.seed = int(seed)
        self.rng = np.random.default_rng(self.seed)
        self.agent = Agent(Knowledge.from_scenario(scenario), rng=self.rng, params=params)
        self.world = BuiltinWorld(scenario, params=params)

    def run(self) -> MissionResult:
        """Run the mission to its end."""
        return run_agent(self.agent, self.world, self.rng, self.scenario.name, self.seed)
