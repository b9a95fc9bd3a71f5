"""The scenario commands of the command line: list, show, and errors reported without a traceback."""

from __future__ import annotations

from pathlib import Path

import pytest
from PIL import Image

from rip_opt.cli import main


def test_list_names_every_builtin(capsys: pytest.CaptureFixture[str]) -> None:
    from rip_opt.world import builtin_scenarios

    assert main(["list"]) == 0
    out = capsys.readouterr().out
    for name in builtin_scenarios():
        assert name in out


def test_show_writes_a_figure(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    target = tmp_path / "front.png"
    assert main(["show", "front", "-o", str(target)]) == 0
    with Image.open(target) as image:
        assert image.size[0] > 400 and image.size[1] > 300
        # Not a blank canvas: the drawing has many distinct colours.
        assert len(image.convert("RGB").getcolors(maxcolors=1_000_000) or []) > 20
    assert "1 object(s)" in capsys.readouterr().out


def test_bad_scenario_is_a_clean_error(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["show", "no_such_scenario"]) == 2  # bad input
    assert "unknown scenario 'no_such_scenario'" in capsys.readouterr().err
