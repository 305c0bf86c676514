"""nbval runs every notebook perturbed at round-off level (``tetherlib.model.roundoff``).

The stored outputs come from unperturbed runs (``make notebooks``); nbval compares the printed
text of a run whose start and tolerances are moved by a relative 1e-12, as another CPU's last
bits would move them. A printed digit that changes is one another machine would not reproduce:
print what is stable instead (a bound, an order of magnitude, a rounded value with its spread).
Only the notebook kernels get the variable; the unit tests in the same process do not. The kernels also
load the runs stored with the repository (``tetherlib.analysis.stored_runs``), as ``make reproduce`` does.

The notebooks of ``SLOW_NOTEBOOKS`` are marked ``slow`` (as the slowest unit tests are, with
``@pytest.mark.slow``): ``make test`` leaves them out (``-m "not
slow"``), ``make test-all`` (what CI runs, ``.ci/run``) and a bare ``pytest`` run them.
"""
import os
import shutil
import tempfile
import uuid

import nbval.kernel
import pytest

from tetherlib.analysis import stored_runs
from tetherlib.model.roundoff import ENV

#: the relative perturbation of every run in a notebook under test
ROUNDOFF = "1e-12"

#: notebooks whose nbval check is marked ``slow`` (measured 2026-12-24 with their stored runs: nb 12 ~25 s,
#: nb 13 ~70 s, nb 14 53 s, nb 16 ~25 s, nb 17 ~35 s; nb 12 187 s and nb 16 ~110 s before more of their runs
#: were stored; together they would take make test past its 450 s on a fresh clone)
SLOW_NOTEBOOKS = ("12_slack_tether.ipynb", "13_driven_climber.ipynb", "14_late_phase.ipynb",
                  "16_orbit_and_drag.ipynb", "17_out_of_plane.ipynb")


class SocketKernelManager(nbval.kernel.KernelManager):
    """nbval's kernel manager on Unix sockets in this worker's own folder instead of TCP ports:
    jupyter_client picks TCP ports by binding port 0 and letting go, so a kernel started at the
    same moment by the other test worker can be handed the same port and die before it replies
    ("Address already in use"; seen in CI). The kernels of ``tetherlib reproduce`` and of the tests
    use :func:`tetherlib.apps.reproduce.kernel_sockets` for the same reason."""

    folder = None  #: set by :func:`pytest_configure`; a socket path must stay under ~100 bytes

    def __init__(self, **kwargs):
        kwargs.setdefault("transport", "ipc")
        kwargs.setdefault("ip", os.path.join(self.folder, uuid.uuid4().hex[:12]))
        super().__init__(**kwargs)


def pytest_configure(config):
    if os.name == "posix":
        SocketKernelManager.folder = tempfile.mkdtemp(prefix="tlk-")
        # nbval.kernel.start_new_kernel looks the class up in its module when a notebook starts
        nbval.kernel.KernelManager = SocketKernelManager


def pytest_unconfigure(config):
    if SocketKernelManager.folder is not None:
        shutil.rmtree(SocketKernelManager.folder, ignore_errors=True)


def pytest_collection_modifyitems(config, items):
    for item in items:
        if type(item).__name__ == "IPyNbCell" and item.path.name in SLOW_NOTEBOOKS:
            item.add_marker(pytest.mark.slow)


@pytest.hookimpl(hookwrapper=True, tryfirst=True)
def pytest_runtest_setup(item):
    # nbval starts a notebook's kernel while its first cell is set up: the kernel inherits the
    # environment of that moment
    if type(item).__name__ != "IPyNbCell":
        yield
        return
    # the runs stored with the repository are loaded as in ``make reproduce`` (``tests/test_stored_runs.py``
    # checks them against the code)
    values = {ENV: ROUNDOFF, stored_runs.ENV: str(stored_runs.DEFAULT_FOLDER)}
    old = {name: os.environ.get(name) for name in values}
    os.environ.update(values)
    try:
        yield
    finally:
        for name, value in old.items():
            if value is None:
                del os.environ[name]
            else:
                os.environ[name] = value
