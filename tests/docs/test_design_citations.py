"""Every citation of the design record points at a page and a section that exist.

The code, the README and the documentation cite the design as ``docs/concepts/<page>.md#<anchor>``;
the anchor is the id mkdocs' ``toc`` extension gives the heading (its default slug).  This test
parses every such citation in ``rip_opt/``, ``formulations/``, ``README.md`` and ``docs/`` and checks
both.  A second test makes sure the old "DESIGN §N" citations, which named a file that is not in the
repository, are gone from the files this repository's design record covers.
"""

from __future__ import annotations

import re
from pathlib import Path

import pytest
from markdown.extensions.toc import slugify

ROOT = Path(__file__).resolve().parents[2]
CITATION = re.compile(r"docs/concepts/([A-Za-z0-9_-]+\.md)#([A-Za-z0-9_-]+)")
HEADING = re.compile(r"^(#{1,6})\s+(.+?)\s*#*\s*$")
#: Files still citing "DESIGN §N" that are being rewritten elsewhere (the agent/world split);
#: delete an entry once its file cites docs/concepts/ pages.
PENDING: set[str] = set()


def _sources() -> list[Path]:
    files = [ROOT / "README.md"]
    for folder, pattern in (("rip_opt", "*.py"), ("formulations", "*.py"), ("docs", "*.md")):
        files += sorted(p for p in (ROOT / folder).rglob(pattern)
                        if "formulations" not in p.relative_to(ROOT).parts[1:2] or folder != "rip_opt")
    return files


def _anchors(page: Path) -> set[str]:
    anchors: set[str] = set()
    fenced = False
    for line in page.read_text(encoding="utf-8").splitlines():
        if line.lstrip().startswith(("```", "~~~")):
            fenced = not fenced
            continue
        match = None if fenced else HEADING.match(line)
        if match:
            text = re.sub(r"[`*_]", "", match.group(2))
            anchors.add(slugify(text, "-"))
    return anchors


def _citations() -> list[tuple[str, int, str, str]]:
    found = []
    for path in _sources():
        for number, line in enumerate(path.read_text(encoding="utf-8").splitlines(), start=1):
            for page, anchor in CITATION.findall(line):
                found.append((str(path.relative_to(ROOT)), number, page, anchor))
    return found


def test_there_are_citations_to_check() -> None:
    assert len(_citations()) >= 50


@pytest.mark.parametrize(("where", "line", "page", "anchor"), _citations(),
                         ids=lambda v: str(v))
def test_every_citation_names_an_existing_page_and_section(where: str, line: int, page: str, anchor: str) -> None:
    target = ROOT / "docs" / "concepts" / page
    assert target.is_file(), f"{where}:{line} cites docs/concepts/{page}, which does not exist"
    anchors = _anchors(target)
    assert anchor in anchors, f"{where}:{line} cites #{anchor}, not a section of {page}: {sorted(anchors)}"


def test_no_citation_of_a_design_file_that_is_not_here() -> None:
    stale = []
    for path in _sources():
        rel = str(path.relative_to(ROOT))
        if rel in PENDING:
            continue
        for number, line in enumerate(path.read_text(encoding="utf-8").splitlines(), start=1):
            if "DESIGN §" in line or "DESIGN.md" in line:
                stale.append(f"{rel}:{number}")
    assert not stale, f"cite a docs/concepts/ page instead: {stale}"
