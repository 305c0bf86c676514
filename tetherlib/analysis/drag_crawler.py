"""The crawler with and without drag (notebook 16, ``docs/model.md`` 16).

**The crawler** (:func:`crawler_table`, :func:`neutral_point`): the paper's runs with and
without drag, and the neutral point (the start that separates crawlers heading for the mother
from those heading for the subsatellite) found by bisection on short runs.
"""
from __future__ import annotations

import math

import numpy as np

from ..model.initial import turned_state
from ..model.params import TetherParams
from ..model.result import SimulationResult
from ..model.simulate import simulate
from .drag_tilt import local_frame, mean_over
from .stable import late_from


#: columns of ``crawler_table``
CRAWLER_DTYPE = [("S0", "f8"), ("drag", "?"), ("heading", "U12"), ("end", "U12"), ("t_within", "f8"),
                 ("t_final", "f8"), ("drag_work", "f8"), ("drag_work_within", "f8"), ("late_from", "f8"),
                 ("energy_drift", "f8")]


def drag_work_at(result: SimulationResult, t: float) -> float:
    """The drag's work since t = 0 at time t (s), J, interpolated on the output samples (it is
    smooth: an integral)."""
    return float(np.interp(t, result.t, result.drag_work))


def crawler_table(cases, t_end: float, dt_out: float = 10.0, within: float = 100.0) -> tuple[np.ndarray, dict]:
    """Run the crawler cases and tabulate them.

    Parameters
    ----------
    cases : iterable of (S0 (m), TetherParams)
        Each case; ``drag`` in the table is ``params.atmosphere != "none"``.
    t_end, dt_out : float
        Of every run, s.
    within : float
        The first approach's distance from the end body headed for, m.

    Returns
    -------
    (table of ``CRAWLER_DTYPE``, {(S0, drag): SimulationResult})
        ``t_within``: the first time within ``within`` m (NaN if never); ``drag_work`` (J, at the
        run's end) and ``drag_work_within`` (J, at the first approach); ``late_from``: the first
        negative tension (s, NaN if none), after which the run is chaotic.
    """
    rows, runs = [], {}
    for S0, p in cases:
        r = simulate(p, float(S0), t_end=t_end, dt_out=dt_out)
        drag = p.atmosphere != "none"
        tw = r.time_within(within)
        late = late_from(r)
        tw = math.nan if tw is None else tw
        rows.append((float(S0), drag, r.heading, r.end, tw, r.t_final,
                     float(r.drag_work[-1]) if r.drag_work.size else 0.0,
                     drag_work_at(r, tw) if (drag and math.isfinite(tw)) else 0.0,
                     math.nan if late is None else late, r.energy_drift))
        runs[(float(S0), drag)] = r
    return np.array(rows, dtype=CRAWLER_DTYPE), runs


def heading_after(params: TetherParams, S0: float, t_probe: float, dt_out: float = 100.0,
                  start_tilt: float | None = None) -> int:
    """+1 if the crawler started at S0 (m) has moved toward the subsatellite after ``t_probe`` s
    (or arrived there), -1 toward the mother. ``start_tilt`` (rad): the tether starts straight at
    that pitch at rest (S0 not on a joint); None: the paper's start along the local vertical."""
    if start_tilt is None:
        r = simulate(params, float(S0), t_end=t_probe, dt_out=dt_out)
    else:
        Y0, k0 = turned_state(params, float(S0), float(start_tilt), 0.0)
        r = simulate(params, None, initial=(Y0[:, :2].copy(), k0), t_end=t_probe, dt_out=dt_out)
    if r.end in ("mother", "subsatellite"):
        return 1 if r.end == "subsatellite" else -1
    return 1 if r.s[-1] > S0 else -1


def neutral_point(params: TetherParams, lo: float, hi: float, tol: float = 0.02, t_probe: float = 3000.0,
                  start_tilt: float | None = None) -> dict:
    """The start S0 (m) that separates crawlers heading for the mother from those heading for the
    subsatellite, by bisection on :func:`heading_after` in [lo, hi] (a crawler from lo must head
    for the mother, one from hi for the subsatellite; neither on a joint).

    Parameters
    ----------
    params : TetherParams
    lo, hi : float
        The bracket, m from the mother.
    tol : float
        Width of the final bracket, m.
    t_probe : float
        Length of every probe run, s.
    start_tilt : float or None
        The probes' start (:func:`heading_after`), rad.

    Returns
    -------
    dict
        ``lo``, ``hi``: the final bracket (m, hi - lo <= tol); ``estimate``: its middle (m);
        ``runs``: the probes made.
    """
    def heads(S0):
        return heading_after(params, S0, t_probe, start_tilt=start_tilt)

    if heads(lo) != -1 or heads(hi) != 1:
        raise ValueError(f"[lo, hi] = [{lo:g}, {hi:g}] m does not bracket the neutral point of this system")
    runs = 2
    while hi - lo > tol:
        mid = 0.5 * (lo + hi)
        if abs(mid / params.string_length - round(mid / params.string_length)) < 1e-6:
            mid += 1e-4 * params.string_length  # not on a joint
        if heads(mid) == 1:
            hi = mid
        else:
            lo = mid
        runs += 1
    return {"lo": lo, "hi": hi, "estimate": 0.5 * (lo + hi), "runs": runs}


def string_angles(result: SimulationResult) -> np.ndarray:
    """Angle (rad) of every string (n, N-1), from the local vertical of the centre of mass toward
    the flight direction, of its direction from the lower particle to the upper one."""
    N = result.params.n_particles
    rel, _ = local_frame(result)
    d = rel[:, :N - 1] - rel[:, 1:N]
    return np.arctan2(d[..., 1], d[..., 0])


def kink_at_crawler(result: SimulationResult) -> tuple[float, float, float]:
    """Time-mean angles (rad, as :func:`string_angles`) of the string just above the one carrying
    the crawler, of that string, and of the one just below: the kink the crawler's own load
    makes in the tether."""
    ang = string_angles(result)
    N = result.params.n_particles
    i = np.arange(result.t.size)
    k = np.asarray(result.k)  # the crawler's string 1..N-1 is column k - 1
    return tuple(mean_over(result.t, ang[i, np.clip(k - 1 + d, 0, N - 2)]) for d in (-1, 0, 1))
