"""The MCAP log of a mission, read back with the ``mcap`` reader and checked against the result's trace.

References: the trace (times, poses, object positions, belief covariances), the result's event lists,
the JSON Schema of each channel (every message validated with ``jsonschema``), and the sensor model
(a ray's range against the true obstacles, recomputed with shapely for a few scans).
"""

from __future__ import annotations

import dataclasses
import json
import math
import time
from datetime import datetime, timezone
from pathlib import Path

import numpy as np
import pytest
from shapely.geometry import LineString, Point

import rip_opt
from rip_opt.sim.result import FixEvent, MissionResult
from rip_opt.viz import mission_mcap
from rip_opt.viz.mcap_log import TOPICS

jsonschema = pytest.importorskip("jsonschema")
reader_module = pytest.importorskip("mcap.reader")


@pytest.fixture(scope="module")
def result() -> MissionResult:
    return rip_opt.run_mission("front", seed=0)


@pytest.fixture(scope="module")
def log(result: MissionResult, tmp_path_factory: pytest.TempPathFactory) -> dict:
    # One Fix event added by hand (front needs none) so the Fix log lines are exercised too.
    fix = FixEvent(time=float(result.trace.times[len(result.trace.times) // 2]), blocked_action="release(m1, l1)",
                   blocker="m9", start=(1.0, 2.0), destination=(2.0, 1.0), reason="test blocker")
    with_fix = dataclasses.replace(result, fixes=(fix,))
    path = mission_mcap(with_fix, tmp_path_factory.mktemp("mcap") / "front.mcap", start_time=START)
    out: dict = {"messages": {}, "schemas": {}, "encodings": set(), "result": with_fix}
    with Path(path).open("rb") as stream:
        reader = reader_module.make_reader(stream)
        summary = reader.get_summary()
        out["channel_count"] = dict(summary.statistics.channel_message_counts)
        out["channels"] = {c.id: c.topic for c in summary.channels.values()}
        out["metadata"] = {m.name: dict(m.metadata) for m in reader.iter_metadata()}
        last = -1
        for schema, channel, message in reader.iter_messages(log_time_order=False):
            assert message.log_time >= last, "messages are written in time order"
            last = message.log_time
            out["schemas"][channel.topic] = (schema.name, schema.encoding, json.loads(schema.data))
            out["encodings"].add(channel.message_encoding)
            out["messages"].setdefault(channel.topic, []).append((message.log_time, json.loads(message.data)))
    return out


START = datetime(2026, 1, 1, 9, 0, tzinfo=timezone.utc)
START_NS = 1_767_258_000 * 1_000_000_000  # 2026-01-01 09:00 UTC


def _ns(t: float) -> int:
    """Log time of simulated time ``t``: the start plus ``t``."""
    return START_NS + round(t * 1e9)


def test_topics_and_schemas(log: dict) -> None:
    assert set(log["messages"]) == set(TOPICS) - {"/teammates"}  # one robot: no teammates
    assert log["encodings"] == {"json"}
    for topic, (name, encoding, schema) in log["schemas"].items():
        assert name == TOPICS[topic] and encoding == "jsonschema"
        validator = jsonschema.Draft7Validator(schema)
        for _, message in log["messages"][topic]:
            validator.validate(message)


def test_counts_match_the_trace(log: dict) -> None:
    result: MissionResult = log["result"]
    trace = result.trace
    n = trace.times.shape[0]
    counts = {topic: len(msgs) for topic, msgs in log["messages"].items()}
    assert counts["/robot/pose"] == counts["/tf"] == counts["/objects"] == counts["/scan"] == n
    assert counts["/map"] == 1
    assert counts["/beliefs"] == trace.belief_times.shape[0]
    assert counts["/planned_path"] == len(trace.planned_paths)
    assert counts["/sensed_obstacles"] == len(trace.sensed_obstacles)
    n_plans = sum(len(a.plans) for a in result.actions)
    assert counts["/events"] == 2 * len(result.actions) + n_plans + len(result.replans) + len(result.fixes)
    # Summary statistics agree with what was read.
    by_topic = {log["channels"][cid]: c for cid, c in log["channel_count"].items() if c}
    assert by_topic == counts


def test_poses_and_timestamps(log: dict) -> None:
    trace = log["result"].trace
    poses = log["messages"]["/robot/pose"]
    times = np.array([t for t, _ in poses])
    np.testing.assert_array_less(np.abs(times - np.array([_ns(t) for t in trace.times])), 1001)
    for (log_time, msg), pose in zip(poses, trace.poses, strict=True):
        stamp = msg["timestamp"]["sec"] * 1_000_000_000 + msg["timestamp"]["nsec"]
        assert stamp == log_time and msg["frame_id"] == "world"
        p, q = msg["pose"]["position"], msg["pose"]["orientation"]
        assert (p["x"], p["y"]) == pytest.approx((pose[0], pose[1]))
        yaw = 2 * math.atan2(q["z"], q["w"])
        assert math.cos(yaw - pose[2]) == pytest.approx(1.0)
        assert q["x"] ** 2 + q["y"] ** 2 + q["z"] ** 2 + q["w"] ** 2 == pytest.approx(1.0)
    for (_, tf), pose in zip(log["messages"]["/tf"], trace.poses, strict=True):
        assert tf["parent_frame_id"] == "world" and tf["child_frame_id"] == "base_link"
        assert (tf["translation"]["x"], tf["translation"]["y"]) == pytest.approx((pose[0], pose[1]))


def test_objects_follow_the_truth_and_the_gripper(log: dict) -> None:
    trace = log["result"].trace
    held_frames = 0
    for k, (_, update) in enumerate(log["messages"]["/objects"]):
        for j, entity in enumerate(update["entities"]):
            c = entity["cylinders"][0]["pose"]["position"]
            assert (c["x"], c["y"]) == pytest.approx(tuple(trace.object_positions[k, j]))
            held = {m["key"]: m["value"] for m in entity["metadata"]}["held"] == "true"
            assert held == (trace.holding[k] == j)
            held_frames += held
    assert held_frames > 0  # front carries m1 to l1


def test_belief_ellipses_have_the_covariance_area(log: dict) -> None:
    trace = log["result"].trace
    for b, (log_time, update) in enumerate(log["messages"]["/beliefs"]):
        assert abs(log_time - _ns(trace.belief_times[b])) <= 1000
        for j, entity in enumerate(update["entities"]):
            size = entity["cylinders"][0]["size"]
            cov = trace.belief_covariances[b][2 * j:2 * j + 2, 2 * j:2 * j + 2]
            # 3-sigma semi-axes a, b: (a b / 9)^2 = det Σ, a^2 + b^2 = 9 tr Σ.
            a, bb = size["x"] / 2, size["y"] / 2
            assert (a * bb / 9) ** 2 == pytest.approx(np.linalg.det(cov), rel=1e-6)
            assert a * a + bb * bb == pytest.approx(9 * np.trace(cov), rel=1e-6)
            centre = entity["cylinders"][0]["pose"]["position"]
            assert (centre["x"], centre["y"]) == pytest.approx(tuple(trace.belief_means[b][j]))


def test_scan_ranges_agree_with_shapely(log: dict) -> None:
    result: MissionResult = log["result"]
    scenario = rip_opt.load_scenario("front")
    obstacles = [o.geometry for o in scenario.all_obstacles]
    scans = log["messages"]["/scan"]
    for k in (0, len(scans) // 3, len(scans) - 1):
        _, scan = scans[k]
        x, y, psi = result.trace.poses[k]
        disks = [Point(c).buffer(o.radius, quad_segs=64) for j, (c, o) in
                 enumerate(zip(result.trace.object_positions[k], scenario.objects, strict=True))
                 if j != result.trace.holding[k]]
        ranges = scan["ranges"]
        angles = np.linspace(scan["start_angle"], scan["end_angle"], len(ranges)) + psi
        for i in range(0, len(ranges), 7):
            far = (x + 10 * math.cos(angles[i]), y + 10 * math.sin(angles[i]))
            ray = LineString([(x, y), far])
            hits = [Point(x, y).distance(ray.intersection(g)) for g in [*obstacles, *disks] if ray.intersects(g)]
            expected = min([scenario.robot.sensing_range, *hits])
            assert ranges[i] == pytest.approx(expected, abs=0.02)


def test_log_messages_for_actions_replans_and_fixes(log: dict) -> None:
    result: MissionResult = log["result"]
    events = [(t, m) for t, m in log["messages"]["/events"]]
    replans = [(t, m) for t, m in events if m["name"] == "replan"]
    assert len(replans) == len(result.replans)
    for (t, msg), ev in zip(replans, result.replans, strict=True):
        assert abs(t - _ns(ev.time)) <= 1000 and ev.condition in msg["message"] and msg["level"] == 3
    fixes = [(t, m) for t, m in events if m["name"] == "fix"]
    assert len(fixes) == 1 and "m9" in fixes[0][1]["message"] and abs(fixes[0][0] - _ns(result.fixes[0].time)) <= 1000
    starts = [m["message"] for _, m in events if m["name"] == "action_start"]
    assert starts == [f"start {a.atom}" + (" [Fix]" if a.fix else "") for a in result.actions]
    automaton = log["messages"]["/automaton"]
    assert "after start" in automaton[0][1]["message"]
    word = tuple(getattr(result, "word", ()) or ())
    failed = sum(1 for a in result.actions if not a.success and not a.fix)
    expected = 1 + (len(word) + failed if word else sum(1 for a in result.actions if not a.fix))
    assert len(automaton) == expected
    assert [t for t, _ in automaton] == sorted(t for t, _ in automaton)
    assert log["metadata"]["rip_opt.mission"]["scenario"] == "front"


def test_log_starts_at_its_start_time_and_keeps_sim_time(log: dict) -> None:
    trace = log["result"].trace
    first = min(t for msgs in log["messages"].values() for t, _ in msgs)
    assert first == START_NS == round(START.timestamp()) * 1_000_000_000
    meta = log["metadata"]["rip_opt.mission"]
    assert meta["start_time"].startswith("2026-01-01T09:00:00") and int(meta["start_time_ns"]) == START_NS
    clock = log["messages"]["/sim_time"]
    assert [m["sim_time"] for _, m in clock] == pytest.approx(list(trace.times))
    for log_time, m in clock:
        assert log_time == _ns(m["sim_time"]) or abs(log_time - _ns(m["sim_time"])) <= 1000
        assert m["timestamp"]["sec"] * 1_000_000_000 + m["timestamp"]["nsec"] == log_time
    update = log["messages"]["/objects"][-1][1]
    sim_time = {e["key"]: e["value"] for e in update["entities"][0]["metadata"]}["sim_time"]
    assert float(sim_time) == pytest.approx(trace.times[-1], abs=1e-3)


def test_default_start_is_now(result: MissionResult, tmp_path: Path) -> None:
    before = time.time_ns()
    path = mission_mcap(result, tmp_path / "now.mcap")
    after = time.time_ns()
    with path.open("rb") as stream:
        reader = reader_module.make_reader(stream)
        first = next(iter(reader.iter_messages(log_time_order=True)))[2].log_time
    assert before - 1000 <= first <= after  # today, not 1970


def test_robot_disk_and_carried_object_are_scene_entities(log: dict) -> None:
    result: MissionResult = log["result"]
    trace = result.trace
    scenario = rip_opt.load_scenario("front")
    updates = log["messages"]["/robot"]
    assert len(updates) == trace.times.shape[0]
    carried = 0
    for k, (_, update) in enumerate(updates):
        (entity,) = update["entities"]
        disk = entity["cylinders"][0]
        assert disk["size"]["x"] == pytest.approx(2 * scenario.robot.radius)
        centre = disk["pose"]["position"]
        assert (centre["x"], centre["y"]) == pytest.approx(tuple(trace.poses[k, :2]))
        meta = {m["key"]: m["value"] for m in entity["metadata"]}
        held = int(trace.holding[k])
        if held >= 0:
            carried += 1
            assert meta["carried"] == trace.object_names[held] and len(entity["cylinders"]) == 2
            obj = entity["cylinders"][1]
            assert obj["size"]["x"] == pytest.approx(2 * scenario.objects[held].radius)
            assert (obj["pose"]["position"]["x"], obj["pose"]["position"]["y"]) == pytest.approx(
                tuple(trace.object_positions[k, held]))
        else:
            assert "carried" not in meta and len(entity["cylinders"]) == 1
    assert carried > 0


def test_run_takes_a_start_time(tmp_path: Path) -> None:
    from rip_opt.cli import main

    out = tmp_path / "run.mcap"
    assert main(["run", "front", "--out", str(tmp_path), "--mcap", str(out), "--mcap-start",
                 "2026-01-01T09:00:00Z"]) == 0
    with out.open("rb") as stream:
        reader = reader_module.make_reader(stream)
        first = next(iter(reader.iter_messages(log_time_order=True)))[2].log_time
    assert first == START_NS
    assert main(["run", "front", "--out", str(tmp_path), "--mcap", str(out), "--mcap-start", "yesterday"]) == 2


@pytest.mark.slow
def test_a_teams_log_has_every_robot_at_every_sample_of_its_own_trace(tmp_path: Path) -> None:
    """The relay team: ``/teammates`` holds r2 at each sample of r2's own trace, at its pose (read back)."""
    team = rip_opt.run_mission("relay", seed=0)
    path = mission_mcap(team, tmp_path / "relay.mcap", start_time=START)
    got = []
    with Path(path).open("rb") as stream:
        for _, _channel, message in reader_module.make_reader(stream).iter_messages(topics=["/teammates"]):
            got.append((message.log_time, json.loads(message.data)))
    own = team.members[1].trace
    assert len(got) == own.times.shape[0]
    for (log_time, msg), t, pose in zip(got, own.times, own.poses, strict=True):
        assert log_time == _ns(float(t))
        entity = msg["entities"][0]
        assert entity["id"] == "robot/r2"
        centre = entity["cylinders"][0]["pose"]["position"]
        assert math.isclose(centre["x"], pose[0], abs_tol=1e-9) and math.isclose(centre["y"], pose[1], abs_tol=1e-9)
