"""JupyterLab: the explorer notebook, run on a copy, redraws when S0 and N change."""
from __future__ import annotations

import hashlib
import shutil

import pytest
from conftest import ROOT, external, record_latency, screenshot, serve_lab
from explorer_page import drag_s0, error_texts, figure_hash, select_n, status_text, wait_figure

NOTEBOOK = ROOT / "notebooks" / "05_explorer.ipynb"


@pytest.fixture()
def lab(tmp_path):
    """JupyterLab on 127.0.0.1 with a token, serving a temporary folder with a copy of the notebook."""
    work = tmp_path / "work"
    (work / "notebooks").mkdir(parents=True)
    shutil.copy2(NOTEBOOK, work / "notebooks" / NOTEBOOK.name)
    with serve_lab(tmp_path, work) as server:
        yield server


def _digest(path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def test_explorer_in_jupyterlab_redraws_on_s0_and_n(lab, page):
    stored = _digest(NOTEBOOK)
    page.goto(f"http://127.0.0.1:{lab['port']}/lab/tree/notebooks/{NOTEBOOK.name}?token={lab['token']}")
    page.wait_for_function(
        "() => { const w = window.jupyterapp && window.jupyterapp.shell.currentWidget;"
        " const k = w && w.sessionContext && w.sessionContext.session && w.sessionContext.session.kernel;"
        " return k && k.status === 'idle'; }", timeout=180_000)
    ok = page.evaluate("() => window.jupyterapp.commands.execute('notebook:run-all-cells')")
    assert ok, "run all cells reported a failing cell:\n" + "\n".join(error_texts(page))[-3000:]
    wait_figure(page, 180)
    assert not error_texts(page), error_texts(page)
    first = figure_hash(page)
    screenshot(page, "lab_explorer_initial")

    before, after, latency = drag_s0(page, 40)
    assert before != after, f"the S0 readout did not move ({before})"
    assert figure_hash(page) != first
    record_latency("JupyterLab", f"S0 {before} -> {after} m", latency)

    second = figure_hash(page)
    previous, latency = select_n(page, 21)
    assert figure_hash(page) != second
    record_latency("JupyterLab", f"N {previous} -> 21", latency)

    assert not error_texts(page), error_texts(page)
    assert "failed" not in status_text(page), status_text(page)
    screenshot(page, "lab_explorer_changed")
    assert external(page.context.requests, {lab["port"]}) == []
    assert _digest(NOTEBOOK) == stored, "JupyterLab wrote into notebooks/"
