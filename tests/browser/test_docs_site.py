"""The documentation site in a browser: every page opens with its math rendered (no raw ``$$``,
``\\frac`` or ``\\begin`` left in the visible text, no MathJax error), every image decoded, every
local link answered, no request leaving 127.0.0.1 and no console error.

The site is built from the stored notebooks into a temporary folder (``python -m tetherlib docs``)
and served by a ``http.server`` started and stopped here; set ``TETHERLIB_SITE=results/site`` to
check the site of a ``make reproduce`` or ``make docs`` instead. ``TETHERLIB_SCREENSHOTS=DIR``
saves the landing page, the model and a notebook page.
"""
from __future__ import annotations

import os
import subprocess
import sys
import urllib.request
from pathlib import Path
from urllib.parse import urljoin, urldefrag, urlparse

import pytest
from conftest import ROOT, external, free_port, screenshot, start, stop, wait_listening

RAW_TEX = ("$$", "\\frac", "\\begin{", "\\mathbf", "\\(", "\\[")
MATH_DONE = """() => {
  if (!document.querySelector('.math')) return true;
  const H = window.MathJax && window.MathJax.Hub;
  return !!(H && window.MathJax.isReady && H.queue.pending === 0 && H.queue.running === 0
            && document.querySelectorAll('.MathJax, .MathJax_Display, .MathJax_CHTML').length > 0);
}"""


@pytest.fixture(scope="module")
def site(tmp_path_factory) -> Path:
    given = os.environ.get("TETHERLIB_SITE")
    if given:
        return Path(given).resolve()
    out = tmp_path_factory.mktemp("docs") / "site"
    run = subprocess.run([sys.executable, "-m", "tetherlib", "docs", "--out", str(out),
                          "--executed", str(out.parent / "none")], cwd=ROOT, capture_output=True, text=True,
                         timeout=900)
    assert run.returncode == 0, run.stdout[-3000:] + run.stderr[-3000:]
    return out


@pytest.fixture(scope="module")
def server(site, tmp_path_factory):
    port = free_port()
    log = tmp_path_factory.mktemp("http") / "http.log"
    proc = start([sys.executable, "-m", "http.server", str(port), "--bind", "127.0.0.1",
                  "--directory", str(site)], log)
    try:
        wait_listening(port, proc, log)
        yield f"http://127.0.0.1:{port}/", port
    finally:
        stop(proc)


def _pages(site: Path) -> list[str]:
    return sorted(str(p.relative_to(site)) for p in site.rglob("*.html") if p.relative_to(site).parts[0] != "_static")


def test_the_site_has_every_part(site):
    pages = _pages(site)
    notebooks = sorted(p.stem for p in (ROOT / "notebooks").glob("*.ipynb"))
    assert {f"notebooks/{name}.html" for name in notebooks} <= set(pages)  # every notebook, by glob
    assert {"index.html", "model.html", "readme.html", "api.html", "search.html"} <= set(pages)
    assert any(p.startswith("generated/tetherlib.SimulationResult") for p in pages)  # the API from docstrings


def test_every_page_renders_offline(browser, page, site, server):
    base, port = server
    errors, failed = [], []
    page.on("console", lambda m: errors.append(f"{page.url}: {m.text}") if m.type == "error" else None)
    page.on("pageerror", lambda e: errors.append(f"{page.url}: {e}"))
    page.on("response", lambda r: failed.append(f"{r.status} {r.url}") if r.status >= 400 else None)
    links, problems = set(), []
    for rel in _pages(site):
        url = urljoin(base, rel)
        page.goto(url, wait_until="load")
        page.wait_for_function(MATH_DONE, timeout=60_000)
        text = page.evaluate("document.body.innerText")
        for raw in RAW_TEX:
            if raw in text:
                i = text.index(raw)
                problems.append(f"{rel}: raw {raw!r} in the text: ...{text[max(0, i - 60):i + 60]!r}...")
        if page.locator(".MathJax_Error, .merror").count() or "Math Processing Error" in text:
            problems.append(f"{rel}: a MathJax error")
        broken = page.evaluate("""() => Array.from(document.images)
            .filter(i => !(i.complete && i.naturalWidth > 0)).map(i => i.src)""")
        problems += [f"{rel}: image not decoded: {src}" for src in broken]
        for href in page.evaluate("() => Array.from(document.querySelectorAll('a[href]')).map(a => a.href)"):
            if urlparse(href).hostname == "127.0.0.1":
                links.add(urldefrag(href)[0])
    assert "MathJax" in (site / "model.html").read_text()  # the model's page has math to render
    for link in sorted(links):  # every local link answers
        try:
            with urllib.request.urlopen(link, timeout=10) as resp:
                assert resp.status == 200
        except Exception as err:  # noqa: BLE001 -- listed below
            problems.append(f"link {link}: {err}")
    assert not problems, "\n".join(problems[:40])
    assert not failed, failed[:20]
    assert not errors, errors[:20]
    assert not external(browser.requests, allowed_ports=(port,)), external(browser.requests, (port,))[:20]


def test_screenshots_of_the_landing_page_the_model_and_a_notebook(page, server):
    base, _ = server
    for rel, name in (("index.html", "site_index"), ("model.html", "site_model"),
                      ("notebooks/02_fig2_fig3_S0_600.html", "site_notebook_02")):
        page.goto(urljoin(base, rel), wait_until="load")
        page.wait_for_function(MATH_DONE, timeout=60_000)
        assert page.locator("h1").count() >= 1
        screenshot(page, name)
