"""The app under many visitors: the kernel of a closed page ends, so memory falls back.

A closed page normally shuts its kernel down at once (Voila's page sends a beacon on
``beforeunload``); a page that goes away without it (a crashed tab, a closed laptop, a lost
network; Playwright's ``page.close()`` by default) leaves its kernel to the culler, which ends it
after ``--cull-idle-timeout`` (60 s) seconds without a connected page, checking every 10 s. The
app's settings are the defaults of ``python -m tetherlib app``. Measured: live kernels and the
resident memory of all the app's processes (launcher, Voila server, kernels), printed at the end
of the run.
"""
from __future__ import annotations

import re
import sys
import time

import psutil
import pytest
from conftest import free_port, record_memory, screenshot, start, stop, wait_listening
from explorer_page import wait_figure

LOADS = 12
IDLE = 120.0  # s of idle after the last page closed


def _live(proc) -> tuple[int, float]:
    """(live kernels, RSS of the app's processes in MB)."""
    root = psutil.Process(proc.pid)
    procs = [root] + root.children(recursive=True)
    rss = 0
    for p in procs:
        try:
            rss += p.memory_info().rss
        except psutil.NoSuchProcess:
            pass
    kernels = 0
    for p in procs:
        try:
            kernels += "ipykernel" in " ".join(p.cmdline())
        except psutil.NoSuchProcess:
            pass
    return kernels, rss / 2**20


@pytest.fixture()
def app(tmp_path):
    port = free_port()
    log = tmp_path / "app.log"
    proc = start([sys.executable, "-m", "tetherlib", "app", "--no-browser", "--port", str(port)], log, cwd=tmp_path)
    try:
        wait_listening(port, proc, log, timeout=120)
        t0 = time.monotonic()
        while not (m := re.search(r"open (http://\S+)", log.read_text())) and time.monotonic() - t0 < 30:
            time.sleep(0.2)
        assert m, f"the app printed no URL:\n{log.read_text()}"
        yield {"proc": proc, "url": m.group(1), "log": log, "cwd": tmp_path}
    finally:
        stop(proc)


def _load(browser, url):
    page = browser.new_page()
    page.goto(url, wait_until="commit", timeout=240_000)
    wait_figure(page, 240)
    return page


def test_a_closed_page_shuts_its_kernel_down_at_once(app, browser):
    page = _load(browser, app["url"])
    assert _live(app["proc"])[0] == 1
    page.close(run_before_unload=True)  # a tab closed normally: the page's beacon
    t0 = time.monotonic()
    while _live(app["proc"])[0] and time.monotonic() - t0 < 20:
        time.sleep(0.5)
    assert _live(app["proc"])[0] == 0, app["log"].read_text()[-2000:]
    assert "403 POST /voila/api/shutdown" not in app["log"].read_text()


def test_kernels_of_pages_gone_without_a_word_are_culled(app, browser):
    base_kernels, base = _live(app["proc"])
    assert base_kernels == 0
    record_memory("before any page", base_kernels, base)
    peak = 0
    for i in range(LOADS):  # each page closed once it shows its first figure, as a class would
        page = _load(browser, app["url"])
        if i == 0:
            screenshot(page, "app_memory_first_page")
        page.close()  # no beforeunload: the kernel is left to the culler
        peak = max(peak, _live(app["proc"])[0])
    kernels, rss = _live(app["proc"])
    record_memory(f"after {LOADS} page loads (peak {peak} kernels)", kernels, rss)
    t0 = time.monotonic()
    while time.monotonic() - t0 < IDLE:
        time.sleep(5.0)
    kernels, idle = _live(app["proc"])
    record_memory(f"after {IDLE:.0f} s idle", kernels, idle)
    log = app["log"].read_text()
    assert peak < LOADS, f"no kernel was culled while {LOADS} pages were loaded: {peak} live"
    assert kernels == 0, log[-3000:]
    assert "Culling 'idle' kernel" in log
    assert idle < base + 100.0, (base, rss, idle)  # back to the server alone (a kernel is ~250 MB)
    assert sorted(p.name for p in app["cwd"].iterdir()) == ["app.log"]  # nothing written where it runs
