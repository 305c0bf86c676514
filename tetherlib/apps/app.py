"""``python -m tetherlib app``: the explorer as a Voila web app, for teaching without code.

The app is the small notebook ``app.ipynb`` beside this module, served by Voila (code hidden) on
127.0.0.1 with a random token unless ``--token`` is given; the URL to open is printed. Ctrl-C
stops the server and its kernels. The notebook calls :func:`explorer`, the one place that names the
views' explorer, so that a rename there is a one-line change here.

Every page load starts a kernel of its own (~250 MB). When a page closes normally, Voila's page
asks the server to shut its kernel down (a beacon on ``beforeunload``; it needs the ``_xsrf``
cookie, which the app's prelaunch hook sets: ``app_config/voila.py``); when it does not (a tab
that crashed, a laptop closed, a phone that dropped the tab, a lost network), the kernel is
culled: jupyter_server's kernel manager, configured by :func:`voila_command`, checks every
``--cull-interval`` seconds (default :data:`CULL_INTERVAL`) and shuts down a kernel that has had
no page connected and no activity for ``--cull-idle-timeout`` seconds (default
:data:`CULL_IDLE_TIMEOUT`; 0: never). These are ``MappingKernelManager.cull_idle_timeout``,
``cull_interval`` and ``cull_connected=False`` (a page still open is never culled, however long
its reader looks at it) and ``cull_busy=False`` (a kernel computing a run is not culled).
The memory is then that of the open pages only. ``--max-kernels`` bounds it: a page load beyond
that many live kernels is refused with a page saying to retry in a minute (HTTP 503).

The "animation" button of the app builds the GIF in memory and offers it inline and as a download
(a data URI): nothing is written into the server's working directory.
"""
from __future__ import annotations

import argparse
import os
import secrets
import signal
import socket
import subprocess
import sys
import time
import webbrowser
from pathlib import Path

HERE = Path(__file__).resolve().parent
APP_NOTEBOOK = HERE / "app.ipynb"
#: a Jupyter data folder with the app's Voila template (Voila's lab template, no CDN requests)
APP_SHARE = HERE / "app_share"
#: the folder of the app's Voila configuration file, ``voila.py`` (its prelaunch hook)
APP_CONFIG = HERE / "app_config"
TEMPLATE = "tetherlib"
HOST = "127.0.0.1"
#: s without a connected page (and without activity) after which a kernel is culled
CULL_IDLE_TIMEOUT = 60
#: s between two checks for kernels to cull
CULL_INTERVAL = 10
#: live kernels (pages) the app serves at once by default; 0: no limit
MAX_KERNELS = 0


#: the app's tabs: title and the explorer it shows (the first one is built and run at start)
TABS = ("the paper's model", "elastic tether", "slack tether", "driven climber", "out of the plane (3D)")


def explorer(**options):
    """The explorers the app shows, one tab each (:data:`TABS`).

    The first tab is the paper's model: S0, N, crossing, lumping and gravity over the overview
    (:func:`tetherlib.views.full_explorer`). The second the elastic, tension-only tether: S0, N, EA
    and zeta (:func:`tetherlib.views.elastic_explorer`, few particles: an elastic run needs steps of
    ~1e-3 s). The third the slack tether, inextensible strings that snap taut with restitution e:
    S0, N and e (:func:`tetherlib.views.late_phase_explorer`). The fourth a speed-driven climber's
    transit: speed, direction, ramps, a pause and N,
    with the rigid closed form (:func:`tetherlib.views.climber_explorer`). The fifth the rigid
    tether started out of its orbit plane: S0, N, pitch (deg) and roll (deg), and the orbit: a J2
    checkbox (the Earth's oblateness; with it gravity is the exact one and the status line gives
    the node's secular rate, deg/day) and the inclination (deg, greyed out without J2: a Kepler
    orbit's dynamics do not depend on it), in an interactive 3D view with a time slider
    (:func:`tetherlib.views.view3d.out_of_plane_explorer`, plotly's WebGL scene, whose
    JavaScript comes from the installed ``anywidget`` lab extension: no network). A tab simulates
    when it is first opened, so the app starts as fast as the first one alone.

    Parameters
    ----------
    **options
        Passed to the first tab's explorer (e.g. ``S0``, ``params``, ``s0_range``). Its
        animation is offered as a download (``download_animation=True``), never written to a file.

    Returns
    -------
    ipywidgets.Tab
    """
    # imported here: the CLI that starts the server never needs the widgets or matplotlib
    import ipywidgets as W

    from ..views import climber_explorer, elastic_explorer, full_explorer, late_phase_explorer
    from ..views.view3d import out_of_plane_explorer

    options.setdefault("download_animation", True)
    options.setdefault("animation_path", None)
    boxes = [full_explorer(**options), elastic_explorer(run=False), late_phase_explorer(run=False),
             climber_explorer(run=False), out_of_plane_explorer(run=False)]
    # the 3D view is built on its first run, in a tab that shows: plotly sizes it to a visible box
    first_runs = [box.redraw for box in boxes[:4]] + [boxes[4].run]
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
            first_runs[i]()

    tabs.observe(first_draw, names="selected_index")
    return tabs


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--port", type=int, default=0, help="port on 127.0.0.1 (default: a free one)")
    parser.add_argument("--token", default=None,
                        help="access token (default: a random one; a token given here shows in the process list)")
    parser.add_argument("--no-browser", action="store_true", help="print the URL, do not open a browser")
    parser.add_argument("--cull-idle-timeout", type=int, default=CULL_IDLE_TIMEOUT, metavar="S",
                        help="shut down the kernel of a page that has been closed (no page connected, no "
                             f"activity) for S seconds (default {CULL_IDLE_TIMEOUT}; 0: never)")
    parser.add_argument("--cull-interval", type=int, default=CULL_INTERVAL, metavar="S",
                        help=f"look for such kernels every S seconds (default {CULL_INTERVAL})")
    parser.add_argument("--max-kernels", type=int, default=MAX_KERNELS, metavar="N",
                        help="serve at most N pages at once (each a kernel of ~250 MB); a page load beyond "
                             "that is refused with a message to retry (default 0: no limit)")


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


def voila_command(port: int, cull_idle_timeout: int = CULL_IDLE_TIMEOUT, cull_interval: int = CULL_INTERVAL,
                  max_kernels: int = MAX_KERNELS) -> list[str]:
    """The Voila command line that serves the app notebook on ``127.0.0.1:port``; the token comes
    from ``$JUPYTER_TOKEN`` (not on the command line, which every local user can read).

    Parameters
    ----------
    port : int
    cull_idle_timeout, cull_interval : int
        s: kernels without a connected page and idle that long are shut down (0: never), checked
        every ``cull_interval`` s (jupyter_server's ``MappingKernelManager`` settings).
    max_kernels : int
        Live kernels at most (0: no limit): the app's kernel manager
        (:class:`tetherlib.apps.app_kernels.BoundedKernelManager`) refuses more.
    """
    return [sys.executable, "-m", "voila", str(APP_NOTEBOOK), f"--Voila.ip={HOST}", f"--port={port}",
            "--Voila.port_retries=0", "--Voila.auto_token=True", "--no-browser", f"--template={TEMPLATE}",
            "--VoilaConfiguration.show_margins=True", "--VoilaConfiguration.show_tracebacks=True",
            "--Voila.config_file_paths", str(APP_CONFIG),
            f"--MappingKernelManager.cull_idle_timeout={cull_idle_timeout}",
            f"--MappingKernelManager.cull_interval={cull_interval}",
            "--MappingKernelManager.cull_connected=False", "--MappingKernelManager.cull_busy=False",
            "--VoilaConfiguration.multi_kernel_manager_class=tetherlib.apps.app_kernels.BoundedKernelManager",
            f"--BoundedKernelManager.max_kernels={max_kernels}"]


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
    for flag, value, low in (("--cull-idle-timeout", args.cull_idle_timeout, 0),
                             ("--cull-interval", args.cull_interval, 1), ("--max-kernels", args.max_kernels, 0)):
        if value < low:
            print(f"tetherlib app: error: {flag}={value} must be >= {low}", file=sys.stderr)
            return 2
    if args.port and not port_free(args.port):
        print(f"tetherlib app: error: --port={args.port} is in use on {HOST}; give another or leave it out",
              file=sys.stderr)
        return 2
    from .cli import compile_first

    compile_first("app")  # the app's kernel would otherwise compile them when a control is first moved
    port = args.port or free_port()
    token = args.token or secrets.token_urlsafe(24)
    env = dict(os.environ, JUPYTER_TOKEN=token)
    # Voila finds its templates on JUPYTER_PATH; the app's own folder comes first
    env["JUPYTER_PATH"] = os.pathsep.join([str(APP_SHARE)] + ([env["JUPYTER_PATH"]] if env.get("JUPYTER_PATH") else []))
    # its own session: Ctrl-C reaches this process only, which then stops the server in order
    proc = subprocess.Popen(voila_command(port, args.cull_idle_timeout, args.cull_interval, args.max_kernels),
                            env=env, start_new_session=True)
    try:
        while proc.poll() is None and not _listening(port):
            time.sleep(0.2)
        if proc.poll() is not None:
            print(f"tetherlib app: error: Voila exited with status {proc.returncode} before serving "
                  f"on {HOST}:{port}", file=sys.stderr)
            return 1
        url = f"http://{HOST}:{port}/?token={token}"
        culled = (f"kernels of closed pages stop after {args.cull_idle_timeout} s" if args.cull_idle_timeout
                  else "kernels of closed pages are never culled")
        limit = (f", at most {args.max_kernels} page{'' if args.max_kernels == 1 else 's'} at once"
                 if args.max_kernels else "")
        print(f"tetherlib app: open {url}  (Ctrl-C stops it; {culled}{limit})", flush=True)
        if not args.no_browser:
            webbrowser.open(url)
        return proc.wait()
    except KeyboardInterrupt:
        print("tetherlib app: stopping", flush=True)
        return 0
    finally:
        stop(proc)
