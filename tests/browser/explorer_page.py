"""Driving the explorer widget in a page (JupyterLab or Voila): find it, move S0, pick N, time it."""
from __future__ import annotations

import hashlib
import time

#: the explorer: the widget box that holds the S0 slider; its figure is the image in its output
EXPLORER = ".widget-vbox:has(.widget-slider)"
FIGURE = f"{EXPLORER} .widget-output img"
ERRORS = ("Traceback", "Error displaying widget", "model not found", "Exception")


def figure_hash(page) -> str:
    """SHA-256 of the explorer figure's image bytes (its data URL)."""
    return hashlib.sha256(page.locator(FIGURE).first.get_attribute("src").encode()).hexdigest()


def wait_figure(page, timeout_s: float) -> None:
    """Wait until the explorer shows a decoded figure, and bring it into view."""
    page.wait_for_selector(FIGURE, timeout=timeout_s * 1000)
    page.wait_for_function(f"() => {{ const i = document.querySelector({FIGURE!r}); "
                           "return i && i.complete && i.naturalWidth > 0; }", timeout=timeout_s * 1000)
    page.locator(EXPLORER).first.scroll_into_view_if_needed()


def _wait_new_figure(page, old_src: str, timeout_s: float) -> float:
    """Wait until the figure's image differs from ``old_src`` and is decoded; the time it happened."""
    page.wait_for_function(
        "([sel, old]) => { const i = document.querySelector(sel); "
        "return i && i.getAttribute('src') !== old && i.complete && i.naturalWidth > 0; }",
        arg=[FIGURE, old_src], timeout=timeout_s * 1000, polling="raf")
    return time.perf_counter()


def drag_s0(page, dx: float, timeout_s: float = 180.0) -> tuple[str, str, float]:
    """Drag the S0 slider's handle by ``dx`` pixels and release it.

    Returns
    -------
    (old readout, new readout, seconds from the release to the new image)
    """
    slider = page.locator(f"{EXPLORER} .widget-slider").first
    handle = slider.locator(".noUi-handle").first
    readout = slider.locator(".widget-readout").first
    before, old_src = readout.inner_text(), page.locator(FIGURE).first.get_attribute("src")
    slider.scroll_into_view_if_needed()  # JupyterLab scrolls inside the notebook panel
    box = handle.bounding_box()
    x, y = box["x"] + box["width"] / 2, box["y"] + box["height"] / 2
    page.mouse.move(x, y)
    page.mouse.down()
    page.mouse.move(x + dx, y, steps=8)
    page.mouse.up()
    released = time.perf_counter()
    shown = _wait_new_figure(page, old_src, timeout_s)
    return before, readout.inner_text(), shown - released


def select_n(page, value: int, timeout_s: float = 180.0) -> tuple[str, float]:
    """Choose N = ``value`` in the N selector; the previous choice and seconds to the new image."""
    return select_option(page, "N", str(value), timeout_s)


def select_option(page, label: str, value: str, timeout_s: float = 180.0) -> tuple[str, float]:
    """Choose ``value`` in the dropdown labelled ``label``; the previous choice and seconds to the
    new image."""
    select = page.locator(f'{EXPLORER} .widget-dropdown:has(label:text-is("{label}")) select').first
    before = select.locator("option:checked").inner_text()
    old_src = page.locator(FIGURE).first.get_attribute("src")
    select.select_option(label=value)
    chosen = time.perf_counter()
    return before, _wait_new_figure(page, old_src, timeout_s) - chosen


def cut_texts(locator) -> list[str]:
    """Texts of the elements of ``locator`` that do not fit in their box (shown cut or with ...)."""
    return [t for t in locator.evaluate_all(
        "els => els.filter(e => e.scrollWidth > e.clientWidth + 1).map(e => e.innerText)") if t.strip()]


def error_texts(page) -> list[str]:
    """Texts on the page that tell of an error: stderr/error outputs and widget failures."""
    texts = page.locator('[data-mime-type="application/vnd.jupyter.stderr"], .jp-OutputArea-output')
    return [t for t in texts.all_inner_texts() if any(e in t for e in ERRORS)]


def status_text(page) -> str:
    return page.locator(f"{EXPLORER} > .widget-html").first.inner_text()


#: the out-of-plane explorer's 3D view (plotly) and the widget box that holds it
PLOT = ".js-plotly-plot"
BOX3D = f".widget-vbox:has({PLOT})"


def drawn_3d(page) -> dict:
    """What plotly drew: the tether trace's x, the title, and a hash of the plot's pixels."""
    state = page.evaluate(f"() => {{ const gd = document.querySelector({PLOT!r});"
                          " return {x: Array.from(gd.data[0].x), title: gd._fullLayout.title.text}; }")
    state["pixels"] = hashlib.sha256(page.locator(PLOT).first.screenshot()).hexdigest()
    return state


def check_view3d(page, where: str, shot: str, record, screenshot) -> None:
    """The drawn 3D view (its first run done) has a WebGL context, a finished run's status and
    t = 0 in its title; dragging its time slider changes the tether's data, the plot's pixels and
    the title, and the readout beside the slider follows. ``record(where, control, seconds)`` and
    ``screenshot(page, name)`` are the suite's (``conftest``); the shots are ``shot``_initial, _moved."""
    page.locator(PLOT).first.scroll_into_view_if_needed()
    page.wait_for_timeout(500)  # the GL scene paints on the next frames
    gl = page.evaluate(f"() => {{ const c = document.querySelector('{PLOT} .gl-container canvas');"
                       " return !!(c.getContext('webgl') || c.getContext('webgl2')) && c.width > 0 && c.height > 0; }")
    assert gl, "the 3D scene has no WebGL context"
    assert not error_texts(page), error_texts(page)
    status = page.locator(f"{BOX3D} > .widget-html").first.inner_text()
    assert "crawler" in status and "invalid" not in status and "failed" not in status, status
    first = drawn_3d(page)
    assert first["title"].startswith("t = 0 s"), first["title"]
    screenshot(page, f"{shot}_initial")
    slider = page.locator(f"{BOX3D} .widget-slider").first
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
    record(where, "3D view time slider", time.perf_counter() - released)
    page.wait_for_timeout(500)
    page.locator(PLOT).first.scroll_into_view_if_needed()
    moved = drawn_3d(page)
    assert moved["x"] != first["x"], "the tether did not move"
    assert moved["pixels"] != first["pixels"], "the 3D view's pixels did not change"
    assert moved["title"].split(",")[0] in page.locator(BOX3D).first.inner_text()  # the readout beside the slider
    screenshot(page, f"{shot}_moved")
    assert not error_texts(page), error_texts(page)
