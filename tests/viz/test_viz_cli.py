"""``rip-opt run … --html FILE --mcap FILE`` writes both viewers of the run it prints."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from rip_opt.cli import main


def test_run_writes_html_and_mcap(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    from mcap.reader import make_reader

    page, log = tmp_path / "front.html", tmp_path / "front.mcap"
    code = main(["run", "front", "--seed", "0", "--out", str(tmp_path), "--html", str(page), "--mcap", str(log)])
    printed = capsys.readouterr().out
    assert code == 0, printed
    assert f"wrote {page}" in printed and f"wrote {log}" in printed
    text = page.read_text(encoding="utf-8")
    assert text.startswith("<!DOCTYPE html>") and 'id="slider"' in text
    # The page tells the same story as the printed summary: same number of replanning events.
    replans = len(re.findall(r"^\s+replan \(", printed, re.M))
    assert text.count('"kind":"replan"') == replans
    with log.open("rb") as stream:
        summary = make_reader(stream).get_summary()
    topics = {c.topic for c in summary.channels.values()}
    assert {"/robot/pose", "/tf", "/scan", "/events", "/map"} <= topics
