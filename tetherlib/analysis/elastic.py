"""Studies of the elastic tether: its rigid limit, the crossing map's stiff limit, statics,
predictability (twin runs) and the spread of the arrival over integrator settings.

Every function runs simulations through ``tetherlib.simulate`` and returns plain numbers or
structured arrays for notebooks and tests; none draws.
"""
from __future__ import annotations

import math

import numpy as np

from ..core.crossing import cross_joint
from ..core.rigid import project_velocities
from ..model import invariants as inv
from ..model.initial import rigid_counterpart, straight_state
from ..model.params import TetherParams
from ..model.result import SimulationError, SimulationResult
from ..model.simulate import simulate
from ..model.system import build_system
from . import run_cache, stored_runs
from .closed_forms import equilibrium_tensions
from .progress import Progress


def run(params: TetherParams, S0, stored: bool = False, **kwargs) -> tuple[SimulationResult, str]:
    """``simulate``, a numerical failure returned as (partial result, message) instead of raised.

    A run that ends without a failure is taken from, or stored in, the run cache when it is on
    (``TETHERLIB_RUN_CACHE``, set by ``tetherlib reproduce``: :mod:`tetherlib.analysis.run_cache`).
    ``stored=True``: a run too slow for every ``make reproduce``, loaded from the repository's
    stored runs when they are on and hold it (:mod:`tetherlib.analysis.stored_runs`).
    """
    try:
        return _made(params, S0, stored, kwargs), ""
    except SimulationError as err:
        return err.result, str(err).split(";")[0]


def _made(params: TetherParams, S0, stored: bool, kwargs: dict) -> SimulationResult:
    """``simulate(params, S0, **kwargs)`` through the run cache, or (``stored``) its stored copy."""
    def make():
        return run_cache.cached(lambda: simulate(params, S0, **kwargs), params, S0, kwargs)[0]

    return stored_runs.stored(make, params, S0, kwargs)[0] if stored else make()


# -- statics --------------------------------------------------------------------------------

def statics(params: TetherParams) -> dict:
    """The elastic tether at rest along the local vertical, no crawler, against the closed form.

    Each string stretches by T_j / EA of its length, T_j = 3 n^2 sum_{i >= j} m_i z_i the
    gravity-gradient tension (``closed_forms.equilibrium_tensions``, linear gravity).
    Returns the simulated initial stretches (m), the closed-form ones, their largest relative
    difference, and (``drift``) the largest change of any string's length over one orbit at rest, m.
    """
    if params.tether != "elastic":
        raise ValueError(f"params.tether={params.tether!r}: statics is a study of the elastic tether")
    Lc = params.string_length
    closed = Lc * equilibrium_tensions(rigid_counterpart(params)) / params.EA
    Y = straight_state(params, None)
    sim = inv.string_lengths(Y, params.n_particles) - Lc
    period = 2.0 * math.pi / params.mean_motion
    r = simulate(params, None, t_end=period, dt_out=period / 50.0)
    lengths = r.string_lengths
    return {"stretch": sim, "closed_form": closed,
            "max_rel_difference": float(np.max(np.abs(sim - closed)) / np.max(np.abs(closed))),
            "drift": float(np.max(np.abs(lengths - lengths[0])))}


# -- the rigid limit ------------------------------------------------------------------------

def rigid_limit(params: TetherParams, S0: float, EA_values, t_end: float, dt_out: float = 10.0,
                stored: bool = False, **kwargs) -> np.ndarray:
    """How far the elastic crawler track s(t) is from the rigid one, for each EA (N).

    ``params`` is the elastic system (its EA is replaced); both runs share the output grid.
    Returns a structured array: EA, t_first_crossing (s, the rigid run's; NaN if none before
    t_end), ds_before (m, max |s_el - s_rig| before that crossing), ds_all (m, over the whole
    run), n_crossings (elastic), steps and wall_time (s) of the elastic run (the stored run's
    when it is loaded). The elastic runs go through the run cache when it is on
    (:mod:`tetherlib.analysis.run_cache`); ``stored=True``: from the repository's stored runs when
    they are on and hold them (:func:`run`; the stiffest take the longest: the step goes like
    1 / sqrt(EA)).
    """
    rigid = simulate(rigid_counterpart(params), S0, t_end=t_end, dt_out=dt_out)
    t_cross = float(rigid.crossings["t"][0]) if rigid.n_crossings else math.nan
    rows = []
    for EA in EA_values:
        p, kw = params.with_(axial_stiffness=float(EA)), {"t_end": t_end, "dt_out": dt_out, **kwargs}
        el = _made(p, S0, stored, kw)  # a failure raises here, as the rigid run's does
        grid_r, grid_e = ~rigid.is_event, ~el.is_event
        n = min(grid_r.sum(), grid_e.sum())
        t = rigid.t[grid_r][:n]
        ds = np.abs(el.s[grid_e][:n] - rigid.s[grid_r][:n])
        before = ds[t < t_cross] if math.isfinite(t_cross) else ds
        rows.append((float(EA), t_cross, float(before.max()) if before.size else math.nan,
                     float(ds.max()), el.n_crossings, el.stats["steps"], el.stats["wall_time"]))
    dt = [("EA", "f8"), ("t_first_crossing", "f8"), ("ds_before", "f8"), ("ds_all", "f8"),
          ("n_crossings", "i8"), ("steps", "i8"), ("wall_time", "f8")]
    return np.array(rows, dtype=dt)


def _at_joint(params: TetherParams, S0: float, t_cross: float, J: int, forward: bool):
    """The rigid run's state an instant before its crossing at t_cross, the crawler put on joint J."""
    r = simulate(params, S0, t_end=t_cross * (1.0 - 1e-12), dt_out=t_cross)
    Y = r.Y[-1].copy()
    N = params.n_particles
    Y[N] = Y[J]
    return Y, int(r.k[-1])


def stiff_limit_crossings(params: TetherParams, S0: float, n: int = 10, t_end: float = 20000.0) -> np.ndarray:
    """The first ``n`` joint crossings of a rigid run, each mapped three ways from the same state.

    (a) the rigid tether's elastic map (impulse against the whole chain's mobility, kinetic
    energy kept); (b) the elastic tether's map (impulse against the joint's particle alone:
    springs transmit no impulse); (c) the stiff-spring limit of (b): the velocities after (b)
    projected (mass-weighted) onto the rigid strings' constraints, which is what the slow motion
    of an infinitely stiff elastic tether keeps while the rest goes into axial vibration.
    Returns a structured array per crossing: t, joint, bend_deg, sdot_rigid (m/s, a), sdot_elastic
    (b), sdot_limit (c), dv_limit (m/s, |crawler velocity of c - of a|), e_vibration (J, the
    kinetic energy (b) puts into motion that the rigid constraints remove) and its share of the
    crawler's relative kinetic energy.
    """
    rigid_params = rigid_counterpart(params)
    r = simulate(rigid_params, S0, t_end=t_end)
    sys_r = build_system(rigid_params)
    sys_e = build_system(params if params.tether == "elastic" else params.with_(tether="elastic"))
    N, M = params.n_particles, params.n_particles + 1
    m = sys_r.m
    rows = []
    for c in r.crossings[:n]:
        J, forward = int(c["joint"]), bool(c["direction"] > 0)
        Y, k = _at_joint(rigid_params, S0, float(c["t"]), J, forward)
        u = Y[M + N] - Y[M + J]
        Ya, Yb = Y.copy(), Y.copy()
        new, sa, _ = cross_joint(0.0, Ya, J, forward, sys_r)
        _, sb, _ = cross_joint(0.0, Yb, J, forward, sys_e)
        Yc = Yb.copy()
        project_velocities(Yc[:M], Yc[M:], new, sys_r)
        e_new = Yc[new] - Yc[new - 1]
        e_new /= np.linalg.norm(e_new)
        sc = float(np.dot(Yc[M + N] - Yc[M + J], e_new))
        ke_b = inv.kinetic_energy(Yb, m, sys_r.n, sys_r.R0)
        ke_c = inv.kinetic_energy(Yc, m, sys_r.n, sys_r.R0)
        e_rel = 0.5 * m[N] * float(np.dot(u, u))
        rows.append((float(c["t"]), J, float(np.degrees(c["bend_angle"])), float(sa), float(sb), sc,
                     float(np.linalg.norm(Yc[M + N] - Ya[M + N])), float(ke_b - ke_c),
                     float((ke_b - ke_c) / e_rel) if e_rel > 0 else math.nan))
    dt = [("t", "f8"), ("joint", "i8"), ("bend_deg", "f8"), ("sdot_rigid", "f8"), ("sdot_elastic", "f8"),
          ("sdot_limit", "f8"), ("dv_limit", "f8"), ("e_vibration", "f8"), ("vibration_share", "f8")]
    return np.array(rows, dtype=dt)


# -- predictability -------------------------------------------------------------------------

def twin_divergence(params: TetherParams, S0: float, t_end: float, eps: float = 1e-9,
                    dt_out: float = 10.0, base: SimulationResult | None = None, stored: bool = False,
                    **kwargs) -> dict:
    """Two runs, the second with the subsatellite displaced along-track by ``eps`` m at t = 0.

    ``base``: the unperturbed run if it exists already (same params, S0, t_end and dt_out);
    ``stored``: both runs from the repository's stored runs when they hold them (:func:`run`).

    Returns ``t`` (s), ``d`` (m, the largest distance between corresponding bodies at each common
    output time, until either run ends), ``lyapunov`` (1/s: the slope of ln d fitted where d has
    grown from 1e3 eps to 1e-2 m, the exponential phase; NaN if it never grows that far),
    ``e_folding`` (s, 1/lyapunov), ``horizon`` (s: the first time d exceeds 1 m, after which a
    figure is a sample of the motion rather than a prediction; None if never) and the two results.
    """
    a = base if base is not None else run(params, S0, t_end=t_end, dt_out=dt_out, stored=stored, **kwargs)[0]
    Y0 = straight_state(params, S0)
    N = params.n_particles
    Y0[N - 1, 1] += eps
    k0 = int(a.k[0])
    b, _ = run(params, None, t_end=t_end, dt_out=dt_out, initial=(Y0, k0), stored=stored, **kwargs)
    ga, gb = ~a.is_event, ~b.is_event
    n = min(ga.sum(), gb.sum())
    t = a.t[ga][:n]
    pa, pb = a.positions[ga][:n], b.positions[gb][:n]
    d = np.max(np.hypot(*np.moveaxis(pa - pb, -1, 0)), axis=1)
    d = np.maximum(d, 1e-300)
    win = (d > 1e3 * eps) & (d < 1e-2)
    lam = math.nan
    if win.sum() >= 3:
        lam = float(np.polyfit(t[win], np.log(d[win]), 1)[0])
    over = np.nonzero(d > 1.0)[0]
    return {"t": t, "d": d, "lyapunov": lam, "e_folding": 1.0 / lam if lam and lam > 0 else math.nan,
            "horizon": float(t[over[0]]) if over.size else None, "runs": (a, b)}


def setting_spread(params: TetherParams, S0: float, settings: dict, t_end: float = 20000.0) -> np.ndarray:
    """Arrival time and first time within 100 m for each integrator setting (label -> kwargs of
    ``simulate``): how much of each is the integration rather than the physics.

    Returns a structured array: setting, end, arrival (s; NaN if none), t_within_100m (s; NaN if
    never), crossings, energy_drift, wall_time (s).
    """
    rows = []
    for label, kw in settings.items():
        r, _ = run(params, S0, t_end=t_end, **kw)
        t100 = r.time_within(100.0)
        rows.append((label, r.end, math.nan if r.arrival_time is None else r.arrival_time,
                     math.nan if t100 is None else t100, r.n_crossings, r.energy_drift,
                     r.stats["wall_time"]))
    dt = [("setting", "U24"), ("end", "U12"), ("arrival", "f8"), ("t_within_100m", "f8"),
          ("crossings", "i8"), ("energy_drift", "f8"), ("wall_time", "f8")]
    return np.array(rows, dtype=dt)


def _run_job(job):
    params, S0, kwargs = job
    return run(params, S0, **kwargs)


def run_all(jobs, workers: int = 2, progress: bool = False) -> list[tuple[SimulationResult, str]]:
    """``run(params, S0, **kwargs)`` for every job ``(params, S0, kwargs)`` on a process pool
    (``workers`` processes; 1: in this process), results in the order of ``jobs``.

    ``progress``: runs done and the time left on stderr (``tetherlib.analysis.progress``)."""
    jobs = list(jobs)
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise ValueError(f"workers={workers!r} must be an integer >= 1")
    bar = Progress(len(jobs), desc="runs", unit="run") if progress else None
    try:
        if workers == 1 or len(jobs) < 2:
            out = []
            for j in jobs:
                out.append(_run_job(j))
                if bar is not None:
                    bar.update()
            return out
        from concurrent.futures import ProcessPoolExecutor, as_completed

        with ProcessPoolExecutor(max_workers=min(workers, len(jobs))) as pool:
            futures = [pool.submit(_run_job, j) for j in jobs]
            for _ in as_completed(futures):
                if bar is not None:
                    bar.update()
            return [f.result() for f in futures]
    finally:
        if bar is not None:
            bar.close()
