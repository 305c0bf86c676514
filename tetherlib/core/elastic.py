"""The elastic tether: tension-only spring-damper strings, the crawler on the chord of its string.

String j (1..N-1) joins particles j-1 and j; its length is l_j = |d_j|, d_j = p_j - p_{j-1},
and its unstretched length Lc. While stretched (l_j > Lc) it pulls both particles toward each
other with the tension

    T_j = max(0, EA (l_j - Lc) / Lc + c_j dl_j/dt),

and while slack (l_j <= Lc) it transmits nothing, damping included. The damping coefficient
c_j = 2 zeta sqrt(k mu_j) makes zeta the damping ratio of the string's own axial mode: the two
particles of the string (reduced mass mu_j) on a spring of stiffness k = EA / Lc.

The crawler keeps the paper's kinematics: it is a particle on the straight chord between
particles k-1 and k (constraint psi = d_k x w = 0, w = c - p_{k-1}, one multiplier), free to
slide along it. Its position along the tether is the material coordinate
sigma = Lc (w . d_k) / |d_k|^2 (0 at particle k-1, Lc at particle k), so that s = (k-1) Lc + sigma
is arc length of unstretched tether from the mother. The power the clipped damping force takes
out, sum_j (T_j - T_el,j) dl_j/dt >= 0, is integrated in the ACC_DISSIPATED accumulator.
"""
from __future__ import annotations

import math

from numba import njit

from .geometry import crawler_gamma, crawler_gradients
from .gravity import applied_accel
from .system import ACC_DISSIPATED


@njit(cache=True)
def string_tension(dx, dy, dvx, dvy, k_axial, Lc, c):
    """A string d = (dx, dy) (m) stretching at d' = (dvx, dvy) (m/s), of stiffness k_axial (N/m),
    unstretched length Lc (m) and damping c (N s/m): (tension, its elastic part (N), length (m),
    dl/dt (m/s)).

    Scalars only: it runs once per string per right-hand side, and array arguments would cost
    reference counting on every call (measured: 4x the whole right-hand side).
    """
    ln = math.sqrt(dx * dx + dy * dy)
    if ln <= Lc:
        return 0.0, 0.0, ln, 0.0
    rate = (dx * dvx + dy * dvy) / ln
    elastic = k_axial * (ln - Lc)
    T = elastic + c * rate
    if T < 0.0:
        T = 0.0
    return T, elastic, ln, rate


@njit(cache=True)
def string_forces(pos, vel, sys, acc, fdamp, taut):
    """Add every string's pull to the accelerations; return the power dissipated, W.

    For a caller that books the damping's work itself and locates slack/taut switches (the
    Verlet step): ``fdamp`` (M, 2) receives the damping part of the strings' forces on each body
    (N) and ``taut`` (N-1,) 1.0 for each string longer than Lc, else 0.0. Pass zero-length
    arrays to skip them.
    """
    minv, c_damp, k_axial, Lc = sys.minv, sys.c_damp, sys.k_axial, sys.Lc
    power = 0.0
    book = fdamp.shape[0] > 0
    if book:
        for i in range(fdamp.shape[0]):  # a loop: numba's slice assignment costs ~10 % here
            fdamp[i, 0] = 0.0
            fdamp[i, 1] = 0.0
    for j in range(1, minv.shape[0] - 1):
        dx = pos[j, 0] - pos[j - 1, 0]
        dy = pos[j, 1] - pos[j - 1, 1]
        T, elastic, ln, rate = string_tension(dx, dy, vel[j, 0] - vel[j - 1, 0],
                                              vel[j, 1] - vel[j - 1, 1], k_axial, Lc, c_damp[j - 1])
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
        fx = T * dx / ln
        fy = T * dy / ln
        acc[j - 1, 0] += minv[j - 1] * fx
        acc[j - 1, 1] += minv[j - 1] * fy
        acc[j, 0] -= minv[j] * fx
        acc[j, 1] -= minv[j] * fy
        power += (T - elastic) * rate  # >= 0: c rate^2, or -T_el rate when clipped (rate < 0)
    return power


@njit(cache=True)
def crawler_constraint(pos, vel, k, sys, acc):
    """Enforce psi'' = 0 with one multiplier (crawler on the chord of string k); returns it."""
    N = pos.shape[0] - 1
    minv = sys.minv
    gcx, gcy, gkx, gky, gmx, gmy = crawler_gradients(pos, k, N)
    ja = (gcx * acc[N, 0] + gcy * acc[N, 1] + gkx * acc[k, 0] + gky * acc[k, 1]
          + gmx * acc[k - 1, 0] + gmy * acc[k - 1, 1])
    gamma = crawler_gamma(vel, k, N)
    corner = (minv[N] * (gcx * gcx + gcy * gcy) + minv[k] * (gkx * gkx + gky * gky)
              + minv[k - 1] * (gmx * gmx + gmy * gmy))
    lam = (gamma - ja) / corner
    acc[N, 0] += minv[N] * lam * gcx
    acc[N, 1] += minv[N] * lam * gcy
    acc[k, 0] += minv[k] * lam * gkx
    acc[k, 1] += minv[k] * lam * gky
    acc[k - 1, 0] += minv[k - 1] * lam * gmx
    acc[k - 1, 1] += minv[k - 1] * lam * gmy
    return lam


@njit(cache=True)
def accel(t, pos, vel, k, sys, acc):
    """Accelerations (M, 2) of the elastic tether and the crawler; returns the dissipated power, W.

    No explicit time dependence; ``t`` (s) is taken for the common signature. ``sys.lam[N-1]``
    receives the crawler's multiplier.
    """
    N = pos.shape[0] - 1
    applied_accel(pos, vel, sys, acc)
    if k == 0:
        acc[N, 0] = 0.0
        acc[N, 1] = 0.0
    power = string_forces(pos, vel, sys, acc, sys.lam[:0].reshape((0, 2)), sys.lam[:0])
    sys.lam[N - 1] = crawler_constraint(pos, vel, k, sys, acc) if k > 0 else 0.0
    return power


@njit(cache=True)
def rhs(t, Y, F, k, sys):
    """Time derivative of the state (2M + n_acc, 2) into F, the dissipated power included
    (when F has the accumulator rows; a bare (2M, 2) state gets the motion only)."""
    M = sys.minv.shape[0]
    F[:M] = Y[M:2 * M]
    F[2 * M:] = 0.0
    power = accel(t, Y[:M], Y[M:2 * M], k, sys, F[M:2 * M])
    row, col = ACC_DISSIPATED
    if F.shape[0] > 2 * M + row:
        F[2 * M + row, col] = power


@njit(cache=True)
def tensions(Y, sys, out):
    """String tensions (N-1,) of the state into ``out``, N (zero where slack)."""
    M = sys.minv.shape[0]
    for j in range(1, M - 1):
        d = Y[j] - Y[j - 1]
        v = Y[M + j] - Y[M + j - 1]
        out[j - 1] = string_tension(d[0], d[1], v[0], v[1], sys.k_axial, sys.Lc, sys.c_damp[j - 1])[0]


@njit(cache=True)
def residual(pos, k):
    """Distance of the crawler from the chord of its string, m (0 without a crawler)."""
    if k == 0:
        return 0.0
    N = pos.shape[0] - 1
    dx = pos[k, 0] - pos[k - 1, 0]
    dy = pos[k, 1] - pos[k - 1, 1]
    wx = pos[N, 0] - pos[k - 1, 0]
    wy = pos[N, 1] - pos[k - 1, 1]
    return abs(dx * wy - dy * wx) / math.sqrt(dx * dx + dy * dy)


@njit(cache=True)
def restore(pos, vel, k, sys, tol, max_iter):
    """Mass-weighted projection of the crawler constraint (positions, then velocities) in place.

    Returns the distance from the chord after the projection, m.
    """
    if k == 0:
        return 0.0
    N = pos.shape[0] - 1
    minv = sys.minv
    for _ in range(max_iter):
        if residual(pos, k) <= tol:
            break
        gcx, gcy, gkx, gky, gmx, gmy = crawler_gradients(pos, k, N)
        corner = (minv[N] * (gcx * gcx + gcy * gcy) + minv[k] * (gkx * gkx + gky * gky)
                  + minv[k - 1] * (gmx * gmx + gmy * gmy))
        dx = pos[k, 0] - pos[k - 1, 0]
        dy = pos[k, 1] - pos[k - 1, 1]
        wx = pos[N, 0] - pos[k - 1, 0]
        wy = pos[N, 1] - pos[k - 1, 1]
        lam = -(dx * wy - dy * wx) / corner
        pos[N, 0] += minv[N] * lam * gcx
        pos[N, 1] += minv[N] * lam * gcy
        pos[k, 0] += minv[k] * lam * gkx
        pos[k, 1] += minv[k] * lam * gky
        pos[k - 1, 0] += minv[k - 1] * lam * gmx
        pos[k - 1, 1] += minv[k - 1] * lam * gmy
    gcx, gcy, gkx, gky, gmx, gmy = crawler_gradients(pos, k, N)
    corner = (minv[N] * (gcx * gcx + gcy * gcy) + minv[k] * (gkx * gkx + gky * gky)
              + minv[k - 1] * (gmx * gmx + gmy * gmy))
    jv = (gcx * vel[N, 0] + gcy * vel[N, 1] + gkx * vel[k, 0] + gky * vel[k, 1]
          + gmx * vel[k - 1, 0] + gmy * vel[k - 1, 1])
    lam = -jv / corner
    vel[N, 0] += minv[N] * lam * gcx
    vel[N, 1] += minv[N] * lam * gcy
    vel[k, 0] += minv[k] * lam * gkx
    vel[k, 1] += minv[k] * lam * gky
    vel[k - 1, 0] += minv[k - 1] * lam * gmx
    vel[k - 1, 1] += minv[k - 1] * lam * gmy
    return residual(pos, k)
