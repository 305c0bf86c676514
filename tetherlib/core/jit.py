"""How the kernels are compiled: numba's ``njit``, cached, and without its reference counting
where a kernel allocates nothing.

numba counts references to every array a compiled function touches: two atomic operations per
array argument and per array read from the ``System`` tuple, at every call that the optimiser
cannot prove needs none (a call that may raise is enough). On the right-hand side at N = 101
they were 12 % of the time without air and 19 % with drag (perf, 2026-12-25). A kernel that
allocates no array and returns none needs no counting: :func:`kernel` compiles it without
(numba's ``_nrt=False``), and numba then refuses, at compile time, the operations that would
need it (``np.zeros``, array expressions, returning a new array or a view). The few kernels that
allocate (work arrays of a whole segment, a crossing's matrices) are :func:`allocating_kernel`.

Each states its choice: numba lets a callee inherit its first caller's setting otherwise, so a
kernel that allocates, compiled first from one that does not, would fail to compile.
:data:`UNCOUNTED` and :data:`COUNTED` list them for the tests (``tests/test_jit.py``): no kernel
without counting may return an array, nor take one from a call (its reference would never be
released).
"""
from __future__ import annotations

from numba import njit

#: the dispatchers compiled without reference counting (:func:`kernel`) and with it
UNCOUNTED: list = []
COUNTED: list = []


def _compiled(fn, counted: bool, options: dict):
    def wrap(f):
        disp = njit(cache=True, _nrt=counted, **options)(f)
        (COUNTED if counted else UNCOUNTED).append(disp)
        return disp
    return wrap if fn is None else wrap(fn)


def kernel(fn=None, **options):
    """``njit(cache=True)`` without reference counting: for kernels that allocate no array and
    return none (``options``: numba's, e.g. ``inline="always"``). As ``@kernel`` or
    ``@kernel(...)``."""
    return _compiled(fn, False, options)


def allocating_kernel(fn=None, **options):
    """``njit(cache=True)`` with numba's reference counting: for kernels that allocate arrays."""
    return _compiled(fn, True, options)
