"""The rigid-string chain: constraints, the O(N) multiplier solve and the projections.

Constraints (each a quadratic in the positions; layout of ``Y`` in ``tetherlib.core.system``):
- string j = 1..N-1:  phi_j = (|d_j|^2 - Lc^2) / 2,  d_j = p_j - p_{j-1};
- crawler on string k: psi_i = (d_k x w) . a_i,  w = c - p_{k-1}  (k = 0 means: no crawler),
  one row (a_1 = Z) in the plane, two in 3D (``docs/model.md`` 15.4; a_i from
  ``geometry.crawler_axes``, held fixed during one evaluation).
Positions have D = 2 or 3 components; one code path computes in 3D and reads Z = 0 for a planar
array, whose out-of-plane row has no column to act on and is dropped (15.4: the planar problem is
the 3D one restricted to Z = 0, so the planar numbers are today's).
``J M^-1 J^T`` is tridiagonal in the strings plus one border column per crawler row with at most
three non-zeros (strings k-1, k, k+1), so every solve is a Thomas sweep plus a 1x1 or 2x2 Schur
complement. Multipliers follow M a = Q + J^T lambda; string tension T_j = -lambda_j |d_j|.
"""
from __future__ import annotations

import math

import numpy as np

from .geometry import (PLANAR_AXES, add_row, crawler_axes, crawler_row, crawler_row_gamma, crawler_row_value,
                       diff3, line_distance, row_corner, row_times)
from . import environment
from .gravity import applied
from .jit import allocating_kernel, kernel
from .system import TETHER_SLACK


@kernel
def _border(pos, minv, k, N, g, col):
    """The border column (J_strings M^-1 G^T) of one crawler row with gradients g (9 components)
    into col (its three non-zeros; col zero elsewhere already)."""
    dx, dy, dz = diff3(pos, k, k - 1)
    col[k - 1] = (minv[k - 1] * (-(dx * g[6] + dy * g[7] + dz * g[8]))
                  + minv[k] * (dx * g[3] + dy * g[4] + dz * g[5]))
    if k >= 2:
        ux, uy, uz = diff3(pos, k - 1, k - 2)
        col[k - 2] = minv[k - 1] * (ux * g[6] + uy * g[7] + uz * g[8])
    if k <= N - 2:
        ux, uy, uz = diff3(pos, k + 1, k)
        col[k] = -minv[k] * (ux * g[3] + uy * g[4] + uz * g[5])


@kernel
def assemble_rows(pos, minv, k, axes, diag, off, b1, b2):
    """Fill the tridiagonal (diag, off) and the border columns b1 (and, in 3D, b2) of
    J M^-1 J^T for the crawler rows with axes ``axes`` (``geometry.crawler_axes``); return the
    corner (c11, c12, c22) (1, 0, 1 without a crawler; c12 = 0, c22 = 1 in the plane)."""
    N = pos.shape[0] - 1
    three = pos.shape[1] == 3
    _string_block(pos, pos, pos, minv, diag, off, b1, b2, b1, False)
    if k == 0:
        return 1.0, 0.0, 1.0
    g1 = crawler_row(pos, k, N, axes[0], axes[1], axes[2])
    g2 = crawler_row(pos, k, N, axes[3], axes[4], axes[5]) if three else g1
    return _crawler_block(pos, minv, k, g1, g2, b1, b2)


@kernel
def _string_block(pos, vel, acc, minv, diag, off, b1, b2, rhs, with_rhs):
    """The string block of J M^-1 J^T (diag, off), the border columns zeroed, and with
    ``with_rhs`` the strings' right-hand side gamma_j - (J acc)_j = -|d_j'|^2 - d_j . (a_j - a_{j-1})
    into rhs: one pass over the strings (each d_j computed once), which is most of a right-hand
    side's memory traffic."""
    N = pos.shape[0] - 1
    ns = N - 1
    three = pos.shape[1] == 3
    if ns < 1:
        return
    dx, dy, dz = diff3(pos, 1, 0)
    for j in range(1, N):
        diag[j - 1] = (minv[j - 1] + minv[j]) * (dx * dx + dy * dy + dz * dz)
        b1[j - 1] = 0.0
        if three:
            b2[j - 1] = 0.0
        if with_rhs:
            dvx, dvy, dvz = diff3(vel, j, j - 1)
            ja = dx * (acc[j, 0] - acc[j - 1, 0]) + dy * (acc[j, 1] - acc[j - 1, 1])
            if three:
                ja += dz * (acc[j, 2] - acc[j - 1, 2])
            rhs[j - 1] = -(dvx * dvx + dvy * dvy + dvz * dvz) - ja
        if j < ns:
            ex, ey, ez = diff3(pos, j + 1, j)
            off[j - 1] = -minv[j] * (dx * ex + dy * ey + dz * ez)
            dx, dy, dz = ex, ey, ez


@kernel
def _crawler_block(pos, minv, k, g1, g2, b1, b2):
    """The crawler rows' border columns (b2 in 3D only) and corner (c11, c12, c22) from their
    gradients g1, g2 (9 components each; g2 unused in the plane)."""
    N = pos.shape[0] - 1
    _border(pos, minv, k, N, g1, b1)
    c11 = row_corner(minv, k, N, g1, g1)
    if pos.shape[1] == 2:
        return c11, 0.0, 1.0
    _border(pos, minv, k, N, g2, b2)
    return c11, row_corner(minv, k, N, g1, g2), row_corner(minv, k, N, g2, g2)


@kernel
def assemble(pos, minv, k, diag, off, bvec):
    """The planar :func:`assemble_rows` (one crawler row, a_1 = Z): fill diag, off, bvec; return
    the corner. For the kernels not yet converted to three components (planar arrays only)."""
    return assemble_rows(pos, minv, k, PLANAR_AXES, diag, off, bvec, bvec)[0]


@kernel
def masked(sys):
    """True when the chain has slack strings (the slack tether, ``tetherlib.core.slack``)."""
    if sys.tether != TETHER_SLACK:
        return False
    for j in range(sys.taut.shape[0]):
        if sys.taut[j] == 0.0:
            return True
    return False


@kernel
def mask_rows(taut, diag, off, bvec, rhs):
    """Replace the rows of slack strings (``taut`` 0) by the identity: zero multiplier, no
    coupling to their neighbours; the chain falls apart into its taut pieces."""
    ns = diag.shape[0]
    for j in range(ns):
        if taut[j] == 0.0:
            diag[j] = 1.0
            if j < ns - 1:
                off[j] = 0.0
            if j > 0:
                off[j - 1] = 0.0
            bvec[j] = 0.0
            rhs[j] = 0.0


@kernel
def solve_rows(diag, off, b1, b2, c11, c12, c22, nb, k, rhs, r1, r2, cp, x2, x3):
    """Solve [[T, B], [B^T, C]] [lam; l] = [rhs; r] in O(N) with nb = 0, 1 or 2 border columns
    B = (b1, b2), corner C = [[c11, c12], [c12, c22]], r = (r1, r2).

    T is symmetric positive definite, so the Thomas sweep needs no pivoting; one sweep carries
    rhs and the nb columns (x2 = T^-1 b1, x3 = T^-1 b2), then the nb x nb Schur complement gives
    the crawler multipliers l. ``rhs`` is overwritten by the string multipliers; returns (l1, l2)
    (zeros for the columns not there; with nb < 2, b2 and x3 are not touched).
    """
    ns = diag.shape[0]
    d0 = diag[0]
    rhs[0] = rhs[0] / d0
    if nb >= 1:
        x2[0] = b1[0] / d0
    if nb == 2:
        x3[0] = b2[0] / d0
    if ns > 1:
        cp[0] = off[0] / d0
    if nb == 2:
        for i in range(1, ns):
            den = diag[i] - off[i - 1] * cp[i - 1]
            if i < ns - 1:
                cp[i] = off[i] / den
            rhs[i] = (rhs[i] - off[i - 1] * rhs[i - 1]) / den
            x2[i] = (b1[i] - off[i - 1] * x2[i - 1]) / den
            x3[i] = (b2[i] - off[i - 1] * x3[i - 1]) / den
        for i in range(ns - 2, -1, -1):
            rhs[i] -= cp[i] * rhs[i + 1]
            x2[i] -= cp[i] * x2[i + 1]
            x3[i] -= cp[i] * x3[i + 1]
    else:
        for i in range(1, ns):
            den = diag[i] - off[i - 1] * cp[i - 1]
            if i < ns - 1:
                cp[i] = off[i] / den
            rhs[i] = (rhs[i] - off[i - 1] * rhs[i - 1]) / den
            x2[i] = (b1[i] - off[i - 1] * x2[i - 1]) / den
        for i in range(ns - 2, -1, -1):
            rhs[i] -= cp[i] * rhs[i + 1]
            x2[i] -= cp[i] * x2[i + 1]
    if nb == 0 or k == 0:
        return 0.0, 0.0
    if nb == 1:
        bx1 = 0.0
        bx2 = 0.0
        for j in range(max(0, k - 2), min(ns, k + 1)):  # the column's only non-zeros
            bx1 += b1[j] * rhs[j]
            bx2 += b1[j] * x2[j]
        l1 = (r1 - bx1) / (c11 - bx2)
        for i in range(ns):
            rhs[i] -= l1 * x2[i]
        return l1, 0.0
    s11 = s12 = s22 = g1 = g2 = 0.0
    for j in range(max(0, k - 2), min(ns, k + 1)):  # the columns' only non-zeros
        s11 += b1[j] * x2[j]
        s12 += b1[j] * x3[j]
        s22 += b2[j] * x3[j]
        g1 += b1[j] * rhs[j]
        g2 += b2[j] * rhs[j]
    a11, a12, a22 = c11 - s11, c12 - s12, c22 - s22
    e1, e2 = r1 - g1, r2 - g2
    if a12 == 0.0:  # decoupled (the 3D crawler at a planar state): the 1x1 solves, bit for bit
        l1 = e1 / a11
        l2 = e2 / a22
    else:
        det = a11 * a22 - a12 * a12
        l1 = (e1 * a22 - a12 * e2) / det
        l2 = (a11 * e2 - a12 * e1) / det
    for i in range(ns):
        rhs[i] -= l1 * x2[i] + l2 * x3[i]
    return l1, l2


@kernel
def solve_bordered(diag, off, bvec, corner, k, rhs, rc, cp, x2):
    """Solve [[T, b], [b^T, corner]] [lam; lam_c] = [rhs; rc] in O(N): :func:`solve_rows` with
    one border column. ``rhs`` is overwritten by the string multipliers; the crawler multiplier
    is returned (0 if k == 0)."""
    return solve_rows(diag, off, bvec, bvec, corner, 0.0, 1.0, 1, k, rhs, rc, 0.0, cp, x2, x2)[0]


@kernel
def apply_rows(pos, minv, k, axes, lam, l1, l2, out):
    """out += M^-1 J^T [lam; l1, l2]  (accelerations, or velocity changes for impulses); the
    crawler rows with axes ``axes``, l2 (the out-of-plane row) only in 3D."""
    _apply_strings(pos, minv, lam, out)
    if k > 0:
        N = pos.shape[0] - 1
        add_row(minv, k, N, crawler_row(pos, k, N, axes[0], axes[1], axes[2]), l1, out)
        if pos.shape[1] == 3:
            add_row(minv, k, N, crawler_row(pos, k, N, axes[3], axes[4], axes[5]), l2, out)


@kernel
def _apply_strings(pos, minv, lam, out):
    """out += M^-1 J_strings^T lam."""
    N = pos.shape[0] - 1
    three = pos.shape[1] == 3
    for j in range(1, N):
        dx, dy, dz = diff3(pos, j, j - 1)
        lj = lam[j - 1]
        out[j, 0] += minv[j] * lj * dx
        out[j, 1] += minv[j] * lj * dy
        out[j - 1, 0] -= minv[j - 1] * lj * dx
        out[j - 1, 1] -= minv[j - 1] * lj * dy
        if three:
            out[j, 2] += minv[j] * lj * dz
            out[j - 1, 2] -= minv[j - 1] * lj * dz


@kernel
def apply_constraint_forces(pos, minv, k, lam, lam_c, out):
    """out += M^-1 J^T [lam; lam_c]: the planar :func:`apply_rows` (one crawler row, a_1 = Z)."""
    apply_rows(pos, minv, k, PLANAR_AXES, lam, lam_c, 0.0, out)


@kernel
def strings_times(pos, v, out):
    """out[:N-1] = J_strings v (m^2/s for velocities)."""
    N = pos.shape[0] - 1
    three = pos.shape[1] == 3
    for j in range(1, N):
        dx, dy, dz = diff3(pos, j, j - 1)
        s = dx * (v[j, 0] - v[j - 1, 0]) + dy * (v[j, 1] - v[j - 1, 1])
        if three:
            s += dz * (v[j, 2] - v[j - 1, 2])
        out[j - 1] = s


@kernel
def rows_times(pos, k, axes, v):
    """(J_psi1 v, J_psi2 v) of the crawler rows with axes ``axes`` ((0, 0) if k == 0; the second
    0 in the plane)."""
    if k == 0:
        return 0.0, 0.0
    N = pos.shape[0] - 1
    r1 = row_times(k, N, crawler_row(pos, k, N, axes[0], axes[1], axes[2]), v)
    if pos.shape[1] == 2:
        return r1, 0.0
    return r1, row_times(k, N, crawler_row(pos, k, N, axes[3], axes[4], axes[5]), v)


@kernel
def jacobian_times(pos, k, v, out):
    """out[:N-1] = J_strings v, returns J_crawler v (0 if k == 0): the planar row (a_1 = Z)."""
    strings_times(pos, v, out)
    return rows_times(pos, k, PLANAR_AXES, v)[0]


@kernel
def _axes(pos, k):
    return crawler_axes(pos, k) if k > 0 else PLANAR_AXES


# inlined at numba's IR level: views of ``ws`` made in the caller, counted as the caller counts
# (returned from a kernel without counting into one with it, their release would free ``ws``)
@kernel(inline="always")
def _columns(ws, three):
    # the second border column and its sweep (3D) in work rows 5, 6
    if three:
        return ws[5], ws[6]
    return ws[2], ws[4]


@kernel
def accel(t, pos, vel, k, sys, acc):
    """Accelerations of every body (into ``acc``) and the multipliers (into ``sys.lam``), O(N).

    Solves (J M^-1 J^T) lambda = gamma - J M^-1 Q with gamma = -Jdot qdot, then
    a = M^-1 (Q + J^T lambda). ``sys.lam``: strings 1..N-1, then the crawler's rows (one in the
    plane, at N - 1; two in 3D, at N - 1 and N). ``pos``, ``vel``, ``acc`` are (M, D), D = 2 or 3.
    The rigid chain has no explicit time dependence; ``t`` (s) is taken for the common signature.
    """
    N = pos.shape[0] - 1
    ns = N - 1
    three = pos.shape[1] == 3
    minv, lam, ws = sys.minv, sys.lam, sys.ws
    diag, off, b1, cp, x2 = ws[0], ws[1], ws[2], ws[3], ws[4]
    b2, x3 = _columns(ws, three)
    # the scalars, not the System: passing the tuple down costs ~10 % of a call at N ~ 100
    if sys.env:
        environment.applied(t, pos, vel, sys, acc)
    else:
        applied(pos, vel, sys.n, sys.mu, sys.R0, sys.gravity, acc)
    if k == 0:
        for c in range(pos.shape[1]):
            acc[N, c] = 0.0
    rhs = lam[:ns]
    _string_block(pos, vel, acc, minv, diag, off, b1, b2, rhs, True)
    c11, c12, c22 = 1.0, 0.0, 1.0
    r1 = r2 = 0.0
    if k > 0:
        # each row's gradients once, for its border, corner, right-hand side and forces
        a = crawler_axes(pos, k)
        g1 = crawler_row(pos, k, N, a[0], a[1], a[2])
        g2 = crawler_row(pos, k, N, a[3], a[4], a[5]) if three else g1
        c11, c12, c22 = _crawler_block(pos, minv, k, g1, g2, b1, b2)
        r1 = crawler_row_gamma(vel, k, N, a[0], a[1], a[2]) - row_times(k, N, g1, acc)
        if three:
            r2 = crawler_row_gamma(vel, k, N, a[3], a[4], a[5]) - row_times(k, N, g2, acc)
    if masked(sys):
        mask_rows(sys.taut, diag, off, b1, rhs)
        if three:
            mask_rows(sys.taut, diag, off, b2, rhs)
    l1, l2 = solve_rows(diag, off, b1, b2, c11, c12, c22, pos.shape[1] - 1, k, rhs, r1, r2, cp, x2, x3)
    lam[ns] = l1
    if three:
        lam[ns + 1] = l2
    _apply_strings(pos, minv, rhs, acc)
    if k > 0:
        add_row(minv, k, N, g1, l1, acc)
        if three:
            add_row(minv, k, N, g2, l2, acc)


@kernel
def residual(pos, k, Lc):
    """Largest constraint violation, m: string length error or crawler distance from its string."""
    N = pos.shape[0] - 1
    worst = 0.0
    for j in range(1, N):
        dx, dy, dz = diff3(pos, j, j - 1)
        e = abs(math.sqrt(dx * dx + dy * dy + dz * dz) - Lc)
        if e > worst:
            worst = e
    if k > 0:
        e = line_distance(pos, k, N)
        if e > worst:
            worst = e
    return worst


@kernel
def project_velocities(pos, vel, k, sys):
    """Mass-weighted projection of the velocities onto J v = 0 (in place).

    Equivalent to the perfectly plastic impulse that enforces the velocity constraints; it
    conserves linear and angular momentum (the constraint impulses are internal).
    """
    N = pos.shape[0] - 1
    ns = N - 1
    three = pos.shape[1] == 3
    minv, lam, ws = sys.minv, sys.lam, sys.ws
    diag, off, b1, cp, x2 = ws[0], ws[1], ws[2], ws[3], ws[4]
    b2, x3 = _columns(ws, three)
    axes = _axes(pos, k)
    c11, c12, c22 = assemble_rows(pos, minv, k, axes, diag, off, b1, b2)
    rhs = lam[:ns]
    strings_times(pos, vel, rhs)
    r1, r2 = rows_times(pos, k, axes, vel)
    for j in range(ns):
        rhs[j] = -rhs[j]
    if masked(sys):
        mask_rows(sys.taut, diag, off, b1, rhs)
        if three:
            mask_rows(sys.taut, diag, off, b2, rhs)
    l1, l2 = solve_rows(diag, off, b1, b2, c11, c12, c22, pos.shape[1] - 1, k, rhs, -r1, -r2, cp, x2, x3)
    apply_rows(pos, minv, k, axes, rhs, l1, l2, vel)


@allocating_kernel
def project_positions(pos, k, sys, tol, max_iter):
    """Mass-weighted Newton projection of the positions onto the constraints (in place); the
    crawler rows' axes are those of each iterate.

    Returns the residual after the last iteration, m.
    """
    N = pos.shape[0] - 1
    ns = N - 1
    three = pos.shape[1] == 3
    minv, lam, ws, Lc = sys.minv, sys.lam, sys.ws, sys.Lc
    diag, off, b1, cp, x2 = ws[0], ws[1], ws[2], ws[3], ws[4]
    b2, x3 = _columns(ws, three)
    dq = np.zeros_like(pos)
    mask = masked(sys)
    for _ in range(max_iter):
        if (chain_residual(pos, k, sys) if mask else residual(pos, k, Lc)) <= tol:
            break
        axes = _axes(pos, k)
        c11, c12, c22 = assemble_rows(pos, minv, k, axes, diag, off, b1, b2)
        rhs = lam[:ns]
        for j in range(1, N):
            dx, dy, dz = diff3(pos, j, j - 1)
            rhs[j - 1] = -0.5 * (dx * dx + dy * dy + dz * dz - Lc * Lc)
        r1 = r2 = 0.0
        if k > 0:
            r1 = -crawler_row_value(pos, k, N, axes[0], axes[1], axes[2])
            if three:
                r2 = -crawler_row_value(pos, k, N, axes[3], axes[4], axes[5])
        if mask:
            mask_rows(sys.taut, diag, off, b1, rhs)
            if three:
                mask_rows(sys.taut, diag, off, b2, rhs)
        l1, l2 = solve_rows(diag, off, b1, b2, c11, c12, c22, pos.shape[1] - 1, k, rhs, r1, r2, cp, x2, x3)
        dq[:, :] = 0.0
        apply_rows(pos, minv, k, axes, rhs, l1, l2, dq)
        for i in range(pos.shape[0]):
            for c in range(pos.shape[1]):
                pos[i, c] += dq[i, c]
    return chain_residual(pos, k, sys) if mask else residual(pos, k, Lc)


@kernel
def chain_residual(pos, k, sys):
    """Largest violation, m, of the constraints in force: the taut strings' lengths (every
    string but the slack tether's slack ones, which may be shorter, never longer), the crawler's
    distance from its string's line."""
    N = pos.shape[0] - 1
    slack = sys.tether == TETHER_SLACK
    worst = 0.0
    for j in range(1, N):
        dx, dy, dz = diff3(pos, j, j - 1)
        e = math.sqrt(dx * dx + dy * dy + dz * dz) - sys.Lc
        if not slack or sys.taut[j - 1] != 0.0:
            e = abs(e)
        if e > worst:
            worst = e
    if k > 0:
        e = line_distance(pos, k, N)
        if e > worst:
            worst = e
    return worst
