"""``python -m tetherlib app``: the Voila app serves the explorer on 127.0.0.1 behind a token,
redraws when S0, N and the crossing change, speaks the reader's words, offers its animation as a
download without writing a file, shows labels that fit, stops with its kernel on Ctrl-C, and draws
its 3D tab (plotly's WebGL scene) offline, its time slider moving the tether, and runs it with J2."""
from __future__ import annotations

import base64
import re
import signal
import socket
import subprocess
import sys
import time
import urllib.error
import urllib.request

import psutil
import pytest
from conftest import external, free_port, record_latency, screenshot, start, stop, wait_listening
from explorer_page import (BOX3D, EXPLORER, PLOT, check_view3d, cut_texts, drag_s0, drawn_3d, error_texts, figure_hash,
                           select_n, select_option, status_text, wait_figure)


@pytest.fixture()
def app(tmp_path):
    port = free_port()
    log = tmp_path / "app.log"
    cmd = [sys.executable, "-m", "tetherlib", "app", "--no-browser", "--port", str(port)]
    proc = start(cmd, log, cwd=tmp_path)
    try:
        wait_listening(port, proc, log, timeout=120)
        t0 = time.monotonic()
        while not (m := re.search(r"open (http://\S+)", log.read_text())) and time.monotonic() - t0 < 30:
            time.sleep(0.2)
        assert m, f"the app printed no URL:\n{log.read_text()}"
        yield {"proc": proc, "port": port, "url": m.group(1), "log": log, "cwd": tmp_path}
    finally:
        stop(proc)


def test_app_url_is_local_and_needs_its_token(app):
    assert re.fullmatch(rf"http://127\.0\.0\.1:{app['port']}/\?token=[\w-]{{20,}}", app["url"]), app["url"]
    try:  # without the token the app is not served: a redirect to the login page, or a refusal
        with urllib.request.urlopen(f"http://127.0.0.1:{app['port']}/", timeout=60) as reply:
            final = reply.geturl()
    except urllib.error.HTTPError as err:
        final = f"HTTP {err.code}"
    assert "/login" in final or final.startswith("HTTP 40"), final


def test_explorer_app_redraws_on_s0_and_n_and_stops_on_ctrl_c(app, page):
    token = app["url"].rsplit("=", 1)[1]
    servers = psutil.Process(app["proc"].pid).children(recursive=True)
    assert servers and not [c for c in servers if token in " ".join(c.cmdline())]  # not shown by ps
    page.goto(app["url"], wait_until="commit", timeout=240_000)  # Voila runs the notebook first
    wait_figure(page, 240)
    assert page.title() == "tetherlib explorer: a tether with a crawler"
    assert not error_texts(page), error_texts(page)
    first = figure_hash(page)
    screenshot(page, "app_initial")

    before, after, latency = drag_s0(page, 40)
    assert before != after, f"the S0 readout did not move ({before})"
    assert figure_hash(page) != first
    record_latency("Voila app", f"S0 {before} -> {after} m", latency)

    second = figure_hash(page)
    previous, latency = select_n(page, 21)
    assert figure_hash(page) != second
    record_latency("Voila app", f"N {previous} -> 21", latency)

    assert not error_texts(page), error_texts(page)
    assert "failed" not in status_text(page), status_text(page)
    screenshot(page, "app_changed")
    assert external(page.context.requests, {app["port"]}) == []

    # crawlers held at a joint by a fold: how often, the joint and the reason, in the reader's words
    select_option(page, "crossing", "paper")  # N = 21: the printed map folds the tether (and blows up)
    status = status_text(page)
    assert re.search(r"held (\d+ times )?by a fold of the tether \(?(first )?at joint \d+, t = [\d.]+ s: it ", status), status
    screenshot(page, "app_paper_map")
    select_option(page, "crossing", "plastic")
    select_n(page, 101)
    status = status_text(page)
    assert re.search(r"reached the (mother|subsatellite) at t = [\d.]+ s; held (\d+ times )?by a fold of the tether.*"
                     r"the plastic map leaves it no speed past the joint", status), status
    assert re.search(r"; \d+ joint crossings?$", status) and not re.search(r"\b1 joint crossings", status), status
    assert not re.search(r"\.result|exception|partial result", status), status

    # the animation: shown and offered as a download, built in memory (no file where the server runs)
    page.locator(f"{EXPLORER} button", has_text="animation").first.click()
    link = page.locator(f"{EXPLORER} a[download]").first
    link.wait_for(state="visible", timeout=240_000)
    href = link.get_attribute("href")
    assert href.startswith("data:image/gif;base64,") and link.get_attribute("download").endswith(".gif")
    assert base64.b64decode(href.split(",", 1)[1])[:6] == b"GIF89a"
    gif = page.locator(f"{EXPLORER} .widget-image").first
    assert gif.evaluate("i => i.complete && i.naturalWidth > 0 && i.clientWidth == i.naturalWidth")  # not stretched
    with page.expect_download() as download:
        link.click()
    assert download.value.suggested_filename == link.get_attribute("download")
    screenshot(page, "app_animation")
    assert sorted(p.name for p in app["cwd"].iterdir()) == ["app.log"], list(app["cwd"].iterdir())

    # the tabs beyond the paper: each simulates when first opened and shows its own figure
    for title, name in (("elastic tether", "app_elastic"), ("slack tether", "app_slack"), ("driven climber", "app_climber")):
        page.get_by_role("tab", name=title).click()
        panel = page.locator(".widget-tab-contents > .widget-vbox:visible, .lm-TabPanel-stackedPanel > .widget-vbox:visible").first
        img = panel.locator(".widget-output img")
        img.wait_for(state="visible", timeout=240_000)
        assert img.evaluate("i => i.complete && i.naturalWidth > 0")
        assert "invalid setting" not in panel.inner_text() and "failed" not in panel.inner_text()
        assert not error_texts(page), error_texts(page)
        # every label and button shows its whole text (the direction buttons were cut)
        assert not cut_texts(panel.locator("button, label, .widget-label")), cut_texts(panel.locator("button, label"))
        screenshot(page, name)
    # and every slider keeps a track to drag (a long description left one none)
    tracks = panel.locator(".widget-slider .noUi-target").evaluate_all("els => els.map(e => e.clientWidth)")
    assert tracks and min(tracks) >= 100, tracks
    assert "pause at (m from the mother)" in panel.inner_text()
    assert "up: subsatellite to mother" in panel.locator("button").all_inner_texts()

    page.close()
    survivors = stop(app["proc"], sig=signal.SIGINT)  # what Ctrl-C in the terminal sends
    assert app["proc"].returncode == 0, app["log"].read_text()[-2000:]
    assert survivors == [], f"still running after Ctrl-C: {survivors}"
    assert "stopping" in app["log"].read_text()


@pytest.mark.parametrize("args, message", [
    (["--port", "70000"], "--port=70000 must be in 0..65535"),
    (["--token", " "], "--token="),
    (["--cull-interval", "0"], "--cull-interval=0 must be >= 1"),
    (["--max-kernels", "-1"], "--max-kernels=-1 must be >= 0"),
])
def test_bad_options_get_one_line(args, message):
    run = subprocess.run([sys.executable, "-m", "tetherlib", "app", "--no-browser", *args],
                         capture_output=True, text=True, timeout=120)
    assert run.returncode == 2 and message in run.stderr and len(run.stderr.strip().splitlines()) == 1, run.stderr


def test_a_port_in_use_is_reported(tmp_path):
    with socket.socket() as busy:
        busy.bind(("127.0.0.1", 0))
        busy.listen()
        port = busy.getsockname()[1]
        run = subprocess.run([sys.executable, "-m", "tetherlib", "app", "--no-browser", "--port", str(port)],
                             capture_output=True, text=True, timeout=120, cwd=tmp_path)
    assert run.returncode == 2 and run.stderr.strip() == (
        f"tetherlib app: error: --port={port} is in use on 127.0.0.1; give another or leave it out"), run.stderr
    assert "open http" not in run.stdout


def test_app_3d_tab_draws_offline_and_its_time_slider_moves_the_tether(app, page):
    problems = []
    page.on("console", lambda m: problems.append(f"console {m.type}: {m.text}") if m.type == "error" else None)
    page.on("pageerror", lambda e: problems.append(f"page error: {e}"))
    page.goto(app["url"], wait_until="commit", timeout=240_000)  # Voila runs the notebook first
    wait_figure(page, 240)
    assert page.locator(PLOT).count() == 0  # the 3D tab simulates (and builds its figure) when opened
    opened = time.perf_counter()
    page.get_by_role("tab", name="out of the plane (3D)").click()
    # the WebGL canvas of the scatter3d scene, with the 21 particles in its first trace
    page.wait_for_selector(f"{PLOT} .gl-container canvas", timeout=240_000)
    page.wait_for_function(f"() => {{ const gd = document.querySelector({PLOT!r});"
                           " return gd && gd.data && gd.data[0].x && gd.data[0].x.length === 21; }",
                           timeout=240_000)
    record_latency("Voila app", "3D tab first run and view", time.perf_counter() - opened)
    check_view3d(page, "Voila app", "app_view3d", record_latency, screenshot)
    assert page.locator(PLOT).first.bounding_box()["width"] > 300  # sized in a visible tab, not collapsed

    # J2: the inclination is greyed out until the checkbox is ticked, then a run says it had J2
    inclination = page.locator(f'{BOX3D} .widget-text:has(label:text-is("inclination (deg)")) input').first
    j2 = page.locator(f"{BOX3D} .widget-checkbox input[type=checkbox]").first
    assert inclination.is_disabled() and "J2 only" in page.locator(BOX3D).first.inner_text()
    j2.check()
    page.wait_for_function("(el) => !el.disabled", arg=inclination.element_handle(), timeout=30_000)
    inclination.fill("51.6")
    inclination.press("Enter")  # a FloatText sends its value on Enter (or on leaving it)
    status = page.locator(f"{BOX3D} > .widget-html").first
    page.wait_for_function("(el) => el.innerText.includes('-5.00 deg/day')",  # the note: the new inclination's rate
                           arg=page.locator(BOX3D).first.element_handle(), timeout=30_000)
    clicked = time.perf_counter()
    page.locator(f"{BOX3D} button", has_text="Run").first.click()
    page.wait_for_function("(el) => el.innerText.includes('J2 on')", arg=status.element_handle(), timeout=240_000)
    record_latency("Voila app", "3D view J2 run", time.perf_counter() - clicked)
    text = status.inner_text()
    assert "crawler" in text and "J2 on, inclination 51.6 deg" in text and "deg/day" in text, text
    assert "invalid" not in text and "failed" not in text, text
    page.locator(PLOT).first.scroll_into_view_if_needed()
    page.wait_for_timeout(500)  # the GL scene paints on the next frames
    assert drawn_3d(page)["title"].startswith("t = 0 s")  # the new run, from its start
    assert not cut_texts(page.locator(f"{BOX3D} label, {BOX3D} .widget-label")), \
        cut_texts(page.locator(f"{BOX3D} label, {BOX3D} .widget-label"))
    screenshot(page, "app_view3d_j2")
    assert not error_texts(page), error_texts(page)
    assert not problems, problems
    assert external(page.context.requests, {app["port"]}) == []
