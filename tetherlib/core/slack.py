"""The slack tether: inextensible strings that can go slack, on the rigid chain's O(N) solve.

String j (1..N-1) is a unilateral constraint: l_j <= Lc, tension T_j >= 0, and T_j = 0 while
l_j < Lc (complementarity). The mode of every string is ``sys.taut[j-1]`` (1.0 taut: the rigid
chain's bilateral constraint on the active set; 0.0 slack: no force). A slack string is a row of
the bordered tridiagonal system replaced by the identity (``rigid.mask_rows``): its multiplier is zero
and the chain falls apart into the taut pieces between slack strings, each solved by the same
Thomas sweep. While every string is taut nothing is masked, and the numbers are the rigid
model's, bit for bit.

The mode changes at two kinds of event (located by the integrator on its dense output):

- *release*: a taut string's tension would turn negative (``release_measure`` > 0);
- *snap*: a slack string reaches Lc while its ends separate (``snap_measure`` > 0): Newton's
  impact law with restitution e on that string, the impulse through the strings taut at that
  instant (``impact``).

Both end in a linear complementarity problem on the strings that are "closed" (at Lc, not
separating), with the matrix A = J M^-1 J^T of the chain (the crawler's chord constraint, which is
bilateral, eliminated by the border): at the acceleration level after a release or impact
(``settle``: which strings pull), at the velocity level in an impact (which strings carry the
impulse). A is symmetric positive definite, so the LCP has one solution, found by Murty's
least-index principal pivoting (finite for P-matrices). A chain whose joints all bend by less
than 90 degrees has off-diagonals -m_j^-1 d_j . d_{j+1} < 0 (an M-matrix, inverse >= 0): a tensile
load on one string is tensile in all, and the first pivot is the answer. A joint bent beyond 90
degrees turns an off-diagonal positive; then a pull on one string can push on another, which must
go slack instead, and the pivoting finds it.
"""
from __future__ import annotations

import math

import numpy as np

from . import drive, rigid, rigid_drive
from .geometry import PLANAR_AXES, crawler_axes, crawler_row, diff3, row_times
from .jit import allocating_kernel, kernel
from .system import DRIVE_NONE, DRIVE_SPEED

#: a snap slower than this (relative speed of the string's ends along it, m/s) is plastic (e = 0):
#: impacts with e < 1 accumulate (each bounce slower by e, the next one sooner), and the string
#: is left taut instead of bouncing ever more often; the kinetic energy not bounced back is of
#: order m (1e-6 m/s)^2 ~ 1e-15 J and is booked with the rest
V_REST = 1e-6
#: a string that snaps again within this time (s) of its last snap is not bounced again (e = 0):
#: the rigid idealisation cannot resolve impacts closer than the contact time of a real string
#: (half its axial period, pi sqrt(mu Lc / EA) ~ 2 ms for the default elastic tether's strings); a
#: mass rattling between two nearly taut strings would otherwise bounce ever faster (Zeno)
T_MERGE = 1e-3
#: a slack string is past Lc (a snap) when (l^2 - Lc^2) / 2 exceeds this fraction of Lc^2: round-off
#: leaves a string that has just bounced on Lc, not beyond it
SNAP_TOL = 1e-12
#: a taut string's tension turns negative (a release) when -T exceeds this fraction of the largest
#: tension: the complementarity solve leaves a released or settled string at zero to round-off
RELEASE_TOL = 1e-12
#: most pivots of one complementarity solve before it gives up (status -1)
MAX_PIVOTS = 400
#: non-improving block pivots before the single-pivot backup (Judice & Pires)
BLOCK_TRIES = 3


@kernel
def string_rate(pos, vel, j):
    """phi_j' = d_j . (v_j - v_{j-1}) (m^2/s) of string j (1..N-1): > 0 while it lengthens."""
    r = ((pos[j, 0] - pos[j - 1, 0]) * (vel[j, 0] - vel[j - 1, 0])
         + (pos[j, 1] - pos[j - 1, 1]) * (vel[j, 1] - vel[j - 1, 1]))
    if pos.shape[1] == 3:
        r += (pos[j, 2] - pos[j - 1, 2]) * (vel[j, 2] - vel[j - 1, 2])
    return r


@kernel
def string_accel(pos, vel, acc, j):
    """phi_j'' = d_j . (a_j - a_{j-1}) + |v_j - v_{j-1}|^2 (m^2/s^2)."""
    dvx = vel[j, 0] - vel[j - 1, 0]
    dvy = vel[j, 1] - vel[j - 1, 1]
    r = ((pos[j, 0] - pos[j - 1, 0]) * (acc[j, 0] - acc[j - 1, 0])
         + (pos[j, 1] - pos[j - 1, 1]) * (acc[j, 1] - acc[j - 1, 1]) + dvx * dvx + dvy * dvy)
    if pos.shape[1] == 3:
        dvz = vel[j, 2] - vel[j - 1, 2]
        r += (pos[j, 2] - pos[j - 1, 2]) * (acc[j, 2] - acc[j - 1, 2]) + dvz * dvz
    return r


@kernel
def _length2(pos, j):
    # l_j^2 of string j (m^2)
    dx, dy, dz = diff3(pos, j, j - 1)
    return dx * dx + dy * dy + dz * dz


@kernel
def release_measure(pos, sys):
    """Largest -T_j = lam_j l_j over the taut strings less ``RELEASE_TOL`` times the largest
    |T_j| (N), from the multipliers of the last solve at ``pos`` (> 0: that string would push
    beyond round-off); and the string (1..N-1)."""
    worst = -np.inf
    scale = 0.0
    jw = 0
    for j in range(1, pos.shape[0] - 1):
        if sys.taut[j - 1] == 0.0:
            continue
        g = sys.lam[j - 1] * math.sqrt(_length2(pos, j))
        scale = max(scale, abs(g))
        if g > worst:
            worst = g
            jw = j
    return worst - RELEASE_TOL * scale, jw


@kernel
def snap_measure(pos, sys):
    """Largest (l_j^2 - Lc^2) / 2 over the slack strings (m^2; > 0: that string is past Lc); and
    the string (1..N-1)."""
    L2 = sys.Lc * sys.Lc
    worst = -np.inf
    jw = 0
    for j in range(1, pos.shape[0] - 1):
        if sys.taut[j - 1] != 0.0:
            continue
        g = 0.5 * (_length2(pos, j) - L2)
        if g > worst:
            worst = g
            jw = j
    return worst, jw


@kernel
def _impulse_solve(t, pos, vel, k, sys, target, dv):
    """Impulses on the taut strings (``sys.taut``), the crawler's chord and (speed drive) the
    drive's row so that every taut string's rate becomes ``target[j-1]`` (m^2/s), the chord rate
    0 and the drive's rate the prescribed one at time t (s): dv = M^-1 J^T Lambda (not applied),
    the string impulses in ``sys.lam[:N-1]`` (kg/s; < 0 pulls)."""
    if pos.shape[1] == 3:
        _impulse_solve3(t, pos, vel, k, sys, target, dv)
        return
    N = pos.shape[0] - 1
    ns = N - 1
    minv, lam, ws = sys.minv, sys.lam, sys.ws
    diag, off, bvec, cp, x2 = ws[0], ws[1], ws[2], ws[3], ws[4]
    corner = rigid.assemble(pos, minv, k, diag, off, bvec)
    rhs = lam[:ns]
    rc = -rigid.jacobian_times(pos, k, vel, rhs)
    for j in range(ns):
        rhs[j] = target[j] - rhs[j]
    dv[:, :] = 0.0
    if sys.drive == DRIVE_SPEED and k > 0:
        u_p, du, _ = drive.string_target(t, k, sys)
        g = drive.speed_gradients(pos, k, N, u_p)
        g1 = crawler_row(pos, k, N, 0.0, 0.0, 1.0)
        _, _, _, c1d, _, cdd = rigid_drive.driven_block(pos, minv, k, g1, g1, g, ws, False)
        r2 = drive.speed_velocity_target(pos, k, N, du) - row_times(k, N, g, vel)
        rigid_drive.mask_driven(sys, ws, False, rhs)
        lam_c, _, lam_d = rigid_drive.solve_driven(ws, False, k, corner, 0.0, 1.0, c1d, 0.0, cdd, rhs, rc, 0.0, r2)
        rigid_drive.apply_driven(pos, minv, k, g1, g1, g, rhs, lam_c, 0.0, lam_d, dv)
        return
    rigid.mask_rows(sys.taut, diag, off, bvec, rhs)
    lam_c = rigid.solve_bordered(diag, off, bvec, corner, k, rhs, rc, cp, x2)
    rigid.apply_constraint_forces(pos, minv, k, rhs, lam_c, dv)


@kernel
def _impulse_solve3(t, pos, vel, k, sys, target, dv):
    """:func:`_impulse_solve` in three components: the crawler's two rows (``rigid``'s axes, as
    its velocity projection) and the speed drive's row (``rigid_drive.solve_driven``)."""
    N = pos.shape[0] - 1
    ns = pos.shape[0] - 2
    minv, lam, ws = sys.minv, sys.lam, sys.ws
    diag, off, b1, cp, x2, b2, x3 = ws[0], ws[1], ws[2], ws[3], ws[4], ws[5], ws[6]
    axes = crawler_axes(pos, k) if k > 0 else PLANAR_AXES
    c11, c12, c22 = rigid.assemble_rows(pos, minv, k, axes, diag, off, b1, b2)
    rhs = lam[:ns]
    rigid.strings_times(pos, vel, rhs)
    r1, r2 = rigid.rows_times(pos, k, axes, vel)
    for j in range(ns):
        rhs[j] = target[j] - rhs[j]
    dv[:, :] = 0.0
    if sys.drive == DRIVE_SPEED and k > 0:
        u_p, du, _ = drive.string_target(t, k, sys)
        g = drive.speed_gradients(pos, k, N, u_p)
        g1 = crawler_row(pos, k, N, axes[0], axes[1], axes[2])
        g2 = crawler_row(pos, k, N, axes[3], axes[4], axes[5])
        _, _, _, c1d, c2d, cdd = rigid_drive.driven_block(pos, minv, k, g1, g2, g, ws, True)
        rd = drive.speed_velocity_target(pos, k, N, du) - row_times(k, N, g, vel)
        rigid_drive.mask_driven(sys, ws, True, rhs)
        l1, l2, ld = rigid_drive.solve_driven(ws, True, k, c11, c12, c22, c1d, c2d, cdd, rhs, -r1, -r2, rd)
        rigid_drive.apply_driven(pos, minv, k, g1, g2, g, rhs, l1, l2, ld, dv)
        return
    rigid.mask_rows(sys.taut, diag, off, b1, rhs)
    rigid.mask_rows(sys.taut, diag, off, b2, rhs)
    l1, l2 = rigid.solve_rows(diag, off, b1, b2, c11, c12, c22, 2, k, rhs, -r1, -r2, cp, x2, x3)
    rigid.apply_rows(pos, minv, k, axes, rhs, l1, l2, dv)


@allocating_kernel
def impact(t, pos, vel, k, sys, closed, pre, e):
    """Newton's impact law on the closed strings, in place on ``vel``; returns the pivots (-1:
    the complementarity solve did not finish).

    ``closed[j-1]`` marks the strings at Lc that take part (the snapping one and the taut ones);
    ``pre[j-1]`` their rates before (m^2/s) and ``e[j-1]`` their restitution: after the impact a
    string carrying an impulse (pulling: Lambda <= 0) has the rate -e pre, one carrying none a rate
    <= -e pre (it does not lengthen faster). The crawler stays on its chord (and a speed-driven
    one at its prescribed speed at time t, s). ``sys.taut`` ends as the strings carrying an
    impulse; the caller decides the modes after it (``settle``). Block principal pivoting
    (Judice & Pires 1994): every violated string flips at once while the number of violations
    falls, else the one of largest index (finite for the P-matrix A).
    """
    ns = pos.shape[0] - 2
    target = np.zeros(ns)
    dv = np.zeros_like(vel)
    v0 = vel.copy()
    bad = np.zeros(ns, dtype=np.bool_)
    for j in range(ns):
        sys.taut[j] = closed[j]
        target[j] = -e[j] * pre[j]
    tol_rate = 1e-12 * _rate_scale(pos, v0)
    tol_lam = 0.0
    best, tries = ns + 1, BLOCK_TRIES
    for it in range(MAX_PIVOTS):
        _impulse_solve(t, pos, v0, k, sys, target, dv)
        if it == 0:
            for j in range(ns):
                tol_lam = max(tol_lam, 1e-12 * abs(sys.lam[j]))
        n_bad = 0
        last = -1
        for j in range(ns):
            bad[j] = False
            if closed[j] == 0.0:
                continue
            if sys.taut[j] != 0.0:
                bad[j] = sys.lam[j] > tol_lam  # it would push: it goes slack instead
            else:  # left out, it would lengthen faster than the law allows: it must pull
                bad[j] = string_rate(pos, v0, j + 1) + string_rate(pos, dv, j + 1) - target[j] > tol_rate
            if bad[j]:
                n_bad += 1
                last = j
        if n_bad == 0:
            for i in range(vel.shape[0]):
                for c in range(vel.shape[1]):
                    vel[i, c] = v0[i, c] + dv[i, c]
            return it + 1
        best, tries = _flip(sys.taut, bad, n_bad, last, best, tries)
    return -1


@kernel
def _flip(taut, bad, n_bad, last, best, tries):
    # one block principal pivot: all violators while their number falls (or for a few tries
    # more), else the last one alone
    if n_bad < best:
        best, tries = n_bad, BLOCK_TRIES
    elif tries > 0:
        tries -= 1
    else:
        taut[last] = 1.0 - taut[last]
        return best, tries
    for j in range(taut.shape[0]):
        if bad[j]:
            taut[j] = 1.0 - taut[j]
    return best, tries


@kernel
def _rate_scale(pos, vel):
    # a string rate (m^2/s) of the motion, for the round-off tolerance of the pivoting
    s = 0.0
    for j in range(1, pos.shape[0] - 1):
        s = max(s, abs(string_rate(pos, vel, j)))
    return max(s, 1e-30)


@kernel
def chain_accel(t, pos, vel, k, sys, acc):
    """The chain's masked solve (accelerations, ``sys.lam``), drive rows included."""
    if sys.drive == DRIVE_NONE or k == 0:
        rigid.accel(t, pos, vel, k, sys, acc)
    else:
        rigid_drive.accel(t, pos, vel, k, sys, acc)


@allocating_kernel
def settle(t, pos, vel, k, sys, closed, acc):
    """Which closed strings pull: the acceleration-level complementarity problem, in place on
    ``sys.taut``; returns the pivots (-1: not finished). Leaves ``acc`` and ``sys.lam`` those of
    the final solve.

    A closed string (``closed[j-1]`` = 1: at Lc, rate 0) is taut if its tension -lam l is >= 0
    and slack if, left free, it would not lengthen (phi'' <= 0); ``acc`` (M, 2) is scratch.
    Block principal pivoting as in ``impact``.
    """
    ns = pos.shape[0] - 2
    bad = np.zeros(ns, dtype=np.bool_)
    tol_lam = 0.0
    tol_acc = 0.0
    best, tries = ns + 1, BLOCK_TRIES
    for it in range(MAX_PIVOTS):
        chain_accel(t, pos, vel, k, sys, acc)
        if it == 0:  # round-off scales of the multipliers and of phi'' = m^-1 lam l^2
            mmax = 0.0
            for i in range(sys.minv.shape[0] - 1):
                mmax = max(mmax, sys.minv[i])
            for j in range(ns):
                tol_lam = max(tol_lam, 1e-12 * abs(sys.lam[j]))
            tol_lam = max(tol_lam, 1e-300)
            tol_acc = tol_lam * mmax * sys.Lc * sys.Lc
        n_bad = 0
        last = -1
        for j in range(ns):
            bad[j] = False
            if closed[j] == 0.0:
                continue
            if sys.taut[j] != 0.0:
                bad[j] = sys.lam[j] > tol_lam  # its tension would be negative: it goes slack
            else:
                bad[j] = string_accel(pos, vel, acc, j + 1) > tol_acc  # free, it would stretch
            if bad[j]:
                n_bad += 1
                last = j
        if n_bad == 0:
            return it + 1
        best, tries = _flip(sys.taut, bad, n_bad, last, best, tries)
    return -1


@kernel
def closed_strings(pos, vel, sys, out):
    """Mark the strings that are closed: at Lc (to 1e-9 relative) or beyond it (a violation the
    projection takes back), and not shortening; a string that is neither is made slack
    (``sys.taut``): its ends approach, or it is shorter. Returns how many are marked. The rate
    tolerance, 1e-3 V_REST Lc (m^2/s), lies far below any bounce a snap leaves (-e phi' with
    phi' >= V_REST Lc) and far above round-off."""
    L2 = sys.Lc * sys.Lc
    tol = 1e-3 * V_REST * sys.Lc
    n = 0
    for j in range(1, pos.shape[0] - 1):
        c = 0.0
        if _length2(pos, j) - L2 >= -2e-9 * L2 and string_rate(pos, vel, j) >= -tol:
            c = 1.0
        else:
            sys.taut[j - 1] = 0.0
        out[j - 1] = c
        n += int(c)
    return n


@kernel
def kinetic(vel, m):
    s = 0.0
    for i in range(vel.shape[0]):
        v2 = vel[i, 0] * vel[i, 0] + vel[i, 1] * vel[i, 1]
        if vel.shape[1] == 3:  # (2 or 3 columns; the capture's ledger calls this in 3D)
            v2 += vel[i, 2] * vel[i, 2]
        s += m[i] * v2
    return 0.5 * s


@kernel
def string_work(pos, v_before, v_after, lam):
    """Energy the string impulses ``lam`` (kg/s) took out of the motion, J: -sum_j Lambda_j
    (phi_j'(before) + phi_j'(after)) / 2, exact for an impulse (the kinetic energy changes by
    Lambda . (J v_before + J v_after) / 2 row by row)."""
    w = 0.0
    for j in range(1, pos.shape[0] - 1):
        if lam[j - 1] != 0.0:
            w -= 0.5 * lam[j - 1] * (string_rate(pos, v_before, j) + string_rate(pos, v_after, j))
    return w


@allocating_kernel
def snap(t, pos, vel, k, sys, j, closed):
    """String j (1..N-1) reaches Lc while its ends separate: Newton's impact with the system's
    restitution (plastic below ``V_REST`` or within ``T_MERGE`` of its last snap), in place on
    ``vel``; the modes are the caller's to settle (``resolve``). Returns (pivots (-1: failed),
    energy the impact took out of the motion (J), work of the speed drive's impulse (J))."""
    ns = pos.shape[0] - 2
    pre = np.zeros(ns)
    e = np.zeros(ns)
    for i in range(ns):
        closed[i] = sys.taut[i]
        pre[i] = string_rate(pos, vel, i + 1)
    closed[j - 1] = 1.0
    if pre[j - 1] >= V_REST * sys.Lc and t - sys.last_snap[j - 1] >= T_MERGE:  # (phi' = l l')
        e[j - 1] = sys.restitution
    sys.last_snap[j - 1] = t
    v0 = vel.copy()
    ke0 = kinetic(vel, sys.m)
    piv = impact(t, pos, vel, k, sys, closed, pre, e)
    if piv < 0:
        return -1, 0.0, 0.0
    J = sys.capture[0]
    if J >= 0:  # a captured crawler moves with its joint (the impulse met the merged mass)
        for c in range(vel.shape[1]):
            vel[vel.shape[0] - 1, c] = vel[J, c]
    loss = string_work(pos, v0, vel, sys.lam)
    drive_work = kinetic(vel, sys.m) - ke0 + loss  # the rest is the drive row's (0 without one)
    return piv, loss, drive_work


@kernel
def _separating(pos, vel, sys):
    # the slack string at Lc (or beyond) whose ends separate fastest, 0 if none
    L2 = sys.Lc * sys.Lc
    tol = 1e-3 * V_REST * sys.Lc
    best, jb = tol, 0
    for j in range(1, pos.shape[0] - 1):
        if sys.taut[j - 1] != 0.0:
            continue
        if _length2(pos, j) - L2 >= -2e-9 * L2:
            r = string_rate(pos, vel, j)
            if r > best:
                best, jb = r, j
    return jb


@kernel
def resolve(t, pos, vel, k, sys, closed, acc):
    """Make a state consistent with the unilateral constraints, in place: every slack string at
    Lc whose ends separate (left so by an impulse elsewhere: a capture, another string's snap)
    snaps first, then the closed strings are settled. Returns (pivots (-1: failed), energy the
    snaps took (J), the speed drive's work in them (J), snaps)."""
    piv, loss, work, n = 0, 0.0, 0.0, 0
    for _ in range(pos.shape[0]):
        j = _separating(pos, vel, sys)
        if j == 0:
            break
        p1, l1, w1 = snap(t, pos, vel, k, sys, j, closed)
        if p1 < 0:
            return -1, loss, work, n
        piv += p1
        loss += l1
        work += w1
        n += 1
    closed_strings(pos, vel, sys, closed)
    p2 = settle(t, pos, vel, k, sys, closed, acc)
    return (piv + p2 if p2 >= 0 else -1), loss, work, n


@kernel
def release(t, pos, vel, k, sys, j, closed, acc):
    """String j (1..N-1) would push: it goes slack, and the other closed strings are settled
    (beyond 90-degree bends its release can load another into compression). In place on
    ``sys.taut``; returns the pivots (-1: failed)."""
    sys.taut[j - 1] = 0.0
    closed_strings(pos, vel, sys, closed)
    closed[j - 1] = 0.0  # committed: left free it shortens (its tension crossed zero)
    return settle(t, pos, vel, k, sys, closed, acc)
