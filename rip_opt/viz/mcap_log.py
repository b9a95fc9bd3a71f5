"""A mission as an MCAP log with Foxglove's message schemas (JSON encoding), so it opens in Foxglove.

Times: the log starts at a wall-clock ``start_time`` (default: now), so Foxglove shows real dates; a
message at simulated time ``t`` has log time, publish time and ``timestamp`` fields ``start_time + t``.
The simulated time itself stays in the log: the ``/sim_time`` topic (one message per sample), the
``sim_time`` metadata of every scene entity, and the file's ``rip_opt.mission`` metadata record
(``start_time`` in ISO 8601 and in ns since the Unix epoch).

Topics (one message per trace sample where it says "per sample"):

=====================  ======================  ==========================================================
topic                  schema                  content
=====================  ======================  ==========================================================
``/map``               ``foxglove.SceneUpdate``  once at the start: boundary, known obstacles, regions
``/sensed_obstacles``  ``foxglove.SceneUpdate``  one per sensed obstacle, at the first ray hit
``/objects``           ``foxglove.SceneUpdate``  per sample: the objects' true disks (cylinders)
``/beliefs``           ``foxglove.SceneUpdate``  per belief snapshot: 3-σ ellipses (flat cylinders)
``/planned_path``      ``foxglove.SceneUpdate``  per planner call: the waypoint path (line strip)
``/robot``             ``foxglove.SceneUpdate``  per sample: the robot's disk and heading, and the carried object
``/robot/pose``        ``foxglove.PoseInFrame``  per sample: ``(x, y, ψ)`` in ``world``
``/teammates``         ``foxglove.SceneUpdate``  per sample of each other robot of a team: its disk, heading, load
``/tf``                ``foxglove.FrameTransform``  per sample: ``world → base_link``
``/scan``              ``foxglove.LaserScan``  per sample: the range scan in ``base_link``
``/events``            ``foxglove.Log``        actions (start, end), planner calls, replanning, Fix mode
``/automaton``         ``foxglove.Log``        after each step: what is still to do, or that the task is accepted
``/sim_time``          ``rip_opt.SimTime``     per sample: the simulated time (s) of that instant
=====================  ======================  ==========================================================

The JSON schemas below are written for the fields this module fills; they follow the field names and
types of Foxglove's published message definitions (time as ``{sec, nsec}``, enums as integers).
"""

from __future__ import annotations

import json
import math
import time
from collections.abc import Iterator
from datetime import datetime, timezone
from pathlib import Path
from typing import Any

import numpy as np

from rip_opt.errors import ParameterError
from rip_opt.sim.result import MissionResult
from rip_opt.viz.timeline import MissionTimeline, belief_ellipse, mission_timeline, rings
from rip_opt.world.scenario import Scenario

WORLD = "world"
BASE = "base_link"
LOG_LEVELS = {"info": 2, "warning": 3, "error": 4}
"""``foxglove.Log`` levels: UNKNOWN 0, DEBUG 1, INFO 2, WARNING 3, ERROR 4, FATAL 5."""
LINE_STRIP, LINE_LOOP = 0, 1

# --------------------------------------------------------------------------- JSON schemas

_NUM = {"type": "number"}
_TIME = {"type": "object", "properties": {"sec": {"type": "integer", "minimum": 0},
                                          "nsec": {"type": "integer", "minimum": 0, "maximum": 999_999_999}},
         "required": ["sec", "nsec"]}
_VEC3 = {"type": "object", "properties": {"x": _NUM, "y": _NUM, "z": _NUM}, "required": ["x", "y", "z"]}
_QUAT = {"type": "object", "properties": {"x": _NUM, "y": _NUM, "z": _NUM, "w": _NUM},
         "required": ["x", "y", "z", "w"]}
_POSE = {"type": "object", "properties": {"position": _VEC3, "orientation": _QUAT},
         "required": ["position", "orientation"]}
_COLOR = {"type": "object", "properties": {"r": _NUM, "g": _NUM, "b": _NUM, "a": _NUM},
          "required": ["r", "g", "b", "a"]}
_LINE = {"type": "object", "properties": {
    "type": {"type": "integer", "enum": [0, 1, 2]}, "pose": _POSE, "thickness": _NUM,
    "scale_invariant": {"type": "boolean"}, "points": {"type": "array", "items": _VEC3}, "color": _COLOR,
    "colors": {"type": "array", "items": _COLOR}, "indices": {"type": "array", "items": {"type": "integer"}}},
    "required": ["type", "pose", "thickness", "scale_invariant", "points", "color", "colors", "indices"]}
_CYLINDER = {"type": "object", "properties": {"pose": _POSE, "size": _VEC3, "bottom_scale": _NUM, "top_scale": _NUM,
                                              "color": _COLOR},
             "required": ["pose", "size", "bottom_scale", "top_scale", "color"]}
_TEXT = {"type": "object", "properties": {"pose": _POSE, "billboard": {"type": "boolean"}, "font_size": _NUM,
                                          "scale_invariant": {"type": "boolean"}, "color": _COLOR,
                                          "text": {"type": "string"}},
         "required": ["pose", "billboard", "font_size", "scale_invariant", "color", "text"]}
_EMPTY_LIST = {"type": "array", "maxItems": 0}
_ENTITY = {"type": "object", "properties": {
    "timestamp": _TIME, "frame_id": {"type": "string"}, "id": {"type": "string"}, "lifetime": _TIME,
    "frame_locked": {"type": "boolean"},
    "metadata": {"type": "array", "items": {"type": "object", "properties": {"key": {"type": "string"},
                                                                              "value": {"type": "string"}},
                                            "required": ["key", "value"]}},
    "arrows": _EMPTY_LIST, "cubes": _EMPTY_LIST, "spheres": _EMPTY_LIST, "triangles": _EMPTY_LIST,
    "models": _EMPTY_LIST, "cylinders": {"type": "array", "items": _CYLINDER},
    "lines": {"type": "array", "items": _LINE}, "texts": {"type": "array", "items": _TEXT}},
    "required": ["timestamp", "frame_id", "id", "lifetime", "frame_locked", "metadata", "arrows", "cubes",
                 "spheres", "cylinders", "lines", "triangles", "texts", "models"]}

SCHEMAS: dict[str, dict[str, Any]] = {
    "foxglove.SceneUpdate": {
        "title": "foxglove.SceneUpdate", "type": "object",
        "properties": {"deletions": {"type": "array", "items": {"type": "object"}},
                       "entities": {"type": "array", "items": _ENTITY}},
        "required": ["deletions", "entities"]},
    "foxglove.PoseInFrame": {
        "title": "foxglove.PoseInFrame", "type": "object",
        "properties": {"timestamp": _TIME, "frame_id": {"type": "string"}, "pose": _POSE},
        "required": ["timestamp", "frame_id", "pose"]},
    "foxglove.FrameTransform": {
        "title": "foxglove.FrameTransform", "type": "object",
        "properties": {"timestamp": _TIME, "parent_frame_id": {"type": "string"},
                       "child_frame_id": {"type": "string"}, "translation": _VEC3, "rotation": _QUAT},
        "required": ["timestamp", "parent_frame_id", "child_frame_id", "translation", "rotation"]},
    "foxglove.LaserScan": {
        "title": "foxglove.LaserScan", "type": "object",
        "properties": {"timestamp": _TIME, "frame_id": {"type": "string"}, "pose": _POSE, "start_angle": _NUM,
                       "end_angle": _NUM, "ranges": {"type": "array", "items": _NUM},
                       "intensities": {"type": "array", "items": _NUM}},
        "required": ["timestamp", "frame_id", "pose", "start_angle", "end_angle", "ranges", "intensities"]},
    "foxglove.Log": {
        "title": "foxglove.Log", "type": "object",
        "properties": {"timestamp": _TIME, "level": {"type": "integer", "enum": [0, 1, 2, 3, 4, 5]},
                       "message": {"type": "string"}, "name": {"type": "string"}, "file": {"type": "string"},
                       "line": {"type": "integer", "minimum": 0}},
        "required": ["timestamp", "level", "message", "name", "file", "line"]},
    "rip_opt.SimTime": {
        "title": "rip_opt.SimTime", "type": "object",
        "properties": {"timestamp": _TIME, "sim_time": {"type": "number", "minimum": 0}},
        "required": ["timestamp", "sim_time"]},
}

TOPICS: dict[str, str] = {
    "/map": "foxglove.SceneUpdate",
    "/sensed_obstacles": "foxglove.SceneUpdate",
    "/objects": "foxglove.SceneUpdate",
    "/beliefs": "foxglove.SceneUpdate",
    "/planned_path": "foxglove.SceneUpdate",
    "/robot": "foxglove.SceneUpdate",
    "/robot/pose": "foxglove.PoseInFrame",
    "/teammates": "foxglove.SceneUpdate",
    "/tf": "foxglove.FrameTransform",
    "/scan": "foxglove.LaserScan",
    "/events": "foxglove.Log",
    "/automaton": "foxglove.Log",
    "/sim_time": "rip_opt.SimTime",
}

# --------------------------------------------------------------------------- message builders


def nanoseconds(t: float) -> int:
    """Simulated time ``t`` (s) as integer nanoseconds (rounded to the nearest µs, so 0.05 s steps stay exact)."""
    return round(float(t) * 1e6) * 1000


def _time(t: float) -> dict[str, int]:
    ns = nanoseconds(t)
    return {"sec": ns // 1_000_000_000, "nsec": ns % 1_000_000_000}


def _vec(x: float, y: float, z: float = 0.0) -> dict[str, float]:
    return {"x": float(x), "y": float(y), "z": float(z)}


def _yaw(psi: float) -> dict[str, float]:
    return {"x": 0.0, "y": 0.0, "z": math.sin(psi / 2.0), "w": math.cos(psi / 2.0)}


def _pose(x: float = 0.0, y: float = 0.0, psi: float = 0.0, z: float = 0.0) -> dict[str, Any]:
    return {"position": _vec(x, y, z), "orientation": _yaw(psi)}


def _color(hex_rgb: str, alpha: float = 1.0) -> dict[str, float]:
    value = int(hex_rgb.lstrip("#"), 16)
    return {"r": ((value >> 16) & 255) / 255, "g": ((value >> 8) & 255) / 255, "b": (value & 255) / 255,
            "a": float(alpha)}


def _loop(points: np.ndarray, color: dict[str, float], thickness: float = 0.03, kind: int = LINE_LOOP,
          z: float = 0.0) -> dict[str, Any]:
    return {"type": kind, "pose": _pose(), "thickness": thickness, "scale_invariant": False,
            "points": [_vec(p[0], p[1], z) for p in np.asarray(points, dtype=float)], "color": color, "colors": [],
            "indices": []}


def _entity(t: float, entity_id: str, *, lines: list | None = None, cylinders: list | None = None,
            texts: list | None = None, metadata: dict[str, str] | None = None) -> dict[str, Any]:
    meta = {**(metadata or {}), "sim_time": f"{float(t):.3f}"}
    return {"timestamp": _time(t), "frame_id": WORLD, "id": entity_id, "lifetime": {"sec": 0, "nsec": 0},
            "frame_locked": False, "metadata": [{"key": k, "value": v} for k, v in meta.items()],
            "arrows": [], "cubes": [], "spheres": [], "cylinders": cylinders or [], "lines": lines or [],
            "triangles": [], "texts": texts or [], "models": []}


def _text(x: float, y: float, text: str) -> dict[str, Any]:
    return {"pose": _pose(x, y, z=0.3), "billboard": True, "font_size": 14.0, "scale_invariant": True,
            "color": _color("#222222"), "text": text}


def _log(t: float, level: str, message: str, name: str) -> dict[str, Any]:
    return {"timestamp": _time(t), "level": LOG_LEVELS[level], "message": message, "name": name, "file": "",
            "line": 0}


def mission_messages(timeline: MissionTimeline) -> Iterator[tuple[str, float, dict[str, Any]]]:
    """``(topic, time, message)`` for every message of the log (not yet sorted by time).

    Parameters
    ----------
    timeline : MissionTimeline
        From :func:`rip_opt.viz.timeline.mission_timeline`.

    Yields
    ------
    tuple
        The topic (a key of :data:`TOPICS`), the simulated time (s) and the JSON-ready message.
    """
    scen, result = timeline.scenario, timeline.result
    trace = result.trace
    t0 = float(trace.times[0])
    ws = scen.workspace
    map_entities = [_entity(t0, "boundary", lines=[_loop(np.asarray(ws.boundary), _color("#222222"), 0.05)])]
    for o in ws.obstacles:
        outline = [_loop(r, _color("#222222")) for r in rings(o.geometry)]
        map_entities.append(_entity(t0, f"known/{o.name}", lines=outline, metadata={"kind": "known obstacle"}))
    for region in ws.regions:
        c = region.centroid
        map_entities.append(_entity(t0, f"region/{region.name}",
                                    lines=[_loop(r, _color("#f3c969")) for r in rings(region.geometry)],
                                    texts=[_text(c[0], c[1], region.name)], metadata={"kind": "region"}))
    yield "/map", t0, {"deletions": [], "entities": map_entities}
    for shape in timeline.sensed:
        yield "/sensed_obstacles", shape.first_seen, {"deletions": [], "entities": [
            _entity(shape.first_seen, f"sensed/{shape.name}", lines=[_loop(shape.vertices, _color("#444444"), 0.04)],
                    metadata={"kind": "sensed obstacle"})]}
    radii = [o.radius for o in scen.objects]
    for k, t in enumerate(trace.times):
        t = float(t)
        x, y, psi = (float(v) for v in trace.poses[k])
        held = int(trace.holding[k])
        entities = []
        for j, name in enumerate(trace.object_names):
            px, py = trace.object_positions[k, j]
            cylinders = [{"pose": _pose(px, py, z=0.05), "size": _vec(2 * radii[j], 2 * radii[j], 0.1),
                          "bottom_scale": 1.0, "top_scale": 1.0,
                          "color": _color("#d95f02" if j == held else "#2bb5c8")}]
            entities.append(_entity(t, f"object/{name}", cylinders=cylinders,
                                    metadata={"held": "true" if j == held else "false"}))
        yield "/objects", t, {"deletions": [], "entities": entities}
        robot = [{"pose": _pose(x, y, psi, z=0.15), "size": _vec(2 * scen.robot.radius, 2 * scen.robot.radius, 0.3),
                  "bottom_scale": 1.0, "top_scale": 1.0, "color": _color("#d95f02", 0.9)}]
        carried = {}
        if held >= 0:
            px, py = trace.object_positions[k, held]
            robot.append({"pose": _pose(px, py, z=0.2), "size": _vec(2 * radii[held], 2 * radii[held], 0.2),
                          "bottom_scale": 1.0, "top_scale": 1.0, "color": _color("#d95f02", 0.6)})
            carried = {"carried": trace.object_names[held]}
        nose = np.array([[x, y], [x + scen.robot.radius * math.cos(psi), y + scen.robot.radius * math.sin(psi)]])
        yield "/robot", t, {"deletions": [], "entities": [
            _entity(t, "robot", cylinders=robot, lines=[_loop(nose, _color("#ffffff"), 0.04, LINE_STRIP, 0.31)],
                    metadata={"radius": f"{scen.robot.radius:g}", **carried})]}
        yield "/sim_time", t, {"timestamp": _time(t), "sim_time": t}
        yield "/robot/pose", t, {"timestamp": _time(t), "frame_id": WORLD, "pose": _pose(x, y, psi)}
        yield "/tf", t, {"timestamp": _time(t), "parent_frame_id": WORLD, "child_frame_id": BASE,
                         "translation": _vec(x, y), "rotation": _yaw(psi)}
    yield from _teammate_messages(result, scen)
    for scan in timeline.scans:
        k = int(np.searchsorted(trace.times, scan.time))
        psi = float(trace.poses[k, 2])
        rel = np.asarray(scan.angles, dtype=float) - psi
        yield "/scan", scan.time, {"timestamp": _time(scan.time), "frame_id": BASE, "pose": _pose(),
                                   "start_angle": float(rel[0]), "end_angle": float(rel[-1]),
                                   "ranges": [float(r) for r in scan.ranges],
                                   "intensities": [1.0 if h >= 0 else 0.0 for h in scan.hit_index]}
    for b, t in enumerate(trace.belief_times):
        mean, cov = trace.belief_means[b], trace.belief_covariances[b]
        entities = []
        for j, name in enumerate(trace.object_names):
            cx, cy, a, bb, ang = belief_ellipse(mean[j], cov[2 * j:2 * j + 2, 2 * j:2 * j + 2], 3.0)
            entities.append(_entity(float(t), f"belief/{name}", cylinders=[{
                "pose": _pose(cx, cy, ang, z=0.005), "size": _vec(2 * a, 2 * bb, 0.01), "bottom_scale": 1.0,
                "top_scale": 1.0, "color": _color("#2bb5c8", 0.3)}], metadata={"n_sigma": "3"}))
        yield "/beliefs", float(t), {"deletions": [], "entities": entities}
    for t, waypoints in trace.planned_paths:
        yield "/planned_path", float(t), {"deletions": [], "entities": [
            _entity(float(t), "plan", lines=[_loop(waypoints, _color("#66a61e"), 0.03, LINE_STRIP, 0.02)])]}
    for event in timeline.events:
        yield "/events", event.time, _log(event.time, event.level, event.text, event.kind)
    for step in timeline.automaton:
        holding = step.holding or "nothing"
        yield "/automaton", step.time, _log(step.time, "info", f"{step.obligations()} (after {step.after}, "
                                            f"holding {holding}; automaton states "
                                            f"{{{', '.join(map(str, step.states))}}})", "automaton")


def _teammate_messages(result: MissionResult, scen: Scenario) -> Iterator[tuple[str, float, dict[str, Any]]]:
    """``/teammates``: each other robot of a team (docs/concepts/teams.md#running-a-team) at every sample of its
    own trace (its world's record), entity ``robot/<name>``: its disk, heading and the object it carries."""
    radii = [o.radius for o in scen.objects]
    for member, robot in zip(result.members[1:], scen.team[1:], strict=False):
        own, r = member.trace, robot.spec.radius
        for k, t in enumerate(own.times):
            t = float(t)
            x, y, psi = (float(v) for v in own.poses[k])
            held = int(own.holding[k])
            body = [{"pose": _pose(x, y, psi, z=0.15), "size": _vec(2 * r, 2 * r, 0.3), "bottom_scale": 1.0,
                     "top_scale": 1.0, "color": _color("#7570b3", 0.9)}]
            carried = {}
            if held >= 0:
                px, py = own.object_positions[k, held]
                body.append({"pose": _pose(px, py, z=0.2), "size": _vec(2 * radii[held], 2 * radii[held], 0.2),
                             "bottom_scale": 1.0, "top_scale": 1.0, "color": _color("#7570b3", 0.6)})
                carried = {"carried": own.object_names[held]}
            nose = np.array([[x, y], [x + r * math.cos(psi), y + r * math.sin(psi)]])
            yield "/teammates", t, {"deletions": [], "entities": [
                _entity(t, f"robot/{robot.name}", cylinders=body,
                        lines=[_loop(nose, _color("#ffffff"), 0.04, LINE_STRIP, 0.31)],
                        metadata={"radius": f"{r:g}", "robot": robot.name, **carried})]}


def start_nanoseconds(start_time: datetime | float | None) -> int:
    """Nanoseconds since the Unix epoch of a log's start: a ``datetime`` (a naive one is taken as UTC),
    Unix seconds, or None for now.

    Raises
    ------
    ParameterError
        For a time before 1970 or not finite.
    """
    if start_time is None:
        return time.time_ns()
    if isinstance(start_time, datetime):
        moment = start_time if start_time.tzinfo is not None else start_time.replace(tzinfo=timezone.utc)
        seconds = moment.timestamp()
    else:
        seconds = float(start_time)
    if not math.isfinite(seconds) or seconds < 0:
        raise ParameterError(f"the MCAP start time must be at or after 1970-01-01 UTC, got {start_time!r}")
    return round(seconds * 1e6) * 1000


def _shift(message: Any, start_ns: int) -> Any:
    """``message`` with every ``timestamp`` field moved from simulated time to ``start_ns`` + simulated time."""
    if isinstance(message, dict):
        out = {}
        for key, value in message.items():
            if key == "timestamp" and isinstance(value, dict) and set(value) == {"sec", "nsec"}:
                ns = start_ns + value["sec"] * 1_000_000_000 + value["nsec"]
                out[key] = {"sec": ns // 1_000_000_000, "nsec": ns % 1_000_000_000}
            else:
                out[key] = _shift(value, start_ns)
        return out
    if isinstance(message, list):
        return [_shift(v, start_ns) for v in message]
    return message


def mission_mcap(result: MissionResult, path: str | Path, scenario: Scenario | str | None = None,
                 start_time: datetime | float | None = None) -> Path:
    """Write ``result`` as an MCAP file (JSON messages with Foxglove's schemas; topics in the module docstring).

    Parameters
    ----------
    result : MissionResult
        The run (from :func:`rip_opt.run_mission`).
    path : str or Path
        The file to write (conventionally ``*.mcap``).
    scenario : Scenario or str, optional
        The scenario it ran on; by default the built-in scenario named ``result.scenario``.
    start_time : datetime or float, optional
        The wall-clock time of simulated time 0 (a ``datetime``, naive = UTC, or Unix seconds); by
        default now.

    Returns
    -------
    Path
        ``path``.

    Raises
    ------
    ScenarioError
        When the scenario cannot be found or the trace is empty.
    ParameterError
        When ``start_time`` is before 1970.
    """
    from mcap.writer import Writer

    start_ns = start_nanoseconds(start_time)
    timeline = mission_timeline(result, scenario)
    messages = sorted(mission_messages(timeline), key=lambda m: nanoseconds(m[1]))
    out = Path(path)
    with out.open("wb") as stream:
        writer = Writer(stream)
        writer.start(profile="", library="rip_opt")
        schema_ids = {name: writer.register_schema(name=name, encoding="jsonschema",
                                                   data=json.dumps(schema).encode())
                      for name, schema in SCHEMAS.items()}
        channels = {topic: writer.register_channel(topic=topic, message_encoding="json",
                                                   schema_id=schema_ids[schema])
                    for topic, schema in TOPICS.items()}
        sequence = dict.fromkeys(TOPICS, 0)
        for topic, t, message in messages:
            ns = start_ns + nanoseconds(t)
            writer.add_message(channel_id=channels[topic], log_time=ns, publish_time=ns,
                               data=json.dumps(_shift(message, start_ns), allow_nan=False).encode(),
                               sequence=sequence[topic])
            sequence[topic] += 1
        writer.add_metadata("rip_opt.mission", {"scenario": result.scenario, "seed": str(result.seed),
                                                "status": str(getattr(result.status, "value", result.status)),
                                                "reason": result.reason, "task": timeline.scenario.task,
                                                "start_time": datetime.fromtimestamp(start_ns / 1e9, timezone.utc)
                                                .isoformat(timespec="microseconds"),
                                                "start_time_ns": str(start_ns)})
        writer.finish()
    return out
