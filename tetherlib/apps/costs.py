"""Measurement primitives of ``tetherlib bench``: RHS cost, whole runs, child processes.

Timings are wall-clock (``time.perf_counter``) and summarised as median, min and max. Child
processes measure what only a fresh interpreter shows: ``import tetherlib``, the start-up of
the first ``simulate`` (loading the numba cache, or compiling with an empty one) and peak memory.
"""
from __future__ import annotations

import json
import os
import statistics
import subprocess
import sys
import tempfile
import time

import numpy as np
from numba import njit

from ..core.dynamics import rhs
from ..model.params import MAST
from ..model.result import SimulationError
from ..model.simulate import simulate
from ..model.system import build_system
from ..reference import dense
from ..reference.scipy_driver import dense_rhs_factory, scipy_rhs, scipy_simulate

ENERGY_BOUND, RESIDUAL_BOUND = 1e-6, 1e-6


def _stats(xs: list[float]) -> dict:
    return {"median": statistics.median(xs), "min": min(xs), "max": max(xs), "n": len(xs)}


def _params(N: int):
    return MAST.with_(n_particles=N)


def _state(N: int, seed: int = 0):
    """A bent, moving chain that satisfies every constraint exactly (crawler at 0.65 L)."""
    p = _params(N)
    Lc, M = p.string_length, N + 1
    rng = np.random.default_rng(seed)
    th = np.pi + rng.normal(0.0, 0.2, N - 1)
    om = rng.normal(0.0, 0.02 / Lc, N - 1)
    d = Lc * np.stack([np.cos(th), np.sin(th)], axis=1)
    dd = om[:, None] * np.stack([-d[:, 1], d[:, 0]], axis=1)
    Y = np.zeros((2 * M, 2))
    Y[1:N] = np.cumsum(d, axis=0)
    Y[M + 1:M + N] = np.cumsum(dd, axis=0)
    Y[:N, 0] += 600.0
    k = min(int(0.65 * (N - 1)) + 1, N - 1)
    e = d[k - 1] / Lc
    Y[N] = Y[k - 1] + 0.3 * d[k - 1]
    Y[M + N] = Y[M + k - 1] + 0.01 * e + 0.3 * dd[k - 1]
    return p, Y, k


@njit(cache=True)
def _rhs_loop(Y, F, k, sys, calls):
    """``rhs`` called ``calls`` times from compiled code, as the integrator calls it."""
    for _ in range(calls):
        rhs(0.0, Y, F, k, sys)
    return F[0, 0]


def rhs_costs(ns, dense_max: int, reps: int) -> list[dict]:
    """Seconds per right-hand side: production (compiled loop, and one call from Python) and dense."""
    rows = []
    for N in ns:
        p, Y, k = _state(N)
        M = N + 1
        sys = build_system(p)
        minv, lam = sys.minv, sys.lam
        F = np.empty_like(Y)
        _rhs_loop(Y, F, k, sys, 1)
        t0 = time.perf_counter()
        _rhs_loop(Y, F, k, sys, 100)
        calls = max(100, int(0.1 / max((time.perf_counter() - t0) / 100, 1e-9)))
        prod, py = [], []
        for _ in range(reps):
            t0 = time.perf_counter()
            _rhs_loop(Y, F, k, sys, calls)
            prod.append((time.perf_counter() - t0) / calls)
            t0 = time.perf_counter()
            for _ in range(1000):
                rhs(0.0, Y, F, k, sys)
            py.append((time.perf_counter() - t0) / 1000)
        row = {"N": N, "production_s": _stats(prod), "production_pycall_s": _stats(py)}
        row.update(rhs_3d_costs(p, Y, k, calls, reps))
        row.update(rhs_env_costs(p, Y, k, calls, reps))
        if N <= dense_max:
            acc_d, lam_d = dense.accelerations(Y[:M], Y[M:], k, sys)
            row["agreement_acc"] = float(np.linalg.norm(F[M:] - acc_d) / np.linalg.norm(acc_d))
            row["agreement_lambda"] = float(np.linalg.norm(lam - lam_d) / np.linalg.norm(lam_d))
            q = Y[:M].ravel()
            pq = dense.constraint_jacobian(q, N, k, p.string_length)
            nq, nc = q.size, pq.shape[0]
            kkt = np.zeros((nq + nc, nq + nc))
            kkt[:nq, :nq] = np.diag(np.repeat(1.0 / minv, 2))
            kkt[:nq, nq:], kkt[nq:, :nq] = -pq.T, pq
            b = np.ones(nq + nc)
            dcalls = max(1, int(0.2 / _timed(lambda: dense.accelerations(Y[:M], Y[M:], k, sys))))
            dense_t, solve_t = [], []
            for _ in range(reps):
                dense_t.append(_timed(lambda: dense.accelerations(Y[:M], Y[M:], k, sys), dcalls))
                solve_t.append(_timed(lambda: np.linalg.solve(kkt, b), dcalls))
            row["dense_s"], row["dense_lu_only_s"] = _stats(dense_t), _stats(solve_t)
            row["ratio_dense_over_production"] = row["dense_s"]["median"] / row["production_s"]["median"]
        rows.append(row)
    return rows


def interleaved(work: list, k: int, calls: int, reps: int) -> dict:
    """Seconds per right-hand side of every case of ``work`` (name, state, derivative array,
    system), timed in turn ``reps`` times so that a shared machine's load falls on all alike:
    name -> median, min, max."""
    times = {name: [] for name, _, _, _ in work}
    for _, Z, F, sy in work:
        _rhs_loop(Z, F, k, sy, 10)
    for _ in range(reps):
        for name, Z, F, sy in work:
            times[name].append(_timed(lambda: _rhs_loop(Z, F, k, sy, calls)) / calls)
    return {name: _stats(v) for name, v in times.items()}


def rhs_3d_costs(p, Y: np.ndarray, k: int, calls: int, reps: int) -> dict:
    """Seconds per right-hand side of the one code path with three columns (issue 18): the
    planar state with a zero Z column (``production_3d_planar_s``) and the same chain turned out
    of the plane by 0.3 rad about X (``production_3d_s``), timed interleaved with the planar
    layout (``production_2d_s``, the same as ``production_s``) so that a shared machine's load
    falls on all three alike, and their ratios to it. The ratio to the planar kernels before
    issue 18 is measured outside (one process importing both; docs/model.md 15.9)."""
    sys2, sys3 = build_system(p), build_system(p, dims=3)
    Y3 = np.column_stack([Y, np.zeros(Y.shape[0])])
    c, s = np.cos(0.3), np.sin(0.3)
    turned = Y3 @ np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]]).T
    cases = (("production_2d_s", Y, sys2), ("production_3d_planar_s", Y3, sys3), ("production_3d_s", turned, sys3))
    out = interleaved([(name, Z, np.empty_like(Z), sy) for name, Z, sy in cases], k, calls, reps)
    planar_s = out["production_2d_s"]["median"]
    out["ratio_3d_planar_over_planar"] = out["production_3d_planar_s"]["median"] / planar_s
    out["ratio_3d_over_planar"] = out["production_3d_s"]["median"] / planar_s
    return out


#: the orbit and the air of the RHS rows (issue 17): name -> TetherParams changes
ENV_CASES = {"production_circular_s": {}, "production_eccentric_s": {"eccentricity": 0.01},
             "production_drag_s": {"atmosphere": "msis"},
             "production_eccentric_drag_s": {"eccentricity": 0.01, "atmosphere": "msis"}}


def rhs_env_costs(p, Y: np.ndarray, k: int, calls: int, reps: int) -> dict:
    """Seconds per right-hand side on an eccentric orbit (e = 0.01), with MSIS drag, and with
    both, timed interleaved with the circular orbit without air (``production_circular_s``,
    the kernels as before issue 17), and their ratios to it (``ratio_<case>_over_circular``)."""
    work = []
    for name, changes in ENV_CASES.items():
        sy = build_system(p.with_(**changes))
        Z = np.vstack([Y, np.zeros((sy.n_acc, Y.shape[1]))])
        work.append((name, Z, np.empty_like(Z), sy))
    out = interleaved(work, k, calls, reps)
    base = out["production_circular_s"]["median"]
    for name in ENV_CASES:
        if name != "production_circular_s":
            out[f"ratio_{name[len('production_'):-2]}_over_circular"] = out[name]["median"] / base
    return out


def _timed(fn, calls: int = 1) -> float:
    t0 = time.perf_counter()
    for _ in range(calls):
        fn()
    return (time.perf_counter() - t0) / calls


def _run_summary(walls, end, t_final, crossings, nfev, drift, res) -> dict:
    return {"wall_s": _stats(walls), "end": end, "t_final": t_final, "crossings": crossings,
            "rhs_evaluations": nfev, "s_per_rhs": statistics.median(walls) / nfev,
            "energy_drift": drift, "max_residual_m": res,
            "accurate": bool(drift < ENERGY_BOUND and res < RESIDUAL_BOUND)}


def _one_run(p, S0: float, t_end: float):
    """One warm ``simulate`` run: (wall s, result; a failed run's partial result all the same)."""
    t0 = time.perf_counter()
    try:
        r = simulate(p, S0, t_end=t_end)
    except SimulationError as err:  # measured all the same: the row says how it ended
        r = err.result
    return time.perf_counter() - t0, r


def _run_row(walls: list[float], r) -> dict:
    res = max(r.max_residual, float(r.residual.max()))
    out = _run_summary(walls, r.end, r.t_final, r.n_crossings, r.stats["rhs_evaluations"],
                       r.energy_drift, res)
    out["crossing_times"] = [float(x) for x in r.crossings["t"]]
    out["steps"] = int(r.stats["steps"])
    return out


def production_run(N: int, S0: float, t_end: float, reps: int, params=None) -> dict:
    """Whole ``simulate`` run (warm cache), median of ``reps``; ``params`` replaces Table 1 with N."""
    p = _params(N) if params is None else params
    walls = []
    for _ in range(reps):
        wall, r = _one_run(p, S0, t_end)
        walls.append(wall)
    return _run_row(walls, r)


#: the whole runs of issue 17 (N = 101): name -> TetherParams changes. ``drag_code`` is the drag's
#: whole kernel on air of zero density (1e-300 kg/m^3): the circular run's motion, so its ratio is
#: what the code costs; ``drag`` and ``eccentric_drag`` add the motion the air excites
ENV_RUNS = {"circular": {}, "eccentric": {"eccentricity": 0.01},
            "drag_code": {"atmosphere": "constant", "air_density": 0.0},
            "drag": {"atmosphere": "msis"}, "eccentric_drag": {"eccentricity": 0.01, "atmosphere": "msis"}}


def env_runs(S0: float, t_end: float, reps: int) -> dict:
    """Whole runs (N = 101) of :data:`ENV_RUNS`, the cases interleaved in each repetition, and
    their ratios to the circular run without air: of the wall time (``ratio_<case>_wall``), of
    the time per RHS evaluation (``ratio_<case>_per_rhs``) and of the steps (``ratio_<case>_steps``)."""
    ps = {name: _params(101).with_(**changes) for name, changes in ENV_RUNS.items()}
    walls = {name: [] for name in ps}
    last = {}
    for _ in range(reps):
        for name, p in ps.items():
            wall, last[name] = _one_run(p, S0, t_end)
            walls[name].append(wall)
    out = {"S0": S0, "t_end": t_end, "cases": {name: _run_row(walls[name], last[name]) for name in ps}}
    base = out["cases"]["circular"]
    for name, row in out["cases"].items():
        if name != "circular":
            out[f"ratio_{name}_wall"] = row["wall_s"]["median"] / base["wall_s"]["median"]
            out[f"ratio_{name}_per_rhs"] = row["s_per_rhs"] / base["s_per_rhs"]
            out[f"ratio_{name}_steps"] = row["steps"] / base["steps"]
    return out


def elastic_costs(cfg: dict, reps: int) -> dict:
    """The elastic tether: right-hand side against the rigid one, whole runs, cost against EA.

    ``rhs``: seconds per right-hand side of each tether model at N = 101 and ``n_big`` (the
    state of ``_state``, its strings stretched by 1e-6 so that they pull); ``runs``: N = 101,
    S0 = 600 m to the end at EA = 5e4 N, and N = ``n_big`` to ``t_big``, with the default
    integrator (Verlet); ``vs_EA``: N = 101, S0 = 650 m to ``t_ea`` s (strings still taut) for
    each EA of ``cfg["EAs"]``: wall time and steps (the step is 0.5 / omega_max while taut, a
    quarter of it once slack; omega_max ~ sqrt(EA)).
    """
    out = {"rhs": [], "runs": {}, "vs_EA": []}
    for N in sorted({101, cfg["n_big"]} & set(cfg["ns"]) | {101}):
        row = {"N": N}
        for tether in ("rigid", "elastic"):
            p, Y, k = _state(N)
            if tether == "elastic":
                p = p.with_(tether="elastic")
                Y[:N] *= 1.0 + 1e-6
            sys = build_system(p)
            Z = np.concatenate([Y, np.zeros((sys.n_acc, 2))])
            F = np.empty_like(Z)
            _rhs_loop(Z, F, k, sys, 10)
            t0 = time.perf_counter()
            _rhs_loop(Z, F, k, sys, 100)
            calls = max(100, int(0.1 / max((time.perf_counter() - t0) / 100, 1e-9)))
            row[tether + "_s"] = _stats([_timed(lambda: _rhs_loop(Z, F, k, sys, calls)) / calls
                                         for _ in range(reps)])
        row["ratio_elastic_over_rigid"] = row["elastic_s"]["median"] / row["rigid_s"]["median"]
        out["rhs"].append(row)
    el = MAST.with_(tether="elastic", axial_stiffness=5e4)
    production_run(101, 650.0, 1.0, 1, params=el)  # load or compile the Verlet kernels first
    out["runs"]["elastic_EA5e4_N101_S600_end"] = production_run(101, 600.0, cfg["t_end"], 1, params=el)
    nb, tb = cfg["n_big"], cfg.get("t_big_elastic", cfg["t_big"])
    out["runs"][f"elastic_EA5e4_N{nb}_S650_t{tb:g}"] = production_run(
        nb, 650.0, tb, 1, params=el.with_(n_particles=nb))
    for EA in cfg["EAs"]:
        r = production_run(101, 650.0, cfg["t_ea"], 1, params=el.with_(axial_stiffness=float(EA)))
        out["vs_EA"].append({"EA": float(EA), "wall_s": r["wall_s"]["median"], "steps": r["steps"],
                             "energy_drift": r["energy_drift"], "end": r["end"], "t_final": r["t_final"]})
    return out


def scipy_run(N: int, S0: float, t_end: float, reps: int, dense_rhs: bool) -> dict:
    """The same run by scipy's DOP853 with the dense (or the compiled) right-hand side."""
    p = _params(N)
    walls = []
    for _ in range(reps):
        t0 = time.perf_counter()
        s = scipy_simulate(p, S0, t_end, rhs_factory=dense_rhs_factory if dense_rhs else scipy_rhs)
        walls.append(time.perf_counter() - t0)
    out = _run_summary(walls, s.end, s.t_final, s.n_crossings, s.stats["rhs_evaluations"],
                       s.energy_drift, s.max_residual)
    out["crossing_times"] = [float(x) for x in s.crossings["t"]]
    return out


_CHILD = """
import json, resource, sys, time, tracemalloc
t0 = time.perf_counter()
import tetherlib as tl
t1 = time.perf_counter()
N, S0, t_end, reps, mem = int(sys.argv[1]), float(sys.argv[2]), float(sys.argv[3]), int(sys.argv[4]), sys.argv[5] == "1"
p, out = tl.MAST.with_(n_particles=N), {"import_s": t1 - t0, "walls_s": []}
if mem:
    tl.simulate(tl.MAST_6, 650.0, t_end=10.0)
    out["rss_before_kb"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    tracemalloc.start()
for _ in range(reps):
    t2 = time.perf_counter()
    tl.simulate(p, S0, t_end=t_end)
    out["walls_s"].append(time.perf_counter() - t2)
if mem:
    out["traced_peak_b"] = tracemalloc.get_traced_memory()[1]
out["peak_rss_kb"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
print(json.dumps(out))
"""


def _child(args, env=None) -> dict:
    out = subprocess.run([sys.executable, "-c", _CHILD, *map(str, args)], capture_output=True,
                         text=True, env=env, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def startup_costs(cfg: dict, reps: int, fresh: bool) -> dict:
    """Import time, warm-cache start-up and (optionally) the empty-cache compile cost, in children.

    Start-up of the first ``simulate`` = its wall time minus that of the same call repeated in
    the same process (N = 101, S0 = 650 m, with a joint crossing, so every kernel is needed).
    """
    case = (101, 650.0, cfg["t_start"], 2, 0)
    _child(case)  # make sure the on-disk cache is warm
    warm = [_child(case) for _ in range(reps)]
    out = {"import_s": _stats([w["import_s"] for w in warm]),
           "warm_first_simulate_s": _stats([w["walls_s"][0] for w in warm]),
           "warm_startup_s": _stats([w["walls_s"][0] - w["walls_s"][1] for w in warm]),
           "fresh_compile_s": None, "fresh_import_s": None}
    if fresh:
        runs = []
        for _ in range(reps):
            with tempfile.TemporaryDirectory() as d:
                runs.append(_child(case, dict(os.environ, NUMBA_CACHE_DIR=d)))
        out["fresh_compile_s"] = _stats([w["walls_s"][0] - w["walls_s"][1] for w in runs])
        out["fresh_import_s"] = _stats([w["import_s"] for w in runs])
    return out


def memory_cost(N: int, t_end: float) -> dict:
    """Peak memory of one ``simulate`` run in a child process.

    ``peak_rss_mb``: ``getrusage(RUSAGE_SELF).ru_maxrss`` at the end (the whole process: Python,
    numpy, scipy, numba/LLVM); ``rss_before_mb``: the same after loading the kernels;
    ``traced_peak_mb``: tracemalloc's peak of the allocations during the run (numpy arrays and
    Python objects; numba's own run-time allocations are not traced).
    """
    r = _child((N, 650.0, t_end, 1, 1))
    return {"N": N, "t_end": t_end, "peak_rss_mb": r["peak_rss_kb"] / 1024.0,
            "rss_before_mb": r["rss_before_kb"] / 1024.0, "traced_peak_mb": r["traced_peak_b"] / 2**20}
