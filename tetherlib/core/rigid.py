"""The rigid-string chain: constraints, the O(N) multiplier solve and the projections.

Constraints (each a quadratic in the positions; layout of ``Y`` in ``tetherlib.core.system``):
- string j = 1..N-1:  phi_j = (|d_j|^2 - Lc^2) / 2,  d_j = p_j - p_{j-1};
- crawler on string k: psi = d_k x w,  w = c - p_{k-1}  (k = 0 means: no crawler).
``J M^-1 J^T`` is tridiagonal in the strings plus one border row/column with at most three
non-zeros (strings k-1, k, k+1), so every solve is a Thomas sweep plus a Schur complement.
Multipliers follow M a = Q + J^T lambda; string tension T_j = -lambda_j |d_j|.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from .geometry import crawler_gamma, crawler_gradients
from .gravity import applied
from .system import TETHER_SLACK


@njit(cache=True)
def assemble(pos, minv, k, diag, off, bvec):
    """Fill the tridiagonal (diag, off) and border (bvec) of J M^-1 J^T; return the corner."""
    N = pos.shape[0] - 1
    ns = N - 1
    for j in range(1, N):
        dx = pos[j, 0] - pos[j - 1, 0]
        dy = pos[j, 1] - pos[j - 1, 1]
        diag[j - 1] = (minv[j - 1] + minv[j]) * (dx * dx + dy * dy)
        if j < ns:
            ex = pos[j + 1, 0] - pos[j, 0]
            ey = pos[j + 1, 1] - pos[j, 1]
            off[j - 1] = -minv[j] * (dx * ex + dy * ey)
        bvec[j - 1] = 0.0
    if k == 0:
        return 1.0
    gcx, gcy, gkx, gky, gmx, gmy = crawler_gradients(pos, k, N)
    dx = pos[k, 0] - pos[k - 1, 0]
    dy = pos[k, 1] - pos[k - 1, 1]
    bvec[k - 1] = minv[k - 1] * (-(dx * gmx + dy * gmy)) + minv[k] * (dx * gkx + dy * gky)
    if k >= 2:
        ux = pos[k - 1, 0] - pos[k - 2, 0]
        uy = pos[k - 1, 1] - pos[k - 2, 1]
        bvec[k - 2] = minv[k - 1] * (ux * gmx + uy * gmy)
    if k <= N - 2:
        ux = pos[k + 1, 0] - pos[k, 0]
        uy = pos[k + 1, 1] - pos[k, 1]
        bvec[k] = -minv[k] * (ux * gkx + uy * gky)
    return (minv[N] * (gcx * gcx + gcy * gcy) + minv[k] * (gkx * gkx + gky * gky)
            + minv[k - 1] * (gmx * gmx + gmy * gmy))


@njit(cache=True)
def masked(sys):
    """True when the chain has slack strings (the slack tether, ``tetherlib.core.slack``)."""
    if sys.tether != TETHER_SLACK:
        return False
    for j in range(sys.taut.shape[0]):
        if sys.taut[j] == 0.0:
            return True
    return False


@njit(cache=True)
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


@njit(cache=True)
def solve_bordered(diag, off, bvec, corner, k, rhs, rc, cp, x2):
    """Solve [[T, b], [b^T, corner]] [lam; lam_c] = [rhs; rc] in O(N).

    T is symmetric positive definite, so the Thomas sweep needs no pivoting. ``rhs`` is
    overwritten by the string multipliers; the crawler multiplier is returned (0 if k == 0).
    """
    ns = diag.shape[0]
    d0 = diag[0]
    rhs[0] = rhs[0] / d0
    x2[0] = bvec[0] / d0
    if ns > 1:
        cp[0] = off[0] / d0
    for i in range(1, ns):
        den = diag[i] - off[i - 1] * cp[i - 1]
        if i < ns - 1:
            cp[i] = off[i] / den
        rhs[i] = (rhs[i] - off[i - 1] * rhs[i - 1]) / den
        x2[i] = (bvec[i] - off[i - 1] * x2[i - 1]) / den
    for i in range(ns - 2, -1, -1):
        rhs[i] -= cp[i] * rhs[i + 1]
        x2[i] -= cp[i] * x2[i + 1]
    if k == 0:
        return 0.0
    bx1 = 0.0
    bx2 = 0.0
    for j in range(max(0, k - 2), min(ns, k + 1)):
        bx1 += bvec[j] * rhs[j]
        bx2 += bvec[j] * x2[j]
    lam_c = (rc - bx1) / (corner - bx2)
    for i in range(ns):
        rhs[i] -= lam_c * x2[i]
    return lam_c


@njit(cache=True)
def apply_constraint_forces(pos, minv, k, lam, lam_c, out):
    """out += M^-1 J^T [lam; lam_c]  (accelerations, or velocity changes for impulses)."""
    N = pos.shape[0] - 1
    for j in range(1, N):
        dx = pos[j, 0] - pos[j - 1, 0]
        dy = pos[j, 1] - pos[j - 1, 1]
        lj = lam[j - 1]
        out[j, 0] += minv[j] * lj * dx
        out[j, 1] += minv[j] * lj * dy
        out[j - 1, 0] -= minv[j - 1] * lj * dx
        out[j - 1, 1] -= minv[j - 1] * lj * dy
    if k > 0:
        gcx, gcy, gkx, gky, gmx, gmy = crawler_gradients(pos, k, N)
        out[N, 0] += minv[N] * lam_c * gcx
        out[N, 1] += minv[N] * lam_c * gcy
        out[k, 0] += minv[k] * lam_c * gkx
        out[k, 1] += minv[k] * lam_c * gky
        out[k - 1, 0] += minv[k - 1] * lam_c * gmx
        out[k - 1, 1] += minv[k - 1] * lam_c * gmy


@njit(cache=True)
def jacobian_times(pos, k, v, out):
    """out[:N-1] = J_strings v, returns J_crawler v (0 if k == 0)."""
    N = pos.shape[0] - 1
    for j in range(1, N):
        dx = pos[j, 0] - pos[j - 1, 0]
        dy = pos[j, 1] - pos[j - 1, 1]
        out[j - 1] = dx * (v[j, 0] - v[j - 1, 0]) + dy * (v[j, 1] - v[j - 1, 1])
    if k == 0:
        return 0.0
    gcx, gcy, gkx, gky, gmx, gmy = crawler_gradients(pos, k, N)
    return (gcx * v[N, 0] + gcy * v[N, 1] + gkx * v[k, 0] + gky * v[k, 1]
            + gmx * v[k - 1, 0] + gmy * v[k - 1, 1])


@njit(cache=True)
def accel(t, pos, vel, k, sys, acc):
    """Accelerations of every body (into ``acc``) and the multipliers (into ``sys.lam``), O(N).

    Solves (J M^-1 J^T) lambda = gamma - J M^-1 Q with gamma = -Jdot qdot, then
    a = M^-1 (Q + J^T lambda). ``sys.lam`` has N entries: strings 1..N-1, then the crawler.
    The rigid chain has no explicit time dependence; ``t`` (s) is taken for the common signature.
    """
    N = pos.shape[0] - 1
    ns = N - 1
    minv, lam, ws = sys.minv, sys.lam, sys.ws
    diag, off, bvec, cp, x2 = ws[0], ws[1], ws[2], ws[3], ws[4]
    # the scalars, not the System: passing the tuple down costs ~10 % of a call at N ~ 100
    applied(pos, vel, sys.n, sys.mu, sys.R0, sys.gravity, acc)
    if k == 0:
        acc[N, 0] = 0.0
        acc[N, 1] = 0.0
    corner = assemble(pos, minv, k, diag, off, bvec)
    rhs = lam[:ns]
    jacobian_times(pos, 0, acc, rhs)
    for j in range(1, N):
        dvx = vel[j, 0] - vel[j - 1, 0]
        dvy = vel[j, 1] - vel[j - 1, 1]
        rhs[j - 1] = -(dvx * dvx + dvy * dvy) - rhs[j - 1]
    rc = 0.0
    if k > 0:
        gcx, gcy, gkx, gky, gmx, gmy = crawler_gradients(pos, k, N)
        ja = (gcx * acc[N, 0] + gcy * acc[N, 1] + gkx * acc[k, 0] + gky * acc[k, 1]
              + gmx * acc[k - 1, 0] + gmy * acc[k - 1, 1])
        rc = crawler_gamma(vel, k, N) - ja
    if masked(sys):
        mask_rows(sys.taut, diag, off, bvec, rhs)
    lam_c = solve_bordered(diag, off, bvec, corner, k, rhs, rc, cp, x2)
    lam[ns] = lam_c
    apply_constraint_forces(pos, minv, k, rhs, lam_c, acc)


@njit(cache=True)
def residual(pos, k, Lc):
    """Largest constraint violation, m: string length error or crawler distance from its string."""
    N = pos.shape[0] - 1
    worst = 0.0
    for j in range(1, N):
        dx = pos[j, 0] - pos[j - 1, 0]
        dy = pos[j, 1] - pos[j - 1, 1]
        e = abs(math.sqrt(dx * dx + dy * dy) - Lc)
        if e > worst:
            worst = e
    if k > 0:
        dx = pos[k, 0] - pos[k - 1, 0]
        dy = pos[k, 1] - pos[k - 1, 1]
        wx = pos[N, 0] - pos[k - 1, 0]
        wy = pos[N, 1] - pos[k - 1, 1]
        e = abs(dx * wy - dy * wx) / math.sqrt(dx * dx + dy * dy)
        if e > worst:
            worst = e
    return worst


@njit(cache=True)
def project_velocities(pos, vel, k, sys):
    """Mass-weighted projection of the velocities onto J v = 0 (in place).

    Equivalent to the perfectly plastic impulse that enforces the velocity constraints; it
    conserves linear and angular momentum (the constraint impulses are internal).
    """
    N = pos.shape[0] - 1
    ns = N - 1
    minv, lam, ws = sys.minv, sys.lam, sys.ws
    diag, off, bvec, cp, x2 = ws[0], ws[1], ws[2], ws[3], ws[4]
    corner = assemble(pos, minv, k, diag, off, bvec)
    rhs = lam[:ns]
    rc = -jacobian_times(pos, k, vel, rhs)
    for j in range(ns):
        rhs[j] = -rhs[j]
    if masked(sys):
        mask_rows(sys.taut, diag, off, bvec, rhs)
    lam_c = solve_bordered(diag, off, bvec, corner, k, rhs, rc, cp, x2)
    apply_constraint_forces(pos, minv, k, rhs, lam_c, vel)


@njit(cache=True)
def project_positions(pos, k, sys, tol, max_iter):
    """Mass-weighted Newton projection of the positions onto the constraints (in place).

    Returns the residual after the last iteration, m.
    """
    N = pos.shape[0] - 1
    ns = N - 1
    minv, lam, ws, Lc = sys.minv, sys.lam, sys.ws, sys.Lc
    diag, off, bvec, cp, x2 = ws[0], ws[1], ws[2], ws[3], ws[4]
    dq = np.zeros_like(pos)
    mask = masked(sys)
    for _ in range(max_iter):
        if (chain_residual(pos, k, sys) if mask else residual(pos, k, Lc)) <= tol:
            break
        corner = assemble(pos, minv, k, diag, off, bvec)
        rhs = lam[:ns]
        for j in range(1, N):
            dx = pos[j, 0] - pos[j - 1, 0]
            dy = pos[j, 1] - pos[j - 1, 1]
            rhs[j - 1] = -0.5 * (dx * dx + dy * dy - Lc * Lc)
        rc = 0.0
        if k > 0:
            dx = pos[k, 0] - pos[k - 1, 0]
            dy = pos[k, 1] - pos[k - 1, 1]
            wx = pos[N, 0] - pos[k - 1, 0]
            wy = pos[N, 1] - pos[k - 1, 1]
            rc = -(dx * wy - dy * wx)
        if mask:
            mask_rows(sys.taut, diag, off, bvec, rhs)
        lam_c = solve_bordered(diag, off, bvec, corner, k, rhs, rc, cp, x2)
        dq[:, :] = 0.0
        apply_constraint_forces(pos, minv, k, rhs, lam_c, dq)
        for i in range(pos.shape[0]):
            pos[i, 0] += dq[i, 0]
            pos[i, 1] += dq[i, 1]
    return chain_residual(pos, k, sys) if mask else residual(pos, k, Lc)


@njit(cache=True)
def chain_residual(pos, k, sys):
    """Largest violation, m, of the constraints in force: the taut strings' lengths (every
    string but the slack tether's slack ones, which may be shorter, never longer), the crawler's
    distance from its string's line."""
    N = pos.shape[0] - 1
    slack = sys.tether == TETHER_SLACK
    worst = 0.0
    for j in range(1, N):
        dx = pos[j, 0] - pos[j - 1, 0]
        dy = pos[j, 1] - pos[j - 1, 1]
        e = math.sqrt(dx * dx + dy * dy) - sys.Lc
        if not slack or sys.taut[j - 1] != 0.0:
            e = abs(e)
        if e > worst:
            worst = e
    if k > 0:
        dx = pos[k, 0] - pos[k - 1, 0]
        dy = pos[k, 1] - pos[k - 1, 1]
        wx = pos[N, 0] - pos[k - 1, 0]
        wy = pos[N, 1] - pos[k - 1, 1]
        e = abs(dx * wy - dy * wx) / math.sqrt(dx * dx + dy * dy)
        if e > worst:
            worst = e
    return worst
