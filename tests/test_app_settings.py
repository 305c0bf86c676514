"""The web app's server settings, without a server: culling and the kernel limit reach Voila's
command line, the limit refuses a page in one sentence, the prelaunch hook sets the cookie."""
import asyncio
import subprocess
import sys

import pytest
from tornado import web

from tetherlib.apps import app
from tetherlib.apps.app_kernels import BoundedKernelManager, set_xsrf_cookie


def test_the_voila_command_culls_kernels_of_closed_pages():
    cmd = app.voila_command(8866, cull_idle_timeout=45, cull_interval=5, max_kernels=30)
    assert "--MappingKernelManager.cull_idle_timeout=45" in cmd and "--MappingKernelManager.cull_interval=5" in cmd
    assert "--MappingKernelManager.cull_connected=False" in cmd  # an open page is never culled
    assert "--BoundedKernelManager.max_kernels=30" in cmd
    i = cmd.index("--Voila.config_file_paths")
    assert (app.APP_CONFIG / "voila.py").is_file() and cmd[i + 1] == str(app.APP_CONFIG)
    defaults = app.voila_command(8866)
    assert f"--MappingKernelManager.cull_idle_timeout={app.CULL_IDLE_TIMEOUT}" in defaults
    assert app.CULL_IDLE_TIMEOUT > 0 and not any(c.startswith(("--token", "--Voila.token")) for c in defaults)


def test_the_help_says_how_kernels_end():
    out = subprocess.run([sys.executable, "-m", "tetherlib", "app", "--help"], capture_output=True, text=True).stdout
    flat = " ".join(out.split())
    assert "--cull-idle-timeout S shut down the kernel of a page that has been closed" in flat
    assert "--max-kernels N serve at most N pages at once" in flat


@pytest.mark.parametrize("limit, live, refused", [(2, ["a", "b"], True), (2, ["a"], False), (0, list("abcdef"), False)])
def test_the_limit_refuses_a_page_beyond_it(monkeypatch, limit, live, refused):
    km = BoundedKernelManager(max_kernels=limit)
    monkeypatch.setattr(km, "list_kernel_ids", lambda: live)

    async def started(self, *args, **kwargs):
        return "new-kernel"
    monkeypatch.setattr(BoundedKernelManager.__mro__[1], "start_kernel", started)
    if refused:
        with pytest.raises(web.HTTPError) as err:
            asyncio.run(km.start_kernel(kernel_name="python3"))
        assert err.value.status_code == 503 and err.value.reason == "Too many visitors"
        assert err.value.log_message.startswith("the app is serving as many visitors as it may (2 pages at once)")
    else:
        assert asyncio.run(km.start_kernel(kernel_name="python3")) == "new-kernel"


def test_the_prelaunch_hook_sets_the_xsrf_cookie():
    class Handler:
        touched = False

        @property
        def xsrf_token(self):
            Handler.touched = True
            return b"token"

    assert set_xsrf_cookie(Handler(), notebook=None, cwd="/") is None and Handler.touched
