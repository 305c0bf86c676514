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
from .drag_tilt import density_at
from .orbit_decay import com_state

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


def own_orbit_angles(result, state=None) -> tuple[np.ndarray, np.ndarray]:
    """Pitch and roll (rad) of the chord from the subsatellite to the mother in the centre of
    mass's own orbital frame (X along its radius, Z along its r x v), from the inertial states
    (``state``: ``orbit_decay.com_state(result)`` if already made).

    Under drag the system leaves the drag-free reference orbit that carries the frame (hundreds
    of kilometres along the track in a day): angles from the frame's axes would then be those of
    its curvature, not the tether's libration."""
    pos, cr, cv = com_state(result) if state is None else state
    ex = cr / np.linalg.norm(cr, axis=-1, keepdims=True)
    h = np.cross(cr, cv)
    ez = h / np.linalg.norm(h, axis=-1, keepdims=True)
    ey = np.cross(ez, ex)
    N = result.params.n_particles
    d = pos[:, 0] - pos[:, N - 1]
    local = np.stack([np.sum(d * e, axis=-1) for e in (ex, ey, ez)], axis=-1)
    return db.angles_from_positions(local, np.zeros_like(local))


def wind_libration(params: TetherParams | None = None, orbits: int = 15, samples_per_orbit: int = 256,
                   keep_runs: bool = False):
    """Drag on an inclined orbit with the air at rest and turning with the Earth, without and with
    J2: a table of one row per case (``docs/model.md`` 16.7).

    Parameters
    ----------
    params : TetherParams or None
        The tether with its air (default: MAST's, N = 21 rigid, no crawler, on the ISS-like orbit,
        exact gravity, MSIS air at its default solar activity); ``j2`` and ``corotation`` are set
        in turn. Started straight along the local vertical (in three columns).
    orbits : int
        Length of the runs in whole periods of the reference orbit (15: 0.96 day at 400 km), so
        that the elements' periodic parts cancel between the first and the last sample.
    samples_per_orbit : int
        Output samples per period. The amplitudes are maxima over the samples: at 256 they are
        within 3e-4 of 1024's (at 64 the J2 rows' pitch moved by 0.005 deg), the decay and the
        inclination's change (first and last sample) do not depend on it.
    keep_runs : bool
        Also return the runs: (table, {case: result}).

    Returns
    -------
    pandas.DataFrame
        Columns ``case``, ``j2``, ``corotation``, ``t_end_s``, ``pitch_amplitude_deg`` and
        ``roll_amplitude_deg`` (the chord's, in the centre of mass's own orbital frame:
        :func:`own_orbit_angles`), ``decay_m`` and ``inclination_change_deg`` (first to last
        sample, of the centre of mass's osculating orbit; with J2 they carry its short-period terms,
        ~6 km and ~0.02 deg at 51.6 deg, and are no secular rates), ``gauss_inclination_change_deg``
        (Kepler rows: ``decay_m`` times the ratio di/da of Gauss's equations,
        ``orbit_closed_forms.corotating_rates``, which depends on neither the density nor the
        ballistic coefficient; NaN with J2), ``mean_density`` (kg/m^3, the air's at the centre of
        mass, averaged over the samples: the decays of two rows compare at equal density),
        ``drag_work_J``, ``energy_drift`` (of M n^2 L^2, the
        drag's work booked), ``steps``, ``wall_s``.
    """
    from . import orbit_closed_forms as ocf
    from ..model.initial import straight_state
    if params is None:
        from .. import MAST
        params = MAST.with_(n_particles=21, gravity="exact", atmosphere="msis", **ISS)
    T = 2.0 * math.pi / params.mean_motion
    rows, runs = [], {}
    for j2 in (False, True):
        for rot in (False, True):
            p = params.with_(j2=j2, corotation=rot)
            label = ("J2, " if j2 else "Kepler, ") + ("air turning" if rot else "air at rest")
            Y = straight_state(p, None)
            initial = (Y, 0) if Y.shape[1] == 3 else (np.column_stack([Y, np.zeros(Y.shape[0])]), 0)
            r = simulate(p, None, initial=initial, t_end=orbits * T, dt_out=T / samples_per_orbit)
            state = com_state(r)
            pitch, roll = own_orbit_angles(r, state)
            _, cr, cv = state
            a, inc = ocf.osculating_semi_major_axis(cr, cv, p.mu), ocf.osculating_inclination(cr, cv)
            density = float(np.mean(density_at(p, np.linalg.norm(cr, axis=-1) - p.r_earth)))
            decay = float(a[-1] - a[0])
            gauss = np.nan  # (no Gauss column with J2)
            if not j2 and not rot:  # the air at rest turns no plane
                gauss = 0.0
            elif not j2:
                da, di = ocf.corotating_rates(p, 1.0, 1.0)
                gauss = math.degrees(decay * di / da)
            rows.append({"case": label, "j2": j2, "corotation": rot, "t_end_s": float(r.t[-1]),
                         "pitch_amplitude_deg": float(np.degrees(np.max(np.abs(pitch)))),
                         "roll_amplitude_deg": float(np.degrees(np.max(np.abs(roll)))),
                         "decay_m": decay, "inclination_change_deg": float(np.degrees(inc[-1] - inc[0])),
                         "gauss_inclination_change_deg": gauss, "mean_density": density,
                         "drag_work_J": float(r.drag_work[-1]), "energy_drift": float(r.energy_drift),
                         "steps": int(r.stats.get("steps", 0)), "wall_s": float(r.stats.get("wall_time", np.nan))})
            runs[label] = r
    table = pd.DataFrame(rows)
    return (table, runs) if keep_runs else table
