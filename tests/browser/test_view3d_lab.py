"""JupyterLab: the out-of-plane explorer's 3D view (plotly's WebGL scatter3d) draws offline, with
no console error, and its time slider moves the tether."""
from __future__ import annotations

import hashlib
import time

import nbformat
import pytest
from conftest import external, record_latency, screenshot, serve_lab
from explorer_page import error_texts

CELL = "from tetherlib.views import view3d\nview3d.out_of_plane_explorer()"
PLOT = ".js-plotly-plot"
#: the explorer box: the VBox that holds the 3D view
BOX = f".widget-vbox:has({PLOT})"


@pytest.fixture()
def lab3d(tmp_path):
    """JupyterLab on 127.0.0.1 with a token, serving a temporary folder with a one-cell notebook
    that builds the explorer (as notebook 17 does)."""
    work = tmp_path / "work"
    work.mkdir()
    nb = nbformat.v4.new_notebook(cells=[nbformat.v4.new_code_cell(CELL)])
    nb.metadata["kernelspec"] = {"name": "python3", "display_name": "Python 3", "language": "python"}
    nbformat.write(nb, work / "view3d.ipynb")
    with serve_lab(tmp_path, work) as server:
        yield server


def _drawn(page) -> dict:
    """What plotly drew: the tether trace's x, the title, and a hash of the plot's pixels."""
    state = page.evaluate(f"() => {{ const gd = document.querySelector({PLOT!r});"
                          " return {x: Array.from(gd.data[0].x), title: gd._fullLayout.title.text}; }")
    state["pixels"] = hashlib.sha256(page.locator(PLOT).first.screenshot()).hexdigest()
    return state


def test_3d_view_draws_offline_and_the_time_slider_moves_it(lab3d, page):
    problems = []
    page.on("console", lambda m: problems.append(f"console {m.type}: {m.text}") if m.type == "error" else None)
    page.on("pageerror", lambda e: problems.append(f"page error: {e}"))
    page.goto(f"http://127.0.0.1:{lab3d['port']}/lab/tree/view3d.ipynb?token={lab3d['token']}")
    page.wait_for_function(
        "() => { const w = window.jupyterapp && window.jupyterapp.shell.currentWidget;"
        " const k = w && w.sessionContext && w.sessionContext.session && w.sessionContext.session.kernel;"
        " return k && k.status === 'idle'; }", timeout=180_000)
    ok = page.evaluate("() => window.jupyterapp.commands.execute('notebook:run-all-cells')")
    assert ok, "run all cells reported a failing cell:\n" + "\n".join(error_texts(page))[-3000:]
    # the WebGL canvas of the scatter3d scene, with the 21 particles in its first trace
    page.wait_for_selector(f"{PLOT} .gl-container canvas", timeout=240_000)
    page.wait_for_function(f"() => {{ const gd = document.querySelector({PLOT!r});"
                           " return gd && gd.data && gd.data[0].x && gd.data[0].x.length === 21; }",
                           timeout=240_000)
    page.locator(PLOT).first.scroll_into_view_if_needed()
    page.wait_for_timeout(500)  # the GL scene paints on the next frames
    gl = page.evaluate(f"() => {{ const c = document.querySelector('{PLOT} .gl-container canvas');"
                       " return !!(c.getContext('webgl') || c.getContext('webgl2')) && c.width > 0; }")
    assert gl, "the 3D scene has no WebGL context"
    assert not error_texts(page), error_texts(page)
    status = page.locator(f"{BOX} > .widget-html").first.inner_text()
    assert "crawler" in status and "invalid" not in status and "failed" not in status, status
    first = _drawn(page)
    assert first["title"].startswith("t = 0 s"), first["title"]
    screenshot(page, "lab_view3d_initial")

    slider = page.locator(f"{BOX} .widget-slider").first
    slider.scroll_into_view_if_needed()
    box = slider.locator(".noUi-handle").first.bounding_box()
    x, y = box["x"] + box["width"] / 2, box["y"] + box["height"] / 2
    page.mouse.move(x, y)
    page.mouse.down()
    page.mouse.move(x + 150, y, steps=10)
    page.mouse.up()
    released = time.perf_counter()
    page.wait_for_function(f"(old) => {{ const gd = document.querySelector({PLOT!r});"
                           " return gd._fullLayout.title.text !== old; }", arg=first["title"], timeout=60_000)
    record_latency("JupyterLab", "3D view time slider", time.perf_counter() - released)
    page.wait_for_timeout(500)
    page.locator(PLOT).first.scroll_into_view_if_needed()
    moved = _drawn(page)
    assert moved["x"] != first["x"], "the tether did not move"
    assert moved["pixels"] != first["pixels"], "the 3D view's pixels did not change"
    assert moved["title"].split(",")[0] in page.locator(BOX).first.inner_text()  # the readout beside the slider
    screenshot(page, "lab_view3d_moved")
    assert not error_texts(page), error_texts(page)
    assert not problems, problems
    assert external(page.context.requests, {lab3d["port"]}) == []
