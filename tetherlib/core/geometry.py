"""Geometry of the crawler's constraint and of a joint (small pure kernels).

Positions have D = 2 (X, Y: the orbit plane) or D = 3 (X, Y, Z: Z the orbit normal)
components (``docs/model.md`` 15.1); every kernel here computes in three components and reads a
Z of 0 for a planar array, so the planar problem is the 3D one restricted to Z = 0 (15.4).
"""
from __future__ import annotations

import math

from .jit import kernel
#: the planar crawler row's axis: a_1 = Z (section 15.4), its row d_k x w . Z the planar psi
PLANAR_AXES = (0.0, 0.0, 1.0, 0.0, 0.0, 0.0)


@kernel
def z_of(a, i):
    """Z component of row i of a (., 2) or (., 3) array: 0 in the plane."""
    return a[i, 2] if a.shape[1] == 3 else 0.0


@kernel
def diff3(a, i, j):
    """Row i minus row j of a (., 2) or (., 3) array as three components (Z = 0 in the plane)."""
    if a.shape[1] == 3:
        return a[i, 0] - a[j, 0], a[i, 1] - a[j, 1], a[i, 2] - a[j, 2]
    return a[i, 0] - a[j, 0], a[i, 1] - a[j, 1], 0.0


@kernel
def crawler_rows(pos):
    """Number of the crawler's constraint rows: 1 in the plane, 2 in 3D (``docs/model.md`` 15.4)."""
    return pos.shape[1] - 1


@kernel
def crawler_axes(pos, k):
    """The crawler rows' two unit axes a_1, a_2 (perpendicular to string k) as a 6-tuple.

    a_1 is the part of Z perpendicular to the string (of X when the string is within 45 deg of
    Z), normalised; a_2 = e x a_1 (section 15.4, as ``tetherlib.reference.dense.crawler_axes``).
    They are held fixed during one evaluation: each row is then a quadratic in the positions. A
    planar array has a_1 = Z exactly (its only row is today's psi); a_2 is then unused.
    """
    if pos.shape[1] == 2:
        return PLANAR_AXES
    dx, dy, dz = diff3(pos, k, k - 1)
    ln = math.sqrt(dx * dx + dy * dy + dz * dz)
    ex, ey, ez = dx / ln, dy / ln, dz / ln
    if abs(ez) < math.sqrt(0.5):
        rx, ry, rz = 0.0, 0.0, 1.0
    else:
        rx, ry, rz = 1.0, 0.0, 0.0
    p = rx * ex + ry * ey + rz * ez
    ax, ay, az = rx - p * ex, ry - p * ey, rz - p * ez
    la = math.sqrt(ax * ax + ay * ay + az * az)
    ax, ay, az = ax / la, ay / la, az / la
    return (ax, ay, az, ey * az - ez * ay, ez * ax - ex * az, ex * ay - ey * ax)


@kernel
def crawler_row(pos, k, N, ax, ay, az):
    """Gradients of the crawler row psi = (d_k x w) . a (a fixed; w = c - p_{k-1}) on the
    crawler, p_k and p_{k-1}, as 9 components (gc, gk, gm), m:
    gc = a x d_k, gk = w x a, gm = (d_k - w) x a (``docs/model.md`` 15.4)."""
    dx, dy, dz = diff3(pos, k, k - 1)
    wx, wy, wz = diff3(pos, N, k - 1)
    ux, uy, uz = dx - wx, dy - wy, dz - wz
    return (ay * dz - az * dy, az * dx - ax * dz, ax * dy - ay * dx,
            wy * az - wz * ay, wz * ax - wx * az, wx * ay - wy * ax,
            uy * az - uz * ay, uz * ax - ux * az, ux * ay - uy * ax)


@kernel
def row_corner(minv, k, N, g, h):
    """g M^-1 h^T for two crawler rows (9 gradient components each)."""
    return (minv[N] * (g[0] * h[0] + g[1] * h[1] + g[2] * h[2])
            + minv[k] * (g[3] * h[3] + g[4] * h[4] + g[5] * h[5])
            + minv[k - 1] * (g[6] * h[6] + g[7] * h[7] + g[8] * h[8]))


@kernel
def row_times(k, N, g, v):
    """g . v for a crawler row g (9 components) and velocities or accelerations v (M, D)."""
    s = (g[0] * v[N, 0] + g[1] * v[N, 1] + g[3] * v[k, 0] + g[4] * v[k, 1]
         + g[6] * v[k - 1, 0] + g[7] * v[k - 1, 1])
    if v.shape[1] == 3:
        s += g[2] * v[N, 2] + g[5] * v[k, 2] + g[8] * v[k - 1, 2]
    return s


@kernel
def add_row(minv, k, N, g, lam, out):
    """out += M^-1 g^T lam for a crawler row g (9 components)."""
    out[N, 0] += minv[N] * lam * g[0]
    out[N, 1] += minv[N] * lam * g[1]
    out[k, 0] += minv[k] * lam * g[3]
    out[k, 1] += minv[k] * lam * g[4]
    out[k - 1, 0] += minv[k - 1] * lam * g[6]
    out[k - 1, 1] += minv[k - 1] * lam * g[7]
    if out.shape[1] == 3:
        out[N, 2] += minv[N] * lam * g[2]
        out[k, 2] += minv[k] * lam * g[5]
        out[k - 1, 2] += minv[k - 1] * lam * g[8]


@kernel
def crawler_row_gamma(vel, k, N, ax, ay, az):
    """The velocity term of the row (d x w) . a: psi'' = G acc + 2 (d' x w') . a, so G acc = gamma
    with gamma = -2 (d' x w') . a (m^2/s^2)."""
    ddx, ddy, ddz = diff3(vel, k, k - 1)
    dwx, dwy, dwz = diff3(vel, N, k - 1)
    return -2.0 * ((ddy * dwz - ddz * dwy) * ax + (ddz * dwx - ddx * dwz) * ay + (ddx * dwy - ddy * dwx) * az)


@kernel
def crawler_row_value(pos, k, N, ax, ay, az):
    """The row's value psi = (d_k x w) . a, m^2."""
    dx, dy, dz = diff3(pos, k, k - 1)
    wx, wy, wz = diff3(pos, N, k - 1)
    return (dy * wz - dz * wy) * ax + (dz * wx - dx * wz) * ay + (dx * wy - dy * wx) * az


@kernel
def crawler_gradients(pos, k, N):
    """The planar row's gradients (gcx, gcy, gkx, gky, gmx, gmy): :func:`crawler_row` with a = Z
    for a planar array (the kernels not yet converted to three components call this)."""
    g = crawler_row(pos, k, N, 0.0, 0.0, 1.0)
    return (g[0], g[1], g[3], g[4], g[6], g[7])


@kernel
def crawler_gamma(vel, k, N):
    """The planar row's velocity term: :func:`crawler_row_gamma` with a = Z (m^2/s^2)."""
    return crawler_row_gamma(vel, k, N, 0.0, 0.0, 1.0)


@kernel
def line_distance(pos, k, N):
    """The crawler's distance from the line of string k, |d_k x w| / |d_k|, m."""
    dx, dy, dz = diff3(pos, k, k - 1)
    wx, wy, wz = diff3(pos, N, k - 1)
    cz = dx * wy - dy * wx
    if pos.shape[1] == 2:  # (the planar expression as it was: |psi| / |d|)
        return abs(cz) / math.sqrt(dx * dx + dy * dy)
    cx = dy * wz - dz * wy
    cy = dz * wx - dx * wz
    return math.sqrt(cx * cx + cy * cy + cz * cz) / math.sqrt(dx * dx + dy * dy + dz * dz)


@kernel
def string_length2(pos, j):
    """|d_j|^2 of string j (particles j-1, j), m^2."""
    dx, dy, dz = diff3(pos, j, j - 1)
    return dx * dx + dy * dy + dz * dz


@kernel
def joint_geometry(pos, J, forward):
    """Old and new string indices and the unit vector (3 components) of the new string (toward
    larger s): (old, new, ex, ey, ez)."""
    if forward:
        old, new = J, J + 1
    else:
        old, new = J + 1, J
    ex, ey, ez = diff3(pos, new, new - 1)
    ln = math.sqrt(ex * ex + ey * ey + ez * ez)
    return old, new, ex / ln, ey / ln, ez / ln


@kernel
def bend_angle(pos, old, new):
    """Angle from string ``old`` to string ``new``, rad: about the bend axis d_old x d_new, signed
    by that axis' Z component (in the plane: the signed angle about the orbit normal)."""
    ax, ay, az = diff3(pos, old, old - 1)
    bx, by, bz = diff3(pos, new, new - 1)
    cz = ax * by - ay * bx
    dot = ax * bx + ay * by + az * bz
    if pos.shape[1] == 2:
        return math.atan2(cz, dot)
    cx = ay * bz - az * by
    cy = az * bx - ax * bz
    s = math.sqrt(cx * cx + cy * cy + cz * cz)
    return math.atan2(s if cz >= 0.0 else -s, dot)
