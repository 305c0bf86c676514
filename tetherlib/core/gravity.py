"""Applied accelerations in the Hill frame: gravity difference, centrifugal and Coriolis terms.

Offsets from the reference point are ~1 km while the orbit radius is ~6.8e6 m, so the exact
inverse-square field is written as a cancellation-free difference from the reference orbit's.
"""
from __future__ import annotations

import math

from numba import njit

from .system import GRAV_EXACT


@njit(cache=True)
def exact_difference(X, Y, mu, R0):
    """Inverse-square gravity at (R0 + X, Y) minus that at (R0, 0), m/s^2, without cancellation."""
    rx = R0 + X
    r2 = rx * rx + Y * Y
    r = math.sqrt(r2)
    dr = -(2.0 * R0 * X + X * X + Y * Y) / (R0 + r)  # R0 - r, without cancellation
    inv_r3 = 1.0 / (r2 * r)
    dinv = dr * (R0 * R0 + R0 * r + r2) * inv_r3 / (R0 * R0 * R0)  # 1/r^3 - 1/R0^3
    return -mu * (X * inv_r3 + R0 * dinv), -mu * Y * inv_r3


@njit(cache=True)
def applied(pos, vel, n, mu, R0, gravity, out):
    """Acceleration of every body (M, 2) under gravity (code ``gravity``) and the frame's inertial
    terms, m/s^2; n the mean motion (rad/s), mu (m^3/s^2), R0 the reference radius (m)."""
    n2 = n * n
    for i in range(pos.shape[0]):
        X = pos[i, 0]
        Y = pos[i, 1]
        if gravity == GRAV_EXACT:
            gx, gy = exact_difference(X, Y, mu, R0)
            ax = gx + n2 * X
            ay = gy + n2 * Y
        else:
            ax = 3.0 * n2 * X
            ay = 0.0
        out[i, 0] = ax + 2.0 * n * vel[i, 1]
        out[i, 1] = ay - 2.0 * n * vel[i, 0]


@njit(cache=True)
def applied_accel(pos, vel, sys, out):
    """:func:`applied` with the scalars of ``sys``."""
    applied(pos, vel, sys.n, sys.mu, sys.R0, sys.gravity, out)


@njit(cache=True)
def gravity_difference(pos, sys, out):
    """Gravity at each body minus gravity at the reference point, m/s^2, in the Hill axes.

    The same field as :func:`applied_accel` without the rotating frame's centrifugal and
    Coriolis terms: what a non-rotating frame translating with the reference point sees.
    """
    n, mu, R0 = sys.n, sys.mu, sys.R0
    n2 = n * n
    for i in range(pos.shape[0]):
        X = pos[i, 0]
        Y = pos[i, 1]
        if sys.gravity == GRAV_EXACT:
            out[i, 0], out[i, 1] = exact_difference(X, Y, mu, R0)
        else:
            out[i, 0] = 2.0 * n2 * X
            out[i, 1] = -n2 * Y
