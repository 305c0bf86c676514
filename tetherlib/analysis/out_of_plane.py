"""Out of the orbit plane (notebook 17, issue 18): rolled starts, the dumbbell's libration
against its angle equations, and the crawler's transit with an out-of-plane libration.

Pure computation on runs of the rigid tether's 3D path (``docs/model.md`` 15): nothing here
integrates equations of its own but :mod:`.dumbbell3d`'s angle equations.

Angles as in :mod:`.dumbbell3d`: pitch theta in the orbit plane from the local vertical toward the
flight direction, roll phi out of the plane toward +Z (the orbit normal), both of the chord from
the subsatellite to the mother.
"""
from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from ..model.initial import turned_state
from ..model.params import TetherParams
from ..model.result import SimulationResult
from ..model.roundoff import perturbation
from ..model.simulate import simulate
from . import dumbbell3d as db


def rolled_start(params: TetherParams, S0: float | None, roll: float, pitch: float = 0.0,
                 roll_rate: float = 0.0, pitch_rate: float = 0.0) -> tuple[np.ndarray, int]:
    """A straight rigid tether turned by pitch and roll (rad, rates rad/s), as ``initial=``.

    ``model.initial.turned_state`` (on a joint, as the paper's S0 = 600 and 650 m are, the
    crawler starts on the string its along-tether acceleration points into). A rigid turn at
    rest in the rotating frame scales every along-tether acceleration of the straight tether by
    the same factor 4 cos^2(roll) - 1 (the linear field n^2 (3X, 0, -Z) along e), so that the
    tether stays in tension and the choice is the planar start's for |roll| < 60 deg; larger
    rolls are refused. Under ``TETHERLIB_ROUNDOFF`` (``model.roundoff``, the nbval check of
    printed digits) the crawler starts at S0 (1 + eps), as ``simulate(params, S0)`` starts it, so
    that a rolled run is perturbed as a planar one is and a 0-degree start stays the planar run.

    Parameters
    ----------
    params : TetherParams
        A rigid (or slack) tether, with or without a drive (a speed drive without a ramp starts
        the crawler sliding at its speed, ``turned_state``).
    S0 : float or None
        Crawler's arc length from the mother, m; None: no crawler.
    roll, pitch : float
        rad.
    roll_rate, pitch_rate : float
        rad/s, in the rotating frame.

    Returns
    -------
    Y0 : ndarray (2(N+1), 3)
        m and m/s.
    k0 : int
        The crawler's string (0 without crawler).
    """
    if not abs(roll) < math.pi / 3.0:
        raise ValueError(f"roll={roll!r} rad: a rolled start needs |roll| < 60 deg (the along-tether pull "
                         f"4 cos^2(roll) - 1 n^2 h keeps its sign)")
    eps = perturbation()
    if S0 is not None and eps and 0.0 < float(S0) < params.length:
        S0 = float(S0) * (1.0 + eps)
    return turned_state(params, S0, pitch, roll, pitch_rate, roll_rate)


class DumbbellCheck(NamedTuple):
    """A compiled rigid-dumbbell run beside the angle equations (:func:`dumbbell_check`).

    Attributes
    ----------
    result : SimulationResult
        The Cartesian run (N = 2, no crawler).
    pitch, roll : ndarray (n_t,)
        Its chord's angles, rad.
    angles : dumbbell3d.AngleSolution
        The angle equations integrated independently at ``result.t``.
    pitch_error, roll_error : float
        max |simulated - equations|, rad.
    """

    result: SimulationResult
    pitch: np.ndarray
    roll: np.ndarray
    angles: db.AngleSolution
    pitch_error: float
    roll_error: float


def dumbbell_params(params: TetherParams) -> TetherParams:
    """The rigid dumbbell of ``params``' end bodies: N = 2, no line, linear gravity."""
    return params.with_(n_particles=2, line_density=0.0, gravity="linear")


def dumbbell_check(params: TetherParams, pitch: float, roll: float, pitch_rate: float = 0.0,
                   roll_rate: float = 0.0, orbits: float = 3.0, samples_per_orbit: int = 200,
                   rtol: float = 1e-12) -> DumbbellCheck:
    """Run the rigid dumbbell of ``params`` (:func:`dumbbell_params`) from a turned start and
    integrate ``dumbbell3d.integrate_angles`` from the same angles.

    Parameters
    ----------
    params : TetherParams
        Its end bodies, length and orbit are used.
    pitch, roll : float
        Initial angles, rad.
    pitch_rate, roll_rate : float
        Initial rates in the rotating frame, rad/s.
    orbits : float
        Length of the run, orbital periods.
    samples_per_orbit : int
        Output samples per orbital period.
    rtol : float
        Relative tolerance of both integrations (the run's atol is 1e-10 m).

    Returns
    -------
    DumbbellCheck
    """
    p = dumbbell_params(params)
    n = p.mean_motion
    period = 2.0 * math.pi / n
    Y0 = db.dumbbell_start(p.m_mother, p.m_sub, p.length, pitch, roll, pitch_rate, roll_rate)
    r = simulate(p, None, t_end=orbits * period, dt_out=period / samples_per_orbit, initial=(Y0, 0),
                 rtol=rtol, atol=1e-10)
    th, ph = db.angles_from_positions(r.Y[:, 0], r.Y[:, 1])
    ang = db.integrate_angles(pitch, roll, pitch_rate, roll_rate, n, float(r.t[-1]), t_eval=r.t, rtol=rtol)
    return DumbbellCheck(r, th, ph, ang, float(np.max(np.abs(th - ang.pitch))), float(np.max(np.abs(ph - ang.roll))))


def upward_crossings(t: np.ndarray, x: np.ndarray) -> np.ndarray:
    """Times (s) at which ``x`` crosses zero upward, by a cubic through the four samples around
    each sign change (exact for a cubic; error O(dt^4) for a smooth signal)."""
    t, x = np.asarray(t, dtype=float), np.asarray(x, dtype=float)
    idx = np.nonzero((x[:-1] < 0.0) & (x[1:] >= 0.0))[0]
    out = []
    for i in idx:
        lo = min(max(i - 1, 0), x.size - 4)
        tt, xx = t[lo:lo + 4], x[lo:lo + 4]
        c = np.polyfit(tt - t[i], xx, 3)
        roots = np.roots(c)
        roots = roots[np.isreal(roots)].real + t[i]
        roots = roots[(roots >= t[i] - 1e-9 * (t[i + 1] - t[i])) & (roots <= t[i + 1])]
        out.append(float(roots[0]) if roots.size else float(t[i] - x[i] * (t[i + 1] - t[i]) / (x[i + 1] - x[i])))
    return np.asarray(out)


def frequency(t: np.ndarray, x: np.ndarray) -> float:
    """Angular frequency (rad/s) of an oscillation from its first and last upward zero crossings."""
    z = upward_crossings(t, x)
    if z.size < 2:
        raise ValueError("frequency needs at least two upward zero crossings")
    return float(2.0 * math.pi * (z.size - 1) / (z[-1] - z[0]))


def transit_row(result: SimulationResult, roll: float, within: float = 100.0) -> dict:
    """What a transit run shows about the crawler and the strings (one row of notebook 17's table).

    Returns
    -------
    dict
        ``roll`` (rad); ``first_crossing`` (s, or None), ``crossings`` (joints crossed before
        ``t_within``, or over the whole run if it never gets there); ``t_within``
        (first time within ``within`` m of the end body it heads for, s, or None); ``heading``;
        ``first_compression`` (first time a string tension turns negative, s, located on the dense
        output, or None) and its string; ``min_tension`` (N, over the samples up to
        ``t_within`` or the whole run); ``max_cross_track`` (largest |Z| of any body, m);
        ``energy_drift`` (of M n^2 L^2).
    """
    t_w = result.time_within(within)
    sl = result.slack()
    upto = result.t <= (t_w if t_w is not None else result.t_final)
    cr = result.crossings["t"]
    return {"roll": float(roll), "first_crossing": float(cr[0]) if cr.size else None, "crossings": int(np.sum(cr < (t_w if t_w is not None else np.inf))),
            "t_within": t_w, "heading": result.heading, "first_compression": sl["first_time"],
            "compression_string": sl["first_string"],
            "min_tension": float(result.tension[upto].min()) if result.tension.size else float("nan"),
            "max_cross_track": float(np.max(np.abs(result.cross_track))),
            "energy_drift": result.energy_drift}


def first_release(result: SimulationResult) -> tuple[float | None, int | None]:
    """The first string to go slack: the time (s, located on the dense output) and the string
    (1..N-1), from the run's events (on the slack tether its first release; on the rigid one its
    first negative tension, where it would); (None, None) if none did."""
    ev = result.events
    hit = ev["kind"] == "first_slack"
    if not np.any(hit) or not np.isfinite(ev["t"][hit][0]):
        return None, None
    return float(ev["t"][hit][0]), int(ev["index"][hit][0])


def arc_difference(a: SimulationResult, b: SimulationResult) -> tuple[np.ndarray, np.ndarray]:
    """The crawler's arc length of ``a`` minus that of ``b`` (m) at ``b``'s output times up to the end
    of the shorter run (s); ``a``'s arc length linearly interpolated between its samples."""
    t_max = min(a.t_final, b.t_final)
    t = b.t[b.t <= t_max]
    return t, np.interp(t, a.t, a.s) - b.s[: t.size]
