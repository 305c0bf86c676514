"""The tether's tilt under air drag (notebook 16, ``docs/model.md`` 16).

**Tilt of the straight rigid tether under drag** (:func:`drag_tilt_line`). The tether is a
straight rigid line at angle theta from the local vertical toward the flight direction, its
centre of mass on a circular orbit at speed V = n R through air at rest. With h_i the signed
height of body i above the centre of mass along the tether (> 0 toward the mother) and
I = sum m_i h_i^2:

- an end body or the crawler of frontal area A_i feels D_i = rho C_d A_i V^2 / 2 against the
  flight direction, at h_i (cos theta, sin theta): torque about the centre of mass
  -D_i h_i cos theta (positive: toward the flight direction);
- the line, by the cross-flow principle, feels only the velocity component normal to it,
  V cos theta, hence a load q cos^2 theta per unit length along the normal (-sin theta,
  cos theta), pushed backward, q = rho C_d d V^2 / 2: torque -q cos^2 theta h per unit length,
  summed over the strings' mid-points: -q cos^2 theta sum_j Lc h_mid_j;
- gravity gradient: -3 n^2 I sin theta cos theta.

Their balance, divided by cos theta:

    3 n^2 I sin theta = -sum_bodies D_i h_i - q cos theta sum_strings Lc h_mid_j,

i.e. sin theta = a + b cos theta, solved exactly (theta = atan b + asin(a / sqrt(1 + b^2))).
For two bodies without line it is sin theta = (D_2/m_2 - D_1/m_1) / (3 n^2 L) (1 the upper body,
``orbit_closed_forms.drag_tilt``). For MAST the line's centre lies ~100 m above the centre of
mass (the 1 kg subsatellite is heavier than the 0.6 kg mother) and its drag dwarfs the bodies'
(0.72 m^2 of line against the end bodies' 0.02 m^2): the tether trails, theta < 0. With
``local=True`` each body and string mid-point takes the density at its own altitude (the
straight line's, h_cm + h cos theta) and its own speed n (R + h cos theta), solved by fixed-point
iteration; the difference is the density's gradient across the kilometre (~1.7 % per km at
400 km).

**The flexible tether under drag** (:func:`tilt_run`, :func:`tilt_table`): the N-particle tether
without crawler, started straight at the closed form's tilt at rest, its end-to-end pitch (mother
minus subsatellite direction, :func:`local_pitch`) and the tilt of its mass distribution's
principal axis (:func:`principal_tilt`), both measured from the local vertical of its centre of
mass (with exact gravity the centre of mass, decelerated by the drag, sinks below the reference
orbit and then, on the lower and faster orbit, runs ahead of it: kilometres in an orbit, and the
reference orbit's radius vector then differs from the local vertical by ~Y_cm / R) and averaged
over whole libration periods.
"""
from __future__ import annotations

import math

from typing import NamedTuple

import numpy as np

from ..model import atmosphere
from ..model.initial import turned_state
from ..model.params import TetherParams
from ..model.result import SimulationResult
from ..model.simulate import simulate
from . import climber as cl

SQRT3 = math.sqrt(3.0)


def _bodies(params: TetherParams, S0: float | None = None):
    """(s (m), m (kg), A (m^2)) of the tether's particles and the crawler (if S0 is given),
    areas only on the end bodies and the crawler."""
    d = params.drag
    N = params.n_particles
    s = np.arange(N) * params.string_length
    m = np.asarray(params.tether_masses, dtype=float)
    A = np.zeros(N)
    A[0], A[-1] = d["area_mother"], d["area_sub"]
    if S0 is not None:
        s, m, A = np.append(s, float(S0)), np.append(m, params.m_crawler), np.append(A, d["area_crawler"])
    return s, m, A


def density_at(params: TetherParams, altitude) -> np.ndarray:
    """Air density (kg/m^3) of ``params``' atmosphere at the altitudes (m), from the model
    itself (``atmosphere.log_density``: MSIS evaluated there)."""
    return np.exp(atmosphere.log_density(params, altitude))


class Tilt(NamedTuple):
    """The straight rigid tether's equilibrium tilt under drag (module docstring).

    Attributes
    ----------
    theta : float
        Tilt from the local vertical toward the flight direction, rad (< 0: the mother trails).
    density : float
        Air density at the centre of mass's altitude, kg/m^3.
    body_drag, line_drag : float
        Drag on the bodies (sum of D_i) and on the whole line (q L, at theta = 0), N.
    body_torque, line_torque : float
        The drags' torques about the centre of mass at theta, N m (the line's with its
        cos^2 theta).
    inertia : float
        I = sum m_i h_i^2, kg m^2.
    tidal_torque : float
        3 n^2 I, N m: the gravity gradient's restoring torque per unit sin theta cos theta.
    iterations : int
        Fixed-point iterations (``local=True``; 0 for the exact solution with uniform air).
    """

    theta: float
    density: float
    body_drag: float
    line_drag: float
    body_torque: float
    line_torque: float
    inertia: float
    tidal_torque: float
    iterations: int


def drag_tilt_line(params: TetherParams, density: float | None = None, S0: float | None = None,
                   local: bool = False, tol: float = 1e-14, max_iter: int = 50) -> Tilt:
    """The straight rigid tether's equilibrium tilt under drag on its bodies and line.

    Parameters
    ----------
    params : TetherParams
        The system, with an atmosphere (its drag settings; the orbit circular at
        ``params.altitude``, the centre of mass on it).
    density : float or None
        Air density, kg/m^3, the same everywhere; None: the atmosphere's at the centre of mass's
        altitude (``params.altitude``).
    S0 : float or None
        The crawler's arc length from the mother (m), held there; None: no crawler.
    local : bool
        Each body and string mid-point with the density at its own altitude and its own orbital
        speed (fixed-point iteration in theta); False: the centre of mass's density and speed for
        all (exact solution).
    tol : float
        Convergence of the iteration, rad.
    max_iter : int
        Most iterations.

    Returns
    -------
    Tilt
    """
    if params.atmosphere == "none":
        raise ValueError("params.atmosphere='none': the tilt under drag needs an atmosphere")
    d = params.drag
    cd, dia = d["drag_coefficient"], d["tether_diameter"]
    n, R = params.mean_motion, params.orbit_radius
    s, m, A = _bodies(params, S0)
    h = float(np.dot(m, s) / m.sum()) - s  # height above the centre of mass along the tether
    N, Lc = params.n_particles, params.string_length
    h_mid = 0.5 * (h[1:N] + h[:N - 1])
    inertia = float(np.dot(m, h * h))
    tidal = 3.0 * n * n * inertia
    rho0 = float(density_at(params, params.altitude)[0]) if density is None else float(density)
    V = n * R

    def loads(theta):
        if local and density is None:
            rho_b = density_at(params, params.altitude + h * math.cos(theta))
            rho_l = density_at(params, params.altitude + h_mid * math.cos(theta))
            v_b, v_l = n * (R + h * math.cos(theta)), n * (R + h_mid * math.cos(theta))
        else:
            rho_b, rho_l, v_b, v_l = rho0, rho0, V, V
        D = 0.5 * rho_b * cd * A * v_b**2
        q = 0.5 * rho_l * cd * dia * v_l**2
        return D, q

    D, q = loads(0.0)
    a = -float(np.dot(D, h)) / tidal
    b = -float(np.sum(q * Lc * h_mid)) / tidal
    theta = math.atan(b) + math.asin(a / math.sqrt(1.0 + b * b))
    iterations = 0
    if local and density is None:
        for iterations in range(1, max_iter + 1):
            D, q = loads(theta)
            a = -float(np.dot(D, h)) / tidal
            b = -float(np.sum(q * Lc * h_mid)) / tidal
            new = math.atan(b) + math.asin(a / math.sqrt(1.0 + b * b))
            done = abs(new - theta) < tol
            theta = new
            if done:
                break
    c = math.cos(theta)
    body_torque = -float(np.dot(D, h)) * c
    line_torque = -float(np.sum(q * Lc * h_mid)) * c * c
    return Tilt(float(theta), rho0, float(np.sum(0.5 * rho0 * cd * A * V * V)),
                float(0.5 * rho0 * cd * dia * V * V * params.length), body_torque, line_torque, inertia, tidal,
                iterations)


def tension_scale(params: TetherParams) -> float:
    """The straight vertical tether's largest string tension, N: the tidal pull on everything
    above the centre of mass, 3 n^2 sum_{h_i > 0} m_i h_i (no crawler)."""
    s = np.arange(params.n_particles) * params.string_length
    m = np.asarray(params.tether_masses, dtype=float)
    h = float(np.dot(m, s) / m.sum()) - s
    return float(3.0 * params.mean_motion**2 * np.sum(np.where(h > 0.0, m * h, 0.0)))


def local_pitch(result: SimulationResult) -> np.ndarray:
    """End-to-end pitch (rad, mother minus subsatellite direction, toward the flight direction)
    from the local vertical at the centre of mass: the frame's pitch minus the angle
    atan2(Y_cm, r + X_cm) of the centre of mass's radius vector from the frame's X axis (0 with
    linear gravity, whose field is the Hill frame's)."""
    theta = np.unwrap(cl.pitch(result)[0])
    if result.params.gravity == "linear":
        return theta
    m = result.masses
    pos = result.positions[..., :2]
    cm = np.einsum("nic,i->nc", pos, m) / m.sum()
    r = result.reference_orbit()[:, 0]
    return theta - np.arctan2(cm[:, 1], r + cm[:, 0])


def local_frame(result: SimulationResult) -> tuple[np.ndarray, np.ndarray]:
    """(positions (n, M, 2) relative to the centre of mass in the axes of its local vertical and
    horizontal, m; the masses (M,), kg): the frame's axes turned by atan2(Y_cm, r + X_cm) (not
    turned with linear gravity)."""
    m = result.masses
    pos = result.positions[..., :2]
    cm = np.einsum("nic,i->nc", pos, m) / m.sum()
    rel = pos - cm[:, None, :]
    if result.params.gravity == "linear":
        return rel, m
    alpha = np.arctan2(cm[:, 1], result.reference_orbit()[:, 0] + cm[:, 0])
    c, s = np.cos(alpha)[:, None], np.sin(alpha)[:, None]
    return np.stack([c * rel[..., 0] + s * rel[..., 1], -s * rel[..., 0] + c * rel[..., 1]], axis=-1), m


def principal_tilt(result: SimulationResult) -> np.ndarray:
    """Tilt (rad) of the principal axis of the system's mass distribution from the local vertical
    of its centre of mass, toward the flight direction, per sample: 1/2 atan2(2 sum m x y,
    sum m (x^2 - y^2)), x up and y forward. For a straight tether it is the pitch; for a bowed
    one it is the angle whose sin cos the gravity gradient's torque 3 n^2 sum m x y measures
    (that torque balances the drag's on the mean, whatever the shape)."""
    rel, m = local_frame(result)
    x, y = rel[..., 0], rel[..., 1]
    return 0.5 * np.arctan2(2.0 * np.sum(m * x * y, axis=1), np.sum(m * (x * x - y * y), axis=1))


def libration_period(params: TetherParams) -> float:
    """2 pi / (sqrt(3) n), s."""
    return 2.0 * math.pi / (SQRT3 * params.mean_motion)


def tilt_run(params: TetherParams, theta0: float, periods: int = 2, dt_out: float = 20.0) -> SimulationResult:
    """The tether of ``params`` without crawler, started straight at pitch ``theta0`` (rad) at
    rest in the rotating frame, run for ``periods`` libration periods."""
    Y0, _ = turned_state(params, None, float(theta0), 0.0)
    return simulate(params, None, initial=(Y0[:, :2].copy(), 0), t_end=periods * libration_period(params),
                    dt_out=dt_out)


def mean_over(t: np.ndarray, y: np.ndarray) -> float:
    """Time average of y over the samples t (trapezoid rule; repeated event times allowed)."""
    t, y = np.asarray(t, float), np.asarray(y, float)
    return float(np.trapezoid(y, t) / (t[-1] - t[0]))


def chord_deflection(result: SimulationResult) -> np.ndarray:
    """Largest distance (m) of a tether particle from the chord mother-subsatellite, per sample:
    how far the tether bows."""
    N = result.params.n_particles
    P = result.positions[:, :N, :2]
    a, b = P[:, :1], P[:, N - 1:N]
    e = (a - b) / np.linalg.norm(a - b, axis=-1, keepdims=True)
    d = P - b
    return np.max(np.abs(d[..., 0] * e[..., 1] - d[..., 1] * e[..., 0]), axis=1)


#: columns of ``tilt_table``
TILT_DTYPE = [("altitude", "f8"), ("f107", "f8"), ("density", "f8"), ("closed_form", "f8"), ("local", "f8"),
              ("simulated", "f8"), ("principal", "f8"), ("swing", "f8"), ("bow", "f8"), ("line_drag", "f8"),
              ("body_drag", "f8")]


def msis(params: TetherParams, altitude: float, f107: float, ap: float = 4.0) -> TetherParams:
    """``params`` at ``altitude`` (m) in NRLMSIS air of f107 = f107a = ``f107`` (sfu) and ``ap``."""
    return params.with_(altitude=float(altitude), atmosphere="msis", f107=float(f107), f107a=float(f107),
                        ap=float(ap), air_density=None)


def closed_form_curve(params: TetherParams, altitudes, f107: float, ap: float = 4.0,
                      local: bool = False) -> np.ndarray:
    """The straight rigid tether's tilt (rad, :func:`drag_tilt_line`) at each altitude (m)."""
    return np.array([drag_tilt_line(msis(params, h, f107, ap), local=local).theta for h in altitudes])


def tilt_table(params: TetherParams, altitudes, f107s, ap: float = 4.0, periods: int = 2,
               dt_out: float = 20.0) -> tuple[np.ndarray, dict]:
    """The closed forms and the flexible tether's mean tilt at every altitude (m) and solar flux
    (sfu), and the runs.

    Returns
    -------
    (table of ``TILT_DTYPE``, {(altitude, f107): SimulationResult})
        ``closed_form``: :func:`drag_tilt_line` with the density at the centre of mass;
        ``local``: the same with each element's own density and speed; ``simulated``: the mean
        end-to-end pitch from the local vertical (:func:`local_pitch`) over ``periods``
        libration periods of the run started at the closed form at rest; ``principal``: the
        same mean of the principal axis's tilt (:func:`principal_tilt`); ``swing``: the chord's largest
        deviation from that mean; ``bow``: the largest distance of the tether from its chord
        (m); all angles rad; drags in N.
    """
    rows, runs = [], {}
    for f107 in f107s:
        for h in altitudes:
            p = msis(params, h, f107, ap)
            cf = drag_tilt_line(p)
            loc = drag_tilt_line(p, local=True)
            r = tilt_run(p, cf.theta, periods, dt_out)
            th = local_pitch(r)
            mean = mean_over(r.t, th)
            runs[(float(h), float(f107))] = r
            rows.append((float(h), float(f107), cf.density, cf.theta, loc.theta, mean,
                         mean_over(r.t, principal_tilt(r)), float(np.max(np.abs(th - mean))),
                         float(np.max(chord_deflection(r))), cf.line_drag,
                         cf.body_drag))
    return np.array(rows, dtype=TILT_DTYPE), runs
