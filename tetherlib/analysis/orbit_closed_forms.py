"""Independent reduced models of the orbit and the air (issue 17's checks, ``docs/model.md`` 16).

- The rigid dumbbell's pitch on an eccentric orbit in the linearised gravity gradient, the
  classical libration equation in the true anomaly nu (' = d/dnu):

      (1 + e cos nu) theta'' - 2 e sin nu (1 + theta') + 3 sin theta cos theta = 0,

  theta the in-plane angle from the local vertical toward the flight direction (the planar code's
  pitch, ``dumbbell3d``). It follows from theta_total = nu + theta and the gravity-gradient
  torque -3 (mu / r^3) I sin theta cos theta with r = p / (1 + e cos nu), nu' (t) = h / r^2.
- The dumbbell's tilt under differential drag on a circular orbit: drag D_i = rho C_d A_i V^2 / 2
  against the flight direction on each end body (V = n R0, the orbital speed; the air at rest),
  torque about the centre of mass cos theta (h_2 D_2 - h_1 D_1) with h_i the bodies' distances
  from it, against the gravity-gradient torque 3 n^2 m_r L^2 sin theta cos theta:

      sin theta_eq = (D_2 / m_2 - D_1 / m_1) / (3 n^2 L),

  the difference of the two bodies' drag decelerations over the tidal acceleration 3 n^2 L
  (2: the lower body, 1: the upper). Neglected: the bodies' speed differences (L / R0 ~ 1e-4)
  and the libration's (n L theta / V ~ 1e-5).
- The textbook decay of a circular orbit under drag: da/dt = -rho (C_d A / m) sqrt(mu a).
"""
from __future__ import annotations

import math

import numpy as np
from scipy.integrate import solve_ivp

from ..model.declare import OMEGA_EARTH


def eccentric_pitch_rhs(nu: float, y: np.ndarray, e: float) -> list:
    """(theta', theta'') in the true anomaly of the classical equation (module docstring)."""
    th, dth = y
    return [dth, (2.0 * e * math.sin(nu) * (1.0 + dth) - 3.0 * math.sin(th) * math.cos(th))
            / (1.0 + e * math.cos(nu))]


def eccentric_pitch(nu: np.ndarray, e: float, theta0: float = 0.0, dtheta0: float = 0.0,
                    nu0: float = 0.0, rtol: float = 1e-12) -> np.ndarray:
    """Pitch (rad) at the true anomalies ``nu`` (rad, increasing from ``nu0``) of the dumbbell
    started at ``theta0`` (rad) with d theta / d nu = ``dtheta0``."""
    nu = np.asarray(nu, dtype=float)
    sol = solve_ivp(eccentric_pitch_rhs, (nu0, float(nu[-1])), [theta0, dtheta0], args=(e,), method="DOP853",
                    rtol=rtol, atol=1e-14, dense_output=True)
    return sol.sol(nu)[0]


def drag_tilt(params) -> float:
    """theta_eq (rad) of the dumbbell under drag on its end bodies, constant density (module
    docstring); ``params`` a ``TetherParams`` with ``atmosphere="constant"``."""
    d = params.drag
    V = params.mean_motion * params.orbit_radius
    q = 0.5 * params.air_density * d["drag_coefficient"] * V * V
    a_top = q * d["area_mother"] / params.m_mother
    a_bottom = q * d["area_sub"] / params.m_sub
    return math.asin((a_bottom - a_top) / (3.0 * params.mean_motion**2 * params.length))


def decay_rate(params, density: float, cda_over_m: float) -> float:
    """da/dt (m/s) of a circular orbit of radius ``params.orbit_radius`` in air of ``density``
    (kg/m^3) for a ballistic coefficient C_d A / m = ``cda_over_m`` (m^2/kg)."""
    return -density * cda_over_m * math.sqrt(params.mu * params.orbit_radius)


def corotating_rates(params, density: float, cda_over_m: float, points: int = 512) -> tuple[float, float]:
    """Orbit-averaged da/dt (m/s) and di/dt (rad/s) of a point mass on a circular orbit of radius
    ``params.orbit_radius`` and inclination ``params.inclination`` in air of ``density`` (kg/m^3)
    turning with the Earth (``declare.OMEGA_EARTH``), ballistic coefficient C_d A / m =
    ``cda_over_m`` (m^2/kg), to first order in the drag.

    Gauss's equations for a circular orbit: da/dt = 2 a_T / n, di/dt = cos u a_N / (n a), the drag
    a = -rho B |w| w / 2 of the velocity relative to the air w = (0, v - OMEGA r cos i,
    OMEGA r sin i cos u) in the radial, along-track and normal axes at the argument of latitude u,
    averaged over u (the trapezoidal rule of a smooth periodic function: exact to round-off with
    ``points`` nodes). Without the rotation the first is :func:`decay_rate`.
    """
    a = params.orbit_radius
    v = math.sqrt(params.mu / a)
    n = v / a
    inc = math.radians(params.inclination)
    u = 2.0 * math.pi * np.arange(points) / points
    wt = v - OMEGA_EARTH * a * math.cos(inc)
    wn = OMEGA_EARTH * a * math.sin(inc) * np.cos(u)
    speed = np.sqrt(wt * wt + wn * wn)
    k = -0.5 * density * cda_over_m * speed
    return float(np.mean(2.0 * k * wt / n)), float(np.mean(np.cos(u) * k * wn / (n * a)))


def osculating_inclination(pos: np.ndarray, vel: np.ndarray) -> np.ndarray:
    """Inclination (rad) of the osculating orbit of inertial positions and velocities (..., 3):
    the angle of r x v from the z axis."""
    h = np.cross(pos, vel)
    return np.arccos(h[..., 2] / np.linalg.norm(h, axis=-1))


def osculating_semi_major_axis(pos: np.ndarray, vel: np.ndarray, mu: float) -> np.ndarray:
    """a = 1 / (2 / r - v^2 / mu) of inertial positions and velocities (..., D), m."""
    r = np.linalg.norm(pos, axis=-1)
    v2 = np.sum(vel * vel, axis=-1)
    return 1.0 / (2.0 / r - v2 / mu)
