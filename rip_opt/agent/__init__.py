"""The robot's side of the architecture: an agent that maps observations to commands and never reads the truth.

``knowledge`` what the robot is given (:class:`Knowledge`); ``messages`` the :class:`Observation` it
receives and the :class:`Command` it sends; ``agent`` the :class:`Agent` (the mission loop as one coroutine);
``sensed_map`` the map it builds from its scans; ``following`` waypoint following with the replanning checks;
``fix_mode`` Fix mode; ``carry_route`` and ``guided_approach`` the fallbacks of a drive; ``placement`` and
``routing`` the geometry helpers; ``action_log`` and ``records`` what it records; ``outcome`` the primitives'
typed outcomes.  Nothing here imports :mod:`rip_opt.sim` (an import-linter contract checks it).
"""

from typing import TYPE_CHECKING

from rip_opt._lazy import lazy_exports
from rip_opt.agent.messages import (
    CameraReading,
    Command,
    Grasp,
    GripperResult,
    MessageError,
    Observation,
    ObstacleKind,
    RecognisedObstacle,
    Release,
    Scan,
)

if TYPE_CHECKING:
    from rip_opt.agent.agent import Agent as Agent
    from rip_opt.agent.agent import AgentReport as AgentReport
    from rip_opt.agent.agent import AgentState as AgentState
    from rip_opt.agent.agent import MissionAborted as MissionAborted
    from rip_opt.agent.agent import MissionTimeout as MissionTimeout
    from rip_opt.agent.knowledge import Knowledge as Knowledge
    from rip_opt.agent.knowledge import ObjectPrior as ObjectPrior

__all__ = [
    "Agent",
    "AgentReport",
    "AgentState",
    "CameraReading",
    "Command",
    "Grasp",
    "GripperResult",
    "Knowledge",
    "MessageError",
    "MissionAborted",
    "MissionTimeout",
    "ObjectPrior",
    "Observation",
    "ObstacleKind",
    "RecognisedObstacle",
    "Release",
    "Scan",
]

# The agent (and with it the controller, the planners and the solvers) loads on first use.
__getattr__, __dir__ = lazy_exports(__name__, {
    "Agent": "rip_opt.agent.agent", "AgentReport": "rip_opt.agent.agent", "AgentState": "rip_opt.agent.agent",
    "MissionAborted": "rip_opt.agent.agent", "MissionTimeout": "rip_opt.agent.agent",
    "Knowledge": "rip_opt.agent.knowledge", "ObjectPrior": "rip_opt.agent.knowledge"})
