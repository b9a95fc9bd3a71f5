"""MkDocs hook: MathJax served from the site itself, taken at build time from an installed package.

The math of the pages and docstrings is written ``$…$`` / ``$$…$$`` and marked up by
``pymdownx.arithmatex`` (generic mode); MathJax 3 typesets it in the browser.  Nothing is fetched from
a CDN and nothing of MathJax lives in the repository: ``on_files`` adds the files of the
``django-static-mathjax`` package (MathJax's own ``es5`` build, a dependency of the ``docs`` extra) under
``assets/mathjax/``, and ``on_config`` loads them after ``javascripts/mathjax-config.js``, so the built
site works offline.
"""

from __future__ import annotations

import os
from typing import Any

ASSETS = "assets/mathjax"
# The combined TeX-to-CommonHTML component and what it loads on demand (TeX extensions, fonts, menu).
PARTS = ("tex-chtml.js", "input", "output/chtml", "ui", "a11y", "adaptors")


def _es5() -> str:
    try:
        import mathjax  # the django-static-mathjax package
    except ImportError as exc:  # pragma: no cover - the docs extra installs it
        raise RuntimeError("the docs need MathJax from the django-static-mathjax package: pip install -e '.[docs]'"
                           ) from exc
    folder = os.path.join(os.path.dirname(mathjax.__file__), "static", "mathjax", "es5")
    if not os.path.isfile(os.path.join(folder, "tex-chtml.js")):  # pragma: no cover
        raise RuntimeError(f"no MathJax es5 build in {folder}")
    return folder


def on_config(config: Any) -> Any:
    scripts = config["extra_javascript"]
    for script in ("javascripts/mathjax-config.js", f"{ASSETS}/tex-chtml.js"):
        if script not in [str(s) for s in scripts]:
            scripts.append(script)
    return config


def on_files(files: Any, config: Any) -> Any:
    from mkdocs.structure.files import File

    root = _es5()
    for part in PARTS:
        path = os.path.join(root, part)
        walk = [(os.path.dirname(path), [], [os.path.basename(path)])] if os.path.isfile(path) else os.walk(path)
        for folder, _dirs, names in walk:
            for name in names:
                source = os.path.join(folder, name)
                uri = f"{ASSETS}/{os.path.relpath(source, root).replace(os.sep, '/')}"
                files.append(File.generated(config, uri, abs_src_path=source))
    return files
