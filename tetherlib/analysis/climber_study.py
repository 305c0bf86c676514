"""Studies of the driven climber: the libration a whole transit leaves, and a pause that removes it.

A *transit* (``transit_legs``) takes the climber from one end body to the other at a cruise
speed, starting from rest and coming to rest at the far end with (1 - cos) ramps, so that it
docks there without an impact. The libration it *leaves* (``libration_left``) is what the
tether then does: the crawler merged into the end body (``climber.docked``), the tether runs
free for one libration period and the largest |pitch| is its amplitude. For the rigid tether
(N = 2) that equals the closed-form amplitude at arrival (``tests/test_drive_climber.py``); the
rigid-tether closed form (``climber.legs_closed_form``) of the same mass distribution is given
beside every flexible result.

The mitigation (``design_pause``): one pause on the way, its place and length chosen so that the
rigid closed form leaves no libration (the pause shifts the phase at which the second part of
the inertia change meets the libration, ``climber`` module docstring).
"""
from __future__ import annotations

import numpy as np

from ..model.params import TetherParams
from ..model.result import SimulationResult
from ..model.simulate import simulate
from . import climber as cl

#: columns of ``transit_table``
TRANSIT_DTYPE = [("N", "i8"), ("upward", "?"), ("speed", "f8"), ("ramp", "f8"), ("t_transit", "f8"),
                 ("amplitude", "f8"), ("closed_form", "f8"), ("min_tension", "f8"), ("end", "U12")]


def transit_legs(params: TetherParams, speed: float, upward: bool = True, ramp: float = 1000.0):
    """(legs, S0) of a whole transit at ``speed`` (m/s) with ramps of ``ramp`` s at both ends."""
    p, S0 = cl.climb(params, speed, upward=upward, ramp=ramp, soft=True)
    return [(p, cl.transit_time(p, S0))], S0


def closed_form_amplitude(legs, S0: float) -> float:
    """Libration amplitude (rad) the rigid-tether closed form leaves after the legs."""
    _, theta, rate = cl.legs_closed_form(legs, S0, n_per_leg=3)
    return float(cl.amplitude(theta[-1], rate[-1], legs[0][0].mean_motion))


def libration_left(arrival: SimulationResult, dt_out: float = 10.0) -> tuple[float, SimulationResult]:
    """(amplitude (rad), the free run): the largest |pitch| over one libration period (x 1.05)
    after the crawler that ``arrival`` brought to an end body docked there."""
    q, Y = cl.docked(arrival)
    free = simulate(q, None, initial=(Y, 0), t_end=1.05 * cl.libration_period(q), dt_out=dt_out)
    theta, _ = cl.pitch(free)
    return cl.observed_amplitude(free.t, theta), free


def run_legs(legs, S0: float, dt_out: float = 10.0) -> dict:
    """Simulate the legs and the free libration after docking: a dict with ``runs`` (results of
    the legs), ``free`` (the free run), ``amplitude`` (rad), ``closed_form`` (rad),
    ``min_tension`` (N, over all runs) and ``end`` (how the last leg ended)."""
    runs = cl.simulate_legs(legs, S0, dt_out=dt_out)
    out = {"runs": runs, "end": runs[-1].end, "closed_form": closed_form_amplitude(legs, S0),
           "free": None, "amplitude": float("nan")}
    if runs[-1].end in ("mother", "subsatellite"):
        out["amplitude"], out["free"] = libration_left(runs[-1], dt_out)
    out["min_tension"] = min(r.min_tension for r in runs + ([out["free"]] if out["free"] else []))
    return out


def transit_table(params: TetherParams, speeds, ramp: float = 1000.0, directions=(True, False),
                  dt_out: float = 10.0) -> tuple[np.ndarray, dict]:
    """Whole transits at every speed (m/s) and direction (True: subsatellite to mother).

    Returns (table of ``TRANSIT_DTYPE``, {(upward, speed): ``run_legs`` dict}).
    """
    rows, runs = [], {}
    for upward in directions:
        for v in speeds:
            legs, S0 = transit_legs(params, float(v), upward, ramp)
            r = run_legs(legs, S0, dt_out)
            runs[(bool(upward), float(v))] = r
            rows.append((params.n_particles, bool(upward), float(v), float(ramp), r["runs"][-1].t_final,
                         r["amplitude"], r["closed_form"], r["min_tension"], r["end"]))
    return np.array(rows, dtype=TRANSIT_DTYPE), runs


def closed_form_curve(params: TetherParams, speeds, upward: bool = True, ramp: float = 1000.0) -> np.ndarray:
    """Closed-form libration amplitude (rad) a transit leaves, for each speed (m/s)."""
    return np.array([closed_form_amplitude(*transit_legs(params, float(v), upward, ramp)) for v in speeds])


def design_pause(params: TetherParams, speed: float, ramp: float = 1000.0, upward: bool = True,
                 max_pause: float | None = None, starts: int = 3) -> dict:
    """The pause (place s_pause, m; length, s) that makes the rigid closed form leave the least
    libration on a transit at ``speed`` (m/s) with ``ramp`` (s) ramps, the pause at most
    ``max_pause`` s (default two libration periods): a grid, then Nelder-Mead from its ``starts``
    best points.

    Returns a dict: ``s_pause``, ``pause``, ``amplitude`` (rad, with the pause) and ``without``
    (rad, the same transit without it), and the ``legs`` and ``S0`` of the paused transit.
    """
    from scipy.optimize import minimize

    L, Lc = params.length, params.string_length
    start = L if upward else 0.0
    reach = abs(speed) * ramp  # each leg needs its two ramps
    lo, hi = sorted((start - reach, L - start + reach) if upward else (reach, L - reach))
    lo, hi = max(lo, reach) + 1e-3, min(hi, L - reach) - 1e-3
    if not lo < hi:
        raise ValueError(f"speed={speed!r} m/s with ramp={ramp!r} s: no room for a pause (each leg needs "
                         f"{reach:g} m for its ramps on the {L:g} m tether)")
    top = 2.0 * cl.libration_period(params) if max_pause is None else float(max_pause)

    def amp(x):
        s = float(np.clip(x[0], lo, hi))
        legs, S0 = cl.pause_legs(params, speed, ramp, s, float(np.clip(abs(x[1]), 0.0, top)), upward)
        return closed_form_amplitude(legs, S0)

    grid = sorted((amp((s, p)), s, p) for s in np.linspace(lo, hi, 7) for p in np.linspace(0.0, top, 9))
    # the amplitude has several zeros and local minima: polish the best few grid points
    res = min((minimize(amp, g[1:], method="Nelder-Mead", options={"xatol": 1e-3, "fatol": 1e-12, "maxiter": 200})
               for g in grid[:starts]), key=lambda r: r.fun)
    s_pause = float(np.clip(res.x[0], lo, hi))
    if abs(s_pause / Lc - round(s_pause / Lc)) < 1e-3:  # not held on a particle (round-off there)
        s_pause += 0.01 * Lc
    pause = float(np.clip(abs(res.x[1]), 0.0, top))
    legs, S0 = cl.pause_legs(params, speed, ramp, s_pause, pause, upward)
    return {"s_pause": s_pause, "pause": pause, "amplitude": closed_form_amplitude(legs, S0),
            "without": closed_form_amplitude(*transit_legs(params, speed, upward, ramp)),
            "legs": legs, "S0": S0}
