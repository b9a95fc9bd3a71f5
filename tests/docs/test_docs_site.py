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


MATH_PAGES = ("api/informative", "api/belief", "api/params", "scenarios/front", "scenarios/replan_occluded")


def _outside_math(html: str) -> str:
    """The page without its arithmatex spans and blocks and its scripts: what is not typeset as math."""
    html = re.sub(r'<(span|div) class="arithmatex">.*?</\1>', "", html, flags=re.S)
    return re.sub(r"<script.*?</script>", "", html, flags=re.S)


def test_math_is_typeset_markup_served_from_the_site(site: Path) -> None:
    for page in MATH_PAGES:
        html = (site / page / "index.html").read_text(encoding="utf-8")
        assert 'class="arithmatex"' in html, page
        rest = _outside_math(html)
        assert "^{" not in rest and "_{" not in rest, (page, re.findall(r".{40}[\^_]\{.{20}", rest)[:3])
        scripts = re.findall(r'<script[^>]*\bsrc="([^"]+)"', html)
        assert any(s.endswith("assets/mathjax/tex-chtml.js") for s in scripts), scripts
        assert not [s for s in scripts if "://" in s or s.startswith("//")], scripts  # no CDN
        assert "fonts.googleapis" not in html
    assert (site / "assets" / "mathjax" / "tex-chtml.js").stat().st_size > 100_000
    assert list((site / "assets" / "mathjax" / "output" / "chtml" / "fonts").rglob("*.woff"))


def test_math_renders_in_a_browser(site: Path) -> None:
    """MathJax, loaded from the built site over HTTP with no network, turns every marked formula into its
    rendered element (``mjx-container``)."""
    import functools
    import http.server
    import shutil
    import tempfile
    import threading
    import time

    chromium, driver_path = shutil.which("chromium") or shutil.which("chromium-browser"), shutil.which("chromedriver")
    if chromium is None or driver_path is None:
        pytest.skip("chromium and chromedriver are not installed (apt-get install chromium chromium-driver)")
    webdriver = pytest.importorskip("selenium.webdriver")
    from selenium.webdriver.chrome.service import Service

    class Quiet(http.server.SimpleHTTPRequestHandler):
        def log_message(self, *args: object) -> None:
            pass

    server = http.server.ThreadingHTTPServer(("127.0.0.1", 0), functools.partial(Quiet, directory=str(site)))
    threading.Thread(target=server.serve_forever, daemon=True).start()
    profile = tempfile.mkdtemp(prefix="rip-opt-docs-")
    options = webdriver.ChromeOptions()
    options.binary_location = chromium
    for flag in ("--headless", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage", "--no-first-run",
                 "--disable-background-networking", f"--user-data-dir={profile}", "--window-size=1400,1000"):
        options.add_argument(flag)
    options.set_capability("goog:loggingPrefs", {"browser": "ALL"})
    driver = webdriver.Chrome(service=Service(executable_path=driver_path), options=options)
    try:
        for page in ("api/belief/", "scenarios/replan_occluded/"):
            driver.get(f"http://127.0.0.1:{server.server_address[1]}/{page}")
            marked = driver.execute_script("return document.querySelectorAll('.arithmatex').length")
            assert marked > 0
            deadline = time.monotonic() + 30
            rendered = 0
            while time.monotonic() < deadline:
                rendered = driver.execute_script(
                    "return document.querySelectorAll('.arithmatex mjx-container').length")
                if rendered >= marked:
                    break
                time.sleep(0.2)
            assert rendered >= marked, (page, rendered, marked)
            errors = driver.execute_script("return document.querySelectorAll('mjx-merror').length")
            assert errors == 0, page
            failed = [e for e in driver.get_log("browser") if e["level"] in ("SEVERE", "ERROR")]
            assert failed == [], failed
    finally:
        driver.quit()
        server.shutdown()
        shutil.rmtree(profile, ignore_errors=True)


def test_scenarios_index_has_a_gallery(site: Path) -> None:
    html = (site / "scenarios" / "index.html").read_text(encoding="utf-8")
    for name in rip_opt.builtin_scenarios():
        assert re.search(rf'<a href="{name}/"><img alt="{name}" src="{name}.png"', html), name
