"""Applied accelerations in the Hill frame: gravity difference, centrifugal and Coriolis terms.

Offsets from the reference point are ~1 km while the orbit radius is ~6.8e6 m, so the exact
inverse-square field is written as a cancellation-free difference from the reference orbit's.
"""
from __future__ import annotations

import math

from .jit import kernel
from .system import GRAV_EXACT


@kernel
def exact_difference(X, Y, mu, R0):
    """Inverse-square gravity at (R0 + X, Y, 0) minus that at (R0, 0, 0), (X, Y) components, m/s^2."""
    gx, gy, _ = exact_difference3(X, Y, 0.0, mu, R0)
    return gx, gy


@kernel
def exact_difference3(X, Y, Z, mu, R0):
    """Inverse-square gravity at (R0 + X, Y, Z) minus that at (R0, 0, 0), m/s^2, without
    cancellation (``docs/model.md`` 15.2); for Z = 0 bit for bit the planar field (Z * Z adds 0)."""
    rx = R0 + X
    r2 = rx * rx + Y * Y + Z * Z
    r = math.sqrt(r2)
    dr = -(2.0 * R0 * X + X * X + Y * Y + Z * Z) / (R0 + r)  # R0 - r, without cancellation
    inv_r3 = 1.0 / (r2 * r)
    dinv = dr * (R0 * R0 + R0 * r + r2) * inv_r3 / (R0 * R0 * R0)  # 1/r^3 - 1/R0^3
    return -mu * (X * inv_r3 + R0 * dinv), -mu * Y * inv_r3, -mu * Z * inv_r3


@kernel
def applied(pos, vel, n, mu, R0, gravity, out):
    """Acceleration of every body (M, D) under gravity (code ``gravity``) and the frame's inertial
    terms, m/s^2; n the mean motion (rad/s), mu (m^3/s^2), R0 the reference radius (m).

    D = 2 (X, Y: the orbit plane) or 3 (X, Y, Z: Z the orbit normal, ``docs/model.md`` 15.2);
    the frame turns about Z, so Z feels gravity only: -mu Z / r^3 (exact) or -n^2 Z (linear).
    """
    n2 = n * n
    three = pos.shape[1] == 3
    for i in range(pos.shape[0]):
        X = pos[i, 0]
        Y = pos[i, 1]
        Z = pos[i, 2] if three else 0.0
        if gravity == GRAV_EXACT:
            gx, gy, gz = exact_difference3(X, Y, Z, mu, R0)
            ax = gx + n2 * X
            ay = gy + n2 * Y
        else:
            ax = 3.0 * n2 * X
            ay = 0.0
            gz = -n2 * Z
        out[i, 0] = ax + 2.0 * n * vel[i, 1]
        out[i, 1] = ay - 2.0 * n * vel[i, 0]
        if three:
            out[i, 2] = gz


@kernel
def applied_accel(pos, vel, sys, out):
    """:func:`applied` with the scalars of ``sys``."""
    applied(pos, vel, sys.n, sys.mu, sys.R0, sys.gravity, out)


@kernel
def gravity_difference(pos, sys, out):
    """Gravity at each body minus gravity at the reference point, m/s^2, in the Hill axes.

    The same field as :func:`applied_accel` without the rotating frame's centrifugal and
    Coriolis terms: what a non-rotating frame translating with the reference point sees.
    """
    n, mu, R0 = sys.n, sys.mu, sys.R0
    n2 = n * n
    three = pos.shape[1] == 3
    for i in range(pos.shape[0]):
        X = pos[i, 0]
        Y = pos[i, 1]
        Z = pos[i, 2] if three else 0.0
        if sys.gravity == GRAV_EXACT:
            gx, gy, gz = exact_difference3(X, Y, Z, mu, R0)
        else:
            gx, gy, gz = 2.0 * n2 * X, -n2 * Y, -n2 * Z
        out[i, 0] = gx
        out[i, 1] = gy
        if three:
            out[i, 2] = gz
