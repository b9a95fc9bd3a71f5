"""The documentation site builds in strict mode and covers what it must.

References: ``rip_opt.builtin_scenarios()`` (each built-in scenario needs a page with its figure),
``rip_opt.__all__`` and ``rip_opt.viz.__all__`` (each public name needs an API entry), the README's two
Quick-start commands (the getting-started page must show them verbatim), and the files under
``docs/`` (every page must be in the navigation; strict mode turns an omission into a failure).
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

import rip_opt
import rip_opt.viz

ROOT = Path(__file__).resolve().parents[2]
DOCS = ROOT / "docs"


def _api_targets() -> set[str]:
    targets = set()
    for page in (DOCS / "api").glob("*.md"):
        targets |= set(re.findall(r"^::: ([\w.]+)$", page.read_text(encoding="utf-8"), re.M))
    return targets


def test_api_pages_point_at_defining_modules() -> None:
    public = {n: rip_opt.viz if n in rip_opt.viz.__all__ else rip_opt for n in [*rip_opt.__all__, *rip_opt.viz.__all__]}
    for target in _api_targets():
        module, name = target.rsplit(".", 1)
        if name in public:
            defined = getattr(getattr(public[name], name), "__module__", None)
            assert defined in (None, module), f"docs/api: {target}, but {name} is defined in {defined}"


def test_getting_started_shows_the_readme_commands() -> None:
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    quick = readme.split("## Quick start", 1)[1].split("\n## ", 1)[0]
    commands = re.findall(r"```bash\n(.*?)\n```", quick, re.S)
    assert len(commands) == 2
    page = (DOCS / "getting-started.md").read_text(encoding="utf-8")
    for command in commands:
        assert command in page


@pytest.fixture(scope="module")
def site(tmp_path_factory: pytest.TempPathFactory) -> Path:
    pytest.importorskip("mkdocs")
    pytest.importorskip("mkdocstrings")
    out = tmp_path_factory.mktemp("site")
    completed = subprocess.run([sys.executable, "-m", "mkdocs", "build", "--strict", "-d", str(out)],
                               cwd=ROOT, capture_output=True, text=True, timeout=600, check=False,
                               env=dict(os.environ, MPLBACKEND="Agg", NO_MKDOCS_2_WARNING="1"))
    assert completed.returncode == 0, completed.stderr[-4000:]
    return out


def test_site_has_a_page_and_figure_per_scenario(site: Path) -> None:
    for name in rip_opt.builtin_scenarios():
        page = site / "scenarios" / name / "index.html"
        assert page.is_file(), f"no page for the built-in scenario {name}"
        assert f'src="../{name}.png"' in page.read_text(encoding="utf-8")
        figure = site / "scenarios" / f"{name}.png"
        assert figure.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_api_reference_renders_parameters(site: Path) -> None:
    html = (site / "api" / "sim" / "index.html").read_text(encoding="utf-8")
    assert "run_mission" in html and "overrides" in html and "Returns" in html
    assert ":class:" not in html and ":func:" not in html  # the Sphinx roles of the docstrings are dropped
    html = (site / "api" / "world" / "index.html").read_text(encoding="utf-8")
    assert "name_or_path" in html and "ScenarioError" in html


def test_every_public_name_is_in_the_built_reference(site: Path) -> None:
    html = "".join(page.read_text(encoding="utf-8") for page in (site / "api").rglob("index.html"))
    for package, names in ((rip_opt, rip_opt.__all__), (rip_opt.viz, rip_opt.viz.__all__)):
        for name in names:
            module = getattr(getattr(package, name), "__module__", None) or package.__name__
            assert f'id="{module}.{name}"' in html, f"{module}.{name} is not in the built API reference"


def test_every_markdown_page_is_built(site: Path) -> None:
    for page in DOCS.rglob("*.md"):
        rel = page.relative_to(DOCS).with_suffix("")
        built = site / ("index.html" if rel.name == "index" and rel.parent == Path(".") else
                        (rel.parent / "index.html" if rel.name == "index" else rel / "index.html"))
        assert built.is_file(), f"{page} was not built"


def test_strict_mode_fails_on_a_broken_link(tmp_path: Path) -> None:
    pytest.importorskip("mkdocs")
    (tmp_path / "docs").mkdir()
    (tmp_path / "docs" / "index.md").write_text("# x\n\n[missing](nowhere.md)\n", encoding="utf-8")
    config = (ROOT / "mkdocs.yml").read_text(encoding="utf-8")
    # The same validation settings, without the plugins and the hook (nothing to document here).
    config = config.split("hooks:", 1)[0]
    config += "nav:\n  - Home: index.md\n"
    (tmp_path / "mkdocs.yml").write_text(config, encoding="utf-8")
    completed = subprocess.run([sys.executable, "-m", "mkdocs", "build", "--strict", "-d",
                                str(tmp_path / "site")], cwd=tmp_path, capture_output=True, text=True,
                               timeout=300, check=False)
    assert completed.returncode != 0 and "nowhere.md" in completed.stderr
