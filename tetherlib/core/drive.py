"""The crawler's drive: a prescribed speed profile, or a thrust with friction (pure kernels).

Derivations: ``docs/model.md``, driven crawler. Notation for the crawler on string k: d = p_k -
p_{k-1}, w = c - p_{k-1}, l = |d|, e = d / l (toward the subsatellite), u = (w . d) / l^2 the
fraction of the string behind the crawler, and the slip speed sdot = (c' - v_u) . e relative to
the tether's material point under the crawler, v_u = (1 - u) v_{k-1} + u v_k.

- ``speed``: the crawler is at the prescribed arc length s_p(t) (``profile``): one more
  constraint chi = w . d - u_p(t) |d|^2 = 0 with u_p = (s_p - (k-1) Lc) / Lc, quadratic in the
  positions like the tether's own. Its multiplier is the drive force; on the constraint its
  gradient is (d, -u d, -(1 - u) d) on (c, p_k, p_{k-1}): the reaction on the string is split by
  the lever rule. The same chi is the elastic tether's material coordinate, so both tether
  models take this row.
- ``force``: a thrust F along e on the crawler, the reaction -F e on the string at the crawler's
  point (lever rule again), minus friction: viscous -c sdot and Coulomb -mu |N| tanh(sdot / v_s),
  N the crawler's normal force (its multiplier times l). N depends on the friction itself;
  ``coulomb`` solves that scalar equation exactly, given how the multiplier responds to a unit
  tangential pair. Below the creep speed v_s the Coulomb force falls smoothly to zero: a crawler
  that would stick creeps instead (no stick-slip switching for the integrator to resolve).

The drive's numbers are in ``System.drive_par`` (slots ``PAR_*``); the time the constraint
needs between right-hand sides (residual, projection) is the state's clock (``ACC_CLOCK``),
integrated with the motion. The last two slots of ``System.lam`` (``force_slot``) receive the
drive force and the friction force on the crawler along e (N), from which ``accumulate`` writes
the powers. Positions have D = 2 or 3 columns (a planar array reads Z = 0, ``geometry.diff3``).
"""
from __future__ import annotations

import math

from .geometry import diff3
from .jit import kernel
from .system import ACC_CLOCK, ACC_DRIVE_WORK, ACC_FRICTION

# slots of System.drive_par
PAR_S0 = 0  #: m, arc length of the crawler from the mother at t = 0
PAR_SPEED = 1  #: m/s, cruise speed V along the tether, > 0 toward the subsatellite
PAR_RAMP = 2  #: s, duration of each (1 - cos) ramp (0: none)
PAR_T_DOWN = 3  #: s, start of the ramp down to the stop (inf: no stop)
PAR_T_STOP = 4  #: s, when the crawler is at the stop position (inf: no stop)
PAR_S_STOP = 5  #: m, the stop position
PAR_THRUST = 6  #: N, thrust F along the tether (force drive)
PAR_MU = 7  #: Coulomb friction coefficient
PAR_VISCOUS = 8  #: N s/m, viscous friction coefficient
PAR_CREEP = 9  #: m/s, creep speed v_s of the regularised Coulomb law
N_PAR = 10


@kernel
def profile(t, par):
    """Prescribed arc length from the mother (m), speed (m/s) and acceleration (m/s^2) at t (s).

    Speed V (1 - cos(pi t / T)) / 2 during the ramp up (0 <= t < T), V while cruising, the
    mirror image during the ramp down before the stop, 0 after it: the acceleration is
    continuous and the integrator's segments break at the ramps' ends.
    """
    s0, V, T = par[PAR_S0], par[PAR_SPEED], par[PAR_RAMP]
    t_down, t_stop = par[PAR_T_DOWN], par[PAR_T_STOP]
    if t >= t_stop:
        return par[PAR_S_STOP], 0.0, 0.0
    if T > 0.0 and t < T:
        x = math.pi * t / T
        return (s0 + 0.5 * V * (t - T / math.pi * math.sin(x)), 0.5 * V * (1.0 - math.cos(x)),
                0.5 * V * math.pi / T * math.sin(x))
    if t < t_down:
        return s0 + V * (t - 0.5 * T), V, 0.0
    tau = t - t_down
    x = math.pi * tau / T
    return (s0 + V * (t_down - 0.5 * T) + 0.5 * V * (tau + T / math.pi * math.sin(x)),
            0.5 * V * (1.0 + math.cos(x)), -0.5 * V * math.pi / T * math.sin(x))


@kernel
def string_target(t, k, sys):
    """The prescribed fraction u_p of string k at time t and its first two rates (1/s, 1/s^2)."""
    s, v, a = profile(t, sys.drive_par)
    Lc = sys.Lc
    return (s - (k - 1) * Lc) / Lc, v / Lc, a / Lc


@kernel
def chord(pos, k, N):
    """The crawler's fraction u of string k, the string's unit vector (ex, ey, ez) (ez = 0 for a
    planar array) and length l (m): (u, ex, ey, ez, l)."""
    dx, dy, dz = diff3(pos, k, k - 1)
    wx, wy, wz = diff3(pos, N, k - 1)
    l2 = dx * dx + dy * dy + dz * dz
    ln = math.sqrt(l2)
    return (wx * dx + wy * dy + wz * dz) / l2, dx / ln, dy / ln, dz / ln, ln


@kernel
def slip_speed(pos, vel, k, N):
    """Speed of the crawler along e relative to the tether's material point under it, m/s."""
    u, ex, ey, ez, _ = chord(pos, k, N)
    vx = vel[N, 0] - (1.0 - u) * vel[k - 1, 0] - u * vel[k, 0]
    vy = vel[N, 1] - (1.0 - u) * vel[k - 1, 1] - u * vel[k, 1]
    s = vx * ex + vy * ey
    if vel.shape[1] == 3:
        s += (vel[N, 2] - (1.0 - u) * vel[k - 1, 2] - u * vel[k, 2]) * ez
    return s


@kernel
def speed_gradients(pos, k, N, u_p):
    """Gradients of chi = w . d - u_p |d|^2 on the crawler, p_k and p_{k-1} as 9 components
    (gc, gk, gm), the layout of ``geometry.crawler_row`` (Z parts 0 for a planar array), m:
    gc = d, gk = w - 2 u_p d, gm = -(w + d) + 2 u_p d."""
    dx, dy, dz = diff3(pos, k, k - 1)
    wx, wy, wz = diff3(pos, N, k - 1)
    return (dx, dy, dz, wx - 2.0 * u_p * dx, wy - 2.0 * u_p * dy, wz - 2.0 * u_p * dz,
            -(wx + dx) + 2.0 * u_p * dx, -(wy + dy) + 2.0 * u_p * dy, -(wz + dz) + 2.0 * u_p * dz)


@kernel
def speed_value(pos, k, N, u_p):
    """chi = w . d - u_p |d|^2, m^2."""
    dx, dy, dz = diff3(pos, k, k - 1)
    wx, wy, wz = diff3(pos, N, k - 1)
    return wx * dx + wy * dy + wz * dz - u_p * (dx * dx + dy * dy + dz * dz)


@kernel
def speed_velocity_target(pos, k, N, du):
    """What G qdot must equal (G the gradient of chi): du_p/dt |d|^2, m^2/s."""
    dx, dy, dz = diff3(pos, k, k - 1)
    return du * (dx * dx + dy * dy + dz * dz)


@kernel
def speed_gamma(pos, vel, k, N, u_p, du, ddu):
    """gamma of chi: G q'' = gamma, the velocity and explicit-time terms of chi'', m^2/s^2."""
    dx, dy, dz = diff3(pos, k, k - 1)
    ddx, ddy, ddz = diff3(vel, k, k - 1)
    dwx, dwy, dwz = diff3(vel, N, k - 1)
    dd = dx * dx + dy * dy + dz * dz
    ddot = dx * ddx + dy * ddy + dz * ddz
    return -(2.0 * (dwx * ddx + dwy * ddy + dwz * ddz) - ddu * dd - 4.0 * du * ddot
             - 2.0 * u_p * (ddx * ddx + ddy * ddy + ddz * ddz))


@kernel
def speed_residual(t, pos, k, sys):
    """Distance of the crawler from its prescribed place along string k, |chi| / |d|, m."""
    N = sys.minv.shape[0] - 1
    u_p, _, _ = string_target(t, k, sys)
    dx, dy, dz = diff3(pos, k, k - 1)
    return abs(speed_value(pos, k, N, u_p)) / math.sqrt(dx * dx + dy * dy + dz * dz)


@kernel
def add_pair(pos, k, sys, f, acc):
    """Add the accelerations of a tangential pair: f e on the crawler, -(1-u) f e on p_{k-1} and
    -u f e on p_k (f in N, > 0 pushes the crawler toward the subsatellite)."""
    N = sys.minv.shape[0] - 1
    minv = sys.minv
    u, ex, ey, ez, _ = chord(pos, k, N)
    acc[N, 0] += minv[N] * f * ex
    acc[N, 1] += minv[N] * f * ey
    acc[k - 1, 0] -= minv[k - 1] * (1.0 - u) * f * ex
    acc[k - 1, 1] -= minv[k - 1] * (1.0 - u) * f * ey
    acc[k, 0] -= minv[k] * u * f * ex
    acc[k, 1] -= minv[k] * u * f * ey
    if acc.shape[1] == 3:
        acc[N, 2] += minv[N] * f * ez
        acc[k - 1, 2] -= minv[k - 1] * (1.0 - u) * f * ez
        acc[k, 2] -= minv[k] * u * f * ez


@kernel
def known_forces(pos, vel, k, sys):
    """(thrust, viscous friction) on the crawler along e, N: F and -c sdot."""
    N = sys.minv.shape[0] - 1
    par = sys.drive_par
    return par[PAR_THRUST], -par[PAR_VISCOUS] * slip_speed(pos, vel, k, N)


@kernel
def coulomb(lam0, beta, ell, sdot, par):
    """Coulomb friction f (N, along e on the crawler) consistent with the normal force it causes.

    The crawler's multiplier is lam0 + beta f (lam0 with every other force applied, beta its
    response to a unit tangential pair), its normal force |lam0 + beta f| ell, and
    f = -mu tanh(sdot / v_s) |lam0 + beta f| ell. With a = -mu tanh(sdot / v_s) ell the unique
    solution is f = a |lam0| / (1 - a beta sign(lam0)) while the denominator is positive; a
    non-positive one (Painleve's paradox: friction so strong that no consistent force exists)
    gives NaN, which stops the integration.
    """
    mu = par[PAR_MU]
    if mu == 0.0:
        return 0.0
    a = -mu * math.tanh(sdot / par[PAR_CREEP]) * ell
    sgn = 1.0 if lam0 >= 0.0 else -1.0
    den = 1.0 - a * beta * sgn
    if den <= 0.0:
        return math.nan
    return a * abs(lam0) / den


@kernel
def coulomb2(l01, l02, b1, b2, ell, sdot, par):
    """Coulomb friction f (N, along e) consistent with the 3D crawler's normal force.

    The crawler's two multipliers are lam0 + beta f (two-vectors), its normal force
    |lam0 + beta f| ell (``docs/model.md`` 15.4), and f = a |lam0 + beta f| with
    a = -mu tanh(sdot / v_s) ell. With f = a g, g >= 0 solves
    (1 - a^2 |beta|^2) g^2 - 2 a (lam0 . beta) g - |lam0|^2 = 0 (section 15.9): with A > 0 its
    one non-negative root; with A <= 0 and a lam0 . beta < 0 the smaller of its two (the branch
    continuous with A > 0, the one :func:`coulomb` takes in the plane); otherwise there is none
    (Painleve's case): NaN, which stops the integration. At a planar state (the out-of-plane
    components exactly 0) it is :func:`coulomb`, bit for bit.
    """
    mu = par[PAR_MU]
    if mu == 0.0:
        return 0.0
    if l02 == 0.0 and b2 == 0.0:
        return coulomb(l01, b1, ell, sdot, par)
    a = -mu * math.tanh(sdot / par[PAR_CREEP]) * ell
    return a * coulomb_root(a, l01, l02, b1, b2)


@kernel
def coulomb_root(a, l01, l02, b1, b2):
    """The smaller g >= 0 with g = |lam0 + a beta g| (g = |lam_c|, the crawler's multipliers'
    norm at the consistent friction f = a g; a in m, beta in 1/m), the root of the quadratic of
    :func:`coulomb2`; NaN if there is none."""
    ll = l01 * l01 + l02 * l02
    ap = a * (l01 * b1 + l02 * b2)
    A = 1.0 - a * a * (b1 * b1 + b2 * b2)
    disc2 = ap * ap + A * ll
    if disc2 < 0.0:
        return math.nan
    disc = math.sqrt(disc2)
    if ap < 0.0:
        return ll / (disc - ap)  # no cancellation; equals (ap + disc) / A
    if A <= 0.0:
        return math.nan
    return (ap + disc) / A


@kernel
def clock(Y, sys):
    """The drive's clock: the time integrated in the state's ``ACC_CLOCK`` slot, s."""
    M = sys.minv.shape[0]
    return Y[2 * M + ACC_CLOCK[0], ACC_CLOCK[1]]


@kernel
def has_clock(Y, sys):
    """Whether the state Y carries the accumulator rows (and with them the clock)."""
    return Y.shape[0] > 2 * sys.minv.shape[0] + ACC_CLOCK[0]


@kernel
def accumulate(Y, F, k, sys):
    """Write the clock's rate (1) and the drive's and friction's powers (W) into F's accumulator
    rows, from the forces of the last solve (the last two slots of ``sys.lam``)."""
    if not has_clock(F, sys):
        return
    M = sys.minv.shape[0]
    N = M - 1
    F[2 * M + ACC_CLOCK[0], ACC_CLOCK[1]] = 1.0
    if k == 0:
        return
    sd = slip_speed(Y[:M], Y[M:2 * M], k, N)
    F[2 * M + ACC_DRIVE_WORK[0], ACC_DRIVE_WORK[1]] = sys.lam[force_slot(sys)] * sd
    F[2 * M + ACC_FRICTION[0], ACC_FRICTION[1]] = -sys.lam[force_slot(sys) + 1] * sd


@kernel
def force_slot(sys):
    """Index in ``sys.lam`` of the drive force (N); the friction force is the next one: the last
    two slots, after the strings' and the crawler's D - 1 multipliers (N, N + 1 planar; N + 1,
    N + 2 in 3D)."""
    return sys.lam.shape[0] - 2
