"""Störmer-Verlet with RATTLE for the elastic tether: a fixed step against the stiff strings.

The elastic tether's axial modes are stiff (omega_max = 2 sqrt(k / m_min), about 2.2e3 rad/s
for EA = 5e4 N and 4 g particles, against an orbital rate of 1.1e-3 rad/s). An explicit
method is then limited by stability on those modes, not by the accuracy of the motion one
wants; velocity Verlet needs one force evaluation per step and is symplectic, so the energy of
the fast modes is neither pumped nor damped by the method. Coriolis and centrifugal forces are
velocity dependent in the Hill frame, so the step is taken in the non-rotating frame that
translates with the reference point on the circular orbit (axes rotated by n t): there the
only forces are the gravity difference from the reference point (time dependent, position only)
and the strings. The crawler's constraint (on the chord of its string) is kept by RATTLE:
SHAKE on the positions with the gradient at the step's start, then the velocity projection.
String damping is evaluated with the half-step velocity (explicit, first order in zeta h omega).

States have 2 (planar) or 3 columns (X, Y, Z; Z the orbit normal, the rotation's axis, so the
same in both frames); one code path, Z = 0 read for a planar array, whose numbers are the planar
step's bit for bit. In 3D the crawler has two rows (``docs/model.md`` 15.4, 15.9): SHAKE holds the
axes of the step's start and solves the rows' 2x2 Newton system, RATTLE projects on both.

The step is STEP_FRACTION / omega_max while every string is taut and SLACK_STEP_FRACTION /
omega_max while a string is slack and for a hold after the last slack string has gone taut again
(or ``max_step`` if smaller). The tension-only law has a kink at l = Lc, and a slack tether snaps
taut and slack again many times: a step that straddles a switch has a local energy error of order
h^2, not h^3, and these errors add up. Every step is therefore cut to end where a string switches
on the step's own path (no step straddles a switch), and the smaller step keeps the remaining
error (cut steps are unequal, and a change of step shifts the shadow energy of the fast modes by
order (h omega)^2 of their energy) at the 1e-6 that the energy balance is held to. Measured, N =
101, S0 = 650 m, EA = 5e4 N, zeta = 0.02, whole run, |E + dissipated - E0| / (M n^2 L^2):
8.9e-5 with neither (h = 0.5 / omega_max), 1.6e-5 with the cuts, 9.4e-7 with the cuts and h/2
throughout, 3.6e-7 at h/4 throughout; switching from h to h/2 at the first slack 2.2e-6 (6.3e-6
for S0 = 600 m), to h/4 1.8e-7 (7.5e-7); zeta = 0: 3.7e-5 at h/2, 1.5e-6 at h/4.

The small step is needed while the snaps' fast ringing lasts, not for the rest of the run: with
every string taut there are no switches to cut at, so the steps are equal again, and the one
change of step back to h shifts the shadow energy by (h omega)^2 of what the fast modes still
hold. The strings' Kelvin-Voigt damping is stiffness-proportional (c / k = 2 zeta / omega_s,
omega_s = sqrt(k / mu) = omega_max / sqrt(2) on the interior strings), so a mode at omega loses its
energy at the rate 2 zeta omega^2 / omega_s: 2.8 zeta omega_max for the fastest. The hold is
SLACK_HOLD_DAMPING_TIMES / (zeta omega_max) (20 of them are 0.45 s at EA = 5e4 N, zeta = 0.02): e^-57 of the snap energy is
left in the fastest modes, e^-14 at omega_max / 2, and the slower ones weigh (omega /
omega_max)^2 less in the shift. An undamped tether (zeta = 0) keeps the small step from the
first slack string on. The default hold is still infinite (the small step from the first slack
string on: the policy the notebooks' stored results were computed with); the hold of 20 damping
times is measured in ``docs/model.md`` section 11.5 and selected by setting
``SLACK_HOLD_DAMPING_TIMES``.

Crossings are located on the cubic Hermite interpolant of the step (positions and velocities at
both ends) and the step is redone to end there; output samples are interpolated the same way.
The energy the damping takes out is booked kick by kick: a kick of length h/2 changes the
kinetic energy by (h/2) F . (v_before + v_after) / 2 exactly, and the damping forces' share of
it goes into the ACC_DISSIPATED accumulator row (a trapezoidal rule on the power, which uses
the half-step velocity, left 1.5e-5 of the scale unbooked in the run above).
"""
from __future__ import annotations

import math

import numpy as np

from . import capture as cc
from .dynamics import crawler_sigma, string_coordinate3
from .elastic import residual, string_forces
from .geometry import add_row, crawler_axes, crawler_row, crawler_row_value, diff3, row_corner, string_length2
from .gravity import gravity_difference
from .integrator import (EVENT_BACKWARD, EVENT_FORWARD, FAIL_MAX_STEPS, FAIL_NOT_FINITE,
                         FAIL_ZENO, REACHED_T_STOP, Segment)
from .jit import allocating_kernel, kernel
from .monitor import MON_MARKS, MON_SLACK_J, MON_SLACK_T, mark_target, n_marks, watching_slack, write_mode
from .system import ACC_DISSIPATED

#: the step as a fraction of 1 / omega_max: h omega_max = 0.5 keeps the fast modes' phase error
#: at 1 % per period and the shadow-energy oscillation at ~3 % of their (small) energy
STEP_FRACTION = 0.5
#: the step once a string has gone slack (module docstring: the energy error of the snaps)
SLACK_STEP_FRACTION = 0.125
#: how long the small step is kept after the last slack string has gone taut again, in damping
#: times 1 / (zeta omega_max) of the strings' fastest axial modes (module docstring); an undamped
#: tether (zeta = 0) keeps it for the rest of the run. The default, inf, keeps it from the first
#: slack string on (the policy every stored number was computed with); 20 is the measured
#: alternative of the module docstring (``docs/model.md`` 11.5), not yet the default
SLACK_HOLD_DAMPING_TIMES = np.inf
#: slots of the step policy's ``clock`` (``new_clock``)
CLOCK_LAST_SLACK = 0
CLOCK_HOLD = 1
CLOCK_RELEASES = 2
CLOCK_SNAPS = 3
CLOCK_SMALL_STEPS = 4
CLOCK_SIZE = 5
#: a string whose squared length is this close to Lc^2 (relative) at a step's start is on its
#: switch already: a cut ended there (SHAKE and round-off move it by less)
SWITCH_TOL = 1e-10


@kernel
def omega_max(sys):
    """Bound on the highest axial frequency of the chain, rad/s (Gershgorin: 2 sqrt(k / m_min))."""
    m_min = np.inf
    for i in range(sys.m.shape[0] - 1):
        if sys.m[i] < m_min:
            m_min = sys.m[i]
    return 2.0 * math.sqrt(sys.k_axial / m_min)


def new_clock(zeta: float, w_max: float, hold_damping_times: float | None = None) -> np.ndarray:
    """The step policy's state for a run (``integrate_segment``) of a tether with damping ratio
    ``zeta`` and fastest axial mode ``w_max`` (rad/s, ``omega_max``): no slack string yet, the
    hold ``hold_damping_times`` (default ``SLACK_HOLD_DAMPING_TIMES``) / (zeta w_max) s (inf for
    zeta = 0), and zero counts of releases (taut to slack), snaps (slack to taut) and small steps.
    """
    n_hold = SLACK_HOLD_DAMPING_TIMES if hold_damping_times is None else hold_damping_times
    clock = np.zeros(CLOCK_SIZE)
    clock[CLOCK_LAST_SLACK] = -np.inf
    clock[CLOCK_HOLD] = n_hold / (zeta * w_max) if zeta * w_max > 0.0 else np.inf
    return clock


@kernel
def _to_inertial(Y, M, th, n, Q, V):
    # Hill (rotating) -> non-rotating axes: q = R(th) x, qdot = R(th) (v + n z x x); the rotation
    # is about Z, so Z and its rate are the same in both (a third column is copied)
    c, s = math.cos(th), math.sin(th)
    three = Y.shape[1] == 3
    for i in range(M):
        x, y = Y[i, 0], Y[i, 1]
        vx, vy = Y[M + i, 0] - n * y, Y[M + i, 1] + n * x
        Q[i, 0], Q[i, 1] = c * x - s * y, s * x + c * y
        V[i, 0], V[i, 1] = c * vx - s * vy, s * vx + c * vy
        if three:
            Q[i, 2] = Y[i, 2]
            V[i, 2] = Y[M + i, 2]


@kernel
def _to_hill(Q, V, M, th, n, Y):
    c, s = math.cos(th), math.sin(th)
    three = Y.shape[1] == 3
    for i in range(M):
        x, y = c * Q[i, 0] + s * Q[i, 1], -s * Q[i, 0] + c * Q[i, 1]
        vx, vy = c * V[i, 0] + s * V[i, 1], -s * V[i, 0] + c * V[i, 1]
        Y[i, 0], Y[i, 1] = x, y
        Y[M + i, 0], Y[M + i, 1] = vx + n * y, vy - n * x
        if three:
            Y[i, 2] = Q[i, 2]
            Y[M + i, 2] = V[i, 2]


@kernel
def forces(t, Q, V, k, sys, A, tmp, D, taut):
    """Unconstrained accelerations in the non-rotating frame into A; returns dissipated power, W.

    Q, V, A, ``tmp`` (scratch) and ``D`` are (M, D) with D = 2 or 3 columns (Z: the orbit normal,
    the same in the Hill and the non-rotating axes). ``D`` receives the damping part of the
    string forces (N) and ``taut`` (N-1,) which strings are taut (see ``elastic.string_forces``).
    The crawler's constraint force is RATTLE's.
    """
    M = sys.minv.shape[0]
    dims = Q.shape[1]
    th = sys.n * t
    c, s = math.cos(th), math.sin(th)
    for i in range(M):
        tmp[i, 0] = c * Q[i, 0] + s * Q[i, 1]
        tmp[i, 1] = -s * Q[i, 0] + c * Q[i, 1]
        if dims == 3:
            tmp[i, 2] = Q[i, 2]
    gravity_difference(tmp, sys, A)
    for i in range(M):
        ax, ay = A[i, 0], A[i, 1]
        A[i, 0], A[i, 1] = c * ax - s * ay, s * ax + c * ay
    if k == 0:
        for col in range(dims):
            A[M - 1, col] = 0.0
    power = string_forces(Q, V, sys, A, D, taut)
    J = sys.capture[0]
    if J >= 0:  # the captured crawler moves with particle J
        for col in range(dims):
            A[M - 1, col] = A[J, col]
    return power


@kernel
def _solve2(c11, c12, c21, c22, r1, r2):
    # [[c11, c12], [c21, c22]] (l1, l2) = (r1, r2) by elimination of l1: where the rows do not
    # couple (c12 = c21 = 0, a planar state in three columns) l1 = r1 / c11 exactly, the plane's
    f = c21 / c11
    l2 = (r2 - f * r1) / (c22 - f * c12)
    return (r1 - c12 * l2) / c11, l2


@kernel
def _add_row_over(minv, k, N, g, lam, h, out):
    # out += M^-1 g^T lam / h for a crawler row g (9 components), SHAKE's velocity correction
    out[N, 0] += minv[N] * lam * g[0] / h
    out[N, 1] += minv[N] * lam * g[1] / h
    out[k, 0] += minv[k] * lam * g[3] / h
    out[k, 1] += minv[k] * lam * g[4] / h
    out[k - 1, 0] += minv[k - 1] * lam * g[6] / h
    out[k - 1, 1] += minv[k - 1] * lam * g[7] / h
    if out.shape[1] == 3:
        out[N, 2] += minv[N] * lam * g[2] / h
        out[k, 2] += minv[k] * lam * g[5] / h
        out[k - 1, 2] += minv[k - 1] * lam * g[8] / h


@kernel
def _shake(Q, Qold, V, h, k, sys):
    # positions onto the crawler's rows psi_i = 0 along M^-1 grad psi_i(Qold); the velocity
    # follows the correction. The rows' axes are those of Qold, held for the step: psi_1 = psi_2
    # = 0 then means d_k x w parallel to the old chord, and since d_k x w is normal to the new
    # one, d_k x w = 0 (one row, a_1 = Z, in the plane; two in 3D, ``docs/model.md`` 15.4)
    N = Q.shape[0] - 1
    minv = sys.minv
    three = Q.shape[1] == 3
    a = crawler_axes(Qold, k)
    g1 = crawler_row(Qold, k, N, a[0], a[1], a[2])
    g2 = crawler_row(Qold, k, N, a[3], a[4], a[5])  # unused in the plane
    for _ in range(8):
        p1 = crawler_row_value(Q, k, N, a[0], a[1], a[2])
        p2 = crawler_row_value(Q, k, N, a[3], a[4], a[5]) if three else 0.0
        dx, dy, dz = diff3(Q, k, k - 1)
        err = max(abs(p1), abs(p2)) if three else abs(p1)
        if err <= 1e-13 * (dx * dx + dy * dy + dz * dz):
            break
        n1 = crawler_row(Q, k, N, a[0], a[1], a[2])
        if three:
            n2 = crawler_row(Q, k, N, a[3], a[4], a[5])
            l1, l2 = _solve2(row_corner(minv, k, N, n1, g1), row_corner(minv, k, N, n1, g2),
                             row_corner(minv, k, N, n2, g1), row_corner(minv, k, N, n2, g2), -p1, -p2)
        else:
            l1, l2 = -p1 / row_corner(minv, k, N, n1, g1), 0.0
        add_row(minv, k, N, g1, l1, Q)
        _add_row_over(minv, k, N, g1, l1, h, V)
        if three:
            add_row(minv, k, N, g2, l2, Q)
            _add_row_over(minv, k, N, g2, l2, h, V)


@kernel
def _row_dot(k, N, g, v):
    # g . v for a crawler row g (9 components), summed body by body (crawler, p_k, p_{k-1}): the
    # planar step's order of additions (``geometry.row_times`` sums component by component)
    if v.shape[1] == 2:
        return ((g[0] * v[N, 0] + g[1] * v[N, 1]) + (g[3] * v[k, 0] + g[4] * v[k, 1])
                + (g[6] * v[k - 1, 0] + g[7] * v[k - 1, 1]))
    return ((g[0] * v[N, 0] + g[1] * v[N, 1] + g[2] * v[N, 2]) + (g[3] * v[k, 0] + g[4] * v[k, 1] + g[5] * v[k, 2])
            + (g[6] * v[k - 1, 0] + g[7] * v[k - 1, 1] + g[8] * v[k - 1, 2]))


@kernel
def _rattle(Q, V, k, sys):
    # velocities onto psi_i' = 0 (mass-weighted), the rows' axes those of Q
    N = Q.shape[0] - 1
    minv = sys.minv
    a = crawler_axes(Q, k)
    g1 = crawler_row(Q, k, N, a[0], a[1], a[2])
    r1 = _row_dot(k, N, g1, V)
    c11 = row_corner(minv, k, N, g1, g1)
    if Q.shape[1] == 2:
        add_row(minv, k, N, g1, -r1 / c11, V)
        return
    g2 = crawler_row(Q, k, N, a[3], a[4], a[5])
    c12 = row_corner(minv, k, N, g1, g2)
    l1, l2 = _solve2(c11, c12, c12, row_corner(minv, k, N, g2, g2), -r1, -_row_dot(k, N, g2, V))
    add_row(minv, k, N, g1, l1, V)
    add_row(minv, k, N, g2, l2, V)


@kernel
def _step(t, h, Q0, V0, A0, D0, taut0, k, sys, Q, V, A, D, taut, Vh, tmp):
    """One RATTLE step of length h from (Q0, V0, A0, D0, taut0) into (Q, V, A, D, taut); ``Vh``
    gets the half-step velocity (after SHAKE).

    Returns (dissipated, switched): the energy the string damping took out during the step (J;
    NaN if the state is not finite) and whether a string became taut or slack. A kick of length
    h/2 changes the kinetic energy by exactly (h/2) F . (v_before + v_after) / 2; the damping
    forces' share of it is what is booked.
    """
    M = Q0.shape[0]
    dims = Q0.shape[1]
    check = 0.0
    work = 0.0
    for i in range(M):
        for c in range(dims):
            v = V0[i, c] + 0.5 * h * A0[i, c]
            work += D0[i, c] * (V0[i, c] + v)
            V[i, c] = v
            Q[i, c] = Q0[i, c] + h * v
            check += Q[i, c]
    if k > 0:
        _shake(Q, Q0, V, h, k, sys)
    for i in range(M):  # (a loop: an array-to-array slice copy needs numba's reference counting)
        for c in range(dims):
            Vh[i, c] = V[i, c]
    forces(t + h, Q, V, k, sys, A, tmp, D, taut)
    for i in range(M):
        for c in range(dims):
            v = V[i, c] + 0.5 * h * A[i, c]
            work += D[i, c] * (V[i, c] + v)
            V[i, c] = v
            check += v
    if k > 0:
        _rattle(Q, V, k, sys)
    switched = False
    for j in range(M - 2):
        if taut[j] != taut0[j]:
            switched = True
            break
    dissipated = -0.25 * h * work
    return (dissipated if math.isfinite(check) else np.nan), switched


@kernel
def _hermite(x, h, q0, v0, q1, v1):
    # cubic Hermite at fraction x of a step of length h from values q and derivatives v
    x2 = x * x
    x3 = x2 * x
    return ((2 * x3 - 3 * x2 + 1) * q0 + (x3 - 2 * x2 + x) * h * v0 + (-2 * x3 + 3 * x2) * q1
            + (x3 - x2) * h * v1)


@kernel
def _sigma_at(x, h, Q0, V0, Q1, V1, k, sys):
    N = Q0.shape[0] - 1
    p0x = _hermite(x, h, Q0[k - 1, 0], V0[k - 1, 0], Q1[k - 1, 0], V1[k - 1, 0])
    p0y = _hermite(x, h, Q0[k - 1, 1], V0[k - 1, 1], Q1[k - 1, 1], V1[k - 1, 1])
    p1x = _hermite(x, h, Q0[k, 0], V0[k, 0], Q1[k, 0], V1[k, 0])
    p1y = _hermite(x, h, Q0[k, 1], V0[k, 1], Q1[k, 1], V1[k, 1])
    cx = _hermite(x, h, Q0[N, 0], V0[N, 0], Q1[N, 0], V1[N, 0])
    cy = _hermite(x, h, Q0[N, 1], V0[N, 1], Q1[N, 1], V1[N, 1])
    p0z = p1z = cz = 0.0
    if Q0.shape[1] == 3:
        p0z = _hermite(x, h, Q0[k - 1, 2], V0[k - 1, 2], Q1[k - 1, 2], V1[k - 1, 2])
        p1z = _hermite(x, h, Q0[k, 2], V0[k, 2], Q1[k, 2], V1[k, 2])
        cz = _hermite(x, h, Q0[N, 2], V0[N, 2], Q1[N, 2], V1[N, 2])
    return string_coordinate3(p0x, p0y, p0z, p1x, p1y, p1z, cx, cy, cz, sys, k)


@kernel
def _event_fraction(h, Q0, V0, Q1, V1, k, sys, target, s0, s1):
    # bisection on the interpolant for sigma = target between x = 0 (s0) and x = 1 (s1)
    a, b = 0.0, 1.0
    gb = s1 - target
    for _ in range(60):
        x = 0.5 * (a + b)
        g = _sigma_at(x, h, Q0, V0, Q1, V1, k, sys) - target
        if (g > 0.0) == (gb > 0.0) or g == 0.0:
            b, gb = x, g
        else:
            a = x
        if b - a < 1e-14:
            break
    return b


@kernel
def _taut(x, d0x, d0y, d0z, dvx, dvy, dvz, dax, day, daz, L2):
    # is the string longer than Lc at fraction x of the step? Its positions on the step's own
    # path are d0 + x dv + x^2 da (dv = h v0, da = h^2 a0 / 2)
    dx = d0x + x * dvx + x * x * dax
    dy = d0y + x * dvy + x * x * day
    dz = d0z + x * dvz + x * x * daz
    return dx * dx + dy * dy + dz * dz > L2


@kernel
def _switch_fraction(h, Q0, V0, A0, sys):
    """The earliest fraction x of the step (0, 1] at which a string becomes taut or slack on the
    step's drift path (1 if none does).

    The tension-only law has a kink at l = Lc; a step across it has a local energy error of
    order h^2 instead of h^3, which over the many snaps of a slack tether accumulates (measured:
    N = 101, S0 = 650 m, zeta = 0 whole run 3e-4 of M n^2 L^2). The step is cut to end at the
    switch on the step's own path, so that no step straddles one. (The clipping of a damped
    tension at zero is not located: its condition involves the staggered half-step velocity,
    which jumps between steps.)
    """
    best = 1.0
    L2 = sys.Lc * sys.Lc
    hh = 0.5 * h * h
    for j in range(1, Q0.shape[0] - 1):
        d0x, d0y, d0z = diff3(Q0, j, j - 1)
        vx, vy, vz = diff3(V0, j, j - 1)
        ax, ay, az = diff3(A0, j, j - 1)
        dvx, dvy, dvz = h * vx, h * vy, h * vz
        dax, day, daz = hh * ax, hh * ay, hh * az
        f0 = d0x * d0x + d0y * d0y + d0z * d0z - L2
        if abs(f0) <= SWITCH_TOL * L2:
            continue  # on the switch already (a cut ended here, up to round-off): it leaves it
        on0 = f0 > 0.0
        if _taut(best, d0x, d0y, d0z, dvx, dvy, dvz, dax, day, daz, L2) == on0:
            continue
        a, b = 0.0, best
        for _ in range(60):
            x = 0.5 * (a + b)
            if _taut(x, d0x, d0y, d0z, dvx, dvy, dvz, dax, day, daz, L2) == on0:
                a = x
            else:
                b = x
            if b - a < 1e-15:
                break
        best = b
    return best


@kernel
def _any_slack(taut):
    for j in range(taut.shape[0]):
        if taut[j] == 0.0:
            return True
    return False


@kernel
def _first_slack(taut):
    # the first slack string (1..N-1), 0 if every string is taut
    for j in range(taut.shape[0]):
        if taut[j] == 0.0:
            return j + 1
    return 0


@kernel
def _slack_onset(t, h, Q0, taut0, taut, sys):
    """(time, string) at which a string went slack during the step from t (s, length h): the
    step's end, where the step was cut at the switch; its start, where a cut ended a step a
    round-off short of the switch (still taut there, on the switch at this step's start)."""
    L2 = sys.Lc * sys.Lc
    for j in range(taut.shape[0]):
        if taut0[j] != 0.0 and taut[j] == 0.0:
            if abs(string_length2(Q0, j + 1) - L2) <= SWITCH_TOL * L2:
                return t, j + 1
            return t + h, j + 1
    return t + h, _first_slack(taut)


@kernel
def _watch_marks(mon, t, h, Q0, V0, Q, V, k, sys, sig0):
    """Arc marks the crawler passed during the step from t (s, length h), located on the step's
    Hermite interpolant, into the monitor ``mon``."""
    Lc = sys.Lc
    sig1 = crawler_sigma(Q, k, sys)
    for i in range(n_marks(mon)):
        tgt = mark_target(mon, i, k, Lc)
        if not math.isnan(tgt) and (sig0 - tgt) * (sig1 - tgt) <= 0.0 and sig1 != sig0:
            mon[MON_MARKS + 2 * i + 1] = t + h * _event_fraction(h, Q0, V0, Q, V, k, sys, tgt, sig0, sig1)


@allocating_kernel
def integrate_segment(t0, Y0, t_stop, h_nom, h_slack, k, sys, max_steps, t_out, out_Y, i_out, mon, out_mode,
                      clock):
    """Integrate the elastic tether from (t0, Y0) (Hill frame) with the crawler on string k
    until t_stop or a joint, with steps of h_nom (s) while every string is taut and h_slack (s)
    while a string is slack and for ``clock[CLOCK_HOLD]`` s after the last one (module docstring);
    same contract as ``tetherlib.core.integrator.integrate_segment`` (returns a ``Segment``,
    whose step is h_nom), monitor ``mon`` included: the first slack string is where a step (cut
    at the switch) ends, marks are located on the step's Hermite interpolant.

    ``clock`` (CLOCK_SIZE,) carries the step policy's state from segment to segment (the last
    time a string was slack, s; the hold, s) and counts the run's releases, snaps and small
    steps (``new_clock``)."""
    M = sys.minv.shape[0]
    n = sys.n
    Lc = sys.Lc
    rows = Y0.shape[0]
    dims = Y0.shape[1]
    drow, dcol = ACC_DISSIPATED
    Q0 = np.zeros((M, dims))
    V0 = np.zeros((M, dims))
    A0 = np.zeros((M, dims))
    Q = np.zeros((M, dims))
    V = np.zeros((M, dims))
    A = np.zeros((M, dims))
    tmp = np.zeros((M, dims))
    Qt = np.zeros((M, dims))
    Vt = np.zeros((M, dims))
    Vh = np.zeros((M, dims))
    D0 = np.zeros((M, dims))
    D = np.zeros((M, dims))
    taut0 = np.zeros(M - 2)
    taut = np.zeros(M - 2)
    tiny = 1e-9 * Lc
    max_res = 0.0
    Y = Y0.copy()
    _to_inertial(Y0, M, n * t0, n, Q0, V0)
    diss0 = Y0[2 * M + drow, dcol] if rows > 2 * M else 0.0
    captured = sys.capture[0] >= 0
    if captured:
        g_free, way = cc.elastic_free_measure(Y0[:M], Y0[M:2 * M], sys)
        if g_free > 0.0:  # let go at once
            return Segment(way, t0, Y0.copy(), h_nom, i_out, 0, 2, 0, 0.0)
    forces(t0, Q0, V0, k, sys, A0, tmp, D0, taut0)
    if watching_slack(mon) and _first_slack(taut0) > 0:
        mon[MON_SLACK_T] = t0
        mon[MON_SLACK_J] = _first_slack(taut0)
    t = t0
    n_steps = 0
    n_rhs = 1
    sig0 = 0.0
    switched = False  # whether the last accepted step changed a string's state
    slack_now = False
    if k > 0:
        sig0 = crawler_sigma(Q0, k, sys)
    while True:
        if t >= t_stop:
            return Segment(REACHED_T_STOP, t, Y, h_nom, i_out, n_steps, n_rhs, 0, max_res)
        if n_steps >= max_steps:
            return Segment(FAIL_MAX_STEPS, t, Y, h_nom, i_out, n_steps, n_rhs, 0, max_res)
        if n_steps == 0 or switched:  # the strings' states change only at a switch
            slack_now = _any_slack(taut0)
        if slack_now:
            clock[CLOCK_LAST_SLACK] = t
        small = slack_now or t - clock[CLOCK_LAST_SLACK] < clock[CLOCK_HOLD]
        h = min(h_slack if small else h_nom, t_stop - t)
        w1, switched = _step(t, h, Q0, V0, A0, D0, taut0, k, sys, Q, V, A, D, taut, Vh, tmp)
        n_rhs += 1
        if switched:
            x = _switch_fraction(h, Q0, V0, A0, sys)
            if x < 1.0:  # redo the step to end at the switch
                h = x * h
                w1, switched = _step(t, h, Q0, V0, A0, D0, taut0, k, sys, Q, V, A, D, taut, Vh, tmp)
                n_rhs += 1
        if not math.isfinite(w1):
            _to_hill(Q0, V0, M, n * t, n, Y)
            if rows > 2 * M:
                Y[2 * M + drow, dcol] = diss0
            return Segment(FAIL_NOT_FINITE, t, Y, h_nom, i_out, n_steps, n_rhs, 0, max_res)
        status = REACHED_T_STOP
        if k > 0:
            sig1 = crawler_sigma(Q, k, sys)
            if 0.0 < sig0 < Lc:
                if sig1 >= Lc or sig1 <= 0.0:
                    target = Lc if sig1 >= Lc else 0.0
                    status = EVENT_FORWARD if sig1 >= Lc else EVENT_BACKWARD
                    x = _event_fraction(h, Q0, V0, Q, V, k, sys, target, sig0, sig1)
                    h = x * h  # redo the step to end at the joint
                    w1, switched = _step(t, h, Q0, V0, A0, D0, taut0, k, sys, Q, V, A, D, taut, Vh, tmp)
                    n_rhs += 1
            elif (sig0 <= 0.0 and sig1 < sig0 - tiny) or (sig0 >= Lc and sig1 > sig0 + tiny):
                # it began the step on a joint and leaves the string again at once
                _to_hill(Q0, V0, M, n * t, n, Y)
                if rows > 2 * M:  # the energy the dampers took so far in this segment
                    Y[2 * M + drow, dcol] = diss0
                return Segment(FAIL_ZENO, t, Y, h_nom, i_out, n_steps, n_rhs, 0, max_res)
            max_res = max(max_res, residual(Q, k))
            _watch_marks(mon, t, h, Q0, V0, Q, V, k, sys, sig0)
        t_new = t + h
        if switched and watching_slack(mon) and _first_slack(taut) > 0:
            mon[MON_SLACK_T], mon[MON_SLACK_J] = _slack_onset(t, h, Q0, taut0, taut, sys)
        diss1 = diss0 + w1
        while i_out < t_out.shape[0] and t_out[i_out] <= t_new and (
                status == REACHED_T_STOP or t_out[i_out] < t_new):
            x = (t_out[i_out] - t) / h if h > 0.0 else 1.0
            for i in range(M):
                for c in range(dims):
                    # velocities from the effective accelerations of the two half kicks (the
                    # constraint's included): the derivative of the position interpolant would
                    # be O(h^2) and, times the orbital speed n R0, spoil the energy
                    a0 = 2.0 * (Vh[i, c] - V0[i, c]) / h
                    a1 = 2.0 * (V[i, c] - Vh[i, c]) / h
                    Qt[i, c] = _hermite(x, h, Q0[i, c], V0[i, c], Q[i, c], V[i, c])
                    Vt[i, c] = _hermite(x, h, V0[i, c], a0, V[i, c], a1)
            _to_hill(Qt, Vt, M, n * t_out[i_out], n, out_Y[i_out])
            write_mode(mon, sys, out_mode[i_out])
            if rows > 2 * M:
                out_Y[i_out, 2 * M:] = Y[2 * M:]
                out_Y[i_out, 2 * M + drow, dcol] = diss0 + x * (diss1 - diss0)
            i_out += 1
        if switched:
            for j in range(M - 2):
                if taut0[j] != taut[j]:
                    clock[CLOCK_RELEASES if taut[j] == 0.0 else CLOCK_SNAPS] += 1.0
        if small:
            clock[CLOCK_SMALL_STEPS] += 1.0
        # the step is accepted: (Q, V, A) becomes the new start; swapped, not copied (every
        # entry of Q, V, A, D is rewritten by the next step)
        Q0, Q = Q, Q0
        V0, V = V, V0
        A0, A = A, A0
        D0, D = D, D0
        taut0, taut = taut, taut0
        diss0 = diss1
        t = t_new
        n_steps += 1
        if captured:  # let go at the first step end where it would slide away (step resolution)
            # in closed form, on the step's own frame: the measure needs only the two strings at J
            # (exactly 0 where both are slack: the crawler stays with J; the right-hand-side version's
            # round-off of either sign let it go there and captured it again at once)
            g_free, way = cc.elastic_free_measure(Q0, V0, sys)
            if g_free > 0.0:
                status = way
        if status != REACHED_T_STOP or t >= t_stop or n_steps >= max_steps:
            _to_hill(Q0, V0, M, n * t, n, Y)
            if rows > 2 * M:
                Y[2 * M + drow, dcol] = diss0
        if status != REACHED_T_STOP:
            return Segment(status, t, Y, h_nom, i_out, n_steps, n_rhs, 0, max_res)
        if k > 0:
            sig0 = crawler_sigma(Q0, k, sys)
