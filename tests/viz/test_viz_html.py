"""The mission viewer page in a real headless browser (Debian's chromium + chromedriver, driven by selenium).

The page must load offline with no console error, the slider must move the robot to the trace's pose of
that frame (the reference is the trace itself, not the page's data), the sensed obstacles must appear at
the first time a ray of the recomputed scan hit them, and a screenshot must not be blank.
"""

from __future__ import annotations

import io
import json
import re
import shutil
import tempfile
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest

import rip_opt
from rip_opt.errors import ScenarioError
from rip_opt.sim.result import MissionResult
from rip_opt.viz import mission_html

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
DRIVER = shutil.which("chromedriver")


@pytest.fixture(scope="module")
def result() -> MissionResult:
    return rip_opt.run_mission("front", seed=0)


@pytest.fixture(scope="module")
def page(result: MissionResult, tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("viewer") / "front.html"
    mission_html(result, path=path)
    return path


def _payload(text: str) -> dict:
    match = re.search(r'<script id="mission-data" type="application/json">(.*?)</script>', text, re.S)
    assert match is not None
    return json.loads(match.group(1).replace("<\\/", "</"))


def test_page_is_self_contained(page: Path, result: MissionResult) -> None:
    text = page.read_text(encoding="utf-8")
    # No external resource: nothing loaded over the network or from another file.
    assert not re.search(r"""(src|href)\s*=\s*["'](?!data:|#)""", text)
    assert "http://" not in text.replace("http://www.w3.org/2000/svg", "")
    assert "https://" not in text
    data = _payload(text)
    assert len(data["frames"]["t"]) == result.trace.times.shape[0]
    assert [e["kind"] for e in data["events"]].count("replan") == len(result.replans)
    assert len(data["plans"]) == len(result.trace.planned_paths)
    assert {s["name"] for s in data["sensed"]} == {n for n, _ in result.trace.sensed_obstacles}


def test_frames_are_thinned_to_max_frames(result: MissionResult) -> None:
    data = _payload(mission_html(result, max_frames=100))
    times = np.array(data["frames"]["t"])
    assert len(times) <= 100 and times[0] == pytest.approx(result.trace.times[0])
    assert times[-1] == pytest.approx(result.trace.times[-1], abs=1e-4) and np.all(np.diff(times) > 0)


def test_empty_trace_is_refused() -> None:
    failed = rip_opt.run_mission("front", seed=-1)  # refused before it starts: no trace
    assert not failed.success
    with pytest.raises(ScenarioError, match=r"empty trace|nothing to show"):
        mission_html(failed)


def test_unknown_scenario_names_the_fix(result: MissionResult) -> None:
    import dataclasses

    renamed = dataclasses.replace(result, scenario="no_such_scenario_here")
    with pytest.raises(ScenarioError, match="scenario="):
        mission_html(renamed)


@pytest.fixture(scope="module")
def browser() -> Iterator[object]:
    if CHROMIUM is None or DRIVER is None:
        pytest.skip("chromium and chromedriver are not installed (apt-get install chromium chromium-driver)")
    webdriver = pytest.importorskip("selenium.webdriver")
    from selenium.webdriver.chrome.service import Service

    profile = tempfile.mkdtemp(prefix="rip-opt-chromium-")
    options = webdriver.ChromeOptions()
    options.binary_location = CHROMIUM
    for flag in ("--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
                 "--disable-component-update", "--disable-sync", "--no-first-run", "--disable-dev-shm-usage",
                 f"--user-data-dir={profile}", "--window-size=1300,900"):
        options.add_argument(flag)
    options.set_capability("goog:loggingPrefs", {"browser": "ALL"})
    driver = webdriver.Chrome(service=Service(executable_path=DRIVER), options=options)
    try:
        yield driver
    finally:
        driver.quit()
        shutil.rmtree(profile, ignore_errors=True)


def _robot(driver: object) -> np.ndarray:
    robot = driver.find_element("id", "robot")  # type: ignore[attr-defined]
    return np.array([float(robot.get_attribute("cx")), float(robot.get_attribute("cy"))])


def test_viewer_in_headless_chromium(browser: object, page: Path, result: MissionResult) -> None:
    from selenium.webdriver.common.keys import Keys

    driver = browser
    driver.get(page.as_uri())  # type: ignore[attr-defined]
    errors = [entry for entry in driver.get_log("browser") if entry["level"] in ("SEVERE", "ERROR")]  # type: ignore[attr-defined]
    assert errors == [], errors
    poses = result.trace.poses
    np.testing.assert_allclose(_robot(driver), poses[0, :2], atol=1e-3)

    slider = driver.find_element("id", "slider")  # type: ignore[attr-defined]
    assert int(slider.get_attribute("max")) == poses.shape[0] - 1
    # Keyboard on the slider, as a person would: End jumps to the last frame, arrows step back.
    slider.click()
    slider.send_keys(Keys.END)
    np.testing.assert_allclose(_robot(driver), poses[-1, :2], atol=1e-3)
    slider.send_keys(Keys.ARROW_LEFT * 5)
    np.testing.assert_allclose(_robot(driver), poses[-6, :2], atol=1e-3)
    assert np.linalg.norm(poses[-1, :2] - poses[0, :2]) > 0.5  # the robot did move

    # A frame in the middle of the first grasp: the action panel names it.
    grasp = result.actions[0]
    k = int(np.searchsorted(result.trace.times, 0.5 * (grasp.start_time + grasp.end_time)))
    driver.execute_script(  # type: ignore[attr-defined]
        "const s = document.getElementById('slider'); s.value = arguments[0];"
        "s.dispatchEvent(new Event('input'));", k)
    np.testing.assert_allclose(_robot(driver), poses[k, :2], atol=1e-3)
    assert grasp.atom in driver.find_element("id", "action").text  # type: ignore[attr-defined]

    # Sensed obstacles: hidden before they were first sensed, shown after.
    timeline = rip_opt.viz.mission_timeline(result)
    later = [s for s in timeline.sensed if s.first_seen > result.trace.times[0]]
    assert later, "front senses at least one obstacle after the start"
    shape = later[0]
    before = int(np.searchsorted(result.trace.times, shape.first_seen)) - 1
    for frame, expected in ((before, "hidden"), (before + 1, "visible")):
        driver.execute_script(  # type: ignore[attr-defined]
            "const s = document.getElementById('slider'); s.value = arguments[0];"
            "s.dispatchEvent(new Event('input'));", frame)
        group = driver.find_element("css selector", f"g.sensed[data-name='{shape.name}']")  # type: ignore[attr-defined]
        assert group.get_attribute("visibility") == expected

    # Play advances the frame by itself.
    driver.execute_script(  # type: ignore[attr-defined]
        "const s = document.getElementById('slider'); s.value = 0; s.dispatchEvent(new Event('input'));")
    driver.find_element("id", "play").click()  # type: ignore[attr-defined]
    import time

    time.sleep(0.6)
    driver.find_element("id", "play").click()  # type: ignore[attr-defined]
    assert int(driver.find_element("id", "map").get_attribute("data-frame")) > 0  # type: ignore[attr-defined]

    from PIL import Image

    shot = Image.open(io.BytesIO(driver.get_screenshot_as_png())).convert("RGB")  # type: ignore[attr-defined]
    pixels = np.asarray(shot).reshape(-1, 3)
    colours = np.unique(pixels // 16, axis=0)
    assert colours.shape[0] > 20, "the screenshot is (nearly) one colour"
    # The robot's orange is on screen.
    orange = np.all(np.abs(pixels.astype(int) - np.array([0xD9, 0x5F, 0x02])) < 40, axis=1)
    assert orange.sum() > 30
    errors = [entry for entry in driver.get_log("browser") if entry["level"] in ("SEVERE", "ERROR")]  # type: ignore[attr-defined]
    assert errors == [], errors


def _show(driver: object, frame: int) -> None:
    driver.execute_script(  # type: ignore[attr-defined]
        "const s = document.getElementById('slider'); s.value = arguments[0];"
        "s.dispatchEvent(new Event('input'));", frame)


def _text(driver: object, element_id: str) -> str:
    return driver.find_element("id", element_id).text  # type: ignore[attr-defined]


def test_viewer_tells_the_remaining_obligations(browser: object, page: Path, result: MissionResult) -> None:
    """The task panel names the atoms still to make true, drops each once its letter is executed, and
    marks acceptance at the end; the reference is the executed word of the result."""
    driver = browser
    driver.get(page.as_uri())  # type: ignore[attr-defined]
    atoms = [next(iter(w.letter)) for w in result.word]
    assert atoms == ["grasp(m1)", "release(m1, l1)"]
    times = result.trace.times
    _show(driver, 0)
    text = _text(driver, "obligations")
    assert text.startswith("still to do:") and all(atom in text for atom in atoms)
    assert not driver.find_element("id", "accepted").is_displayed()  # type: ignore[attr-defined]
    assert "{" not in text  # words, not sets of automaton state numbers
    for k, letter in enumerate(result.word):
        frame = int(np.searchsorted(times, letter.time + 1e-9))  # the first sample after the letter
        _show(driver, min(frame, len(times) - 1))
        text = _text(driver, "obligations")
        later = atoms[k + 1:]
        assert all(atom not in text for atom in atoms[:k + 1]), text
        assert all(atom in text for atom in later), text
    _show(driver, len(times) - 1)
    assert _text(driver, "obligations").startswith("task satisfied")
    badge = driver.find_element("id", "accepted")  # type: ignore[attr-defined]
    assert badge.is_displayed() and "accepted" in badge.text


def test_viewer_at_the_start_and_in_the_event_list(browser: object, page: Path, result: MissionResult) -> None:
    driver = browser
    driver.get(page.as_uri())  # type: ignore[attr-defined]
    first = result.actions[0]
    assert first.start_time == pytest.approx(result.trace.times[0])
    _show(driver, 0)
    assert _text(driver, "action").startswith(first.atom)  # what started at t = 0, not "idle"
    # Each planner call made by replanning is listed after the replan that caused it.
    items = driver.execute_script(  # type: ignore[attr-defined]
        "return Array.from(document.querySelectorAll('#events li'), li => li.textContent)")
    replans = [i for i, text in enumerate(items) if " replan for " in text]
    assert len(replans) == len(result.replans) > 0
    caused = 0
    for i in replans:
        when = items[i].split(" s ", 1)[0]
        same = [j for j, text in enumerate(items) if text.startswith(when + " s  plan for")]
        assert all(j > i for j in same), (items[i], same)
        caused += bool(same)
    assert caused > 0


def test_map_has_axes_and_the_timeline_is_above_the_fold(browser: object, page: Path) -> None:
    driver = browser
    driver.execute_cdp_cmd("Emulation.setDeviceMetricsOverride",  # type: ignore[attr-defined]
                           {"width": 1400, "height": 1000, "deviceScaleFactor": 1, "mobile": False})
    try:
        driver.get(page.as_uri())  # type: ignore[attr-defined]
        height = driver.execute_script("return window.innerHeight")  # type: ignore[attr-defined]
        assert height == 1000
        box = driver.execute_script(  # type: ignore[attr-defined]
            "return document.getElementById('timeline').getBoundingClientRect().toJSON()")
        assert box["height"] > 20 and box["bottom"] <= height
        ticks = [t.text for t in driver.find_elements("css selector", "#axes text.tick.x")]  # type: ignore[attr-defined]
        x1 = rip_opt.load_scenario("front").workspace.bounds[2]
        assert ticks[0] == "0" and float(ticks[-1]) <= x1 and len(ticks) >= 3
        assert driver.find_element("id", "scalebar").text.endswith(" m")  # type: ignore[attr-defined]
        assert any(t.text == "x [m]" for t in driver.find_elements("css selector", "#axes text"))  # type: ignore[attr-defined]
    finally:
        driver.execute_cdp_cmd("Emulation.clearDeviceMetricsOverride", {})  # type: ignore[attr-defined]


def test_legend_names_only_what_is_drawn(browser: object, page: Path, result: MissionResult) -> None:
    driver = browser
    driver.get(page.as_uri())  # type: ignore[attr-defined]
    assert not any(a.fix for a in result.actions)
    legend = driver.find_element("css selector", ".legend").text  # type: ignore[attr-defined]
    assert "Fix-mode moves" not in legend and "Fix" not in legend
    assert ("replanning" in legend) == bool(result.replans)


def test_events_at_one_instant_are_in_causal_order() -> None:
    """On a failed grasp the last replanning and its planner call come before the failure they caused,
    and each action's own events lie between its start and its end (the action log is the reference)."""
    failed = rip_opt.run_mission("failure_small_range", seed=0)
    assert not failed.success
    events = rip_opt.viz.mission_timeline(failed).events
    texts = [e.text for e in events]
    for action in failed.actions:
        start = texts.index(f"start {action.atom}")
        end = next(i for i, t in enumerate(texts) if t.startswith(f"{action.atom} ") and i > start)
        for plan in action.plans:
            own = [i for i, e in enumerate(events) if e.kind == "plan" and abs(e.time - plan.time) < 1e-9]
            assert own and all(start < i < end for i in own)
        for ev in action.replans:
            own = [i for i, e in enumerate(events) if e.kind == "replan" and abs(e.time - ev.time) < 1e-9]
            assert own and all(start < i < end for i in own)


@pytest.mark.slow
def test_a_teams_viewer_moves_every_robot(browser: object, tmp_path: Path) -> None:
    """The relay team (two robots): the page draws the second robot too, and at the last frame its disk is
    where that robot's own trace ends (each robot's world record, not the first robot's)."""
    from selenium.webdriver.common.keys import Keys

    team = rip_opt.run_mission("relay", seed=0)
    assert len(team.members) == 2
    path = tmp_path / "relay.html"
    mission_html(team, path=path)
    data = _payload(path.read_text(encoding="utf-8"))
    assert [m["name"] for m in data["teammates"]] == ["r2"]
    assert len(data["teammates"][0]["x"]) == len(data["frames"]["t"])
    driver = browser
    driver.get(path.as_uri())  # type: ignore[attr-defined]
    errors = [entry for entry in driver.get_log("browser") if entry["level"] in ("SEVERE", "ERROR")]  # type: ignore[attr-defined]
    assert errors == [], errors
    mates = driver.find_elements("css selector", "circle.teammate")  # type: ignore[attr-defined]
    assert len(mates) == 1
    slider = driver.find_element("id", "slider")  # type: ignore[attr-defined]
    slider.click()
    slider.send_keys(Keys.END)
    own = team.members[1].trace
    last = own.poses[np.searchsorted(own.times, team.trace.times[-1], side="right") - 1, :2]
    drawn = np.array([float(mates[0].get_attribute("cx")), float(mates[0].get_attribute("cy"))])
    np.testing.assert_allclose(drawn, last, atol=1e-3)
