"""One self-contained HTML page of a mission: an offline viewer with a time slider (inline SVG and JavaScript).

The page holds the run as one JSON object and draws it with its own script (no library, no network):
the map (boundary, regions, known obstacles, the true unknown obstacles faint), the robot and the
objects at the slider's time (the carried object moves with the gripper), the 3-σ belief ellipses of
the latest belief snapshot at or before that time, each sensed obstacle from the first time a ray hit
it, the planned waypoint paths (the newest bright), the path driven so far, and a timeline of the
actions with the replanning and Fix events (at the top, so it stays in view).  The map has metre
ticks on two edges and a scale bar.  A panel shows the current action (the one that starts at this
instant included), the gripper and the task's progress in words: the atoms of the actions still to do,
or "task satisfied (accepted)" with a mark once the executed word is accepted (from
:func:`rip_opt.viz.timeline.mission_timeline`; the Büchi states are in the row's tooltip).
"""

from __future__ import annotations

import html
import json
import math
from pathlib import Path
from typing import Any

import numpy as np

from rip_opt.sim.result import MissionResult
from rip_opt.viz.timeline import MissionTimeline, belief_ellipse, mission_timeline, rings
from rip_opt.world.scenario import Scenario

_DIGITS = 4


def _r(value: float) -> float:
    return round(float(value), _DIGITS)


def _pts(array: np.ndarray) -> list[list[float]]:
    return [[_r(x), _r(y)] for x, y in np.asarray(array, dtype=float)[:, :2]]


def _frame_indices(n: int, max_frames: int) -> np.ndarray:
    if n <= max_frames:
        return np.arange(n)
    return np.unique(np.round(np.linspace(0, n - 1, max_frames)).astype(int))


def viewer_data(timeline: MissionTimeline, max_frames: int = 2000) -> dict[str, Any]:
    """The JSON payload of the page (plain lists and numbers, rounded to 0.1 mm).

    Parameters
    ----------
    timeline : MissionTimeline
        From :func:`rip_opt.viz.timeline.mission_timeline`.
    max_frames : int
        At most this many trace samples are kept (evenly spaced, first and last always kept).

    Returns
    -------
    dict
        ``frames`` (time, pose, action index, held object, object positions), ``beliefs``,
        ``sensed``, ``plans``, ``actions``, ``events``, ``automaton`` and the static map.
    """
    scen, result = timeline.scenario, timeline.result
    trace = result.trace
    keep = _frame_indices(trace.times.shape[0], max_frames)
    xmin, ymin, xmax, ymax = scen.workspace.bounds
    beliefs = []
    for mean, cov in zip(trace.belief_means, trace.belief_covariances, strict=True):
        row = []
        for j in range(mean.shape[0]):
            cx, cy, a, b, ang = belief_ellipse(mean[j], cov[2 * j:2 * j + 2, 2 * j:2 * j + 2], 3.0)
            row.append([_r(cx), _r(cy), _r(a), _r(b), round(math.degrees(ang), 2)])
        beliefs.append(row)
    return {
        "title": f"{scen.name}, seed {result.seed}",
        "verdict": "success" if result.success else f"failed ({getattr(result.status, 'value', result.status)})",
        "reason": result.reason,
        "task": scen.task,
        "bounds": [_r(xmin), _r(ymin), _r(xmax), _r(ymax)],
        "boundary": _pts(np.asarray(scen.workspace.boundary)),
        "regions": [{"name": r.name, "rings": [_pts(g) for g in rings(r.geometry)]} for r in scen.workspace.regions],
        "known": [{"name": o.name, "rings": [_pts(g) for g in rings(o.geometry)]} for o in scen.workspace.obstacles],
        "unknown": [{"name": o.name, "rings": [_pts(g) for g in rings(o.geometry)]} for o in scen.unknown_obstacles],
        "robot_radius": _r(scen.robot.radius),
        "sensing_range": _r(scen.robot.sensing_range),
        "objects": [{"name": o.name, "radius": _r(o.radius)} for o in scen.objects],
        "teammates": _teammates(result, scen, trace.times[keep]),
        "frames": {
            "t": [_r(trace.times[k]) for k in keep],
            "x": [_r(trace.poses[k, 0]) for k in keep],
            "y": [_r(trace.poses[k, 1]) for k in keep],
            "psi": [_r(trace.poses[k, 2]) for k in keep],
            "action": [int(trace.action_index[k]) for k in keep],
            "holding": [int(trace.holding[k]) for k in keep],
            "objects": [_pts(trace.object_positions[k]) for k in keep],
        },
        "beliefs": {"t": [_r(t) for t in trace.belief_times], "ellipses": beliefs},
        "sensed": [{"name": s.name, "t": _r(s.first_seen), "points": _pts(s.vertices)} for s in timeline.sensed],
        "plans": [{"t": _r(t), "points": _pts(w)} for t, w in trace.planned_paths],
        "actions": [{"index": a.index, "atom": a.atom, "kind": str(getattr(a.kind, "value", a.kind)),
                     "start": _r(a.start_time), "end": _r(a.end_time), "success": a.success, "fix": a.fix,
                     "reason": a.reason}
                    for a in result.actions],
        "events": [{"t": _r(e.time), "kind": e.kind, "level": e.level, "text": e.text,
                    "pos": None if e.position is None else [_r(e.position[0]), _r(e.position[1])]}
                   for e in timeline.events],
        "automaton": [{"t": _r(s.time), "states": list(s.states), "holding": s.holding, "after": s.after,
                       "todo": list(s.todo), "cycle": list(s.cycle), "satisfied": s.satisfied,
                       "infeasible": s.infeasible, "text": s.obligations()}
                      for s in timeline.automaton],
    }


def _teammates(result: MissionResult, scen: Scenario, times: np.ndarray) -> list[dict[str, Any]]:
    """A team's other robots (docs/concepts/teams.md#running-a-team) at the viewer's frame times: each robot's
    name, radius and pose at the last sample of its own trace at or before every frame time (its trace is
    its own world's record); empty for one robot."""
    out: list[dict[str, Any]] = []
    team = scen.team
    for member, robot in zip(result.members[1:], team[1:], strict=False):
        own = member.trace
        if own.times.shape[0] == 0:
            continue
        index = np.clip(np.searchsorted(own.times, times, side="right") - 1, 0, own.times.shape[0] - 1)
        out.append({"name": robot.name, "radius": _r(robot.spec.radius),
                    "x": [_r(own.poses[k, 0]) for k in index], "y": [_r(own.poses[k, 1]) for k in index],
                    "psi": [_r(own.poses[k, 2]) for k in index]})
    return out


def mission_html(result: MissionResult, scenario: Scenario | str | None = None, path: str | Path | None = None,
                 max_frames: int = 2000) -> str:
    """The mission as one self-contained HTML page (inline SVG and JavaScript, works offline).

    Parameters
    ----------
    result : MissionResult
        The run (from :func:`rip_opt.run_mission`).
    scenario : Scenario or str, optional
        The scenario it ran on; by default the built-in scenario named ``result.scenario``.
    path : str or Path, optional
        When given, the page is also written there (UTF-8).
    max_frames : int
        At most this many trace samples on the slider.

    Returns
    -------
    str
        The HTML text.

    Raises
    ------
    ScenarioError
        When the scenario cannot be found or the trace is empty.
    """
    timeline = mission_timeline(result, scenario)
    data = viewer_data(timeline, max_frames)
    # "</" cannot end the script element early once escaped.
    payload = json.dumps(data, separators=(",", ":"), allow_nan=False).replace("</", "<\\/")
    page = (_TEMPLATE.replace("__TITLE__", html.escape(data["title"]))
            .replace("__STYLE__", _STYLE).replace("__SCRIPT__", _SCRIPT).replace("__DATA__", payload))
    if path is not None:
        Path(path).write_text(page, encoding="utf-8")
    return page


_TEMPLATE = """<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>rip_opt mission: __TITLE__</title>
<link rel="icon" href="data:,">
<meta name="viewport" content="width=device-width, initial-scale=1">
<style>__STYLE__</style></head>
<body>
<header><h1 id="title"></h1><div id="verdict"></div><div id="task"></div></header>
<section id="timelinebox"><svg id="timeline" xmlns="http://www.w3.org/2000/svg" height="58"></svg></section>
<main>
<section id="mapbox"><svg id="map" xmlns="http://www.w3.org/2000/svg"></svg></section>
<aside>
<div class="controls"><button id="play" type="button">Play</button>
<input id="slider" type="range" min="0" max="0" step="1" value="0" aria-label="time">
<span id="clock">t = 0.0 s</span></div>
<table id="status"><tr><th>action</th><td id="action">idle</td></tr>
<tr><th>gripper</th><td id="holding">empty</td></tr>
<tr id="progress"><th>task progress</th><td><span id="accepted" hidden>&#10003; accepted</span>
<span id="obligations">-</span><div id="automaton"></div></td></tr>
<tr><th>last event</th><td id="lastevent">-</td></tr></table>
<div class="legend"><span class="sw grasp"></span>grasp <span class="sw release"></span>release
<span id="fixkey"><span class="sw disassemble"></span>Fix-mode moves</span>
<span id="replankey"><span class="sw replan"></span>replanning</span>
<span class="sw belief"></span>belief 3&sigma; <span class="sw plan"></span>planned path</div>
<ol id="events"></ol>
</aside></main>
<script id="mission-data" type="application/json">__DATA__</script>
<script>__SCRIPT__</script>
</body></html>
"""

_STYLE = """
body{font-family:system-ui,sans-serif;margin:0;padding:8px 14px;color:#222;background:#fafafa}
header h1{font-size:18px;margin:2px 0}#verdict,#task{font-size:13px;color:#444}
main{display:flex;gap:14px;align-items:flex-start}#mapbox{flex:3;min-width:300px}
#map{display:block;width:100%;height:auto;max-height:calc(100vh - 170px);background:#fff;border:1px solid #ccc}
aside{flex:2;min-width:260px;font-size:13px}.controls{display:flex;gap:8px;align-items:center}
#slider{flex:1}#play{width:64px}table{border-collapse:collapse;margin:8px 0;width:100%}
th{text-align:left;padding:2px 6px 2px 0;color:#555;font-weight:600;width:38%}td{padding:2px 0}
#events{max-height:300px;overflow:auto;padding-left:32px;margin:6px 0}#events li{margin:2px 0;color:#999}
#events li.past{color:#222}#events li.warning.past{color:#b35806}#events li.error.past{color:#c00}
.legend{font-size:12px;color:#444}.sw{display:inline-block;width:12px;height:8px;margin:0 3px 0 8px}
.sw.grasp{background:#1b9e77}.sw.release{background:#7570b3}.sw.disassemble{background:#e7298a}
.sw.replan{background:#d95f02}.sw.belief{border:1px solid #2bb5c8}.sw.plan{background:#66a61e}
#timelinebox{margin:6px 0}#timeline{display:block;width:100%;background:#fff;border:1px solid #ccc;cursor:pointer}
#accepted{display:inline-block;background:#1b9e77;color:#fff;border-radius:3px;padding:0 5px;margin-right:4px;
font-weight:600}#accepted[hidden]{display:none}#progress.infeasible #obligations{color:#c00}
#automaton{font-size:11px;color:#777}
"""

_SCRIPT = r"""
"use strict";
(function () {
  const D = JSON.parse(document.getElementById("mission-data").textContent);
  const NS = "http://www.w3.org/2000/svg";
  const F = D.frames, N = F.t.length;
  const COLORS = {grasp: "#1b9e77", release: "#7570b3", disassemble: "#e7298a", idle: "#999999"};
  function el(tag, attrs, parent) {
    const e = document.createElementNS(NS, tag);
    for (const k in attrs) e.setAttribute(k, attrs[k]);
    if (parent) parent.appendChild(e);
    return e;
  }
  function ptsAttr(points) { return points.map(p => p[0] + "," + p[1]).join(" "); }
  function lastAtOrBefore(times, t) {
    let lo = 0, hi = times.length - 1, best = -1;
    while (lo <= hi) { const m = (lo + hi) >> 1; if (times[m] <= t + 1e-9) { best = m; lo = m + 1; } else hi = m - 1; }
    return best;
  }
  document.getElementById("title").textContent = "Mission " + D.title;
  document.getElementById("verdict").textContent = D.verdict + " \u2014 " + D.reason;
  document.getElementById("task").textContent = "task: " + D.task;
  // The legend names only what the page draws.
  document.getElementById("fixkey").hidden = !D.actions.some(a => a.fix);
  document.getElementById("replankey").hidden = !D.events.some(e => e.kind === "replan");
  const [x0, y0, x1, y1] = D.bounds, m = 0.3;
  const span = Math.max(x1 - x0, y1 - y0), fs = Math.max(0.22, 0.025 * span);
  const ml = m + 3.2 * fs, mt = m + 1.2 * fs;  // room for the tick labels (left, bottom) and the scale bar (top)
  const map = document.getElementById("map");
  map.setAttribute("viewBox", (x0 - ml) + " " + (-(y1 + mt)) + " " + (x1 - x0 + ml + m) + " " + (y1 - y0 + ml + mt));
  const world = el("g", {transform: "scale(1,-1)"}, map);
  const labels = el("g", {"font-size": fs, "text-anchor": "middle"}, map);
  function label(text, x, y, color) {
    const t = el("text", {x: x, y: -y, fill: color || "#222"}, labels); t.textContent = text; return t;
  }
  // Axes: metre ticks along the bottom and left edges, and a scale bar above the map.
  const step = [0.5, 1, 2, 5, 10, 20, 50].find(s => span / s <= 10) || 100;
  const axes = el("g", {id: "axes", "font-size": fs, fill: "#555"}, map), tick = 0.4 * fs;
  for (let v = Math.ceil(x0 / step) * step; v <= x1 + 1e-9; v += step) {
    el("line", {x1: v, x2: v, y1: -y0, y2: -y0 + tick, stroke: "#555", "stroke-width": 0.02}, axes);
    const t = el("text", {class: "tick x", x: v, y: -y0 + tick + fs, "text-anchor": "middle"}, axes);
    t.textContent = String(+v.toFixed(2));
  }
  for (let v = Math.ceil(y0 / step) * step; v <= y1 + 1e-9; v += step) {
    el("line", {x1: x0, x2: x0 - tick, y1: -v, y2: -v, stroke: "#555", "stroke-width": 0.02}, axes);
    const t = el("text", {class: "tick y", x: x0 - tick - 0.2 * fs, y: -v + 0.35 * fs, "text-anchor": "end"}, axes);
    t.textContent = String(+v.toFixed(2));
  }
  el("text", {x: (x0 + x1) / 2, y: -y0 + tick + 2.2 * fs, "text-anchor": "middle"}, axes).textContent = "x [m]";
  const ly = [x0 - ml + 0.9 * fs, -(y0 + y1) / 2];
  el("text", {x: ly[0], y: ly[1], "text-anchor": "middle", transform: "rotate(-90 " + ly[0] + " " + ly[1] + ")"},
     axes).textContent = "y [m]";
  const bar = el("g", {id: "scalebar"}, axes), by = -(y1 + 0.35 * fs);
  el("line", {x1: x1 - step, x2: x1, y1: by, y2: by, stroke: "#222", "stroke-width": 0.05}, bar);
  for (const bx of [x1 - step, x1]) el("line", {x1: bx, x2: bx, y1: by - 0.2 * fs, y2: by + 0.2 * fs,
                                                 stroke: "#222", "stroke-width": 0.03}, bar);
  el("text", {x: x1 - step - 0.6 * fs, y: by + 0.35 * fs, "text-anchor": "end", fill: "#222"}, bar)
    .textContent = step + " m";
  function centroid(points) {
    let sx = 0, sy = 0; for (const p of points) { sx += p[0]; sy += p[1]; }
    return [sx / points.length, sy / points.length];
  }
  el("polygon", {points: ptsAttr(D.boundary), fill: "none", stroke: "#222", "stroke-width": 0.04}, world);
  for (const r of D.regions) for (const ring of r.rings) {
    el("polygon", {points: ptsAttr(ring), fill: "#f3c969", "fill-opacity": 0.5}, world);
    const c = centroid(ring); label(r.name, c[0], c[1] - 0.1);
  }
  for (const o of D.known) for (const ring of o.rings) el("polygon", {points: ptsAttr(ring), fill: "#222"}, world);
  for (const o of D.unknown) for (const ring of o.rings)
    el("polygon", {points: ptsAttr(ring), fill: "#9a9a9a", "fill-opacity": 0.18, stroke: "#888",
                   "stroke-width": 0.015, "stroke-dasharray": "0.06 0.04"}, world);
  const sensed = D.sensed.map(s => {
    const g = el("g", {class: "sensed", "data-name": s.name}, world);
    el("polygon", {points: ptsAttr(s.points), fill: "#444", "fill-opacity": 0.8, stroke: "#000",
                   "stroke-width": 0.015}, g);
    return {t: s.t, g: g};
  });
  const plans = D.plans.map(p => {
    const g = el("g", {class: "plan"}, world);
    el("polyline", {points: ptsAttr(p.points), fill: "none", stroke: "#66a61e", "stroke-width": 0.025,
                    "stroke-dasharray": "0.08 0.05"}, g);
    for (const q of p.points) el("circle", {cx: q[0], cy: q[1], r: 0.04, fill: "#66a61e"}, g);
    return {t: p.t, g: g};
  });
  const driven = el("g", {}, world);
  const MARK = {replan: "#d95f02", fix: "#e7298a", brake: "#7f7f7f", collision: "#cc0000"};
  const replans = D.events.filter(e => e.kind in MARK).map(e => {
    const g = el("g", {class: "marker " + e.kind}, world);
    if (e.pos) el("circle", {cx: e.pos[0], cy: e.pos[1], r: 0.09, fill: MARK[e.kind],
                             stroke: "#fff", "stroke-width": 0.02}, g);
    return {t: e.t, g: g};
  });
  const ellipses = D.objects.map(() => el("ellipse", {fill: "#2bb5c8", "fill-opacity": 0.12, stroke: "#2bb5c8",
                                                      "stroke-width": 0.025}, world));
  const objects = D.objects.map(o => el("circle", {r: o.radius, fill: "#2bb5c8", stroke: "#16707c",
                                                   "stroke-width": 0.02}, world));
  const objectLabels = D.objects.map(o => label(o.name, 0, 0, "#16707c"));
  const range = el("circle", {r: D.sensing_range, fill: "none", stroke: "#fdb863", "stroke-width": 0.02,
                              "stroke-dasharray": "0.1 0.06"}, world);
  const robot = el("circle", {id: "robot", r: D.robot_radius, fill: "#d95f02", "fill-opacity": 0.9}, world);
  const heading = el("line", {stroke: "#fff", "stroke-width": 0.04}, world);
  // A team's other robots: a disk, a heading and the name of each, moved with the frames.
  const mates = D.teammates.map(m => ({m: m, disk: el("circle", {r: m.radius, fill: "#7570b3", "fill-opacity": 0.85,
                                                                   class: "teammate"}, world),
                                        head: el("line", {stroke: "#fff", "stroke-width": 0.04}, world),
                                        name: label(m.name, 0, 0, "#54278f")}));
  // Path segments coloured by action, built once, shown up to the current frame.
  const colourKey = a => a.fix ? "disassemble" : a.kind;  // every Fix-mode action in Fix mode's colour
  const segs = [];
  for (let i = 1; i < N; i++) {
    const a = F.action[i], kind = a >= 0 && a < D.actions.length ? colourKey(D.actions[a]) : "idle";
    segs.push(el("line", {x1: F.x[i - 1], y1: F.y[i - 1], x2: F.x[i], y2: F.y[i], stroke: COLORS[kind] || "#999",
                          "stroke-width": 0.035, "stroke-linecap": "round"}, driven));
  }
  // Timeline: action spans, event ticks, cursor.
  const tl = document.getElementById("timeline");
  const T0 = F.t[0], T1 = Math.max(F.t[N - 1], T0 + 1e-6), W = 1000;
  tl.setAttribute("viewBox", "0 0 " + W + " 58"); tl.setAttribute("preserveAspectRatio", "none");
  const tx = t => (t - T0) / (T1 - T0) * W;
  for (const a of D.actions) {
    const r = el("rect", {x: tx(a.start), y: 6, width: Math.max(1, tx(a.end) - tx(a.start)), height: 20,
                          fill: COLORS[colourKey(a)] || "#999", "fill-opacity": a.success ? 0.85 : 0.35}, tl);
    el("title", {}, r).textContent = a.atom + (a.fix ? " [Fix]" : "") + (a.success ? "" : " (failed)");
  }
  for (const e of D.events) {
    if (!(e.kind in MARK)) continue;
    const l = el("line", {x1: tx(e.t), x2: tx(e.t), y1: 28, y2: 52, stroke: MARK[e.kind], "stroke-width": 3}, tl);
    el("title", {}, l).textContent = e.text;
  }
  const cursor = el("line", {y1: 0, y2: 58, stroke: "#000", "stroke-width": 2}, tl);
  // Event list.
  const list = document.getElementById("events");
  const items = D.events.map(e => {
    const li = document.createElement("li"); li.className = e.level;
    li.textContent = e.t.toFixed(1) + " s  " + e.text; list.appendChild(li); return {t: e.t, li: li};
  });
  const slider = document.getElementById("slider");
  slider.max = String(N - 1);
  let frame = 0, lastShown = null;
  function show(i) {
    frame = Math.max(0, Math.min(N - 1, i | 0));
    const t = F.t[frame], x = F.x[frame], y = F.y[frame], psi = F.psi[frame];
    robot.setAttribute("cx", x); robot.setAttribute("cy", y);
    range.setAttribute("cx", x); range.setAttribute("cy", y);
    heading.setAttribute("x1", x); heading.setAttribute("y1", y);
    heading.setAttribute("x2", x + D.robot_radius * Math.cos(psi));
    heading.setAttribute("y2", y + D.robot_radius * Math.sin(psi));
    for (const q of mates) {
      const mx = q.m.x[frame], my = q.m.y[frame], mp = q.m.psi[frame];
      q.disk.setAttribute("cx", mx); q.disk.setAttribute("cy", my);
      q.head.setAttribute("x1", mx); q.head.setAttribute("y1", my);
      q.head.setAttribute("x2", mx + q.m.radius * Math.cos(mp));
      q.head.setAttribute("y2", my + q.m.radius * Math.sin(mp));
      q.name.setAttribute("x", mx); q.name.setAttribute("y", -(my + q.m.radius + 0.08));
    }
    const held = F.holding[frame];
    D.objects.forEach((o, j) => {
      const p = F.objects[frame][j];
      objects[j].setAttribute("cx", p[0]); objects[j].setAttribute("cy", p[1]);
      objects[j].setAttribute("stroke", j === held ? "#d95f02" : "#16707c");
      objectLabels[j].setAttribute("x", p[0]); objectLabels[j].setAttribute("y", -(p[1] + o.radius + 0.08));
    });
    const b = lastAtOrBefore(D.beliefs.t, t);
    ellipses.forEach((e, j) => {
      if (b < 0) { e.setAttribute("visibility", "hidden"); return; }
      const [cx, cy, a, bb, ang] = D.beliefs.ellipses[b][j];
      e.setAttribute("visibility", "visible");
      e.setAttribute("cx", cx); e.setAttribute("cy", cy); e.setAttribute("rx", a); e.setAttribute("ry", bb);
      e.setAttribute("transform", "rotate(" + ang + " " + cx + " " + cy + ")");
    });
    for (const s of sensed) s.g.setAttribute("visibility", s.t <= t + 1e-9 ? "visible" : "hidden");
    let newest = -1;
    plans.forEach((p, k) => { if (p.t <= t + 1e-9) newest = k; });
    plans.forEach((p, k) => {
      p.g.setAttribute("visibility", k <= newest ? "visible" : "hidden");
      p.g.setAttribute("opacity", k === newest ? 1 : 0.25);
    });
    for (const r of replans) r.g.setAttribute("visibility", r.t <= t + 1e-9 ? "visible" : "hidden");
    segs.forEach((s, k) => s.setAttribute("visibility", k < frame ? "visible" : "hidden"));
    const a = F.action[frame];
    // The sample's action, or else the one that starts at this instant (the first sample of a run is
    // taken before the first action is marked as running).
    const act = a >= 0 && a < D.actions.length ? D.actions[a] :
      (D.actions.find(q => q.start <= t + 1e-9 && t < q.end - 1e-9) || null);
    document.getElementById("action").textContent =
      act ? act.atom + (act.fix ? " [Fix]" : "") + " (" + act.kind + ")" : "idle";
    document.getElementById("holding").textContent = held >= 0 ? D.objects[held].name : "empty";
    const s = lastAtOrBefore(D.automaton.map(q => q.t), t), prog = s < 0 ? null : D.automaton[s];
    document.getElementById("obligations").textContent = prog ? prog.text : "-";
    document.getElementById("accepted").hidden = !(prog && prog.satisfied);
    document.getElementById("progress").classList.toggle("infeasible", !!(prog && prog.infeasible));
    const auto = document.getElementById("automaton");
    auto.textContent = prog ? "after " + prog.after + "; " + prog.states.length + " automaton state" +
      (prog.states.length === 1 ? "" : "s") : "";
    auto.title = prog ? "Büchi states {" + prog.states.join(", ") + "}" : "";
    let last = null;
    for (const it of items) {
      const past = it.t <= t + 1e-9; it.li.classList.toggle("past", past); if (past) last = it;
    }
    document.getElementById("lastevent").textContent = last ? last.li.textContent : "-";
    if (last !== lastShown) {  // keep the newest past event in view in the list
      lastShown = last;
      list.scrollTop = last ? Math.max(0, last.li.offsetTop - list.offsetTop - list.clientHeight / 2) : 0;
    }
    document.getElementById("clock").textContent = "t = " + t.toFixed(1) + " s";
    cursor.setAttribute("x1", tx(t)); cursor.setAttribute("x2", tx(t));
    slider.value = String(frame);
    map.setAttribute("data-frame", String(frame));
  }
  slider.addEventListener("input", () => show(Number(slider.value)));
  tl.addEventListener("click", ev => {
    const box = tl.getBoundingClientRect(), t = T0 + (ev.clientX - box.left) / box.width * (T1 - T0);
    show(Math.max(0, lastAtOrBefore(F.t, t)));
  });
  let timer = null;
  const play = document.getElementById("play");
  const stride = Math.max(1, Math.round(N / 400));
  play.addEventListener("click", () => {
    if (timer !== null) { clearInterval(timer); timer = null; play.textContent = "Play"; return; }
    if (frame >= N - 1) show(0);
    play.textContent = "Pause";
    timer = setInterval(() => {
      if (frame >= N - 1) { clearInterval(timer); timer = null; play.textContent = "Play"; return; }
      show(frame + stride);
    }, 40);
  });
  show(0);
})();
"""
