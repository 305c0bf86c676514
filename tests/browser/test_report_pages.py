"""The HTML report in a browser: every page loads with its title, every image is decoded, no
widget repr or path repr is left, and nothing is requested from the network.

The report is built by a small reproduce run (three notebooks) into a temporary folder; set
``TETHERLIB_REPORT=results/report`` to check the report of a full ``make reproduce`` instead.
"""
from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest
from conftest import ROOT, external, screenshot

#: a small run that still has a paper-vs-ours table, a statements table, a widget cell and figures
SUBSET = ("02_", "05_", "11_")
RESIDUE = re.compile(r"VBox\(|HBox\(|interactive\(children|PosixPath\(|Output\(\)|\d+%\||\{[A-Za-z_]\w*\}")


@pytest.fixture(scope="module")
def report(tmp_path_factory) -> Path:
    given = os.environ.get("TETHERLIB_REPORT")
    if given:
        return Path(given).resolve()
    out = tmp_path_factory.mktemp("reproduce")
    cmd = [sys.executable, "-m", "tetherlib", "reproduce", "--out", str(out),
           "-p", "anim_path", repr(str(out / "explorer.gif"))]
    for name in SUBSET:
        cmd += ["--only", name]
    run = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=900)
    assert run.returncode == 0, run.stdout[-2000:] + run.stderr[-2000:]
    return out / "report"


def _pages(report: Path) -> list[Path]:
    return sorted(p for p in report.glob("*.html") if p.name != "index.html")


def _check_page(page, path: Path) -> str:
    """Load ``path``; its images decoded, no residue; returns the page's title."""
    page.goto(path.as_uri())
    page.wait_for_load_state("load")
    images = page.evaluate("() => Array.from(document.images).map(i => [i.currentSrc.slice(0, 60), "
                           "i.complete && i.naturalWidth > 0])")
    assert all(ok for _, ok in images), f"{path.name}: images not decoded: {[s for s, ok in images if not ok]}"
    text = page.inner_text("body")
    assert not RESIDUE.findall(text), f"{path.name}: {sorted(set(RESIDUE.findall(text)))}"
    return page.title()


def test_index_links_every_page_and_shows_every_figure(report, page):
    index = report / "index.html"
    _check_page(page, index)
    links = page.eval_on_selector_all("table a[href$='.html']", "els => els.map(a => [a.getAttribute('href'), a.textContent])")
    pages = {p.name for p in _pages(report)}
    assert pages and {href for href, _ in links} == pages
    figures = sorted((report.parent / "figures").glob("*.png"))
    thumbs = page.eval_on_selector_all(".gallery img", "els => els.map(i => i.naturalWidth)")
    assert figures and len(thumbs) == len(figures) and all(w > 0 for w in thumbs)
    for href in page.eval_on_selector_all(".gallery a", "els => els.map(a => a.getAttribute('href'))"):
        assert (report / href).resolve().is_file(), href
    assert page.locator("table").count() >= 2, "no result table on the index"
    screenshot(page, "report_index")
    assert external(page.context.requests) == []


def test_every_page_loads_with_its_title_and_no_residue(report, page):
    page.goto((report / "index.html").as_uri())
    titles = dict(page.eval_on_selector_all("table a[href$='.html']", "els => els.map(a => [a.getAttribute('href'), a.textContent])"))
    for path in _pages(report):
        assert _check_page(page, path) == titles[path.name]
        assert page.locator("h1").first.inner_text().strip().rstrip("¶").strip() == titles[path.name]
        screenshot(page, f"report_{path.stem}")
    assert external(page.context.requests) == []
