"""The app's kernel manager: jupyter_server's, with a bound on the number of live kernels.

Loaded by the Voila server of ``python -m tetherlib app`` (``--VoilaConfiguration.
multi_kernel_manager_class``), never by the command line itself. Every page load of the app
starts a kernel (~250 MB); culling (``MappingKernelManager.cull_idle_timeout``, see
:mod:`tetherlib.apps.app`) ends those of closed pages, and ``max_kernels`` bounds the memory of
the open ones: a page load beyond it is answered with HTTP 503 and a line saying to try again
once someone has closed a page. :func:`set_xsrf_cookie` is the prelaunch hook that lets a closed
page shut its own kernel down at once.
"""
from __future__ import annotations

from jupyter_server.services.kernels.kernelmanager import AsyncMappingKernelManager
from tornado import web
from traitlets import Integer


class BoundedKernelManager(AsyncMappingKernelManager):
    """``AsyncMappingKernelManager`` that starts no kernel beyond ``max_kernels`` live ones."""

    max_kernels = Integer(0, config=True, help="live kernels at most (0: no limit)")

    async def start_kernel(self, *args, **kwargs):
        live = len(self.list_kernel_ids())
        if self.max_kernels and live >= self.max_kernels:
            self.log.warning("tetherlib app: refused a page: %d kernels are live (max_kernels=%d)", live,
                             self.max_kernels)
            pages = f"{self.max_kernels} page{'' if self.max_kernels == 1 else 's'}"
            raise web.HTTPError(503, f"the app is serving as many visitors as it may ({pages} at once); "
                                     "try again in a minute, once someone has closed a page",
                                reason="Too many visitors")
        return await super().start_kernel(*args, **kwargs)


def set_xsrf_cookie(handler, notebook=None, cwd=None):
    """Voila's prelaunch hook: give the page's response the ``_xsrf`` cookie.

    When the page is closed, Voila's page sends ``POST voila/api/shutdown/<kernel>`` (a beacon
    on ``beforeunload``) with the ``_xsrf`` cookie's value; without the cookie the server refuses
    it (403 "'_xsrf' argument missing") and the kernel lives on until it is culled. Nothing in
    Voila's page response reads the token, so the cookie is never set: reading
    ``handler.xsrf_token`` sets it (tornado's own token). Returns None: the notebook is unchanged.
    """
    handler.xsrf_token  # noqa: B018 -- read for its effect: it sets the cookie
    return None
