"""rip_opt.viz: figures, animations, the offline HTML viewer and the MCAP log of a mission.

``plot_scenario``, ``plot_plan``, ``plot_mission``, ``plot_snapshot`` (the run at one instant),
``plot_belief_dets`` and ``animate_mission`` draw with matplotlib;
``mission_html`` writes one self-contained HTML page with a time slider; ``mission_mcap`` writes the run
as an MCAP file with Foxglove's message schemas; ``mission_timeline`` is what both viewers read.
"""

from __future__ import annotations

from rip_opt.viz.html import mission_html
from rip_opt.viz.mcap_log import mission_mcap
from rip_opt.viz.mission_plot import animate_mission, plot_belief_dets, plot_mission, plot_snapshot
from rip_opt.viz.plan_plot import plot_plan
from rip_opt.viz.scenario_plot import plot_scenario
from rip_opt.viz.timeline import MissionTimeline, mission_timeline

__all__ = ["MissionTimeline", "animate_mission", "mission_html", "mission_mcap", "mission_timeline",
           "plot_belief_dets", "plot_mission", "plot_plan", "plot_scenario", "plot_snapshot"]
