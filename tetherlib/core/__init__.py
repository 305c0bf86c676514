"""Compiled core: numba/numpy kernels on arrays and the ``System`` tuple; no model code.

Modules: ``system`` (the ``System`` tuple and the kernel codes), ``gravity`` (applied
accelerations), ``rigid`` (the rigid-string chain), ``geometry``, ``dynamics`` (the entry points
the integrator calls), ``crossing`` (joint-crossing maps), ``dop853`` (the method's table),
``integrator`` (the event-driven DOP853).
"""
