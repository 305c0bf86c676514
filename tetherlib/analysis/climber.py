"""The driven climber: the rigid-tether closed form, libration measures, mitigation by the profile.

Closed form (``docs/model.md``, driven crawler). A straight rigid tether with the crawler at a
*prescribed* arc length s(t), linear gravity gradient: every body is on one line through the
centre of mass, which stays on the reference orbit. The angular momentum about it is
H = I(s) (n + theta'), theta the tether's angle from the local vertical toward the flight
direction and I(s) = sum m_j (s_j - s_cm)^2 + m_c (s - s_cm)^2 the moment of inertia, and the
gravity-gradient torque is -(3/2) n^2 I sin(2 theta); the drive's force and the crawler's normal
force act at one point of the line and cancel in the torque. So

    d/dt [I(s(t)) (n + theta')] = -(3/2) n^2 I(s(t)) sin(2 theta),

one ODE for theta given s(t), exact for N = 2 (the only tether that stays straight).

After the transit the crawler is at an end body and I is constant: theta librates with the
conserved theta'^2 / 2 + (3/2) n^2 sin^2 theta, i.e. with the amplitude A of
sin^2 A = sin^2 theta + theta'^2 / (3 n^2) (``amplitude``). For small angles, with psi =
theta sqrt(I), psi'' + 3 n^2 psi = -n I' / sqrt(I) (to O(I'^2 / I^2)), whence

    A ~ (2 / sqrt 3) |int exp(-i w t) d sqrt(I)| / sqrt(I_end),   w = sqrt(3) n,

(``amplitude_estimate``): the libration left is the Fourier component of the inertia change at
the libration frequency, which vanishes for a transit whose d sqrt(I)/dt has no such component
(e.g. a constant one lasting a whole number of libration periods) and is smaller the smoother
the speed profile. That is the mitigation this module measures.
"""
from __future__ import annotations

import math

import numpy as np

from ..core import drive as cd
from ..model import drive as md
from ..model.declare import default
from ..model.params import TetherParams
from ..model.result import SimulationResult

SQRT3 = math.sqrt(3.0)


def libration_period(params: TetherParams) -> float:
    """Small-amplitude pitch libration period of a straight tether, 2 pi / (sqrt(3) n), s."""
    return 2.0 * math.pi / (SQRT3 * params.mean_motion)


def inertia(params: TetherParams, s) -> np.ndarray:
    """Moment of inertia about the centre of mass of the straight tether with the crawler at arc
    length s (m, array) from the mother, kg m^2 (all particle masses, crawler included)."""
    m = np.asarray(params.tether_masses, dtype=float)
    sj = np.arange(params.n_particles) * params.string_length
    mc = params.m_crawler
    s = np.asarray(s, dtype=float)
    mass = m.sum() + mc
    first = np.dot(m, sj) + mc * s
    return np.dot(m, sj * sj) + mc * s * s - first * first / mass


def inertia_slope(params: TetherParams, s) -> np.ndarray:
    """dI/ds = 2 m_c (s - s_cm(s)), kg m."""
    m = np.asarray(params.tether_masses, dtype=float)
    sj = np.arange(params.n_particles) * params.string_length
    mc = params.m_crawler
    s = np.asarray(s, dtype=float)
    return 2.0 * mc * (s - (np.dot(m, sj) + mc * s) / (m.sum() + mc))


def _profile_pieces(par: np.ndarray, t_end: float) -> list[float]:
    return [0.0] + [b for b in md.breakpoints(par) if b < t_end] + [t_end]


def pitch_closed_form(params: TetherParams, S0: float, t, theta0: float = 0.0, rate0: float = 0.0,
                      rtol: float = 1e-12) -> np.ndarray:
    """Pitch angle theta(t) (rad) of a straight rigid tether whose crawler follows the speed
    drive of ``params`` from S0 (m), at the times t (s, increasing, from 0), from the reduced
    angular-momentum equation (module docstring); theta0 (rad) and rate0 (rad/s) at t = 0.

    Exact for ``n_particles=2`` with ``gravity="linear"``; for more particles it is the
    rigid-tether model of the same mass distribution.
    """
    from scipy.integrate import solve_ivp

    if params.drive != "speed":
        raise ValueError(f"params.drive={params.drive!r}: the closed form needs the speed drive (a known s(t))")
    md.check_run(params, S0)
    t = np.asarray(t, dtype=float)
    if t.ndim != 1 or t.size == 0 or t[0] < 0.0 or np.any(np.diff(t) < 0.0):
        raise ValueError("t must be a non-empty increasing array of times >= 0 s")
    par = md.parameters(params, S0)
    f = _pitch_ode(params, par)
    times, back = np.unique(t, return_inverse=True)  # samples may repeat a time (events)
    out = np.empty(times.size)
    out[times == 0.0] = theta0
    y = [float(theta0), float(rate0)]
    pieces = _profile_pieces(par, float(times[-1]))
    for a, b in zip(pieces[:-1], pieces[1:]):
        if b <= a:
            continue
        sel = (times > a) & (times <= b)
        # the piece's end is always evaluated: the next piece starts from it
        t_eval = np.union1d(times[sel], [b])
        sol = solve_ivp(f, (a, b), y, method="DOP853", rtol=rtol, atol=1e-14, t_eval=t_eval)
        out[sel] = sol.y[0][np.searchsorted(t_eval, times[sel])]
        y = list(sol.y[:, -1])
    return out[back]


def _pitch_ode(params: TetherParams, par: np.ndarray):
    n = params.mean_motion
    m = np.asarray(params.tether_masses, dtype=float)
    sj = np.arange(params.n_particles) * params.string_length
    mc, mass = params.m_crawler, float(m.sum()) + params.m_crawler
    first0, second0 = float(np.dot(m, sj)), float(np.dot(m, sj * sj))

    def f(tt, y):
        s, v, _ = cd.profile(tt, par)
        first = first0 + mc * s
        ratio = 2.0 * mc * (s - first / mass) * v / (second0 + mc * s * s - first * first / mass)
        return [y[1], -ratio * (n + y[1]) - 1.5 * n * n * math.sin(2.0 * y[0])]

    return f


def legs_closed_form(legs, S0: float, n_per_leg: int = 200, rtol: float = 1e-10):
    """The closed form over a sequence of speed-drive legs [(params, duration s), ...] run one
    after the other from S0 (m), each leg starting where the last stopped (``pause_legs``).

    Returns (t (s), theta (rad), rate (rad/s)) on ``n_per_leg`` points per leg.
    """
    from scipy.integrate import solve_ivp

    y = [0.0, 0.0]
    ts, ths, rates = [], [], []
    t0, s = 0.0, float(S0)
    for params, duration in legs:
        par = md.parameters(params, s)
        pieces = _profile_pieces(par, duration)
        for a, b in zip(pieces[:-1], pieces[1:]):
            if b <= a:
                continue
            sol = solve_ivp(_pitch_ode(params, par), (a, b), y, method="DOP853", rtol=rtol, atol=1e-14,
                            t_eval=np.linspace(a, b, max(2, int(n_per_leg * (b - a) / duration))))
            ts.append(t0 + sol.t)
            ths.append(sol.y[0])
            rates.append(sol.y[1])
            y = list(sol.y[:, -1])
        s = float(cd.profile(duration, par)[0])
        t0 += duration
    return np.concatenate(ts), np.concatenate(ths), np.concatenate(rates)


def pause_legs(params: TetherParams, speed: float, ramp: float, s_pause: float, pause: float,
               upward: bool = True) -> tuple[list, float]:
    """A whole transit with one pause: to ``s_pause`` (m, coming to rest), held there ``pause``
    s, then on to the end body (coming to rest there), at ``speed`` (m/s) with (1 - cos) ramps of
    ``ramp`` s. Returns (legs [(params, duration s), ...], S0 (m))."""
    L = params.length
    V = -abs(speed) if upward else abs(speed)
    start, end = (L, 0.0) if upward else (0.0, L)
    legs = [(params.with_(drive_speed=V, drive_ramp=ramp, stop_at=s_pause), md.stop_time(V, ramp, start, s_pause))]
    if pause > 0.0:
        legs.append((params.with_(drive_speed=0.0), float(pause)))
    legs.append((params.with_(drive_speed=V, drive_ramp=ramp, stop_at=end), md.stop_time(V, ramp, s_pause, end)))
    return legs, start


def simulate_legs(legs, S0: float, dt_out: float = 10.0) -> list[SimulationResult]:
    """Run the legs [(params, duration s), ...] one after the other from S0 (m), each from the
    state the last one ended in; returns their results (each with its own t = 0)."""
    from ..model.simulate import simulate

    out = []
    for i, (params, duration) in enumerate(legs):
        if i == 0:
            r = simulate(params, S0, t_end=duration + 1.0, dt_out=dt_out)
        else:
            r = simulate(params, None, t_end=duration + (1.0 if params.drive_speed else 0.0),
                         dt_out=dt_out, initial=(out[-1].Y[-1], int(out[-1].k[-1])))
        out.append(r)
    return out


def pitch(result: SimulationResult) -> tuple[np.ndarray, np.ndarray]:
    """Angle (rad) from the local vertical, toward the flight direction, of the line from the
    subsatellite to the mother, and its rate (rad/s) in the orbiting frame, per sample."""
    N = result.params.n_particles
    M = N + 1
    Y = result.Y
    d = Y[:, 0] - Y[:, N - 1]
    dv = Y[:, M] - Y[:, M + N - 1]
    theta = np.arctan2(d[:, 1], d[:, 0])
    rate = (d[:, 0] * dv[:, 1] - d[:, 1] * dv[:, 0]) / np.sum(d * d, axis=1)
    return theta, rate


def amplitude(theta, rate, n: float) -> np.ndarray:
    """Libration amplitude A (rad) of a rigid tether of constant inertia with pitch theta (rad)
    and rate (rad/s): sin^2 A = sin^2 theta + rate^2 / (3 n^2), capped at pi/2 (it tumbles)."""
    x = np.sin(theta) ** 2 + np.asarray(rate) ** 2 / (3.0 * n * n)
    return np.arcsin(np.sqrt(np.minimum(x, 1.0)))


def amplitude_left(result: SimulationResult) -> float:
    """Libration amplitude (rad) the transit leaves: ``amplitude`` of the pitch at the run's end."""
    theta, rate = pitch(result)
    return float(amplitude(theta[-1], rate[-1], result.params.mean_motion))


def amplitude_estimate(params: TetherParams, S0: float, n_time: int = 4001) -> float:
    """First-order libration amplitude (rad) a speed-driven transit from S0 to its end leaves:
    (2 / sqrt 3) |int exp(-i sqrt(3) n t) d sqrt(I)| / sqrt(I_end) (module docstring)."""
    par = md.parameters(params, S0)
    t_arr = transit_time(params, S0)
    t = np.linspace(0.0, t_arr, n_time)
    s, v, _ = md.prescribed(par, t)
    I = inertia(params, s)
    dsqrt = inertia_slope(params, s) * v / (2.0 * np.sqrt(I))
    w = SQRT3 * params.mean_motion
    z = np.trapezoid(dsqrt * np.exp(-1j * w * t), t)
    return float(2.0 / SQRT3 * abs(z) / math.sqrt(float(inertia(params, s[-1]))))


def transit_time(params: TetherParams, S0: float) -> float:
    """When the speed drive of ``params`` from S0 (m) reaches its stop, or else the end body it
    heads for, s."""
    if params.drive != "speed" or params.drive_speed == 0.0:
        raise ValueError("transit_time needs a moving speed drive (drive_speed != 0)")
    md.check_run(params, S0)
    V, T = params.drive_speed, params.drive_ramp
    if params.stop_at is not None:
        return md.stop_time(V, T, S0, params.stop_at)
    target = params.length if V > 0.0 else 0.0
    return abs(target - S0) / abs(V) + 0.5 * T


def climb(params: TetherParams, speed: float, upward: bool = True, ramp: float = 0.0,
          soft: bool = False) -> tuple[TetherParams, float]:
    """(params, S0) of a whole transit: from the subsatellite to the mother (``upward``) or back,
    at ``speed`` (m/s, > 0), with (1 - cos) ramps of ``ramp`` s at the start and, with ``soft``,
    before coming to rest at the end body (the run then ends there at rest)."""
    if not speed > 0.0:
        raise ValueError(f"speed={speed!r} m/s: give the climber's speed, > 0")
    L = params.length
    V = -speed if upward else speed
    S0 = L if upward else 0.0
    stop = (0.0 if upward else L) if soft else None
    return params.with_(drive_speed=V, drive_ramp=float(ramp), stop_at=stop), S0


def docked(result: SimulationResult) -> tuple[TetherParams, np.ndarray]:
    """The system after the crawler docked at the end body it reached: (params with the crawler's
    mass added to that end body and no drive, initial state for ``simulate(params, None,
    initial=(Y, 0))``). Docking is perfectly plastic: momentum is conserved, the end body takes
    the crawler's velocity share and the rigid strings pass the change on (mass-weighted
    projection onto the string constraints)."""
    from ..core.rigid import project_velocities
    from ..model.system import build_system

    if result.end not in ("mother", "subsatellite"):
        raise ValueError(f"result.end={result.end!r}: docking needs a crawler at an end body")
    p = result.params
    N = p.n_particles
    M = N + 1
    j = 0 if result.end == "mother" else N - 1
    field = "m_mother" if j == 0 else "m_sub"
    free = {name: default(name) for name in ("drive", *md.DRIVE_FIELD_NAMES)}  # the free crawler's
    q = p.with_(**{field: getattr(p, field) + p.m_crawler}, **free)
    Y = result.Y[-1].copy()
    m_end, mc = p.tether_masses[j], p.m_crawler
    Y[M + j] = (m_end * Y[M + j] + mc * Y[M + N]) / (m_end + mc)
    Y[N] = Y[j]
    Y[M + N] = Y[M + j]
    project_velocities(Y[:M], Y[M:], 0, build_system(q, with_crawler=False, dims=Y.shape[1]))
    return q, Y


def observed_amplitude(t: np.ndarray, theta: np.ndarray, t_from: float = 0.0) -> float:
    """Largest |theta| (rad) from ``t_from`` (s) on: the libration amplitude a free run shows."""
    sel = np.asarray(t) >= t_from
    return float(np.max(np.abs(np.asarray(theta)[sel])))
