"""Compiled core: numba/numpy kernels on arrays and the ``System`` tuple; no model code.

Modules: ``system`` (the ``System`` tuple and the kernel codes), ``gravity`` (applied
accelerations), ``rigid`` (the rigid-string chain), ``geometry``, ``dynamics`` (the entry points
the integrator calls), ``crossing`` (joint-crossing maps), ``dop853`` (the method's table),
``integrator`` (the event-driven DOP853).
"""
from __future__ import annotations

import hashlib
import os
from pathlib import Path


def _drop_stale_kernel_cache() -> None:
    """Delete numba's on-disk cache of the kernels when any kernel source has changed.

    numba invalidates a cached function only when its own file changes, not when a function it
    calls (in another file) does: after an edit of ``elastic.py`` the cached ``dynamics.rhs``
    would still run the old code. So the cache is stamped with a hash of every file that holds
    cached kernels, and dropped as a whole when the hash differs. A cache elsewhere
    (``NUMBA_CACHE_DIR``) is the user's to manage.
    """
    if os.environ.get("NUMBA_CACHE_DIR"):
        return
    here = Path(__file__).resolve().parent
    sources = sorted(here.glob("*.py")) + [here.parent / "apps" / "costs.py"]
    digest = hashlib.sha1()
    for f in sources:
        if f.exists():
            digest.update(f.name.encode() + b"\0" + f.read_bytes())
    stamp = here / "__pycache__" / "kernels.sha1"
    try:
        if stamp.exists() and stamp.read_text() == digest.hexdigest():
            return
        for d in (here / "__pycache__", here.parent / "apps" / "__pycache__"):
            for f in list(d.glob("*.nbi")) + list(d.glob("*.nbc")):
                f.unlink(missing_ok=True)
        stamp.parent.mkdir(exist_ok=True)
        stamp.write_text(digest.hexdigest())
    except OSError:  # a read-only install: numba then caches elsewhere or not at all
        pass


_drop_stale_kernel_cache()
