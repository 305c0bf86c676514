"""Real-browser tests (``make test-browser``): Debian's Chromium driven by Playwright.

Servers run on 127.0.0.1 on free ports, each in its own process group, and are stopped by their
fixtures (also when a test fails). Every request a page makes is recorded: one that leaves this
machine fails the test. Widget-change latencies are printed at the end of the run.
"""
from __future__ import annotations

import contextlib
import json
import os
import secrets
import shutil
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path
from urllib.parse import urlparse

import pytest

CHROMIUM = "/usr/bin/chromium"
CHROMIUM_ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
                 "--disable-component-update", "--disable-sync", "--no-first-run"]
ROOT = Path(__file__).resolve().parents[2]
LATENCIES: list[tuple[str, str, float]] = []
#: the app's memory under repeated page loads (test_app_memory.py): (moment, live kernels, MB)
MEMORY: list[tuple[str, int, float]] = []


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def wait_listening(port: int, proc: subprocess.Popen, log: Path, timeout: float = 120.0) -> None:
    """Wait until something accepts connections on 127.0.0.1:port; fail if ``proc`` exits first."""
    t0 = time.monotonic()
    while time.monotonic() - t0 < timeout:
        if proc.poll() is not None:
            pytest.fail(f"server exited with status {proc.returncode}:\n{log.read_text()[-3000:]}")
        with socket.socket() as s:
            if s.connect_ex(("127.0.0.1", port)) == 0:
                return
        time.sleep(0.2)
    pytest.fail(f"nothing listens on 127.0.0.1:{port} after {timeout:.0f} s:\n{log.read_text()[-3000:]}")


def start(cmd: list[str], log: Path, **kwargs) -> subprocess.Popen:
    """Start ``cmd`` in a new process group, output to ``log``."""
    out = open(log, "wb")  # noqa: SIM115 -- closed by stop()
    proc = subprocess.Popen(cmd, stdout=out, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL,
                            start_new_session=True, **kwargs)
    proc.log_file = out
    return proc


def stop(proc: subprocess.Popen, sig: int = signal.SIGTERM, timeout: float = 20.0) -> list[int]:
    """Stop the process group ``proc`` leads (``sig``, then SIGKILL after ``timeout``) and the
    processes it started in groups of their own (kernels).

    Returns
    -------
    list of int
        Descendants that were still running after ``proc`` had stopped (then killed here).
    """
    import psutil

    try:
        descendants = psutil.Process(proc.pid).children(recursive=True) if proc.poll() is None else []
    except psutil.NoSuchProcess:
        descendants = []
    if proc.poll() is None:
        try:
            os.killpg(proc.pid, sig)
            proc.wait(timeout)
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
        except ProcessLookupError:
            pass
    proc.log_file.close()
    _, alive = psutil.wait_procs(descendants, timeout=10)
    for child in alive:
        child.kill()
    return [child.pid for child in alive]


def record_latency(where: str, control: str, seconds: float) -> None:
    LATENCIES.append((where, control, seconds))


def record_memory(moment: str, kernels: int, rss_mb: float) -> None:
    MEMORY.append((moment, kernels, rss_mb))


def pytest_terminal_summary(terminalreporter):
    if MEMORY:
        terminalreporter.section("the app's memory (the app's processes: launcher, Voila server, kernels)")
        for moment, kernels, rss in MEMORY:
            terminalreporter.write_line(f"{moment:52s} {kernels:3d} kernels {rss:8.0f} MB RSS")
    if LATENCIES:
        terminalreporter.section("widget change latency (release of the control -> new figure image)")
        for where, control, seconds in LATENCIES:
            terminalreporter.write_line(f"{where:12s} {control:28s} {seconds:6.2f} s")


@pytest.fixture(scope="session")
def browser():
    """A Chromium context with a fresh user-data dir; ``browser.requests`` lists every URL asked for."""
    from playwright.sync_api import sync_playwright

    if not Path(CHROMIUM).exists():
        pytest.fail(f"{CHROMIUM} is missing: run `make test-browser`, which installs Debian's chromium")
    profile = Path(os.environ.get("TMPDIR", "/tmp")) / f"tetherlib-chromium-{os.getpid()}"
    with sync_playwright() as pw:
        context = pw.chromium.launch_persistent_context(
            str(profile), executable_path=CHROMIUM, headless=True, args=CHROMIUM_ARGS,
            viewport={"width": 1400, "height": 1000})
        context.requests = []
        context.on("request", lambda request: context.requests.append(request.url))
        try:
            yield context
        finally:
            context.close()
            shutil.rmtree(profile, ignore_errors=True)


def external(urls, allowed_ports=()) -> list[str]:
    """The URLs that would leave this machine (or reach a local port not in ``allowed_ports``)."""
    bad = []
    for url in urls:
        u = urlparse(url)
        if u.scheme in ("data", "blob", "file", "about", "chrome-extension", "devtools"):
            continue
        if u.scheme in ("http", "https", "ws", "wss") and u.hostname == "127.0.0.1" and u.port in allowed_ports:
            continue
        bad.append(url)
    return bad


@pytest.fixture()
def page(browser):
    """A new tab, closed afterwards; the request log starts empty."""
    p = browser.new_page()
    browser.requests.clear()
    yield p
    p.close()


def screenshot(page, name: str) -> None:
    """Save a full-page PNG into ``$TETHERLIB_SCREENSHOTS`` when that is set (for a person to look at)."""
    folder = os.environ.get("TETHERLIB_SCREENSHOTS")
    if folder:
        Path(folder).mkdir(parents=True, exist_ok=True)
        page.screenshot(path=str(Path(folder) / f"{name}.png"), full_page=True)


@contextlib.contextmanager
def serve_lab(tmp_path: Path, work: Path):
    """JupyterLab on 127.0.0.1 with a token (in the environment, not on the command line, which
    every local user can read), serving ``work``, with its own config, runtime, workspace and
    settings folders under ``tmp_path`` and no news toast (nothing fetched for it); stopped on
    exit. Yields {"port", "token", "log"}."""
    config = tmp_path / "config"
    (config / "labconfig").mkdir(parents=True)
    (config / "labconfig" / "page_config.json").write_text(json.dumps(
        {"disabledExtensions": {"@jupyterlab/apputils-extension:announcements": True}}))
    env = dict(os.environ, JUPYTER_CONFIG_DIR=str(config), JUPYTER_RUNTIME_DIR=str(tmp_path / "runtime"),
               JUPYTERLAB_WORKSPACES_DIR=str(tmp_path / "workspaces"),
               JUPYTERLAB_SETTINGS_DIR=str(tmp_path / "settings"))
    port, token = free_port(), secrets.token_urlsafe(24)
    env["JUPYTER_TOKEN"] = token
    cmd = [sys.executable, "-m", "jupyterlab", "--no-browser", "--ServerApp.ip=127.0.0.1",
           f"--ServerApp.port={port}", "--ServerApp.port_retries=0", f"--ServerApp.root_dir={work}",
           "--LabApp.expose_app_in_browser=True", "--LabApp.check_for_updates_class=jupyterlab.NeverCheckForUpdate"]
    if os.geteuid() == 0:
        cmd.append("--allow-root")
    log = tmp_path / "lab.log"
    proc = start(cmd, log, env=env, cwd=work)
    try:
        wait_listening(port, proc, log)
        yield {"port": port, "token": token, "log": log}
    finally:
        stop(proc)
