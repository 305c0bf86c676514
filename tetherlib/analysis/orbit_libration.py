"""Libration forced by an eccentric orbit (notebook 16, ``docs/model.md`` 16).

**Libration forced by eccentricity.** The rigid dumbbell's pitch obeys the classical equation
(``orbit_closed_forms.eccentric_pitch``); linearised at small e, theta'' + 3 theta = 2 e sin nu
(' = d/d nu), whose forced solution is theta = e sin nu: an amplitude e (the quasi-static
estimate 2e/3, which drops theta'', is off by the factor 3/2: the forcing at the orbital
frequency is not slow against the free libration at sqrt(3)). Started at rest along the local
vertical at perigee the free libration (e / sqrt(3)) sin(sqrt(3) nu) rides on it, so the largest
|theta| approaches e (1 + 1/sqrt(3)) = 1.58 e. :func:`libration_components` fits both.
"""
from __future__ import annotations

import math

from typing import NamedTuple

import numpy as np

from ..model.initial import turned_state
from ..model.params import MAST, TetherParams
from ..model.result import SimulationResult
from ..model.simulate import simulate
from . import climber as cl
from . import orbit_closed_forms as ocf

SQRT3 = math.sqrt(3.0)


def dumbbell(e: float, base: TetherParams = MAST) -> TetherParams:
    """The rigid dumbbell of ``base``'s end bodies and length (N = 2, no line, linear gravity)
    on a reference orbit of eccentricity ``e`` (perigee at ``base.altitude``)."""
    return base.with_(n_particles=2, line_density=0.0, gravity="linear", eccentricity=float(e))


class Libration(NamedTuple):
    """The dumbbell's pitch on an eccentric orbit, simulated and from the classical equation.

    Attributes
    ----------
    e : float
        Eccentricity.
    result : SimulationResult
        The run.
    nu : ndarray
        True anomaly at the samples, rad (from 0 at perigee).
    simulated, classical : ndarray
        Pitch (rad) of the run (unwrapped) and of ``orbit_closed_forms.eccentric_pitch``.
    max_difference : float
        max |simulated - classical|, rad.
    max_pitch : float
        max |classical|, rad.
    """

    e: float
    result: SimulationResult
    nu: np.ndarray
    simulated: np.ndarray
    classical: np.ndarray
    max_difference: float
    max_pitch: float


def eccentric_libration(e: float, orbits: float = 3.0, samples_per_orbit: int = 200,
                        base: TetherParams = MAST) -> Libration:
    """Run the dumbbell of :func:`dumbbell` from rest along the local vertical at perigee for
    ``orbits`` orbital periods (output every 1 / ``samples_per_orbit`` period) and compare its
    pitch with the classical libration equation."""
    p = dumbbell(e, base)
    T = 2.0 * math.pi / p.mean_motion
    Y0, _ = turned_state(p, None, 0.0, 0.0)
    r = simulate(p, None, initial=(Y0[:, :2].copy(), 0), t_end=orbits * T, dt_out=T / samples_per_orbit)
    nu = r.reference_orbit()[:, 4]
    classical = ocf.eccentric_pitch(nu, float(e))
    simulated = np.unwrap(cl.pitch(r)[0])
    return Libration(float(e), r, nu, simulated, classical, float(np.max(np.abs(simulated - classical))),
                     float(np.max(np.abs(classical))))


def libration_components(nu: np.ndarray, theta: np.ndarray) -> dict:
    """Least-squares amplitudes (rad) of the pitch at the orbital frequency (``forced``, in
    sin nu and cos nu), at the free libration's sqrt(3) (``free``) and at 2 nu (``second``), and
    the largest residual of that fit (``residual``).

    Parameters
    ----------
    nu : ndarray
        True anomaly, rad.
    theta : ndarray
        Pitch, rad.
    """
    nu = np.asarray(nu, dtype=float)
    cols = [np.sin(nu), np.cos(nu), np.sin(SQRT3 * nu), np.cos(SQRT3 * nu), np.sin(2 * nu), np.cos(2 * nu),
            np.ones_like(nu)]
    A = np.column_stack(cols)
    c, *_ = np.linalg.lstsq(A, theta, rcond=None)
    return {"forced": float(math.hypot(c[0], c[1])), "forced_sin": float(c[0]),
            "free": float(math.hypot(c[2], c[3])), "second": float(math.hypot(c[4], c[5])),
            "residual": float(np.max(np.abs(A @ c - theta)))}
