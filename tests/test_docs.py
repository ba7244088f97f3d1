"""The README and the manual: every relative link resolves to a file of the checkout, every page
is in the site's navigation, and the README stays a front door (at most 300 lines)."""

from __future__ import annotations

import importlib
import json
import re
from pathlib import Path

from tests.serving import ROOT

DOCS = ROOT / "docs"
_LINK = re.compile(r"\]\(([^)#\s]+)(#[^)\s]*)?\)")


def _links(page: Path) -> list[str]:
    text = re.sub(r"```.*?```", "", page.read_text(encoding="utf-8"), flags=re.S)  # code blocks hold no links
    return [m.group(1) for m in _LINK.finditer(text) if not re.match(r"[a-z]+:", m.group(1))]


def test_every_relative_link_of_the_readme_and_the_manual_resolves():
    pages = [ROOT / "README.md", *sorted(DOCS.rglob("*.md"))]
    missing = [(str(p.relative_to(ROOT)), link) for p in pages for link in _links(p) if not (p.parent / link).exists()]
    assert not missing, missing


def test_every_manual_page_is_in_the_site_navigation():
    nav = (ROOT / "mkdocs.yml").read_text(encoding="utf-8")
    pages = [p.relative_to(DOCS).as_posix() for p in DOCS.rglob("*.md")]
    assert [p for p in pages if p not in nav] == []


def test_the_readme_is_a_front_door():
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    assert len(readme.splitlines()) <= 300
    for heading in ("## Two commands", "## The command line", "## Python API", "## REST", "## Layout", "## Security"):
        assert heading in readme


def test_the_manuals_python_session_is_the_readmes():
    block = re.compile(r"```python\n(.*?)```", re.S)
    readme = (ROOT / "README.md").read_text(encoding="utf-8").split("## Python API", 1)[1].split("\n## ", 1)[0]
    assert block.findall(readme)[0] in block.findall((DOCS / "python.md").read_text(encoding="utf-8"))


RENDERERS = {
    "methods": ("bench.bench_methods", "page_table"),
    "world": ("bench.bench_world", "page_tables"),
    "verification": ("bench.bench_verification", "page_table"),
}  # a results file's kind -> the function that renders its table


def test_results_pages_show_the_tables_their_results_files_give():
    """Each results file under docs/results/ is cited by a page, and every page that cites it shows
    the table rendered from the file's runs, cell for cell (a hand-edited figure fails here)."""
    files = sorted((DOCS / "results").glob("*.json"))
    assert files, "no results files"
    pages = {p: p.read_text(encoding="utf-8") for p in DOCS.rglob("*.md")}
    for f in files:
        doc = json.loads(f.read_text(encoding="utf-8"))
        assert {"command", "date", "load", "runs"} <= set(doc), f.name
        module, function = RENDERERS[doc["kind"]]
        table = getattr(importlib.import_module(module), function)(doc["runs"])  # at call time: it loads the simulator
        citing = [p for p, text in pages.items() if f"results/{f.name}" in text]
        assert citing, f"no page cites docs/results/{f.name}"
        for p in citing:
            assert table in pages[p], f"{p.relative_to(ROOT)} does not show the table of {f.name}:\n{table}"
