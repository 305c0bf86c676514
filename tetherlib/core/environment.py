"""The orbit as it is: an eccentric reference orbit and air drag, as applied accelerations.

With ``sys.env`` = 0 (circular orbit, no air) the kernels call ``gravity.applied`` as before and
nothing here runs. Otherwise :func:`applied` replaces it (``docs/model.md`` 16):

- the frame turns with the radius vector of the reference Keplerian orbit, at the rate
  nu' (t) with nu'' = -2 r' nu' / r, its origin on the orbit at radius r(t): the frame terms are
  nu'^2 (X, Y) + nu'' (Y, -X) + 2 nu' (v_Y, -v_X), and gravity is taken about r(t) (exact: the
  cancellation-free difference of ``gravity.exact_difference3``; linear: mu / r^3 (2X, -Y, -Z));
- drag on every body with a frontal area, -rho C_d A |u| u / 2, u its velocity relative to the
  air (at rest in the inertial frame, or turning with the Earth: :func:`air_frame`, ``docs/model.md``
  16.7; in the J2 frame :func:`_drag_j2`), rho from the run's fit of log density against
  altitude; the strings' share by the cross-flow principle, -rho C_d d l |u_n| u_n / 2 with
  u_n the component of the string's mid-point velocity normal to it, half on each of its two
  particles.

The powers the balance books are left in ``sys.env_pw`` (copied into the accumulator row
``ACC_AIR`` by ``dynamics.rhs``): [0] the drag's power, in the inertial frame with exact gravity
(the energy is then the inertial one) and in the rotating frame with linear gravity (the energy
is then the frame's Jacobi function); [1] with linear gravity on an eccentric orbit, the rate of
change of that Jacobi function through the frame's time dependence (0 otherwise).
"""
from __future__ import annotations

import math

import numpy as np

from .gravity import applied as gravity_applied
from .gravity import exact_difference3
from . import j2
from .jit import kernel
from .system import ENV_AIR, ENV_J2, ENV_ORBIT, GRAV_EXACT

#: slots of ``System.orbit``
ORB_A, ORB_E, ORB_NK, ORB_M0 = 0, 1, 2, 3
#: slots of ``System.air``: centre and half-width of the altitude band of the density's fit (m),
#: the central body's radius (m), the strings' drag per unit length and density, C_d d / 2 (m),
#: the altitude offset from the reference orbit up to which the density's series holds (m,
#: ``tetherlib.model.system.series_reach``; beyond it the band's series itself), the air's rotation
#: rate (rad/s, 0: at rest in the inertial frame) and the sine and cosine of the orbit's inclination
AIR_HC, AIR_HW, AIR_RE, AIR_STRING, AIR_REACH, AIR_WE, AIR_SI, AIR_CI = 0, 1, 2, 3, 4, 5, 6, 7
AIR_SLOTS = 8
#: rows of ``System.air_ws``: positions, velocities (6), the strings' forces, powers, offsets, densities (6)
AIR_WS_ROWS = 12
#: slots of ``System.air_fr`` after the air's frame (0-8, :func:`air_frame`): the reference altitude
#: (m, NaN before the first call) at which ``FR_RHO0`` holds the density there (kg/m^3) and the
#: next six the coefficients of its series (:func:`_density_series`)
FR_HREF, FR_RHO0 = 9, 10
#: slot of ``System.air_fr``: 1 when the Z rows of ``System.air_ws`` (2 and 5) hold a 3-column
#: state's values, 0 while they are zeros (a planar state leaves them so, instead of writing
#: zeros into them at every call)
FR_ZROWS = 17
AIR_FR_SLOTS = 18


@kernel
def reference_state(t, orbit, mu):
    """(r (m), r' (m/s), nu' (rad/s), nu'' (rad/s^2), nu (rad)) of the reference Keplerian orbit at
    t (s), ``orbit`` = [a (m), e, mean motion (rad/s), mean anomaly at t = 0 (rad)]."""
    a, e, nk = orbit[ORB_A], orbit[ORB_E], orbit[ORB_NK]
    if e == 0.0:
        return a, 0.0, nk, 0.0, orbit[ORB_M0] + nk * t
    Mt = orbit[ORB_M0] + nk * t
    turns = math.floor(Mt / (2.0 * math.pi) + 0.5)
    Mr = Mt - 2.0 * math.pi * turns  # in [-pi, pi): Newton from E = M (or pi for e > 0.8) converges
    E = Mr if e < 0.8 else math.copysign(math.pi, Mr)
    for _ in range(60):
        dE = (E - e * math.sin(E) - Mr) / (1.0 - e * math.cos(E))
        E -= dE
        if abs(dE) < 1e-15:
            break
    cE, sE = math.cos(E), math.sin(E)
    r = a * (1.0 - e * cE)
    nudot = math.sqrt(mu * a * (1.0 - e * e)) / (r * r)
    rdot = math.sqrt(mu * a) * e * sE / r
    nu = 2.0 * math.atan2(math.sqrt(1.0 + e) * math.sin(0.5 * E), math.sqrt(1.0 - e) * math.cos(0.5 * E))
    return r, rdot, nudot, -2.0 * rdot * nudot / r, nu + 2.0 * math.pi * turns


@kernel
def reference_states(ts, orbit, mu, out):
    """:func:`reference_state` at every time of ``ts`` (s) into ``out`` (n, 5)."""
    for i in range(ts.shape[0]):
        r, rd, w, wd, nu = reference_state(ts[i], orbit, mu)
        out[i, 0], out[i, 1], out[i, 2], out[i, 3], out[i, 4] = r, rd, w, wd, nu


#: Taylor terms of ln rho about the reference altitude that the kernel evaluates (``System.air_rho``
#: holds the band's Chebyshev series and its first TAYLOR_TERMS derivatives, in blocks of equal length)
TAYLOR_TERMS = 4


def density_blocks(coef: np.ndarray) -> np.ndarray:
    """``System.air_rho`` from the band's Chebyshev series (in x = (h - centre) / half-width):
    the series and its first TAYLOR_TERMS derivatives in x, each in a block of len(coef)."""
    K = coef.shape[0]
    out = np.zeros((TAYLOR_TERMS + 1) * K)
    c = np.asarray(coef, dtype=float)
    for k in range(TAYLOR_TERMS + 1):
        out[k * K:k * K + c.shape[0]] = c
        c = np.polynomial.chebyshev.chebder(c) if c.shape[0] > 1 else np.zeros(1)
    return out


@kernel
def _clenshaw(x, coef, start, K):
    b1 = 0.0
    b2 = 0.0
    for j in range(start + K - 1, start, -1):
        b1, b2 = 2.0 * x * b1 - b2 + coef[j], b1
    return x * b1 - b2 + coef[start]


@kernel
def log_density(h, air, coef):
    """Natural log of the air density (kg/m^3) at altitude h (m): the Chebyshev series of the run's
    band (the first block of ``coef``; ``tetherlib.model.atmosphere.fit_band``: smooth, so that bodies
    crossing table nodes cost the error control nothing), Clenshaw's recurrence; constant beyond the
    band's ends."""
    x = min(max((h - air[AIR_HC]) / air[AIR_HW], -1.0), 1.0)
    return _clenshaw(x, coef, 0, coef.shape[0] // (TAYLOR_TERMS + 1))


@kernel
def taylor(h_ref, air, coef):
    """ln rho at h_ref (m) and its Taylor coefficients there, (d^k ln rho / dh^k) / k! (m^-k) for
    k = 1 .. TAYLOR_TERMS (= 4; zeros beyond the band's ends, where the fit is held constant)."""
    K = coef.shape[0] // (TAYLOR_TERMS + 1)
    x = (h_ref - air[AIR_HC]) / air[AIR_HW]
    inside = -1.0 <= x <= 1.0
    x = min(max(x, -1.0), 1.0)
    w = 1.0 / air[AIR_HW]
    # the five Clenshaw recurrences of ``_clenshaw`` side by side: each is a chain of dependent
    # operations, and one loop lets them overlap (the same operations in the same order: the same
    # numbers); on an eccentric orbit this runs at every call (0.13 us of the drag's ~1 us at N = 101)
    a1 = a2 = b1 = b2 = c1 = c2 = d1 = d2 = e1 = e2 = 0.0
    for j in range(K - 1, 0, -1):
        a1, a2 = 2.0 * x * a1 - a2 + coef[j], a1
        b1, b2 = 2.0 * x * b1 - b2 + coef[K + j], b1
        c1, c2 = 2.0 * x * c1 - c2 + coef[2 * K + j], c1
        d1, d2 = 2.0 * x * d1 - d2 + coef[3 * K + j], d1
        e1, e2 = 2.0 * x * e1 - e2 + coef[4 * K + j], e1
    l0 = x * a1 - a2 + coef[0]
    if not inside:
        return l0, 0.0, 0.0, 0.0, 0.0
    return (l0, (x * b1 - b2 + coef[K]) * w, (x * c1 - c2 + coef[2 * K]) * w * w / 2.0,
            (x * d1 - d2 + coef[3 * K]) * w * w * w / 6.0, (x * e1 - e2 + coef[4 * K]) * w * w * w * w / 24.0)


@kernel
def _density_series(t4):
    # rho(h_ref + dh) / rho(h_ref) = exp(c1 dh + .. + c4 dh^4) = 1 + b1 dh + .. + b6 dh^6, from
    # f' = q' f: k b_k = sum_i i c_i b_(k-i). One polynomial per body instead of the Taylor
    # series of q and then of exp(q); where it holds (``AIR_REACH``) is measured per run
    b0 = 1.0
    c1, c2, c3, c4 = t4[1], t4[2], t4[3], t4[4]
    b1 = c1 * b0
    b2 = (c1 * b1 + 2.0 * c2 * b0) / 2.0
    b3 = (c1 * b2 + 2.0 * c2 * b1 + 3.0 * c3 * b0) / 3.0
    b4 = (c1 * b3 + 2.0 * c2 * b2 + 3.0 * c3 * b1 + 4.0 * c4 * b0) / 4.0
    b5 = (c1 * b4 + 2.0 * c2 * b3 + 3.0 * c3 * b2 + 4.0 * c4 * b1) / 5.0
    b6 = (c1 * b5 + 2.0 * c2 * b4 + 3.0 * c3 * b3 + 4.0 * c4 * b2) / 6.0
    return b1, b2, b3, b4, b5, b6


@kernel
def _offset(X, s, inv2r, invr):
    # |R + rho| - |R| = X + s / (2 (r + X)) - ...  (s = Y^2 + Z^2) without cancellation; for
    # offsets ~1 km the terms left out are ~s^2 / 8 r^3 and s X^2 / 2 r^3: ~1e-9 m; no division
    return X + s * inv2r * (1.0 - X * invr)


@kernel
def _air_velocity(X, Y, Z, vx, vy, vz, fr):
    # velocity relative to the air in the rotating axes: U0 + v + Om x rho (``air_frame``)
    return (fr[0] + vx + (fr[4] * Z - fr[5] * Y), fr[1] + vy + (fr[5] * X - fr[3] * Z),
            fr[2] + vz + (fr[3] * Y - fr[4] * X))


@kernel
def _air_power(X, Y, Z, fx, fy, fz, r, fr):
    # F . (A x P), P = (r + X, Y, Z): the work rate of the force F on the air's motion there
    Px = r + X
    return (fx * (fr[7] * Z - fr[8] * Y) + fy * (fr[8] * Px - fr[6] * Z)
            + fz * (fr[6] * Y - fr[7] * Px))


@kernel
def air_frame(r, rdot, vt, wx, wz, ax, ay, az, fr):
    """The air seen from the rotating axes, into ``fr`` (9,): a body's velocity relative to the air
    is U0 + v + Om x rho with U0 = fr[0:3] (m/s) and Om = fr[3:6] (rad/s); A = fr[6:9] (rad/s)
    the air's angular velocity (its velocity at P = R + rho is A x P).

    The frame's origin moves at (r', vt, 0) (vt = r nu' = h / r) and turns at omega = (wx, 0, wz);
    with the air's A: U0 = (r', vt, 0) - A x (r, 0, 0) = (r', vt - A_z r, A_y r), Om = omega - A.
    A = 0 gives today's terms exactly (multiplications by 0 add exact zeros)."""
    fr[0], fr[1], fr[2] = rdot, vt - az * r, ay * r
    fr[3], fr[4], fr[5] = wx - ax, -ay, wz - az
    fr[6], fr[7], fr[8] = ax, ay, az


@kernel
def applied_accel(t, pos, vel, sys, out):
    """Applied accelerations (M, D) at time t (s): ``gravity.applied`` on a circular orbit without
    air (``sys.env`` = 0), :func:`applied` otherwise."""
    if sys.env:
        applied(t, pos, vel, sys, out)
    else:
        gravity_applied(pos, vel, sys.n, sys.mu, sys.R0, sys.gravity, out)


# inlined at numba's IR level: called with the flags as constants, it is a loop of its own without
# their tests (measured at N = 101, the planar exact-gravity loop with the strings' rows: ~0.1 us of
# the ~2.1 us of ``applied`` with drag; the numbers are the same)
@kernel(inline="always")
def _gravity_loop(pos, vel, out, ws, m, mu, r, rdot, k1, w, w2, wdot, three, rows, exact):
    """Gravity and the frame's inertial terms of every body into ``out`` (:func:`applied`), the
    positions and velocities copied into the rows of ``ws`` when ``rows``; returns the frame's power
    (linear gravity on an eccentric orbit, W: ``m`` the masses, kg)."""
    p_frame = 0.0
    for i in range(pos.shape[0]):
        X = pos[i, 0]
        Y = pos[i, 1]
        Z = pos[i, 2] if three else 0.0
        if rows:
            ws[0, i], ws[1, i], ws[3, i], ws[4, i] = X, Y, vel[i, 0], vel[i, 1]
            if three:  # a planar state's Z rows are zeros (``_z_rows``): exact zeros
                ws[2, i], ws[5, i] = Z, vel[i, 2]
        if exact:
            gx, gy, gz = exact_difference3(X, Y, Z, mu, r)
        else:
            gx, gy, gz = 2.0 * k1 * X, -k1 * Y, -k1 * Z
            if wdot != 0.0:  # d/dt of the Jacobi function through nu'(t) and r(t)
                u = 0.5 * k1 * (-2.0 * X * X + Y * Y + Z * Z)
                p_frame += m[i] * (-wdot * (X * vel[i, 1] - Y * vel[i, 0]) - w * wdot * (X * X + Y * Y)
                                   - 3.0 * rdot / r * u)
        out[i, 0] = gx + w2 * X + wdot * Y + 2.0 * w * vel[i, 1]
        out[i, 1] = gy + w2 * Y - wdot * X - 2.0 * w * vel[i, 0]
        if three:
            out[i, 2] = gz
    return p_frame


# inlined into its callers at numba's IR level, as :func:`_drag` is into it (measured at N = 101,
# the drag's kernel timed alone: 0.10-0.14 us saved of ~1.5 us by inlining ``_drag``)
@kernel(inline="always")
def applied(t, pos, vel, sys, out):
    """Accelerations (M, D) of gravity, the eccentric frame's inertial terms and drag, m/s^2;
    the powers the balance books into ``sys.env_pw`` (module docstring)."""
    if sys.env & ENV_J2:
        j2.applied(t, pos, vel, sys, out)
        sys.env_pw[1] = 0.0
        sys.env_pw[0] = _drag_j2(pos, vel, sys, out) if sys.env & ENV_AIR else 0.0
        return
    M = pos.shape[0]
    three = pos.shape[1] == 3
    mu = sys.mu
    if sys.env & ENV_ORBIT:
        r, rdot, w, wdot, nu = reference_state(t, sys.orbit, mu)
    else:
        r, rdot, w, wdot, nu = sys.R0, 0.0, sys.n, 0.0, 0.0
    exact = sys.gravity == GRAV_EXACT
    k1 = mu / (r * r * r)
    w2 = w * w
    # the strings' drag reads contiguous rows (``_strings``, in SIMD lanes): they are copied here,
    # where the positions and velocities are read anyway; column M - 1 of ``air_ws`` is spare
    rows = (sys.env & ENV_AIR) != 0 and sys.air[AIR_STRING] != 0.0
    ws = sys.air_ws
    if rows:
        _z_rows(ws, three, sys.air_fr)
    if rows and exact and not three:  # the drag's usual case: the loop with its flags as constants
        p_frame = _gravity_loop(pos, vel, out, ws, sys.m, mu, r, rdot, k1, w, w2, wdot, False, True, True)
    else:
        p_frame = _gravity_loop(pos, vel, out, ws, sys.m, mu, r, rdot, k1, w, w2, wdot, three, rows, exact)
    sys.env_pw[1] = p_frame
    if sys.env & ENV_AIR:
        # the air's rotation: the pole in the frame's axes at the argument of latitude nu (the
        # perigee at the ascending node, ``docs/model.md`` 16.7)
        air = sys.air
        we = air[AIR_WE]
        ax, ay, az = 0.0, 0.0, 0.0
        if we != 0.0:
            if not sys.env & ENV_ORBIT:
                nu = reference_state(t, sys.orbit, mu)[4]
            ax, ay, az = we * air[AIR_SI] * math.sin(nu), we * air[AIR_SI] * math.cos(nu), we * air[AIR_CI]
        fr = sys.air_fr
        air_frame(r, rdot, r * w, 0.0, w, ax, ay, az, fr)
        sys.env_pw[0] = _drag(pos, vel, sys, out, r, fr, exact, False)
    else:
        sys.env_pw[0] = 0.0


@kernel
def _z_rows(ws, three, fr):
    # a planar state (D = 2) reads zeros from the Z rows: set them once, after a 3-column state
    # (the same System used for both) or never
    if three:
        fr[FR_ZROWS] = 1.0
    elif fr[FR_ZROWS] != 0.0:
        ws[2, :] = 0.0
        ws[5, :] = 0.0
        fr[FR_ZROWS] = 0.0


@kernel
def _drag_j2(pos, vel, sys, out):
    """Drag in the J2 frame (``tetherlib.core.j2``, whose ``frame`` filled ``sys.j2_ws`` for this t):
    the origin's velocity (r', h / r, 0), omega = (wx, 0, wz), the pole's components along the axes
    the inertial z ones of X, Y, Z; the altitude above the sphere of radius r_earth. The power is
    the inertial one (gravity is exact with J2)."""
    ws = sys.j2_ws
    R, V = ws[j2.WS_R], ws[j2.WS_V]
    r, h = ws[j2.WS_RH, 0], ws[j2.WS_RH, 1]
    rdot = (R[0] * V[0] + R[1] * V[1] + R[2] * V[2]) / r
    we = sys.air[AIR_WE]
    fr = sys.air_fr
    air_frame(r, rdot, h / r, ws[j2.WS_W, 0], ws[j2.WS_W, 2], we * ws[j2.WS_X, 2], we * ws[j2.WS_Y, 2],
              we * ws[j2.WS_Z, 2], fr)
    return _drag(pos, vel, sys, out, r, fr, True, True)


@kernel
def _series_at(h_ref, air, coef, fr):
    # rho0 and the series' coefficients at h_ref, kept in ``fr`` from the last call: on a circular
    # orbit h_ref never changes, and recomputing them was ~0.09 us of the ~1.3 us drag at N = 101
    # (the same numbers either way: they depend on h_ref alone)
    if fr[FR_HREF] != h_ref:
        t4 = taylor(h_ref, air, coef)
        fr[FR_RHO0] = math.exp(t4[0])
        fr[FR_RHO0 + 1], fr[FR_RHO0 + 2], fr[FR_RHO0 + 3], fr[FR_RHO0 + 4], fr[FR_RHO0 + 5], fr[FR_RHO0 + 6] = \
            _density_series(t4)
        fr[FR_HREF] = h_ref
    return (fr[FR_RHO0], fr[FR_RHO0 + 1], fr[FR_RHO0 + 2], fr[FR_RHO0 + 3], fr[FR_RHO0 + 4], fr[FR_RHO0 + 5],
            fr[FR_RHO0 + 6])


@kernel
def _series(dh, b1, b2, b3, b4, b5, b6):
    return 1.0 + dh * (b1 + dh * (b2 + dh * (b3 + dh * (b4 + dh * (b5 + dh * b6)))))


@kernel(inline="never")
def _far(h, air, coef):
    return math.exp(log_density(h, air, coef))


@kernel
def _rho(h_ref, dh, rho0, b1, b2, b3, b4, b5, b6, air, coef):
    # rho0 times the series of ``_density_series`` within the reach where it holds;
    # beyond it (tethers of many kilometres, fits of high degree) the band's own series
    if abs(dh) > air[AIR_REACH]:
        return _far(h_ref + dh, air, coef)
    return rho0 * _series(dh, b1, b2, b3, b4, b5, b6)


@kernel
def density_near(h_ref, dh, air, coef):
    """Air density (kg/m^3) the drag kernel uses at altitude h_ref + dh (m) for a reference orbit
    at altitude h_ref (m)."""
    t4 = taylor(h_ref, air, coef)
    b1, b2, b3, b4, b5, b6 = _density_series(t4)
    return _rho(h_ref, dh, math.exp(t4[0]), b1, b2, b3, b4, b5, b6, air, coef)


@kernel(inline="always")
def _drag(pos, vel, sys, out, r, fr, exact, copy_rows):
    """Add the drag accelerations to ``out``; returns the drag's power (module docstring), W.
    ``r`` (m) the reference orbit's radius, ``fr`` the air in the rotating axes (:func:`air_frame`);
    ``copy_rows``: copy the positions and velocities into ``sys.air_ws`` (:func:`applied`'s
    gravity loop has done it otherwise)."""
    M = pos.shape[0]
    N = M - 1
    three = pos.shape[1] == 3
    air, cda, minv = sys.air, sys.cda, sys.minv
    J = sys.capture[0]
    coef = sys.air_rho
    h_ref = r - air[AIR_RE]
    rho0, b1, b2, b3, b4, b5, b6 = _series_at(h_ref, air, coef, fr)
    inv2r, invr = 0.5 / r, 1.0 / r
    power = 0.0
    for i in (0, N - 1, N):  # the bodies with a frontal area: the end bodies and the crawler
        if cda[i] == 0.0 or sys.m[i] == 0.0:
            continue
        X, Y = pos[i, 0], pos[i, 1]
        Z = pos[i, 2] if three else 0.0
        ux, uy, uz = _air_velocity(X, Y, Z, vel[i, 0], vel[i, 1], vel[i, 2] if three else 0.0, fr)
        rho = _rho(h_ref, _offset(X, Y * Y + Z * Z, inv2r, invr), rho0, b1, b2, b3, b4, b5, b6, air, coef)
        c = -cda[i] * rho * math.sqrt(ux * ux + uy * uy + uz * uz)
        b = J if (i == N and J >= 0) else i  # a captured crawler's drag acts on its joint's body
        out[b, 0] += c * ux * minv[b]
        out[b, 1] += c * uy * minv[b]
        if three:
            out[b, 2] += c * uz * minv[b]
        if exact:  # inertial: at the body's inertial velocity u + A x P
            power += c * (ux * ux + uy * uy + uz * uz) + _air_power(X, Y, Z, c * ux, c * uy, c * uz, r, fr)
        else:
            power += c * (ux * vel[i, 0] + uy * vel[i, 1] + uz * (vel[i, 2] if three else 0.0))
    cs = air[AIR_STRING]
    if cs == 0.0:
        return power
    ws = sys.air_ws
    if copy_rows:
        _z_rows(ws, three, fr)
        px, py, pz, vx, vy, vz = ws[0], ws[1], ws[2], ws[3], ws[4], ws[5]
        for i in range(N):  # contiguous rows: the strings' loop then runs in SIMD lanes
            px[i], py[i], vx[i], vy[i] = pos[i, 0], pos[i, 1], vel[i, 0], vel[i, 1]
            if three:  # (as in :func:`applied`)
                pz[i], vz[i] = pos[i, 2], vel[i, 2]
    # ``three`` as a constant: numba compiles a planar loop without the Z terms (the same numbers: a
    # planar state's Z rows are exact zeros) and the 3D one
    if three:
        n_far = _strings(ws, N, cs, r, fr, rho0, b1, b2, b3, b4, b5, b6, inv2r, invr, exact, air[AIR_REACH], True,
                         False)
    elif fr[2] == 0.0 and fr[3] == 0.0 and fr[4] == 0.0 and fr[6] == 0.0 and fr[7] == 0.0 and fr[8] == 0.0:
        # the air at rest in the inertial frame, seen in the orbit's plane (a planar run's usual case)
        n_far = _strings(ws, N, cs, r, fr, rho0, b1, b2, b3, b4, b5, b6, inv2r, invr, exact, air[AIR_REACH], False,
                         True)
    else:
        n_far = _strings(ws, N, cs, r, fr, rho0, b1, b2, b3, b4, b5, b6, inv2r, invr, exact, air[AIR_REACH], False,
                         False)
    fx, fy, fz, pw, dh, rho = ws[6], ws[7], ws[8], ws[9], ws[10], ws[11]
    fx[0], fy[0], fz[0], fx[N], fy[N], fz[N] = 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
    if n_far:  # strings beyond the series' reach (tethers of many km): the fit's own density
        reach = air[AIR_REACH]
        for j in range(1, N):
            if abs(dh[j]) > reach:
                f = _far(h_ref + dh[j], air, coef) / rho[j]
                fx[j] *= f
                fy[j] *= f
                fz[j] *= f
                pw[j] *= f
    # particle i takes half of string i (on its mother's side) and half of string i + 1; the
    # strings' powers summed in the same loop, in the same order (pw[0] = 0 adds nothing)
    pw[0] = 0.0
    for i in range(N):
        a = 0.5 * minv[i]
        out[i, 0] += (fx[i] + fx[i + 1]) * a
        out[i, 1] += (fy[i] + fy[i + 1]) * a
        if three:
            out[i, 2] += (fz[i] + fz[i + 1]) * a
        power += pw[i]
    return power


@kernel(error_model="numpy")
def _strings(ws, N, cs, r, fr, rho0, b1, b2, b3, b4, b5, b6, inv2r, invr, exact, reach, three, still):
    """The cross-flow drag of strings 1..N-1 from the contiguous rows of ``ws`` (positions and
    velocities 0-5) into its rows 6-11: the force (N, normal to the string), its power (W:
    inertial with exact gravity, rotating-frame with linear), the mid-point's altitude offset (m)
    and the series' density there (kg/m^3); returns how many mid-points lie beyond ``reach`` (m)
    of the series. No branch and no call: LLVM runs it in SIMD lanes (numpy's error model: no
    zero-division test; IEEE operations, so the numbers are those of the scalar loop). ``three`` is
    a constant at its calls (numba compiles the plane's loop and the 3D one): the planar loop reads no
    Z rows, whose exact zeros gave the same numbers. So is ``still`` (planar only): the air at rest
    in the inertial frame (``fr``'s out-of-plane terms and the air's rotation zeros); its loop leaves
    out the terms that are then exact zeros (the same numbers, to the sign of a zero)."""
    px, py, pz, vx, vy, vz = ws[0], ws[1], ws[2], ws[3], ws[4], ws[5]
    fx, fy, fz, pw, dh, rho = ws[6], ws[7], ws[8], ws[9], ws[10], ws[11]
    u0x, u0y, u0z, ox, oy, oz, ax, ay, az = fr[0], fr[1], fr[2], fr[3], fr[4], fr[5], fr[6], fr[7], fr[8]
    n_far = 0
    for j in range(1, N):
        dx = px[j] - px[j - 1]
        dy = py[j] - py[j - 1]
        dz = pz[j] - pz[j - 1] if three else 0.0
        X = px[j - 1] + 0.5 * dx  # the string's mid-point
        Y = py[j - 1] + 0.5 * dy
        Z = pz[j - 1] + 0.5 * dz if three else 0.0
        vmx = 0.5 * (vx[j] + vx[j - 1])
        vmy = 0.5 * (vy[j] + vy[j - 1])
        vmz = 0.5 * (vz[j] + vz[j - 1]) if three else 0.0
        if still:  # ``_air_velocity`` with Om = (0, 0, oz) and U0 = (u0x, u0y, 0)
            ux, uy = u0x + vmx - oz * Y, u0y + vmy + oz * X
            l2 = dx * dx + dy * dy
            ud = ux * dx + uy * dy
            lun = math.sqrt(max(l2 * (ux * ux + uy * uy) - ud * ud, 0.0))
        else:  # ``_air_velocity``
            ux, uy, uz = u0x + vmx + (oy * Z - oz * Y), u0y + vmy + (oz * X - ox * Z), u0z + vmz + (ox * Y - oy * X)
            l2 = dx * dx + dy * dy + dz * dz
            ud = ux * dx + uy * dy + uz * dz
            # l |u_n| = sqrt(l^2 |u|^2 - (u . d)^2): one square root for the length and the speed
            lun = math.sqrt(max(l2 * (ux * ux + uy * uy + uz * uz) - ud * ud, 0.0))
        g = ud / l2 if l2 > 0.0 else 0.0
        h = _offset(X, Y * Y + Z * Z, inv2r, invr)
        rj = rho0 * _series(h, b1, b2, b3, b4, b5, b6)
        c = -cs * lun * rj
        if still:  # the work at the mid-point's inertial velocity u (A = 0)
            f1, f2 = c * (ux - g * dx), c * (uy - g * dy)
            fx[j], fy[j], fz[j], dh[j], rho[j] = f1, f2, 0.0, h, rj
            pw[j] = (f1 * ux + f2 * uy) if exact else (f1 * vmx + f2 * vmy)
        else:
            f1, f2, f3 = c * (ux - g * dx), c * (uy - g * dy), c * (uz - g * dz)
            fx[j], fy[j], fz[j], dh[j], rho[j] = f1, f2, f3, h, rj
            Px = r + X  # the work at the mid-point's inertial velocity u + A x P (``_air_power``)
            pa = f1 * (ay * Z - az * Y) + f2 * (az * Px - ax * Z) + f3 * (ax * Y - ay * Px)
            pw[j] = (f1 * ux + f2 * uy + f3 * uz + pa) if exact else (f1 * vmx + f2 * vmy + f3 * vmz)
        n_far += abs(h) > reach
    return n_far
