"""JupyterLab: the out-of-plane explorer's 3D view (plotly's WebGL scatter3d) draws offline, with
no console error, and its time slider moves the tether."""
from __future__ import annotations


import nbformat
import pytest
from conftest import external, record_latency, screenshot, serve_lab
from explorer_page import PLOT, check_view3d, error_texts

CELL = "from tetherlib.views import view3d\nview3d.out_of_plane_explorer()"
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
    check_view3d(page, "JupyterLab", "lab_view3d", record_latency, screenshot)
    assert not problems, problems
    assert external(page.context.requests, {lab3d["port"]}) == []
