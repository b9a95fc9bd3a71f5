"""MkDocs hook: one page per built-in scenario, each with its figure drawn at build time.

``on_config`` lists every built-in scenario (``rip_opt.builtin_scenarios()``) under "Scenarios" in the
navigation; ``on_files`` draws ``scenarios/<name>.png`` with :func:`rip_opt.viz.plot_scenario` and, for a
scenario without a hand-written ``scenarios/<name>.md``, generates a page from the scenario's own
description, so a new built-in scenario can never be left without a page.  Likewise a public name
(``rip_opt.__all__``, ``rip_opt.viz.__all__``) that no ``docs/api/*.md`` page lists yet gets its entry on
a generated page "More public names".  ``on_page_markdown`` fills the Scenarios index's gallery (every
scenario's figure, linked to its page); ``on_page_content`` drops the Sphinx roles of the docstrings
from the rendered reference.
"""

from __future__ import annotations

import io
import os
import re
from typing import Any

os.environ.setdefault("MPLBACKEND", "Agg")


def _scenarios() -> list[str]:
    import rip_opt

    return list(rip_opt.builtin_scenarios())


def _unlisted_names(docs_dir: str) -> list[str]:
    """``module.name`` of the public names no API page lists with a ``::: module.name`` line."""
    import glob

    import rip_opt
    import rip_opt.viz

    listed = set()
    for page in glob.glob(os.path.join(docs_dir, "api", "*.md")):
        with open(page, encoding="utf-8") as handle:
            listed |= {line[4:].strip().rsplit(".", 1)[-1] for line in handle if line.startswith("::: ")}
    out = []
    for package, names in ((rip_opt, rip_opt.__all__), (rip_opt.viz, rip_opt.viz.__all__)):
        for name in names:
            module = getattr(getattr(package, name), "__module__", None) or package.__name__
            if name not in listed:
                out.append(f"{module}.{name}")
    return sorted(out)


_MORE = "api/more.md"


def on_config(config: Any) -> Any:
    unlisted = _unlisted_names(config["docs_dir"])
    config["extra"]["_rip_opt_unlisted"] = unlisted
    for item in config["nav"]:
        if isinstance(item, dict) and "Scenarios" in item:
            item["Scenarios"] = ["scenarios/index.md"] + [{name: f"scenarios/{name}.md"} for name in _scenarios()]
        if isinstance(item, dict) and "API reference" in item and unlisted:
            item["API reference"].append({"More public names": _MORE})
    return config


def _figure(name: str) -> bytes:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    import rip_opt
    from rip_opt.viz import plot_scenario

    fig = plot_scenario(rip_opt.load_scenario(name))
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=80)
    plt.close(fig)
    return buffer.getvalue()


def _generated_page(name: str) -> str:
    import rip_opt

    scenario = rip_opt.load_scenario(name)
    objects = ", ".join(o.name for o in scenario.objects)
    return (f"# `{name}`\n\n{scenario.description}\n\n![The {name} scenario]({name}.png)\n\n"
            f"Task: `{scenario.task}`. Objects: {objects}. Regions: {', '.join(scenario.region_names)}.\n\n"
            f"```bash\nrip-opt show {name} -o {name}.png\nrip-opt run {name} --out out --html {name}.html\n```\n")


def on_files(files: Any, config: Any) -> Any:
    from mkdocs.structure.files import File

    for name in _scenarios():
        files.append(File.generated(config, f"scenarios/{name}.png", content=_figure(name)))
        if files.get_file_from_path(f"scenarios/{name}.md") is None:
            files.append(File.generated(config, f"scenarios/{name}.md", content=_generated_page(name)))
    unlisted = config["extra"].get("_rip_opt_unlisted", [])
    if unlisted:
        body = "# More public names\n\nPublic names not yet placed on a topic page.\n\n"
        body += "\n".join(f"::: {target}\n" for target in unlisted)
        files.append(File.generated(config, _MORE, content=body))
    return files


_ROLE = re.compile(r":(?:class|func|meth|mod|data|attr|exc|obj):(?=<code>)")


_GALLERY = "<!-- The build hook (docs/_hooks/scenarios.py) puts one figure per built-in scenario here. -->"


def on_page_markdown(markdown: str, page: Any, config: Any, files: Any) -> str:
    """The Scenarios index: a gallery of every built-in scenario's figure, each linking to its page."""
    if page.file.src_uri != "scenarios/index.md" or _GALLERY not in markdown:
        return markdown
    import rip_opt

    rows = ["| | | |", "| --- | --- | --- |"]
    cells = []
    for name, description in rip_opt.builtin_scenarios().items():
        short = description.split(": ")[0].split("; ")[0].rstrip(".")
        cells.append(f"[![{name}]({name}.png)]({name}.md)<br>[`{name}`]({name}.md): {short}")
    while len(cells) % 3:
        cells.append("")
    rows += ["| " + " | ".join(cells[k:k + 3]) + " |" for k in range(0, len(cells), 3)]
    return markdown.replace(_GALLERY, "\n".join(rows))


def on_page_content(html: str, page: Any, config: Any, files: Any) -> str:
    """Drop the Sphinx roles (``:class:``, ``:func:``…) the docstrings use; the name stays as code."""
    return _ROLE.sub("", html)
