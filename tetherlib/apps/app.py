"""``python -m tetherlib app``: the explorer as a Voila web app, for teaching without code.

The app is the small notebook ``app.ipynb`` beside this module, served by Voila (code hidden) on
127.0.0.1 with a random token unless ``--token`` is given; the URL to open is printed. Ctrl-C
stops the server and its kernels. The notebook calls :func:`explorer`, the one place that names the
views' explorer, so that a rename there is a one-line change here.
"""
from __future__ import annotations

import argparse
import os
import secrets
import signal
import socket
import subprocess
import sys
import tempfile
import time
import webbrowser
from pathlib import Path

HERE = Path(__file__).resolve().parent
APP_NOTEBOOK = HERE / "app.ipynb"
#: a Jupyter data folder with the app's Voila template (Voila's lab template, no CDN requests)
APP_SHARE = HERE / "app_share"
TEMPLATE = "tetherlib"
#: where the "write animation" button writes (set by ``run`` for the app's kernel)
ANIMATION_ENV = "TETHERLIB_APP_ANIMATION"
HOST = "127.0.0.1"


#: the app's tabs: title and the explorer it shows (the first one is built and run at start)
TABS = ("the paper's model", "slack tether", "driven climber")


def explorer(**options):
    """The explorers the app shows, one tab each (:data:`TABS`).

    The first tab is the paper's model: S0, N, crossing, lumping and gravity over the overview
    (:func:`tetherlib.views.full_explorer`). The second the elastic, tension-only tether: S0, N, EA
    and zeta (:func:`tetherlib.views.elastic_explorer`, few particles: an elastic run needs steps of
    ~1e-3 s). The third a speed-driven climber's transit: speed, direction, ramps, a pause and N,
    with the rigid closed form (:func:`tetherlib.views.climber_explorer`). A tab simulates when it is
    first opened, so the app starts as fast as the first one alone.

    Parameters
    ----------
    **options
        Passed to the first tab's explorer (e.g. ``S0``, ``params``, ``s0_range``).
        ``animation_path`` defaults to ``$TETHERLIB_APP_ANIMATION`` or a GIF in the temporary folder.

    Returns
    -------
    ipywidgets.Tab
    """
    # imported here: the CLI that starts the server never needs the widgets or matplotlib
    import ipywidgets as W

    from ..views import climber_explorer, elastic_explorer, full_explorer

    default = os.environ.get(ANIMATION_ENV) or str(Path(tempfile.gettempdir()) / "tetherlib_explorer.gif")
    options.setdefault("animation_path", default)
    boxes = [full_explorer(**options), elastic_explorer(run=False), climber_explorer(run=False)]
    for box in boxes[1:]:
        box.status.value = "<i>opens with a first run when this tab is selected</i>"
    tabs = W.Tab(children=boxes)
    for i, title in enumerate(TABS):
        tabs.set_title(i, title)
    drawn = {0}

    def first_draw(change) -> None:
        i = change["new"]
        if i is not None and i not in drawn:
            drawn.add(i)
            boxes[i].redraw()

    tabs.observe(first_draw, names="selected_index")
    return tabs


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--port", type=int, default=0, help="port on 127.0.0.1 (default: a free one)")
    parser.add_argument("--token", default=None,
                        help="access token (default: a random one; a token given here shows in the process list)")
    parser.add_argument("--no-browser", action="store_true", help="print the URL, do not open a browser")


def free_port() -> int:
    """A port on 127.0.0.1 that nothing listens on now."""
    with socket.socket() as s:
        s.bind((HOST, 0))
        return s.getsockname()[1]


def port_free(port: int) -> bool:
    """Whether ``port`` on 127.0.0.1 can be bound now."""
    with socket.socket() as s:
        try:
            s.bind((HOST, port))
        except OSError:
            return False
        return True


def voila_command(port: int) -> list[str]:
    """The Voila command line that serves the app notebook on ``127.0.0.1:port``; the token comes
    from ``$JUPYTER_TOKEN`` (not on the command line, which every local user can read)."""
    return [sys.executable, "-m", "voila", str(APP_NOTEBOOK), f"--Voila.ip={HOST}", f"--port={port}",
            "--Voila.port_retries=0", "--Voila.auto_token=True", "--no-browser", f"--template={TEMPLATE}",
            "--VoilaConfiguration.show_margins=True", "--VoilaConfiguration.show_tracebacks=True"]


def _listening(port: int) -> bool:
    with socket.socket() as s:
        s.settimeout(0.5)
        return s.connect_ex((HOST, port)) == 0


def stop(proc: subprocess.Popen, timeout: float = 15.0) -> None:
    """Stop ``proc`` and its process group: SIGTERM (Voila shuts its kernels down), then SIGKILL."""
    if proc.poll() is not None:
        return
    try:
        os.killpg(proc.pid, signal.SIGTERM)
        proc.wait(timeout)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait()
    except ProcessLookupError:
        pass


def run(args) -> int:
    if not 0 <= args.port <= 65535:
        print(f"tetherlib app: error: --port={args.port} must be in 0..65535 (0: a free port)", file=sys.stderr)
        return 2
    if args.token is not None and not args.token.strip():
        print(f"tetherlib app: error: --token={args.token!r} is blank: give a token or leave it out",
              file=sys.stderr)
        return 2
    if args.port and not port_free(args.port):
        print(f"tetherlib app: error: --port={args.port} is in use on {HOST}; give another or leave it out",
              file=sys.stderr)
        return 2
    port = args.port or free_port()
    token = args.token or secrets.token_urlsafe(24)
    env = dict(os.environ, JUPYTER_TOKEN=token)
    # Voila finds its templates on JUPYTER_PATH; the app's own folder comes first
    env["JUPYTER_PATH"] = os.pathsep.join([str(APP_SHARE)] + ([env["JUPYTER_PATH"]] if env.get("JUPYTER_PATH") else []))
    env.setdefault(ANIMATION_ENV, str(Path.cwd() / "tetherlib_explorer.gif"))
    # its own session: Ctrl-C reaches this process only, which then stops the server in order
    proc = subprocess.Popen(voila_command(port), env=env, start_new_session=True)
    try:
        while proc.poll() is None and not _listening(port):
            time.sleep(0.2)
        if proc.poll() is not None:
            print(f"tetherlib app: error: Voila exited with status {proc.returncode} before serving "
                  f"on {HOST}:{port}", file=sys.stderr)
            return 1
        url = f"http://{HOST}:{port}/?token={token}"
        print(f"tetherlib app: open {url}  (Ctrl-C stops it)", flush=True)
        if not args.no_browser:
            webbrowser.open(url)
        return proc.wait()
    except KeyboardInterrupt:
        print("tetherlib app: stopping", flush=True)
        return 0
    finally:
        stop(proc)
