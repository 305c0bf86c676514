"""Compiled core: numba/numpy kernels on arrays and the ``System`` tuple; no model code.

Modules: ``system`` (the ``System`` tuple and the kernel codes), ``gravity`` (applied
accelerations), ``rigid`` (the rigid-string chain), ``geometry``, ``dynamics`` (the entry points
the integrator calls), ``crossing`` (joint-crossing maps), ``dop853`` (the method's table),
``integrator`` (the event-driven DOP853), ``jit`` (how the kernels are compiled: without numba's
reference counting unless they allocate).
"""
from __future__ import annotations

import hashlib
import os
import sys
from pathlib import Path


def _drop_stale_kernel_cache(here: Path | None = None, extra: tuple | None = None, note=None) -> str | None:
    """Delete numba's on-disk cache of the kernels when any kernel source has changed.

    numba invalidates a cached function only when its own file changes, not when a function it
    calls (in another file) does: after an edit of ``elastic.py`` the cached ``dynamics.rhs``
    would still run the old code. So the cache is stamped with a hash of every file that holds
    cached kernels, and dropped as a whole when the hash differs. A cache elsewhere
    (``NUMBA_CACHE_DIR``) is the user's to manage.

    The first run after that compiles for minutes without a word, so one line on stderr (``note``,
    default ``sys.stderr.write``) says so: the cache is empty (nothing compiled yet) or was dropped.
    ``here`` (default this package's folder) and ``extra`` (more files whose kernels are cached,
    default ``apps/costs.py`` beside ``here``'s package) are parameters for the tests. Returns the
    line, None if the cache stands (or is not ours).
    """
    if os.environ.get("NUMBA_CACHE_DIR"):
        return None
    if here is None:
        here = Path(__file__).resolve().parent
    if extra is None:
        extra = (here.parent / "apps" / "costs.py",)
    sources = sorted(here.glob("*.py")) + list(extra)
    digest = hashlib.sha1()
    for f in sources:
        if f.exists():
            digest.update(f.name.encode() + b"\0" + f.read_bytes())
    stamp = here / "__pycache__" / "kernels.sha1"
    try:
        if stamp.exists() and stamp.read_text() == digest.hexdigest():
            return None
        dropped = 0
        for d in {here / "__pycache__", *(Path(f).parent / "__pycache__" for f in extra)}:
            for f in list(d.glob("*.nbi")) + list(d.glob("*.nbc")):
                f.unlink(missing_ok=True)
                dropped += 1
        stamp.parent.mkdir(exist_ok=True)
        stamp.write_text(digest.hexdigest())
    except OSError:  # a read-only install: numba then caches elsewhere or not at all
        return None
    why = "was dropped: a kernel source changed" if dropped else "is empty: nothing compiled yet"
    line = (f"tetherlib: numba's cache of the compiled kernels {why}; the first run compiles them "
            f"(about 3 minutes of one core, once), or 'python -m tetherlib compile' does it now on two cores\n")
    (note or sys.stderr.write)(line)
    return line


#: the line :func:`_drop_stale_kernel_cache` wrote when this process found numba's cache empty or
#: dropped it (None: the cache stands, or is the user's): the command line then compiles every
#: kernel on two processes before its first run (``tetherlib.apps.cli.compile_first``)
CACHE_NOTE = _drop_stale_kernel_cache()
