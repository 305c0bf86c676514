"""The rigid chain with a driven crawler: the drive's row in the O(N) multiplier solve.

``tetherlib.core.rigid`` solves (J M^-1 J^T) lambda = r for the strings (tridiagonal T) and the
crawler's D - 1 rows psi_i (border columns b_i, three non-zeros each; one row in the plane, two
in 3D, ``docs/model.md`` 15.4). The speed drive adds its constraint chi (``tetherlib.core.drive``)
as one more border column b_d with the same three strings:

    [[T, B, b_d], [B^T, C, c_d], [b_d^T, c_d^T, c_dd]] [lam; lam_c; lam_d] = [r; r_c; r_d].

In the plane B is one column and ``rigid.solve_rows`` takes (b_1, b_d) as its two columns: one
Thomas sweep with three right-hand sides and a 2x2 Schur complement, today's numbers. In 3D the
two crawler rows and the drive make three columns; the solve borders the crawler's two-column
system once more (block elimination): z = A2^-1 [r; r_c], y = A2^-1 [b_d; c_d] (two calls of
``rigid.solve_rows``), then lam_d = (r_d - h . z) / (c_dd - h . y), h = [b_d; c_d], and the
rest z - lam_d y. Still O(N), and the planar path is untouched.

The force drive adds no constraint: its thrust and viscous friction are applied forces; Coulomb
friction depends on the crawler's multipliers lam_c (a D - 1 vector), whose response beta to a
unit tangential pair costs O(1) once T^-1 B is known (T is symmetric: b . T^-1 r1 = (T^-1 b) . r1),
and the friction's own multipliers one more sweep. The free crawler never comes here
(``tetherlib.core.dynamics`` dispatches), so its numbers are untouched.
"""
from __future__ import annotations

import math

import numpy as np

from . import drive, rigid
from .environment import applied_accel
from .geometry import (add_row, crawler_axes, crawler_row, crawler_row_gamma, crawler_row_value, diff3, row_corner,
                       row_times)
from .jit import allocating_kernel, kernel
from .system import DRIVE_SPEED


# inlined at numba's IR level: views of ``ws`` made in the caller, counted as the caller counts
# (returned from a kernel without counting into one with it, their release would free ``ws``)
@kernel(inline="always")
def _cols(ws, three):
    """Work rows: (b2, x3, the drive's (or the unit pair's) column b_d, its solution x_d). In the
    plane b2, x3 are unused and b_d, x_d are rows 5, 6; in 3D b2, x3 are rows 5, 6 (as in
    ``rigid``) and b_d, x_d rows 7, 8."""
    if three:
        return ws[5], ws[6], ws[7], ws[8]
    return ws[2], ws[4], ws[5], ws[6]


@kernel
def _rows(pos, k, N, axes):
    """The crawler rows' gradients (9 components each; the second = the first, unused, in the
    plane)."""
    g1 = crawler_row(pos, k, N, axes[0], axes[1], axes[2])
    g2 = crawler_row(pos, k, N, axes[3], axes[4], axes[5]) if pos.shape[1] == 3 else g1
    return g1, g2


@kernel
def mask_driven(sys, ws, three, rhs):
    """The slack tether's slack strings out of the solve (``rigid.mask_rows``), every border
    column included."""
    b2, _, bd, _ = _cols(ws, three)
    rigid.mask_rows(sys.taut, ws[0], ws[1], ws[2], rhs)
    for j in range(bd.shape[0]):
        if sys.taut[j] == 0.0:
            bd[j] = 0.0
            if three:
                b2[j] = 0.0


@kernel
def _zero(col, lo, hi):
    for j in range(lo, hi):
        if col[j] != 0.0:
            return False
    return True


@kernel
def solve_driven(ws, three, k, c11, c12, c22, c1d, c2d, cdd, rhs, r1, r2, rd):
    """Solve the strings' system bordered by the crawler's rows (D - 1) and the drive's row (b_d
    in ``_cols``) in O(N); ``rhs`` is overwritten by the string multipliers; returns
    (lam_c1, lam_c2, lam_d) (lam_c2 = 0 in the plane)."""
    diag, off, b1, cp, x2 = ws[0], ws[1], ws[2], ws[3], ws[4]
    b2, x3, bd, xd = _cols(ws, three)
    if not three:
        l1, ld = rigid.solve_rows(diag, off, b1, bd, c11, c1d, cdd, 2, k, rhs, r1, rd, cp, x2, xd)
        return l1, 0.0, ld
    ns = diag.shape[0]
    lo, hi = max(0, k - 2), min(ns, k + 1)  # the border columns' only non-zeros
    if c12 == 0.0 and c2d == 0.0 and _zero(b2, lo, hi):
        # the out-of-plane row decoupled (a planar state in three columns): the planar solve of
        # (psi_1, chi), bit for bit, and psi_2 on its own
        l1, ld = rigid.solve_rows(diag, off, b1, bd, c11, c1d, cdd, 2, k, rhs, r1, rd, cp, x2, xd)
        return l1, r2 / c22, ld
    l1, l2 = rigid.solve_rows(diag, off, b1, b2, c11, c12, c22, 2, k, rhs, r1, r2, cp, x2, x3)
    for j in range(ns):
        xd[j] = bd[j]
    y1, y2 = rigid.solve_rows(diag, off, b1, b2, c11, c12, c22, 2, k, xd, c1d, c2d, cp, x2, x3)
    hz = c1d * l1 + c2d * l2
    hy = c1d * y1 + c2d * y2
    for j in range(lo, hi):
        hz += bd[j] * rhs[j]
        hy += bd[j] * xd[j]
    ld = (rd - hz) / (cdd - hy)
    for j in range(ns):
        rhs[j] -= ld * xd[j]
    return l1 - ld * y1, l2 - ld * y2, ld


@kernel
def driven_block(pos, minv, k, g1, g2, gd, ws, three):
    """The crawler rows' and the drive row's border columns and corners (strings block filled)."""
    N = pos.shape[0] - 1
    _, _, bd, _ = _cols(ws, three)
    c11, c12, c22 = rigid._crawler_block(pos, minv, k, g1, g2, ws[2], _cols(ws, three)[0])
    bd[:] = 0.0
    rigid._border(pos, minv, k, N, gd, bd)
    c2d = row_corner(minv, k, N, g2, gd) if three else 0.0
    return c11, c12, c22, row_corner(minv, k, N, g1, gd), c2d, row_corner(minv, k, N, gd, gd)


@kernel
def apply_driven(pos, minv, k, g1, g2, gd, rhs, l1, l2, ld, out):
    """out += M^-1 J^T [lam; l1, l2; ld] (l2 in 3D only, ld with the speed drive's row gd)."""
    N = pos.shape[0] - 1
    rigid._apply_strings(pos, minv, rhs, out)
    add_row(minv, k, N, g1, l1, out)
    if pos.shape[1] == 3:
        add_row(minv, k, N, g2, l2, out)
    add_row(minv, k, N, gd, ld, out)


@kernel
def pair_rhs(pos, minv, k, g1, g2, col):
    """Right-hand side -J M^-1 Q1 of a unit tangential pair (``drive.add_pair`` with f = 1 N):
    the strings' part into col (three non-zeros), the crawler rows' returned (r1, r2; r2 = 0 in
    the plane)."""
    N = pos.shape[0] - 1
    three = pos.shape[1] == 3
    u, ex, ey, ez, _ = drive.chord(pos, k, N)
    acx, acy, acz = minv[N] * ex, minv[N] * ey, minv[N] * ez
    amx, amy, amz = -minv[k - 1] * (1.0 - u) * ex, -minv[k - 1] * (1.0 - u) * ey, -minv[k - 1] * (1.0 - u) * ez
    akx, aky, akz = -minv[k] * u * ex, -minv[k] * u * ey, -minv[k] * u * ez
    col[:] = 0.0
    dx, dy, dz = diff3(pos, k, k - 1)
    col[k - 1] = -(dx * (akx - amx) + dy * (aky - amy) + dz * (akz - amz))
    if k >= 2:
        ux, uy, uz = diff3(pos, k - 1, k - 2)
        col[k - 2] = -(ux * amx + uy * amy + uz * amz)
    if k <= N - 2:
        ux, uy, uz = diff3(pos, k + 1, k)
        col[k] = ux * akx + uy * aky + uz * akz
    r1 = _row_pair(g1, acx, acy, acz, akx, aky, akz, amx, amy, amz, three)
    r2 = _row_pair(g2, acx, acy, acz, akx, aky, akz, amx, amy, amz, three) if three else 0.0
    return r1, r2


@kernel
def _row_pair(g, acx, acy, acz, akx, aky, akz, amx, amy, amz, three):
    # -g . a of a crawler row and the unit pair's accelerations (the in-plane sum first, in the
    # planar order)
    s = g[0] * acx + g[1] * acy + g[3] * akx + g[4] * aky + g[6] * amx + g[7] * amy
    if three:
        s += g[2] * acz + g[5] * akz + g[8] * amz
    return -s


@kernel
def _coulomb(pos, vel, k, ws, three, c11, c12, c22, l1, l2, sys):
    """The Coulomb force (N) consistent with its normal force, the unit pair's right-hand side
    left in the drive's column and returned (r1, r2) for its multipliers' solve."""
    N = pos.shape[0] - 1
    minv = sys.minv
    b1, x2 = ws[2], ws[4]
    b2, x3, col, _ = _cols(ws, three)
    a = crawler_axes(pos, k)
    g1, g2 = _rows(pos, k, N, a)
    _, _, _, _, ell = drive.chord(pos, k, N)
    rc1, rc2 = pair_rhs(pos, minv, k, g1, g2, col)
    if rigid.masked(sys):
        for j in range(col.shape[0]):
            if sys.taut[j] == 0.0:
                col[j] = 0.0
    ns = col.shape[0]
    bx2 = x2r1 = 0.0
    for j in range(max(0, k - 2), min(ns, k + 1)):
        bx2 += b1[j] * x2[j]
        x2r1 += x2[j] * col[j]
    sdot = drive.slip_speed(pos, vel, k, N)
    if not three:
        beta = (rc1 - x2r1) / (c11 - bx2)
        return drive.coulomb(l1, beta, ell, sdot, sys.drive_par), rc1, 0.0
    s12 = s22 = x3r1 = 0.0
    for j in range(max(0, k - 2), min(ns, k + 1)):
        s12 += b1[j] * x3[j]
        s22 += b2[j] * x3[j]
        x3r1 += x3[j] * col[j]
    # the crawler's 2x2 Schur complement S and the pair's response beta = S^-1 e_pair
    a11, a12, a22 = c11 - bx2, c12 - s12, c22 - s22
    e1, e2 = rc1 - x2r1, rc2 - x3r1
    if a12 == 0.0:  # decoupled (a planar state): beta_2 = 0 exactly, the planar force
        be1, be2 = e1 / a11, e2 / a22
    else:
        det = a11 * a22 - a12 * a12
        be1, be2 = (e1 * a22 - a12 * e2) / det, (a11 * e2 - a12 * e1) / det
    return drive.coulomb2(l1, l2, be1, be2, ell, sdot, sys.drive_par), rc1, rc2


@kernel
def accel(t, pos, vel, k, sys, acc):
    """Accelerations (into ``acc``) and multipliers (into ``sys.lam``) with the crawler on string
    k > 0 driven; positions (M, D), D = 2 or 3. ``sys.lam``: the strings, the crawler's D - 1
    rows, then (``drive.force_slot``) the drive and friction forces along e, N."""
    N = pos.shape[0] - 1
    ns = N - 1
    three = pos.shape[1] == 3
    minv, lam, ws = sys.minv, sys.lam, sys.ws
    diag, off, b1, cp, x2 = ws[0], ws[1], ws[2], ws[3], ws[4]
    b2, x3, col, _ = _cols(ws, three)
    fs = drive.force_slot(sys)
    applied_accel(t, pos, vel, sys, acc)
    f_thrust, f_visc = 0.0, 0.0
    if sys.drive != DRIVE_SPEED:
        f_thrust, f_visc = drive.known_forces(pos, vel, k, sys)
        drive.add_pair(pos, k, sys, f_thrust + f_visc, acc)
    rhs = lam[:ns]
    rigid._string_block(pos, vel, acc, minv, diag, off, b1, b2, rhs, True)
    a = crawler_axes(pos, k)
    g1, g2 = _rows(pos, k, N, a)
    r1 = crawler_row_gamma(vel, k, N, a[0], a[1], a[2]) - row_times(k, N, g1, acc)
    r2 = crawler_row_gamma(vel, k, N, a[3], a[4], a[5]) - row_times(k, N, g2, acc) if three else 0.0
    if sys.drive == DRIVE_SPEED:
        u_p, du, ddu = drive.string_target(t, k, sys)
        g = drive.speed_gradients(pos, k, N, u_p)
        c11, c12, c22, c1d, c2d, cdd = driven_block(pos, minv, k, g1, g2, g, ws, three)
        rd = drive.speed_gamma(pos, vel, k, N, u_p, du, ddu) - row_times(k, N, g, acc)
        if rigid.masked(sys):
            mask_driven(sys, ws, three, rhs)
        l1, l2, ld = solve_driven(ws, three, k, c11, c12, c22, c1d, c2d, cdd, rhs, r1, r2, rd)
        apply_driven(pos, minv, k, g1, g2, g, rhs, l1, l2, ld, acc)
        lam[ns] = l1
        if three:
            lam[ns + 1] = l2
        lam[fs] = ld * math.sqrt(g[0] * g[0] + g[1] * g[1] + g[2] * g[2])  # G_c = d: along e, times |d|
        lam[fs + 1] = 0.0
        return
    c11, c12, c22 = rigid._crawler_block(pos, minv, k, g1, g2, b1, b2)
    masked = rigid.masked(sys)
    if masked:
        rigid.mask_rows(sys.taut, diag, off, b1, rhs)
        if three:
            rigid.mask_rows(sys.taut, diag, off, b2, rhs)
    nb = pos.shape[1] - 1
    l1, l2 = rigid.solve_rows(diag, off, b1, b2, c11, c12, c22, nb, k, rhs, r1, r2, cp, x2, x3)
    f_c = 0.0
    rc1 = rc2 = 0.0
    if sys.drive_par[drive.PAR_MU] > 0.0:
        f_c, rc1, rc2 = _coulomb(pos, vel, k, ws, three, c11, c12, c22, l1, l2, sys)
    rigid.apply_rows(pos, minv, k, a, rhs, l1, l2, acc)
    if f_c != 0.0:  # NaN included: it stops the integration
        for j in range(ns):
            col[j] *= f_c
        m1, m2 = rigid.solve_rows(diag, off, b1, b2, c11, c12, c22, nb, k, col, f_c * rc1, f_c * rc2, cp, x2, x3)
        rigid.apply_rows(pos, minv, k, a, col, m1, m2, acc)
        drive.add_pair(pos, k, sys, f_c, acc)
        for j in range(ns):
            rhs[j] += col[j]
        l1 += m1
        l2 += m2
    lam[ns] = l1
    if three:
        lam[ns + 1] = l2
    lam[fs] = f_thrust
    lam[fs + 1] = f_visc + f_c


@kernel
def residual(t, pos, k, sys):
    """Largest violation of the chain's, the crawler's and the speed drive's constraints, m."""
    r = rigid.chain_residual(pos, k, sys)
    if sys.drive == DRIVE_SPEED and k > 0:
        r = max(r, drive.speed_residual(t, pos, k, sys))
    return r


@kernel
def project_velocities(pos, vel, k, sys, t):
    """Mass-weighted projection of the velocities onto J v = target at time t (s), in place:
    the speed drive's row asks for the prescribed rate; otherwise ``rigid.project_velocities``."""
    if sys.drive != DRIVE_SPEED or k == 0:
        rigid.project_velocities(pos, vel, k, sys)
        return
    N = pos.shape[0] - 1
    ns = N - 1
    three = pos.shape[1] == 3
    minv, lam, ws = sys.minv, sys.lam, sys.ws
    a = crawler_axes(pos, k)
    rigid._string_block(pos, pos, pos, minv, ws[0], ws[1], ws[2], _cols(ws, three)[0], ws[2], False)
    g1, g2 = _rows(pos, k, N, a)
    u_p, du, _ = drive.string_target(t, k, sys)
    g = drive.speed_gradients(pos, k, N, u_p)
    c11, c12, c22, c1d, c2d, cdd = driven_block(pos, minv, k, g1, g2, g, ws, three)
    rhs = lam[:ns]
    rigid.strings_times(pos, vel, rhs)
    for j in range(ns):
        rhs[j] = -rhs[j]
    r1 = -row_times(k, N, g1, vel)
    r2 = -row_times(k, N, g2, vel) if three else 0.0
    rd = drive.speed_velocity_target(pos, k, N, du) - row_times(k, N, g, vel)
    if rigid.masked(sys):
        mask_driven(sys, ws, three, rhs)
    l1, l2, ld = solve_driven(ws, three, k, c11, c12, c22, c1d, c2d, cdd, rhs, r1, r2, rd)
    apply_driven(pos, minv, k, g1, g2, g, rhs, l1, l2, ld, vel)


@allocating_kernel
def project_positions(pos, k, sys, t, tol, max_iter):
    """Mass-weighted Newton projection of the positions onto every constraint at time t (s), in
    place (the crawler rows' axes those of each iterate); returns the residual after it, m."""
    if sys.drive != DRIVE_SPEED or k == 0:
        return rigid.project_positions(pos, k, sys, tol, max_iter)
    N = pos.shape[0] - 1
    ns = N - 1
    three = pos.shape[1] == 3
    minv, lam, ws, Lc = sys.minv, sys.lam, sys.ws, sys.Lc
    u_p, _, _ = drive.string_target(t, k, sys)
    dq = np.zeros_like(pos)
    for _ in range(max_iter):
        if residual(t, pos, k, sys) <= tol:
            break
        a = crawler_axes(pos, k)
        rigid._string_block(pos, pos, pos, minv, ws[0], ws[1], ws[2], _cols(ws, three)[0], ws[2], False)
        g1, g2 = _rows(pos, k, N, a)
        g = drive.speed_gradients(pos, k, N, u_p)
        c11, c12, c22, c1d, c2d, cdd = driven_block(pos, minv, k, g1, g2, g, ws, three)
        rhs = lam[:ns]
        for j in range(1, N):
            dx, dy, dz = diff3(pos, j, j - 1)
            rhs[j - 1] = -0.5 * (dx * dx + dy * dy + dz * dz - Lc * Lc)
        r1 = -crawler_row_value(pos, k, N, a[0], a[1], a[2])
        r2 = -crawler_row_value(pos, k, N, a[3], a[4], a[5]) if three else 0.0
        rd = -drive.speed_value(pos, k, N, u_p)
        if rigid.masked(sys):
            mask_driven(sys, ws, three, rhs)
        l1, l2, ld = solve_driven(ws, three, k, c11, c12, c22, c1d, c2d, cdd, rhs, r1, r2, rd)
        dq[:, :] = 0.0
        apply_driven(pos, minv, k, g1, g2, g, rhs, l1, l2, ld, dq)
        for i in range(pos.shape[0]):
            for c in range(pos.shape[1]):
                pos[i, c] += dq[i, c]
    return residual(t, pos, k, sys)
