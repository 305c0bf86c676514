"""A climber's transit on a tether librating out of the plane: what the drive can and cannot remove.

The crawler, driven at a prescribed speed along the tether (``drive="speed"``), changes the
tether's moment of inertia and so its pitch (the in-plane libration, ``climber`` module): it
has authority over the pitch through the Coriolis force of its motion along a tether turning at
n + pitch rate. Out of the plane it has almost none (Williams & Ockels 2010): the roll
libration at 2n is driven by the tidal and centrifugal torques about an axis in the orbit plane,
and a mass sliding along the tether changes the inertia about that axis but exerts no torque
about it, so that to first order the roll's action is kept and only its amplitude drifts with
the inertia (``docs/model.md`` 15.7, 15.9).

:func:`transit` runs one transit from a rolled start (``out_of_plane.rolled_start``: at rest in
the rotating frame at roll phi_0, the roll's turning point), docks the crawler at the end body
(``climber.docked``) and lets the tether run free for about one orbit, and returns the
amplitudes before and after.
"""
from __future__ import annotations

import math

import numpy as np

from ..model.params import TetherParams
from ..model.result import SimulationResult
from ..model.simulate import simulate
from . import climber as cl
from .dumbbell3d import angles_from_positions
from .out_of_plane import rolled_start
from ..model.initial import turned_state

#: seconds of the (1 - cos) ramps at both ends of the transit: the crawler leaves and docks at rest
RAMP = 300.0


def chord_angles(result: SimulationResult) -> tuple[np.ndarray, np.ndarray]:
    """Pitch and roll (rad) per sample of the chord from the subsatellite to the mother."""
    N = result.params.n_particles
    return angles_from_positions(result.Y[:, 0], result.Y[:, N - 1])


def transit(params: TetherParams, S0: float, roll_deg: float, speed: float = 0.3, upward: bool = False,
            free_orbits: float = 1.05, dt_out: float = 10.0) -> dict:
    """One climber transit from S0 to an end body on a rolled tether, and the libration it leaves.

    Parameters
    ----------
    params : TetherParams
        The rigid tether (its ``n_particles``: 21 or 51 keep a call under ~20 s); drive fields
        are replaced.
    S0 : float
        The crawler's start, m from the mother.
    roll_deg : float
        The roll libration's amplitude at the start, deg: the tether at rest in the rotating frame
        at that roll (its turning point), pitch 0.
    speed : float
        Cruise speed, m/s (> 0), with ramps of ``RAMP`` s at both ends.
    upward : bool
        Toward the mother (True) or the subsatellite (False).
    free_orbits : float
        How long the docked tether runs free, orbits (1.05: two roll periods, about 1.8 pitch
        periods).
    dt_out : float
        Output interval, s.

    Returns
    -------
    dict
        ``roll_before``, ``pitch_before`` (deg: the start's amplitudes, the roll its turning
        point, the pitch 0); ``roll_after``, ``pitch_after`` (deg: largest |roll|, |pitch| of
        the chord in the free run after docking); ``roll_no_transit``, ``pitch_no_transit`` (deg:
        the same measurement on the rolled start with the crawler docked at that end body from
        the outset: what the roll does without a transit, the pitch it drives by itself);
        ``roll_transit_max``, ``pitch_transit_max`` (deg, during the transit); ``t_transit`` (s,
        the arrival at the end body; the stop there may end the run up to ~1 s early, 12.5);
        ``max_abs_z`` (m, any body, transit and free run); ``first_compression`` (s, the first
        negative tension, located on the dense output, or None) and ``compression_string``;
        ``min_tension`` (N, transit and free run); ``end``; ``energy_drift`` (of the transit, of
        M n^2 L^2); ``runs`` (the transit and the free run after docking).
    """
    if not speed > 0.0:
        raise ValueError(f"speed={speed!r} m/s: give the climber's speed, > 0")
    end = 0.0 if upward else params.length
    p = params.with_(drive_speed=-speed if upward else speed, drive_ramp=RAMP, stop_at=end, **_NO_DRIVE_BUT_SPEED)
    t_transit = cl.transit_time(p, S0)
    Y0, k0 = rolled_start(p, S0, math.radians(roll_deg))
    run = simulate(p, None, initial=(Y0, k0), t_end=t_transit + 10.0, dt_out=dt_out)
    theta, phi = chord_angles(run)
    sl = run.slack()
    out = {"roll_before": float(roll_deg), "pitch_before": 0.0, "t_transit": float("nan"), "end": run.end,
           "pitch_transit_max": _max_deg(theta), "roll_transit_max": _max_deg(phi),
           "first_compression": sl["first_time"], "compression_string": sl["first_string"],
           "energy_drift": run.energy_drift, "runs": [run]}
    z, tmin = [_max_z(run)], [float(run.tension.min())]
    # the reference: the same rolled start with the crawler already docked at that end body, free
    # for as long (the pitch a roll drives by itself, 15.7, and the roll left without a transit)
    field = "m_mother" if upward else "m_sub"
    q = params.with_(**{field: getattr(params, field) + params.m_crawler}, **_NO_DRIVE)
    ref = _free(q, *turned_state(q, None, 0.0, math.radians(roll_deg)), free_orbits, dt_out)
    out["pitch_no_transit"], out["roll_no_transit"] = (_max_deg(a) for a in chord_angles(ref))
    out["roll_after"] = out["pitch_after"] = float("nan")
    if run.end in ("mother", "subsatellite"):
        out["t_transit"] = float(run.t_final)
        q, Y = cl.docked(run)
        free = _free(q, Y, 0, free_orbits, dt_out)
        out["pitch_after"], out["roll_after"] = (_max_deg(a) for a in chord_angles(free))
        z.append(_max_z(free))
        tmin.append(float(free.tension.min()))
        out["runs"].append(free)
    out["max_abs_z"] = max(z)
    out["min_tension"] = min(tmin)
    return out


#: a free crawler's drive fields, and those of a speed drive other than its speed, ramp and stop
_NO_DRIVE = {"drive": None, "drive_speed": None, "drive_ramp": 0.0, "stop_at": None, "drive_force": None,
             "friction": 0.0, "friction_viscous": 0.0}
_NO_DRIVE_BUT_SPEED = {"drive": None, "drive_force": None, "friction": 0.0, "friction_viscous": 0.0}


def _free(q: TetherParams, Y: np.ndarray, k: int, orbits: float, dt_out: float) -> SimulationResult:
    return simulate(q, None, initial=(Y, k), t_end=orbits * 2.0 * math.pi / q.mean_motion, dt_out=dt_out)


def _max_deg(a: np.ndarray) -> float:
    return math.degrees(float(np.max(np.abs(a))))


def _max_z(r: SimulationResult) -> float:
    return float(np.max(np.abs(r.Y[:, :r.params.n_particles, 2])))


def table(params: TetherParams, S0: float, rolls_deg=(5.0, 20.0), speed: float = 0.3, upward: bool = False) -> list[dict]:
    """:func:`transit` for each start roll (deg), without the runs: rows for a notebook's table."""
    rows = []
    for roll in rolls_deg:
        row = transit(params, S0, roll, speed, upward)
        row.pop("runs")
        rows.append(row)
    return rows
