"""``python -m tetherlib app``: the Voila app serves the explorer on 127.0.0.1 behind a token,
redraws when S0 and N change, and stops with its kernel on Ctrl-C."""
from __future__ import annotations

import os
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
from explorer_page import drag_s0, error_texts, figure_hash, select_n, status_text, wait_figure


@pytest.fixture()
def app(tmp_path):
    port = free_port()
    log = tmp_path / "app.log"
    cmd = [sys.executable, "-m", "tetherlib", "app", "--no-browser", "--port", str(port)]
    env = dict(os.environ, TETHERLIB_APP_ANIMATION=str(tmp_path / "explorer.gif"))
    proc = start(cmd, log, env=env, cwd=tmp_path)
    try:
        wait_listening(port, proc, log, timeout=120)
        t0 = time.monotonic()
        while not (m := re.search(r"open (http://\S+)", log.read_text())) and time.monotonic() - t0 < 30:
            time.sleep(0.2)
        assert m, f"the app printed no URL:\n{log.read_text()}"
        yield {"proc": proc, "port": port, "url": m.group(1), "log": log}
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

    # the tabs beyond the paper: each simulates when first opened and shows its own figure
    for title, name in (("slack tether", "app_elastic"), ("driven climber", "app_climber")):
        page.get_by_role("tab", name=title).click()
        panel = page.locator(".widget-tab-contents > .widget-vbox:visible, .lm-TabPanel-stackedPanel > .widget-vbox:visible").first
        img = panel.locator(".widget-output img")
        img.wait_for(state="visible", timeout=240_000)
        assert img.evaluate("i => i.complete && i.naturalWidth > 0")
        assert "invalid setting" not in panel.inner_text() and "failed" not in panel.inner_text()
        assert not error_texts(page), error_texts(page)
        screenshot(page, name)

    page.close()
    survivors = stop(app["proc"], sig=signal.SIGINT)  # what Ctrl-C in the terminal sends
    assert app["proc"].returncode == 0, app["log"].read_text()[-2000:]
    assert survivors == [], f"still running after Ctrl-C: {survivors}"
    assert "stopping" in app["log"].read_text()


@pytest.mark.parametrize("args, message", [
    (["--port", "70000"], "--port=70000 must be in 0..65535"),
    (["--token", " "], "--token="),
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
