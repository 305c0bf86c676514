"""Joint-crossing maps (``docs/model.md``, crossing a joint) as small functions on the state arrays.

When the crawler reaches joint J (particle J) it leaves string ``old`` for string ``new``.
Every map acts on velocities only and leaves the crawler exactly at particle J; afterwards
every velocity constraint of the new configuration holds.

- ``elastic``: internal impulse +P on the crawler, -P on particle J (the tether responding
  through its rigid strings) such that the crawler's velocity relative to particle J lies along
  the new string and kinetic energy is unchanged. Momentum and angular momentum are conserved.
- ``plastic``: the same impulse with the relative speed that keeps momentum and loses energy;
  identical to the mass-weighted projection onto the new velocity constraints.
- ``paper``: the paper's Eqs. 14-15 as printed, then a mass-weighted projection.

A speed-driven crawler (``speed_crossing``) keeps its prescribed speed whatever ``sys.crossing``:
the same internal impulse with the prescribed relative speed; the energy it changes is the drive's.
"""
from __future__ import annotations

import math

import numpy as np

from . import rigid_drive
from .drive import profile
from .geometry import bend_angle, joint_geometry
from .jit import allocating_kernel, kernel
from .rigid import project_velocities
from .system import CROSS_ELASTIC, CROSS_PAPER, DRIVE_SPEED, TETHER_ELASTIC

#: impulse_crossing status: the crawler goes on past the joint
CROSSED = 0
#: impulse_crossing status: the map leaves the crawler no speed past the joint (it stays there)
STUCK = 1


@allocating_kernel
def tether_mobility(pos, J, sys):
    """D x D mobility W of particle J in the tether alone: dv_J = W @ impulse, s/kg (D = 2 or 3
    columns of ``pos``: one unit impulse per component, ``docs/model.md`` 15.5).

    Rigid strings pass an impulse on to the whole chain; elastic strings transmit forces, not
    impulses, so on an elastic tether the particle alone takes it: W = I / m_J.
    """
    minv = sys.minv
    D = pos.shape[1]
    W = np.zeros((D, D))
    if sys.tether == TETHER_ELASTIC:
        for a in range(D):
            W[a, a] = minv[J]
        return W
    v = np.zeros_like(pos)
    for a in range(D):
        v[:, :] = 0.0
        v[J, a] = minv[J]
        project_velocities(pos, v, 0, sys)
        for b in range(D):
            W[b, a] = v[J, b]
    return W


@kernel
def _inverse2(a00, a01, a10, a11):
    # a 2x2 inverse by its adjugate, as the planar maps have always computed it
    det = a00 * a11 - a01 * a10
    return a11 / det, -a01 / det, -a10 / det, a00 / det


@allocating_kernel
def contact_matrix(pos, J, sys):
    """K = W + I / m_c, how the crawler's velocity relative to particle J answers an internal
    impulse between them (W: :func:`tether_mobility`), s/kg, and K^-1: (K, K^-1), D x D,
    symmetric positive definite.

    In 3D K^-1 is taken by eliminating Z first (the Schur complement S = A - b b^T / c of
    K = [[A, b], [b^T, c]]): at a planar state b = 0 exactly, so the in-plane block of K^-1 is
    the planar map's 2x2 inverse bit for bit and a planar start crosses joints as the plane does.
    """
    K = tether_mobility(pos, J, sys)
    mci = sys.minv[pos.shape[0] - 1]
    D = K.shape[0]
    for a in range(D):
        K[a, a] += mci
    Ki = np.empty_like(K)
    if D == 2:
        Ki[0, 0], Ki[0, 1], Ki[1, 0], Ki[1, 1] = _inverse2(K[0, 0], K[0, 1], K[1, 0], K[1, 1])
        return K, Ki
    b0, b1, c = K[0, 2], K[1, 2], K[2, 2]
    s00, s01, s10, s11 = _inverse2(K[0, 0] - b0 * b0 / c, K[0, 1] - b0 * b1 / c,
                                   K[1, 0] - b1 * b0 / c, K[1, 1] - b1 * b1 / c)
    Ki[0, 0], Ki[0, 1], Ki[1, 0], Ki[1, 1] = s00, s01, s10, s11
    t0 = -(s00 * b0 + s01 * b1) / c  # -S^-1 b / c
    t1 = -(s10 * b0 + s11 * b1) / c
    Ki[0, 2], Ki[1, 2] = t0, t1
    Ki[2, 0], Ki[2, 1] = t0, t1
    Ki[2, 2] = 1.0 / c - (b0 * t0 + b1 * t1) / c
    return K, Ki


@kernel
def solve_contact(K, Ki, r, out):
    """out = K^-1 r (the planar form as it was: (k11 rx - k01 ry) / det K, ...)."""
    D = K.shape[0]
    if D == 2 or (K[0, 2] == 0.0 and K[1, 2] == 0.0):  # (Z decoupled: a planar state in 3D)
        det = K[0, 0] * K[1, 1] - K[0, 1] * K[1, 0]
        out[0] = (K[1, 1] * r[0] - K[0, 1] * r[1]) / det
        out[1] = (-K[1, 0] * r[0] + K[0, 0] * r[1]) / det
        if D == 3:
            out[2] = r[2] / K[2, 2]
        return
    for a in range(D):
        s = Ki[a, 0] * r[0]
        for b in range(1, D):
            s += Ki[a, b] * r[b]
        out[a] = s


@allocating_kernel
def impulse_crossing(pos, vel, J, forward, sys):
    """Apply the elastic or plastic crossing impulse (``sys.crossing``) at joint J in place.

    Returns (new string index, sdot after, status): status CROSSED, or STUCK when the plastic
    map leaves the crawler no speed along its direction of travel (it would stop at J).
    """
    N = pos.shape[0] - 1
    D = pos.shape[1]
    minv = sys.minv
    old, new, ex, ey, ez = joint_geometry(pos, J, forward)
    e = np.array((ex, ey, ez))[:D]
    mci = minv[N]
    _, Ki = contact_matrix(pos, J, sys)
    u = np.empty(D)
    for a in range(D):
        u[a] = vel[N, a] - vel[J, a]
    uKu = eKe = eKu = 0.0
    for a in range(D):
        ku = Ki[a, 0] * u[0]
        ke = Ki[a, 0] * e[0]
        for b in range(1, D):
            ku += Ki[a, b] * u[b]
            ke += Ki[a, b] * e[b]
        uKu += u[a] * ku
        eKe += e[a] * ke
        eKu += e[a] * ku
    sgn = 1.0 if forward else -1.0
    if sys.crossing == CROSS_ELASTIC:
        sdot = sgn * math.sqrt(uKu / eKe)
    else:
        sdot = eKu / eKe
    status = CROSSED
    if sgn * sdot <= 0.0:
        status = STUCK
    for a in range(D):
        p = Ki[a, 0] * (sdot * e[0] - u[0])
        for b in range(1, D):
            p += Ki[a, b] * (sdot * e[b] - u[b])
        vel[N, a] += mci * p
        vel[J, a] -= minv[J] * p
        pos[N, a] = pos[J, a]
    if sys.tether == TETHER_ELASTIC:
        # the crawler now moves along the new chord relative to particle J: its velocity
        # constraint holds by construction, and no string carries an impulse
        return new, sdot, status
    # Spread -P through the rigid strings: the tether's velocities satisfied J v = 0 before.
    project_velocities(pos, vel, 0, sys)
    project_velocities(pos, vel, new, sys)
    return new, sdot, status


@allocating_kernel
def paper_crossing(pos, vel, J, forward, sys):
    """The paper's Eqs. 14-15 as printed, then a mass-weighted projection (in place).

    theta_i is the angle of string i measured counter-clockwise about the orbit normal; the
    rates of the old and new strings change by Eqs. 14-15 with the signed sliding speed and
    bend angle theta_new - theta_old; every other string rate, the crawler's velocity relative
    to particle J and the total linear momentum are held; then the velocities are projected
    onto the new constraints. Returns (new string index, sdot after, CROSSED).
    """
    N = pos.shape[0] - 1
    old, new, ex, ey, _ = joint_geometry(pos, J, forward)
    m = 1.0 / sys.minv
    mc, mJ, m0, mN1 = m[N], m[J], m[0], m[N - 1]
    far = J + 1 if forward else J - 1
    ox = pos[old, 0] - pos[old - 1, 0]
    oy = pos[old, 1] - pos[old - 1, 1]
    lo = math.sqrt(ox * ox + oy * oy)
    nx = pos[new, 0] - pos[new - 1, 0]
    ny = pos[new, 1] - pos[new - 1, 1]
    ln = math.sqrt(nx * nx + ny * ny)
    ux = vel[N, 0] - vel[J, 0]
    uy = vel[N, 1] - vel[J, 1]
    sdot = (ux * ox + uy * oy) / lo
    tb = math.tan(0.5 * bend_angle(pos, old, new))
    num = mc * ((m0 + mN1) * (mc + mJ) + 2.0 * m0 * mN1)
    dth_old = -num / (lo * m0 * (mc + mJ) * (mN1 + mc + mJ)) * sdot * tb
    dth_new = -num / (ln * m[far] * (mc + mJ) * (m0 + mc + mJ)) * sdot * tb
    p0x = 0.0
    p0y = 0.0
    for i in range(N + 1):
        p0x += m[i] * vel[i, 0]
        p0y += m[i] * vel[i, 1]
    rates = np.empty((N, 2))
    for i in range(1, N):
        rates[i, 0] = vel[i, 0] - vel[i - 1, 0]
        rates[i, 1] = vel[i, 1] - vel[i - 1, 1]
    # d/dt d = theta_dot * perp(d), perp(d) = (-d_y, d_x)
    rates[old, 0] += -dth_old * oy
    rates[old, 1] += dth_old * ox
    rates[new, 0] += -dth_new * ny
    rates[new, 1] += dth_new * nx
    vel[0, 0] = 0.0
    vel[0, 1] = 0.0
    for i in range(1, N):
        vel[i, 0] = vel[i - 1, 0] + rates[i, 0]
        vel[i, 1] = vel[i - 1, 1] + rates[i, 1]
    vel[N, 0] = vel[J, 0] + ux
    vel[N, 1] = vel[J, 1] + uy
    px = 0.0
    py = 0.0
    mt = 0.0
    for i in range(N + 1):
        px += m[i] * vel[i, 0]
        py += m[i] * vel[i, 1]
        mt += m[i]
    cx = (p0x - px) / mt
    cy = (p0y - py) / mt
    for i in range(N + 1):
        vel[i, 0] += cx
        vel[i, 1] += cy
    pos[N, 0] = pos[J, 0]
    pos[N, 1] = pos[J, 1]
    project_velocities(pos, vel, new, sys)
    ux = vel[N, 0] - vel[J, 0]
    uy = vel[N, 1] - vel[J, 1]
    return new, ux * ex + uy * ey, CROSSED


@kernel
def cross_joint(t, Y, J, forward, sys):
    """The crawler at joint J (time t, s) moves onto the next string: apply ``sys.crossing``.

    Acts in place on the state ``Y`` (2M + n_acc, D); returns (new string, sdot after (m/s),
    status). The paper's map is planar by construction (``docs/model.md`` 15.5): planar states
    only; the others (the speed drive's included) take D = 2 or 3 columns.
    """
    M = sys.minv.shape[0]
    pos = Y[:M]
    vel = Y[M:2 * M]
    if sys.drive == DRIVE_SPEED:
        return speed_crossing(t, pos, vel, J, forward, sys)
    if sys.crossing == CROSS_PAPER:
        return paper_crossing(pos, vel, J, forward, sys)
    return impulse_crossing(pos, vel, J, forward, sys)


@allocating_kernel
def speed_crossing(t, pos, vel, J, forward, sys):
    """A speed-driven crawler at joint J (time t, s) keeps its prescribed speed, in place.

    Its velocity relative to particle J turns from u (along the old string) to sdot_p(t) e_new
    (e_new the new string's unit vector toward the subsatellite). The internal impulse doing it,
    +P on the crawler and -P on the tether at J, is P = K^-1 (sdot_p e_new - u) with
    K = W + I / m_c (W the tether's mobility at J): it conserves linear and angular momentum,
    and changes the kinetic energy by P . (u + u') / 2, which is the drive's work. Returns
    (new string index, sdot after (m/s), CROSSED, or STUCK if the profile has no speed onward).
    """
    N = pos.shape[0] - 1
    minv = sys.minv
    D = pos.shape[1]
    old, new, ex, ey, ez = joint_geometry(pos, J, forward)
    mci = minv[N]
    K, Ki = contact_matrix(pos, J, sys)
    sdot = profile(t, sys.drive_par)[1]
    status = CROSSED if (sdot > 0.0 if forward else sdot < 0.0) else STUCK
    if sys.tether == TETHER_ELASTIC:
        # the profile prescribes the material coordinate: on a string of length l the crawler
        # slides past the joint at sdot_p l / Lc (the rate of chi = 0 at u = 0 or 1)
        ell = math.hypot(pos[new, 0] - pos[new - 1, 0], pos[new, 1] - pos[new - 1, 1])
        if D == 3:  # hypot(h, 0) = h: a planar state in three columns crosses as the plane does
            ell = math.hypot(ell, pos[new, 2] - pos[new - 1, 2])
        sdot *= ell / sys.Lc
    rx = sdot * ex - (vel[N, 0] - vel[J, 0])
    ry = sdot * ey - (vel[N, 1] - vel[J, 1])
    if D == 2 or (K[0, 2] == 0.0 and K[1, 2] == 0.0):
        # the plane, or K decoupled in Z (a planar state in three columns): the planar map as it
        # was, its 2x2 inverse written out, and Z on its own
        k00, k01, k10, k11 = K[0, 0], K[0, 1], K[1, 0], K[1, 1]
        det = k00 * k11 - k01 * k10
        px = (k11 * rx - k01 * ry) / det
        py = (-k10 * rx + k00 * ry) / det
        vel[N, 0] += mci * px
        vel[N, 1] += mci * py
        vel[J, 0] -= minv[J] * px
        vel[J, 1] -= minv[J] * py
        if D == 3:
            pz = (sdot * ez - (vel[N, 2] - vel[J, 2])) / K[2, 2]
            vel[N, 2] += mci * pz
            vel[J, 2] -= minv[J] * pz
    else:  # P = K^-1 (sdot e_new - u), K^-1 by eliminating Z first (``contact_matrix``)
        r = (rx, ry, sdot * ez - (vel[N, 2] - vel[J, 2]))
        for a in range(3):
            p = Ki[a, 0] * r[0] + Ki[a, 1] * r[1] + Ki[a, 2] * r[2]
            vel[N, a] += mci * p
            vel[J, a] -= minv[J] * p
    # on the elastic tether the impulse stays on particle J (W = I / m_J), and at c = p_J the
    # crawler's relative velocity sdot_p e_new meets both its rows by construction; the rigid
    # tether passes -P on through its strings
    elastic = sys.tether == TETHER_ELASTIC
    if not elastic:
        project_velocities(pos, vel, 0, sys)
    for a in range(D):
        pos[N, a] = pos[J, a]
    if not elastic:
        rigid_drive.project_velocities(pos, vel, new, sys, t)
    return new, sdot, status
