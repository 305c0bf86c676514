"""Closed forms and reduced models the simulations are checked against.

- libration of a straight tether without crawler: small-amplitude frequency sqrt(3) n;
- equilibrium tensions T_k = 3 n^2 sum_{j >= k} m_j z_j (z_j below the centre of mass);
- escape of a crawler from the neutral point on a *rigid radial* tether:
  s(t) - s_n = (S0 - s_n) cosh(sqrt(3) n t), and the arrival time it predicts;
- a *rigid librating* tether (rigid rod plus sliding crawler, two degrees of freedom), the
  "simplified" model of the paper's refs. 7-8, integrated with scipy.

Derivation of the rigid-tether transit (linear gravity gradient, Hill frame). Let the tether
be a rigid rod of mass m_t with centre of mass at arc length s_n from the mother (the neutral
point), and d = s_n - s the crawler's distance from it along the rod (positive toward the
mother, i.e. upward). With theta the rod's angle from the local vertical, toward the flight
direction, the Lagrangian is
    L = J (n + theta')^2 / 2 + mu_r d'^2 / 2 + n^2 J (3 cos^2 theta - 1) / 2,
    J = I_t + mu_r d^2,  mu_r = m_t m_c / (m_t + m_c),
so that
    d'' = d [(n + theta')^2 + n^2 (3 cos^2 theta - 1)],
    theta'' = -3 n^2 sin theta cos theta - 2 mu_r d d' (n + theta') / J.
If the rod is *held radial* (theta = 0: its libration, which the crawler's Coriolis force
drives, is ignored) the first equation is d'' = 3 n^2 d, exactly linear for any d, hence
    d(t) = d0 cosh(sqrt(3) n t),  t_arrival = arccosh(D / |d0|) / (sqrt(3) n),
with D = s_n toward the mother and D = L - s_n toward the subsatellite. Assumptions: linear
gravity gradient (errors O(L / R0) ~ 1e-4), tether rigid and straight, crawler frictionless
and undriven, rod held radial (closed form) or free to librate (``rigid_rod_transit``).
"""
from __future__ import annotations

import math

import numpy as np

from ..model import options as opt
from ..model.initial import along_string_accel, straight_state
from ..model.params import TetherParams, _check_positive
from ..model.simulate import simulate
from ..model.system import build_system

SQRT3 = math.sqrt(3.0)


# -- libration ------------------------------------------------------------------------------

def libration_run(params: TetherParams, theta0: float = 0.02, t_end: float = opt.T_END,
                  dt_out: float = opt.DT_OUT, rtol: float = opt.RTOL) -> tuple[np.ndarray, np.ndarray]:
    """Free libration of the straight tether (no crawler) released tilted by theta0.

    The tether starts straight, tilted by ``theta0`` rad from the local vertical toward the
    flight direction, at rest in the orbiting frame. Returns (t, angle): output times (s, every
    ``dt_out`` up to the last multiple of it not after ``t_end``) and the angle of the
    mother-to-subsatellite chord from the local vertical (rad).
    """
    t_end = _check_positive("t_end", t_end)
    dt_out = _check_positive("dt_out", dt_out)
    theta0 = float(theta0)
    if not abs(theta0) < 1.0:
        raise ValueError(f"theta0={theta0!r} rad: give a tilt with |theta0| < 1 rad")
    N = params.n_particles
    Y = straight_state(params, None)
    X = Y[:N, 0].copy()
    Y[:N, 0], Y[:N, 1] = X * math.cos(theta0), X * math.sin(theta0)
    t_stop = int(t_end / dt_out) * dt_out
    r = simulate(params, None, t_end=t_stop, dt_out=dt_out, rtol=rtol, atol=opt.ATOL,
                 max_steps=10_000_000, initial=(Y, 0))
    chord = r.Y[1:, 0] - r.Y[1:, N - 1]
    return r.t, np.concatenate([[theta0], np.arctan2(chord[:, 1], chord[:, 0])])


def libration_frequency(params: TetherParams, theta0: float = 0.0) -> float:
    """Libration frequency of a rigid straight tether, rad/s: sqrt(3) n (1 - theta0^2 / 4).

    theta'' = -(3/2) n^2 sin(2 theta) is a pendulum in 2 theta; the factor is its
    first-order amplitude correction (relative error O(theta0^4)).
    """
    return SQRT3 * params.mean_motion * (1.0 - float(theta0) ** 2 / 4.0)


def oscillation_frequency(t: np.ndarray, x: np.ndarray) -> float:
    """Angular frequency (rad/s) from the mean spacing of the upward zero crossings of x(t)."""
    x = np.asarray(x) - np.mean(x)
    i = np.nonzero((x[:-1] < 0.0) & (x[1:] >= 0.0))[0]
    if i.size < 2:
        raise ValueError("fewer than two upward zero crossings: run longer (t_end)")
    tz = t[i] - x[i] * (t[i + 1] - t[i]) / (x[i + 1] - x[i])  # linear interpolation
    return float(2.0 * math.pi / np.mean(np.diff(tz)))


# -- equilibrium tensions -------------------------------------------------------------------

def equilibrium_tensions(params: TetherParams) -> np.ndarray:
    """Tensions (N-1,) of the straight vertical tether without crawler, N.

    T_k = 3 n^2 sum_{j >= k} m_j z_j, z_j the depth of particle j below the centre of mass:
    the tidal pull on everything below string k (linear gravity gradient).
    """
    X = straight_state(params, None)[: params.n_particles, 0]  # height above the CoM
    m = np.asarray(params.tether_masses)
    below = np.cumsum((m * -X)[::-1])[::-1]  # sum over j >= k
    return 3.0 * params.mean_motion**2 * below[1:]


# -- crawler escape on a rigid tether --------------------------------------------------------

def _end_distance(params: TetherParams, S0: float) -> tuple[float, float, str]:
    sn = params.neutral_point
    d0 = sn - float(S0)
    if d0 > 0:
        return d0, sn, "mother"
    return d0, params.length - sn, "subsatellite"


def escape_law(params: TetherParams, S0: float, t) -> np.ndarray:
    """s(t) = s_n + (S0 - s_n) cosh(sqrt(3) n t): the crawler on a rigid radial tether, m."""
    sn = params.neutral_point
    return sn + (float(S0) - sn) * np.cosh(SQRT3 * params.mean_motion * np.asarray(t, dtype=float))


def escape_arrival_time(params: TetherParams, S0, margin: float = 0.0) -> np.ndarray:
    """Rigid radial tether: time to come within ``margin`` (m) of an end body, s.

    arccosh(D/|S0 - s_n|)/(sqrt(3) n) with D = s_n - margin toward the mother and
    L - s_n - margin toward the subsatellite; infinite at the neutral point. Accepts an array of S0.
    """
    S0 = np.atleast_1d(np.asarray(S0, dtype=float))
    sn = params.neutral_point
    D = np.where(S0 < sn, sn, params.length - sn) - float(margin)
    d = np.abs(S0 - sn)
    with np.errstate(divide="ignore"):
        t = np.arccosh(np.maximum(D / d, 1.0)) / (SQRT3 * params.mean_motion)
    return t if t.size > 1 else t[:1]


def escape_sensitivity(params: TetherParams, S0) -> np.ndarray:
    """|d t_arrival / d S0| of the radial closed form, s per m (about 1/(sqrt(3) n |S0 - s_n|))."""
    S0 = np.atleast_1d(np.asarray(S0, dtype=float))
    sn = params.neutral_point
    D = np.where(S0 < sn, sn, params.length - sn)
    d = np.abs(S0 - sn)
    r = D / d
    return (r / d) / np.sqrt(r * r - 1.0) / (SQRT3 * params.mean_motion)


def escape_check(result, levels=(1.0, 10.0, 100.0)) -> np.ndarray:
    """When |s - s_n| first reached each level (m): simulated and cosh-law times, s.

    Returns a structured array: level, t_sim (NaN if never), t_law.
    """
    p = result.params
    d = np.abs(result.s - p.neutral_point)
    d0 = abs(float(result.S0) - p.neutral_point)
    rows = []
    for lv in levels:
        i = int(np.argmax(d >= lv)) if np.any(d >= lv) else -1
        if i > 0:
            t_sim = result.t[i - 1] + (lv - d[i - 1]) * (result.t[i] - result.t[i - 1]) / (d[i] - d[i - 1])
        else:
            t_sim = math.nan
        t_law = math.acosh(lv / d0) / (SQRT3 * p.mean_motion) if lv > d0 else 0.0
        rows.append((lv, t_sim, t_law))
    return np.array(rows, dtype=[("level", "f8"), ("t_sim", "f8"), ("t_law", "f8")])


def exact_gravity_neutral_shift(params: TetherParams, h: float = 0.01) -> float:
    """Shift (m, toward the subsatellite) of the point of zero initial along-tether acceleration.

    From the straight initial state with ``params.gravity`` (the shift is 0 for "linear"),
    by a secant through S0 = s_n and s_n + h.
    """
    sn = params.neutral_point
    k = min(int((sn + 0.5 * h) // params.string_length) + 1, params.n_particles - 1)
    sys = build_system(params)
    a0 = along_string_accel(sys, straight_state(params, sn), k)
    a1 = along_string_accel(sys, straight_state(params, sn + h), k)
    return float(-a0 * h / (a1 - a0))


def rigid_rod_transit(params: TetherParams, S0: float, t_end: float = opt.T_END,
                      librate: bool = True, rtol: float = 1e-10) -> dict:
    """Crawler on a rigid tether (the paper's "simplified" refs. 7-8), linear gravity gradient.

    Returns a dict: ``t`` (s), ``s`` (m from the mother), ``theta`` (rad, rod angle from the
    vertical toward the flight direction), ``end`` ("mother", "subsatellite" or "t_end"),
    ``arrival_time`` (s or None). ``librate=False`` holds the rod radial (the closed form).
    """
    from scipy.integrate import solve_ivp

    t_end = _check_positive("t_end", t_end)
    m = np.asarray(params.tether_masses)
    s_j = np.arange(params.n_particles) * params.string_length
    sn = params.neutral_point
    mt, mc = float(m.sum()), params.m_crawler
    It = float(np.dot(m, (s_j - sn) ** 2))
    mur = mt * mc / (mt + mc)
    n = params.mean_motion
    top, bottom = sn, -(params.length - sn)

    def f(t, y):
        d, dd, th, w = y
        J = It + mur * d * d
        c, s = math.cos(th), math.sin(th)
        ddd = d * ((n + w) ** 2 + n * n * (3.0 * c * c - 1.0))
        if not librate:
            return [dd, 3.0 * n * n * d, 0.0, 0.0]
        return [dd, ddd, w, -3.0 * n * n * s * c - 2.0 * mur * d * dd * (n + w) / J]

    def hit_top(t, y):
        return y[0] - top

    def hit_bottom(t, y):
        return y[0] - bottom

    hit_top.terminal = hit_bottom.terminal = True
    sol = solve_ivp(f, (0.0, t_end), [sn - float(S0), 0.0, 0.0, 0.0], method="DOP853",
                    rtol=rtol, atol=1e-9, events=(hit_top, hit_bottom), dense_output=False,
                    max_step=50.0)
    end, arr = "t_end", None
    if sol.t_events[0].size:
        end, arr = "mother", float(sol.t_events[0][0])
    elif sol.t_events[1].size:
        end, arr = "subsatellite", float(sol.t_events[1][0])
    return {"t": sol.t, "s": sn - sol.y[0], "theta": sol.y[2], "end": end, "arrival_time": arr}
