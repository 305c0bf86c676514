"""The elastic tether: tension-only spring-damper strings, the crawler on the chord of its string.

String j (1..N-1) joins particles j-1 and j; its length is l_j = |d_j|, d_j = p_j - p_{j-1},
and its unstretched length Lc. While stretched (l_j > Lc) it pulls both particles toward each
other with the tension

    T_j = max(0, EA (l_j - Lc) / Lc + c_j dl_j/dt),

and while slack (l_j <= Lc) it transmits nothing, damping included. The damping coefficient
c_j = 2 zeta sqrt(k mu_j) makes zeta the damping ratio of the string's own axial mode: the two
particles of the string (reduced mass mu_j) on a spring of stiffness k = EA / Lc.

The crawler keeps the paper's kinematics: it is a particle on the straight chord between
particles k-1 and k (constraint d_k x w = 0, w = c - p_{k-1}: one row, one multiplier, in the
plane; two rows (d_k x w) . a_i in 3D, ``docs/model.md`` 15.4), free to slide along it. Its position along the tether is the material coordinate
sigma = Lc (w . d_k) / |d_k|^2 (0 at particle k-1, Lc at particle k), so that s = (k-1) Lc + sigma
is arc length of unstretched tether from the mother. States have 2 (planar) or 3 columns (X, Y,
Z); one code path, Z = 0 read for a planar array (``docs/model.md`` 15.9). The power the clipped damping force takes
out, sum_j (T_j - T_el,j) dl_j/dt >= 0, is integrated in the ACC_DISSIPATED accumulator (``dynamics.rhs``).
"""
from __future__ import annotations

import math

from .geometry import (add_row, crawler_axes, crawler_row, crawler_row_gamma, crawler_row_value, diff3,
                       line_distance, row_corner, row_times)
from .environment import applied_accel
from .jit import kernel


@kernel
def string_tension(dx, dy, dvx, dvy, k_axial, Lc, c):
    """:func:`string_tension3` of a string in the orbit plane."""
    return string_tension3(dx, dy, 0.0, dvx, dvy, 0.0, k_axial, Lc, c)


@kernel
def string_tension3(dx, dy, dz, dvx, dvy, dvz, k_axial, Lc, c):
    """A string d = (dx, dy, dz) (m) stretching at d' = (dvx, dvy, dvz) (m/s), of stiffness k_axial
    (N/m), unstretched length Lc (m) and damping c (N s/m): (tension, its elastic part (N), length
    (m), dl/dt (m/s)).

    Scalars only: it runs once per string per right-hand side, and array arguments would cost
    reference counting on every call (measured: 4x the whole right-hand side).
    """
    ln = math.sqrt(dx * dx + dy * dy + dz * dz)
    if ln <= Lc:
        return 0.0, 0.0, ln, 0.0
    rate = (dx * dvx + dy * dvy + dz * dvz) / ln
    elastic = k_axial * (ln - Lc)
    T = elastic + c * rate
    if T < 0.0:
        T = 0.0
    return T, elastic, ln, rate


@kernel
def string_forces(pos, vel, sys, acc, fdamp, taut):
    """Add every string's pull to the accelerations; return the power dissipated, W.

    For a caller that books the damping's work itself and locates slack/taut switches (the
    Verlet step): ``fdamp`` (M, D) receives the damping part of the strings' forces on each body
    (N) and ``taut`` (N-1,) 1.0 for each string longer than Lc, else 0.0. Pass zero-length
    arrays to skip them.
    """
    minv, c_damp, k_axial, Lc = sys.minv, sys.c_damp, sys.k_axial, sys.Lc
    three = pos.shape[1] == 3
    power = 0.0
    book = fdamp.shape[0] > 0
    if book:
        for i in range(fdamp.shape[0]):  # a loop: numba's slice assignment costs ~10 % here
            for c in range(fdamp.shape[1]):
                fdamp[i, c] = 0.0
    for j in range(1, minv.shape[0] - 1):
        dx, dy, dz = diff3(pos, j, j - 1)
        dvx, dvy, dvz = diff3(vel, j, j - 1)
        T, elastic, ln, rate = string_tension3(dx, dy, dz, dvx, dvy, dvz, k_axial, Lc, c_damp[j - 1])
        if book:
            taut[j - 1] = 1.0 if elastic != 0.0 else 0.0
        if elastic == 0.0:  # slack: no force, no damping
            continue
        if book:
            g = (T - elastic) / ln
            fdamp[j - 1, 0] += g * dx
            fdamp[j - 1, 1] += g * dy
            fdamp[j, 0] -= g * dx
            fdamp[j, 1] -= g * dy
            if three:
                fdamp[j - 1, 2] += g * dz
                fdamp[j, 2] -= g * dz
        fx = T * dx / ln
        fy = T * dy / ln
        acc[j - 1, 0] += minv[j - 1] * fx
        acc[j - 1, 1] += minv[j - 1] * fy
        acc[j, 0] -= minv[j] * fx
        acc[j, 1] -= minv[j] * fy
        if three:
            fz = T * dz / ln
            acc[j - 1, 2] += minv[j - 1] * fz
            acc[j, 2] -= minv[j] * fz
        power += (T - elastic) * rate  # >= 0: c rate^2, or -T_el rate when clipped (rate < 0)
    return power


@kernel
def _solve_rows(c11, c12, c22, r1, r2, three):
    # the crawler rows' 1x1 (plane) or 2x2 (3D) system, its corner [[c11, c12], [c12, c22]]
    if not three:
        return r1 / c11, 0.0
    det = c11 * c22 - c12 * c12
    return (r1 * c22 - c12 * r2) / det, (c11 * r2 - c12 * r1) / det


@kernel
def crawler_constraint(pos, vel, k, sys, acc):
    """Enforce the crawler rows' psi_i'' = 0 (crawler on the chord of string k) with their
    multipliers (one in the plane, two in 3D), added to ``acc``; returns them (l1, l2)."""
    N = pos.shape[0] - 1
    minv = sys.minv
    three = pos.shape[1] == 3
    a = crawler_axes(pos, k)
    g1 = crawler_row(pos, k, N, a[0], a[1], a[2])
    r1 = crawler_row_gamma(vel, k, N, a[0], a[1], a[2]) - row_times(k, N, g1, acc)
    c11 = row_corner(minv, k, N, g1, g1)
    if not three:
        l1 = r1 / c11
        add_row(minv, k, N, g1, l1, acc)
        return l1, 0.0
    g2 = crawler_row(pos, k, N, a[3], a[4], a[5])
    r2 = crawler_row_gamma(vel, k, N, a[3], a[4], a[5]) - row_times(k, N, g2, acc)
    l1, l2 = _solve_rows(c11, row_corner(minv, k, N, g1, g2), row_corner(minv, k, N, g2, g2), r1, r2, True)
    add_row(minv, k, N, g1, l1, acc)
    add_row(minv, k, N, g2, l2, acc)
    return l1, l2


@kernel
def accel(t, pos, vel, k, sys, acc):
    """Accelerations (M, D) of the elastic tether and the crawler; returns the dissipated power, W.

    No explicit time dependence; ``t`` (s) is taken for the common signature. ``sys.lam[N-1]``
    receives the crawler's multiplier (and ``sys.lam[N]`` its second row's, in 3D).
    """
    N = pos.shape[0] - 1
    applied_accel(t, pos, vel, sys, acc)
    if k == 0:
        for c in range(pos.shape[1]):
            acc[N, c] = 0.0
    power = string_forces(pos, vel, sys, acc, sys.lam[:0].reshape((0, 2)), sys.lam[:0])
    l1, l2 = crawler_constraint(pos, vel, k, sys, acc) if k > 0 else (0.0, 0.0)
    sys.lam[N - 1] = l1
    if pos.shape[1] == 3:
        sys.lam[N] = l2
    return power


@kernel
def tensions(Y, sys, out):
    """String tensions (N-1,) of the state into ``out``, N (zero where slack)."""
    M = sys.minv.shape[0]
    for j in range(1, M - 1):
        dx, dy, dz = diff3(Y, j, j - 1)
        dvx, dvy, dvz = diff3(Y, M + j, M + j - 1)
        out[j - 1] = string_tension3(dx, dy, dz, dvx, dvy, dvz, sys.k_axial, sys.Lc, sys.c_damp[j - 1])[0]


@kernel
def residual(pos, k):
    """Distance of the crawler from the chord of its string, m (0 without a crawler)."""
    if k == 0:
        return 0.0
    return line_distance(pos, k, pos.shape[0] - 1)


@kernel
def restore(pos, vel, k, sys, tol, max_iter):
    """Mass-weighted projection of the crawler rows (positions, then velocities) in place; the
    rows' axes are those of each iterate.

    Returns the distance from the chord after the projection, m.
    """
    if k == 0:
        return 0.0
    N = pos.shape[0] - 1
    minv = sys.minv
    three = pos.shape[1] == 3
    for _ in range(max_iter):
        if residual(pos, k) <= tol:
            break
        a = crawler_axes(pos, k)
        g1 = crawler_row(pos, k, N, a[0], a[1], a[2])
        g2 = crawler_row(pos, k, N, a[3], a[4], a[5])
        r2 = -crawler_row_value(pos, k, N, a[3], a[4], a[5]) if three else 0.0
        l1, l2 = _solve_rows(row_corner(minv, k, N, g1, g1), row_corner(minv, k, N, g1, g2),
                             row_corner(minv, k, N, g2, g2), -crawler_row_value(pos, k, N, a[0], a[1], a[2]),
                             r2, three)
        add_row(minv, k, N, g1, l1, pos)
        if three:
            add_row(minv, k, N, g2, l2, pos)
    a = crawler_axes(pos, k)
    g1 = crawler_row(pos, k, N, a[0], a[1], a[2])
    g2 = crawler_row(pos, k, N, a[3], a[4], a[5])
    l1, l2 = _solve_rows(row_corner(minv, k, N, g1, g1), row_corner(minv, k, N, g1, g2),
                         row_corner(minv, k, N, g2, g2), -row_times(k, N, g1, vel),
                         -row_times(k, N, g2, vel) if three else 0.0, three)
    add_row(minv, k, N, g1, l1, vel)
    if three:
        add_row(minv, k, N, g2, l2, vel)
    return residual(pos, k)
