"""J2 on an ISS-like inclined orbit over a day: what the oblateness does to the tether's libration
(``docs/model.md`` 16.6).

One function for the notebook: the same tether run with and without J2 (400 km, 51.6 deg by
default), and a tidy table of the in-plane pitch and out-of-plane roll amplitudes of the chord
from the subsatellite to the mother, the largest cross-track offset, the reference orbit's nodal
regression and the energy check. Pure computation on ``simulate`` runs.
"""
from __future__ import annotations

import math

import numpy as np
import pandas as pd

from ..model.j2_orbit import secular_node_rate
from ..model.params import TetherParams
from ..model.simulate import simulate
from . import dumbbell3d as db

#: the ISS-like orbit: altitude (m), inclination (deg)
ISS = {"altitude": 400e3, "inclination": 51.6}
DAY = 86400.0  #: s


def nodal_regression(result) -> float:
    """The reference orbit's node's regression over the run, deg/day (a line fit of the ascending
    node's longitude from H = R x V of the J2 frame's origin; 0 without J2)."""
    if not result.params.j2:
        return 0.0
    from ..core import j2 as cj2
    fr = result.j2_frames()
    H = np.cross(fr[:, cj2.WS_R], fr[:, cj2.WS_V])
    node = np.unwrap(np.arctan2(H[:, 0], -H[:, 1]))
    return float(math.degrees(np.polyfit(result.t, node, 1)[0]) * DAY)


def secular_regression(params: TetherParams) -> float:
    """The node's textbook secular regression for the start's elements, deg/day
    (``j2_orbit.secular_node_rate``; the mean elements of the day differ by O(J2): 0.5 % at 400 km)."""
    rate = secular_node_rate(params.mu, params.semi_major_axis, params.eccentricity,
                             math.radians(params.inclination), params.r_earth)
    return math.degrees(rate) * DAY


def libration_row(result, label: str) -> dict:
    """One row of :func:`j2_libration`'s table from a 3D run."""
    P = result.positions
    N = result.params.n_particles
    pitch, roll = db.angles_from_positions(P[:, 0], P[:, N - 1])
    return {"case": label, "j2": bool(result.params.j2), "t_end_s": float(result.t[-1]),
            "pitch_amplitude_deg": float(np.degrees(np.max(np.abs(pitch)))),
            "roll_amplitude_deg": float(np.degrees(np.max(np.abs(roll)))),
            "max_abs_Z_m": float(np.max(np.abs(result.cross_track))),
            "nodal_regression_deg_per_day": nodal_regression(result),
            "energy_drift": float(result.energy_drift),
            "angular_momentum_drift": float(result.angular_momentum_drift),
            "crossings": int(result.n_crossings), "end": result.end,
            "wall_s": float(result.stats.get("wall_time", np.nan))}


def j2_libration(params: TetherParams | None = None, S0: float | None = None, t_end: float = DAY,
                 dt_out: float = 60.0, keep_runs: bool = False):
    """The tether on an ISS-like orbit with and without J2: a table of one row per case.

    Parameters
    ----------
    params : TetherParams or None
        The tether (default: MAST's, N = 21 rigid, on the ISS-like orbit, 400 km and 51.6 deg);
        ``j2`` is set to False and True in turn.
    S0 : float or None
        The crawler's start, m (None: no crawler; 600 m is the neutral point, where it stays).
    t_end, dt_out : float
        Length of the runs and spacing of the samples, s (default one day, every minute).

    Returns
    -------
    pandas.DataFrame
        Columns ``case``, ``j2``, ``t_end_s``, ``pitch_amplitude_deg`` (in plane, from the local
        vertical), ``roll_amplitude_deg`` (out of the plane), ``max_abs_Z_m`` (largest cross-track
        offset of any body), ``nodal_regression_deg_per_day`` (the reference orbit's; 0 without
        J2), ``energy_drift`` (of M n^2 L^2: the inertial energy with the J2 potential; the
        circular orbit's without), ``angular_momentum_drift``, ``crossings``, ``end``, ``wall_s``.
        Without J2 the straight start is an equilibrium: both amplitudes and Z stay 0.
    keep_runs : bool
        Also return the runs: (table, {"Kepler": result, "J2": result}).
    """
    if params is None:
        from .. import MAST
        params = MAST.with_(n_particles=21, **ISS)
    rows, runs = [], {}
    for j2 in (False, True):
        p = params.with_(j2=j2)
        initial = None
        if not j2:  # the same start in three columns: the planar run's numbers, its Z zero
            from ..model.initial import starting_string, straight_state
            Y = straight_state(p, S0)
            k = 0 if S0 is None else starting_string(p, S0, Y)[0]
            initial = (np.column_stack([Y, np.zeros(Y.shape[0])]), k)
        r = simulate(p, None if initial else S0, t_end=t_end, dt_out=dt_out, initial=initial)
        rows.append(libration_row(r, "J2" if j2 else "Kepler"))
        runs["J2" if j2 else "Kepler"] = r
    return (pd.DataFrame(rows), runs) if keep_runs else pd.DataFrame(rows)
