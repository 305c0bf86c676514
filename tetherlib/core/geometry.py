"""Geometry of the crawler's constraint and of a joint (small pure kernels)."""
from __future__ import annotations

import math

from numba import njit


@njit(cache=True)
def crawler_gradients(pos, k, N):
    """Gradients of psi = d_k x w (crawler on the line of string k) on the crawler, p_k and
    p_{k-1}, as (gcx, gcy, gkx, gky, gmx, gmy)."""
    dx = pos[k, 0] - pos[k - 1, 0]
    dy = pos[k, 1] - pos[k - 1, 1]
    wx = pos[N, 0] - pos[k - 1, 0]
    wy = pos[N, 1] - pos[k - 1, 1]
    # perp(v) = (-v_y, v_x); grad_c = perp(d), grad_pk = -perp(w), grad_pk-1 = perp(w - d)
    return (-dy, dx, wy, -wx, -(wy - dy), wx - dx)


@njit(cache=True)
def crawler_gamma(vel, k, N):
    """The velocity term of psi = d x w: psi'' = G a + 2 (d' x w'), so G a = gamma with
    gamma = -2 (d' x w') (m^2/s^2)."""
    ddx = vel[k, 0] - vel[k - 1, 0]
    ddy = vel[k, 1] - vel[k - 1, 1]
    dwx = vel[N, 0] - vel[k - 1, 0]
    dwy = vel[N, 1] - vel[k - 1, 1]
    return -2.0 * (ddx * dwy - ddy * dwx)


@njit(cache=True)
def joint_geometry(pos, J, forward):
    """Old and new string indices and the unit vector of the new string (toward larger s)."""
    if forward:
        old, new = J, J + 1
    else:
        old, new = J + 1, J
    ex = pos[new, 0] - pos[new - 1, 0]
    ey = pos[new, 1] - pos[new - 1, 1]
    ln = math.sqrt(ex * ex + ey * ey)
    return old, new, ex / ln, ey / ln


@njit(cache=True)
def bend_angle(pos, old, new):
    """Signed angle from string ``old`` to string ``new`` (about the orbit normal), rad."""
    ax = pos[old, 0] - pos[old - 1, 0]
    ay = pos[old, 1] - pos[old - 1, 1]
    bx = pos[new, 0] - pos[new - 1, 0]
    by = pos[new, 1] - pos[new - 1, 1]
    return math.atan2(ax * by - ay * bx, ax * bx + ay * by)
