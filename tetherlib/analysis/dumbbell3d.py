"""The rigid dumbbell in three dimensions: pitch and roll libration, and straight 3D starts.

An independent reduced model of issue 18's first check: two point masses joined by a massless
rigid rod of length L (the tether with N = 2 and no line density, no crawler), in the linearised
gravity gradient of a circular orbit (Hill frame, ``docs/model.md`` section 15), described by
two angles instead of Cartesian coordinates, so that the dense 3D formulation
(``tetherlib.reference.dense``) can be checked against it.

Angle convention. Hill frame: X radially outward, Y the flight direction, Z = X x Y the orbit
normal, rotating at the orbital rate n about Z. The rod's unit vector from the lower body
(subsatellite) to the upper one (mother) is

    e(theta, phi) = (cos phi cos theta, cos phi sin theta, sin phi),

with theta the **pitch**, the in-plane angle from the local vertical toward the flight direction
(the planar code's libration angle, ``closed_forms.libration_run``), and phi the **roll**, the
out-of-plane angle, positive toward +Z. theta = phi = 0 is the tether hanging along the local
vertical, mother on top. The angles are measured in the rotating frame, so theta' = phi' = 0 is
the tether turning rigidly with the orbit.

Equations (derivation in ``docs/model.md`` section 15.7). With the reduced mass m_r and
T = m_r L^2 [(theta' + n)^2 cos^2 phi + phi'^2] / 2 (inertial rotation rate of the rod) and the
tidal potential V = -m_r n^2 L^2 (3 cos^2 phi cos^2 theta - 1) / 2, Lagrange's equations are

    theta'' = 2 (theta' + n) phi' tan phi - (3/2) n^2 sin 2 theta,
    phi''   = -sin phi cos phi [(theta' + n)^2 + 3 n^2 cos^2 theta],

independent of the masses and of L: small pitch at sqrt(3) n, small roll at exactly 2 n, and
coupled at finite amplitude. Their Jacobi integral (the energy in the rotating frame, per
m_r L^2) is

    h = [theta'^2 cos^2 phi + phi'^2] / 2 - n^2 cos^2 phi / 2 - n^2 (3 cos^2 phi cos^2 theta - 1) / 2.

Assumptions: linear gravity gradient (errors O(L / R0) ~ 1e-4 against exact gravity), circular
reference orbit, rigid massless rod, point masses; the centre of mass sits at the origin of the
Hill frame at rest (in the linear field it decouples exactly from the rod's rotation). The
equations are singular at |phi| = pi/2 (rod along the orbit normal).
"""
from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np


class AngleSolution(NamedTuple):
    """Pitch and roll of the rigid dumbbell from ``integrate_angles``.

    Attributes
    ----------
    t : ndarray (n_t,)
        Times, s.
    pitch, roll : ndarray (n_t,)
        theta and phi, rad.
    pitch_rate, roll_rate : ndarray (n_t,)
        theta' and phi', rad/s.
    sol : callable
        scipy's dense output: ``sol(t)`` gives (pitch, roll, pitch_rate, roll_rate) at any t.
    """

    t: np.ndarray
    pitch: np.ndarray
    roll: np.ndarray
    pitch_rate: np.ndarray
    roll_rate: np.ndarray
    sol: object


def angle_rhs(t: float, y: np.ndarray, n: float) -> np.ndarray:
    """Right-hand side of the pitch/roll equations, y = (theta, phi, theta', phi') (rad, rad/s).

    Parameters
    ----------
    t : float
        Time, s (unused: the equations are autonomous).
    y : ndarray (4,)
        Pitch, roll (rad), their rates (rad/s).
    n : float
        Orbital rate of the circular reference orbit, rad/s.
    """
    th, ph, thd, phd = y
    w = thd + n  # the rod's inertial rotation rate about the orbit normal, projected
    thdd = 2.0 * w * phd * math.tan(ph) - 1.5 * n * n * math.sin(2.0 * th)
    phdd = -math.sin(ph) * math.cos(ph) * (w * w + 3.0 * n * n * math.cos(th) ** 2)
    return np.array([thd, phd, thdd, phdd])


def jacobi_angles(pitch, roll, pitch_rate, roll_rate, n: float) -> np.ndarray:
    """Jacobi integral h of the angle equations per m_r L^2, 1/s^2 (conserved; module docstring)."""
    th, ph = np.asarray(pitch), np.asarray(roll)
    thd, phd = np.asarray(pitch_rate), np.asarray(roll_rate)
    c2 = np.cos(ph) ** 2
    return (0.5 * (thd * thd * c2 + phd * phd) - 0.5 * n * n * c2
            - 0.5 * n * n * (3.0 * c2 * np.cos(th) ** 2 - 1.0))


def integrate_angles(pitch: float, roll: float, pitch_rate: float, roll_rate: float, n: float,
                     t_end: float, t_eval: np.ndarray | None = None, rtol: float = 1e-12,
                     atol: float = 1e-15) -> AngleSolution:
    """Integrate the rigid-dumbbell pitch/roll equations with scipy's DOP853.

    Parameters
    ----------
    pitch, roll : float
        Initial theta and phi, rad (|roll| < pi/2).
    pitch_rate, roll_rate : float
        Initial theta' and phi' in the rotating frame, rad/s.
    n : float
        Orbital rate, rad/s.
    t_end : float
        End time, s (> 0).
    t_eval : ndarray, optional
        Output times, s (default: scipy's steps).
    rtol, atol : float
        Tolerances of ``solve_ivp``; atol in rad and rad/s (the rates are ~n ~ 1e-3 rad/s, so
        the default 1e-15 is a relative 1e-12 on them too).

    Returns
    -------
    AngleSolution
    """
    from scipy.integrate import solve_ivp

    if not (t_end > 0 and math.isfinite(t_end)):
        raise ValueError(f"t_end={t_end!r} must be a finite time > 0 s")
    if not abs(roll) < 0.5 * math.pi:
        raise ValueError(f"roll={roll!r} rad: the angle equations need |roll| < pi/2")
    sol = solve_ivp(angle_rhs, (0.0, float(t_end)), [pitch, roll, pitch_rate, roll_rate],
                    method="DOP853", args=(float(n),), t_eval=t_eval, rtol=rtol, atol=atol,
                    dense_output=True)
    if sol.status != 0:
        raise RuntimeError(f"solve_ivp failed on the angle equations: {sol.message}")
    return AngleSolution(sol.t, sol.y[0], sol.y[1], sol.y[2], sol.y[3], sol.sol)


def tether_direction(pitch: float, roll: float) -> np.ndarray:
    """Unit vector (3,) from the lower body to the upper one, e(theta, phi) (module docstring)."""
    cp = math.cos(roll)
    return np.array([cp * math.cos(pitch), cp * math.sin(pitch), math.sin(roll)])


def direction_rate(pitch: float, roll: float, pitch_rate: float, roll_rate: float) -> np.ndarray:
    """Time derivative (3,) of ``tether_direction`` in the rotating frame, 1/s.

    e' = theta' cos phi e_theta + phi' e_phi, e_theta = (-sin theta, cos theta, 0),
    e_phi = (-sin phi cos theta, -sin phi sin theta, cos phi)."""
    st, ct, sp, cp = math.sin(pitch), math.cos(pitch), math.sin(roll), math.cos(roll)
    return (pitch_rate * cp * np.array([-st, ct, 0.0])
            + roll_rate * np.array([-sp * ct, -sp * st, cp]))


def angles_from_positions(upper: np.ndarray, lower: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Pitch and roll (rad) of the chord from ``lower`` to ``upper`` (arrays (..., 3), m).

    theta = atan2(e_Y, e_X), phi = atan2(e_Z, hypot(e_X, e_Y)): the inverse of
    ``tether_direction`` for |theta| < pi, |phi| < pi/2."""
    d = np.asarray(upper, dtype=float) - np.asarray(lower, dtype=float)
    return (np.arctan2(d[..., 1], d[..., 0]),
            np.arctan2(d[..., 2], np.hypot(d[..., 0], d[..., 1])))


def straight_start(s: np.ndarray, m: np.ndarray, pitch: float, roll: float, pitch_rate: float = 0.0,
                   roll_rate: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """Positions and velocities (len(s), 3) of bodies on a straight tether turned by pitch and roll.

    Body i sits at arc length ``s[i]`` from the upper end (the mother, s = 0) of a straight line
    through the centre of mass of all the bodies, which is at the origin of the Hill frame and at
    rest there; the line has direction ``-tether_direction(pitch, roll)`` from the mother down,
    and turns rigidly at (pitch_rate, roll_rate) relative to the rotating frame. Every string
    length and the crawler's place on its string are therefore exact, and the velocities satisfy
    every velocity constraint (a rigid rotation).

    Parameters
    ----------
    s : array (n_b,)
        Arc lengths from the mother, m (tether particles j L_c, then the crawler at S0).
    m : array (n_b,)
        Masses, kg (0 for an inert slot, e.g. the crawler of a run without crawler).
    pitch, roll : float
        theta, phi, rad (module docstring).
    pitch_rate, roll_rate : float
        theta', phi', rad/s.

    Returns
    -------
    pos, vel : ndarray (n_b, 3)
        Hill-frame offsets (X, Y, Z), m, and their rates in the rotating frame, m/s: the rows of
        a dense-formulation state (``np.vstack([pos, vel])``).
    """
    s, m = np.asarray(s, dtype=float), np.asarray(m, dtype=float)
    h = np.sum(m * s) / np.sum(m) - s  # height above the centre of mass along the tether
    e = tether_direction(pitch, roll)
    de = direction_rate(pitch, roll, pitch_rate, roll_rate)
    return h[:, None] * e[None, :], h[:, None] * de[None, :]


def dumbbell_start(m_top: float, m_bottom: float, length: float, pitch: float, roll: float,
                   pitch_rate: float = 0.0, roll_rate: float = 0.0) -> np.ndarray:
    """State (6, 3) of the rigid dumbbell in the dense formulation's layout, N = 2, no crawler.

    Rows: mother, subsatellite, the (inert) crawler slot at the midpoint, then their velocities;
    ``straight_start`` with s = (0, L, L/2) and the slot massless.

    Parameters
    ----------
    m_top, m_bottom : float
        Masses of the upper (mother) and lower (subsatellite) body, kg.
    length : float
        Rod length, m.
    pitch, roll : float
        rad.
    pitch_rate, roll_rate : float
        rad/s.
    """
    pos, vel = straight_start([0.0, length, 0.5 * length], [m_top, m_bottom, 0.0],
                              pitch, roll, pitch_rate, roll_rate)
    return np.vstack([pos, vel])
