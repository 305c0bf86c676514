"""``python -m tetherlib bench``: cost of the O(N) compiled path against the dense reference.

One run measures, on this machine and side by side: seconds per right-hand-side evaluation
(production kernel called from compiled code, and the dense KKT reference of
``tetherlib.dense``); whole runs of ``simulate``; the same run integrated by scipy's DOP853 with
the dense right-hand side (``tetherlib.events.scipy_simulate``: same method, tolerances, first
step and crossing maps, no projection); the compile cost with an empty numba cache, the
start-up of a second process, the ``import tetherlib`` time, and the peak resident memory of
the N = 1001 run (``resource.getrusage(RUSAGE_SELF).ru_maxrss`` in a child process). Every
timing is the median of ``--reps`` repetitions, with min and max. Energy drift and constraint
residual are printed for every run; targets are printed, never asserted.
"""
from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time

FULL = {"ns": [6, 11, 21, 51, 101, 201, 501, 1001], "dense_max": 201, "t_short": 1000.0,
        "t_end": 20000.0, "n_big": 1001, "t_big": 1000.0, "t_start": 400.0}
QUICK = {"ns": [6, 11], "dense_max": 11, "t_short": 20.0, "t_end": 60.0, "n_big": 21,
         "t_big": 20.0, "t_start": 20.0}
ENERGY_BOUND, RESIDUAL_BOUND = 1e-6, 1e-6


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    parser.add_argument("--quick", action="store_true", help="few N, 1 repetition, short runs (for tests)")
    parser.add_argument("--reps", type=int, default=None, help="repetitions per timing (default 3; 1 with --quick)")
    parser.add_argument("--dense-reps", type=int, default=None, help="repetitions of the dense whole run (default: --reps)")
    parser.add_argument("--no-fresh-compile", action="store_true", help="skip the empty-cache compile measurement")


def _stats(xs: list[float]) -> dict:
    return {"median": statistics.median(xs), "min": min(xs), "max": max(xs), "n": len(xs)}


def _params(N: int):
    from .params import MAST
    return MAST.with_(n_particles=N)


def _state(N: int, seed: int = 0):
    """A bent, moving chain that satisfies every constraint exactly (crawler at 0.65 L)."""
    import numpy as np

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


def _rhs_loop(Y, F, minv, k, n, mu, R0, grav, lam, ws, calls):
    for _ in range(calls):
        _RHS(Y, F, minv, k, n, mu, R0, grav, lam, ws)
    return F[0, 0]


_RHS = None
_LOOP = None


def _loop():
    """The timing loop, compiled on first use (``rhs`` called from compiled code, as the integrator does)."""
    global _RHS, _LOOP
    if _LOOP is None:
        from numba import njit

        from .integrator import rhs
        _RHS = rhs
        _LOOP = njit(cache=True)(_rhs_loop)
    return _LOOP


def rhs_costs(ns, dense_max: int, reps: int) -> list[dict]:
    """Seconds per right-hand side: production (compiled loop, and one call from Python) and dense."""
    import numpy as np

    from . import dense
    from .chain import workspace
    from .initial import system_arrays
    from .integrator import rhs

    loop = _loop()
    rows = []
    for N in ns:
        p, Y, k = _state(N)
        M = N + 1
        _, minv = system_arrays(p)
        ws, lam = workspace(N)
        F = np.empty_like(Y)
        a = (minv, k, p.mean_motion, p.mu, p.orbit_radius, 0)
        loop(Y, F, *a, lam, ws, 1)
        t0 = time.perf_counter()
        loop(Y, F, *a, lam, ws, 100)
        calls = max(100, int(0.1 / max((time.perf_counter() - t0) / 100, 1e-9)))
        prod, py = [], []
        for _ in range(reps):
            t0 = time.perf_counter()
            loop(Y, F, *a, lam, ws, calls)
            prod.append((time.perf_counter() - t0) / calls)
            t0 = time.perf_counter()
            for _ in range(1000):
                rhs(Y, F, *a, lam, ws)
            py.append((time.perf_counter() - t0) / 1000)
        row = {"N": N, "production_s": _stats(prod), "production_pycall_s": _stats(py)}
        if N <= dense_max:
            acc_d, lam_d = dense.accelerations(Y[:M], Y[M:], *a)
            row["agreement_acc"] = float(np.linalg.norm(F[M:] - acc_d) / np.linalg.norm(acc_d))
            row["agreement_lambda"] = float(np.linalg.norm(lam - lam_d) / np.linalg.norm(lam_d))
            q = Y[:M].ravel()
            pq = dense.constraint_jacobian(q, N, k, p.string_length)
            nq, nc = q.size, pq.shape[0]
            kkt = np.zeros((nq + nc, nq + nc))
            kkt[:nq, :nq] = np.diag(np.repeat(1.0 / minv, 2))
            kkt[:nq, nq:], kkt[nq:, :nq] = -pq.T, pq
            b = np.ones(nq + nc)
            dcalls = max(1, int(0.2 / _timed(lambda: dense.accelerations(Y[:M], Y[M:], *a))))
            dense_t, solve_t = [], []
            for _ in range(reps):
                dense_t.append(_timed(lambda: dense.accelerations(Y[:M], Y[M:], *a), dcalls))
                solve_t.append(_timed(lambda: np.linalg.solve(kkt, b), dcalls))
            row["dense_s"], row["dense_lu_only_s"] = _stats(dense_t), _stats(solve_t)
            row["ratio_dense_over_production"] = row["dense_s"]["median"] / row["production_s"]["median"]
        rows.append(row)
    return rows


def _timed(fn, calls: int = 1) -> float:
    t0 = time.perf_counter()
    for _ in range(calls):
        fn()
    return (time.perf_counter() - t0) / calls


def _run_summary(walls, end, t_final, crossings, nfev, drift, res) -> dict:
    return {"wall_s": _stats(walls), "end": end, "t_final": t_final, "crossings": crossings,
            "rhs_evaluations": nfev, "energy_drift": drift, "max_residual_m": res,
            "accurate": bool(drift < ENERGY_BOUND and res < RESIDUAL_BOUND)}


def production_run(N: int, S0: float, t_end: float, reps: int) -> dict:
    """Whole ``simulate`` run (warm cache), median of ``reps``."""
    from .simulate import simulate

    p = _params(N)
    walls = []
    for _ in range(reps):
        t0 = time.perf_counter()
        r = simulate(p, S0, t_end=t_end)
        walls.append(time.perf_counter() - t0)
    res = max(r.max_residual, float(r.residual.max()))
    out = _run_summary(walls, r.end, r.t_final, r.n_crossings, r.stats["rhs_evaluations"],
                       r.energy_drift, res)
    out["crossing_times"] = [float(x) for x in r.crossings["t"]]
    return out


def scipy_run(N: int, S0: float, t_end: float, reps: int, dense_rhs: bool) -> dict:
    """The same run by scipy's DOP853 with the dense (or the compiled) right-hand side."""
    from .events import dense_rhs_factory, scipy_rhs, scipy_simulate

    p = _params(N)
    walls = []
    for _ in range(reps):
        t0 = time.perf_counter()
        s = scipy_simulate(p, S0, t_end, rhs_factory=dense_rhs_factory if dense_rhs else scipy_rhs)
        walls.append(time.perf_counter() - t0)
    out = _run_summary(walls, s["end"], s["t_final"], len(s["crossings"]), s["nfev"],
                       s["energy_drift"], s["max_residual"])
    out["crossing_times"] = [c[0] for c in s["crossings"]]
    return out


_CHILD = """
import json, resource, sys, time
t0 = time.perf_counter()
import tetherlib as tl
t1 = time.perf_counter()
rss0 = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
N, S0, t_end = int(sys.argv[1]), float(sys.argv[2]), float(sys.argv[3])
p = tl.MAST.with_(n_particles=N)
walls = []
for _ in range(int(sys.argv[4])):
    t2 = time.perf_counter()
    tl.simulate(p, S0, t_end=t_end)
    walls.append(time.perf_counter() - t2)
print(json.dumps({"import_s": t1 - t0, "walls_s": walls, "rss_after_import_kb": rss0,
                  "peak_rss_kb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss}))
"""


def _child(args, env=None) -> dict:
    out = subprocess.run([sys.executable, "-c", _CHILD, *map(str, args)], capture_output=True,
                         text=True, env=env, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def startup_costs(cfg: dict, reps: int, fresh: bool) -> dict:
    """Import time, warm-cache start-up and (optionally) the empty-cache compile cost, in children.

    Start-up of the first ``simulate`` = its wall time minus that of the same call repeated in
    the same process (N = 101, S0 = 650 m, one joint crossing, so every kernel is loaded).
    """
    case = (101, 650.0, cfg["t_start"], 2)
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
    """Peak resident set of a child process that runs ``simulate`` once (ru_maxrss), MB."""
    r = _child((N, 650.0, t_end, 1))
    return {"N": N, "t_end": t_end, "peak_rss_mb": r["peak_rss_kb"] / 1024.0,
            "rss_after_import_mb": r["rss_after_import_kb"] / 1024.0, "method": "getrusage ru_maxrss (child)"}


def measure(quick: bool = False, reps: int | None = None, dense_reps: int | None = None,
            fresh: bool = True) -> dict:
    """Every measurement of the benchmark, as one dict (what ``--json`` prints)."""
    cfg = QUICK if quick else FULL
    reps = reps or (1 if quick else 3)
    dense_reps = dense_reps or reps
    load0 = os.getloadavg()
    out = {"machine": {"cpu_count": os.cpu_count(), "usable_cores": len(os.sched_getaffinity(0)),
                       "python": sys.version.split()[0], "load_avg_start": load0},
           "config": dict(cfg, reps=reps, dense_reps=dense_reps, quick=quick)}
    out["rhs"] = rhs_costs(cfg["ns"], cfg["dense_max"], reps)
    ts, te, nb, tb = cfg["t_short"], cfg["t_end"], cfg["n_big"], cfg["t_big"]
    production_run(101, 650.0, 1.0, 1)  # load the cached kernels: start-up is measured apart
    short = f"N101_S650_t{ts:g}"
    out["runs"] = runs = {
        short: production_run(101, 650.0, ts, reps),
        "N101_S650_end": production_run(101, 650.0, te, reps),
        "N101_S600_end": production_run(101, 600.0, te, reps),
        f"N{nb}_S650_t{tb:g}": production_run(nb, 650.0, tb, reps),
        short + "_scipy_compiled_rhs": scipy_run(101, 650.0, ts, reps, dense_rhs=False),
        short + "_scipy_dense_rhs": scipy_run(101, 650.0, ts, dense_reps, dense_rhs=True),
    }
    prod, dns = runs[short], runs[short + "_scipy_dense_rhs"]
    out["ratio_dense_over_production_run"] = dns["wall_s"]["median"] / prod["wall_s"]["median"]
    n_common = min(len(prod["crossing_times"]), len(dns["crossing_times"]))
    out["dense_vs_production_crossing_dt_s"] = max(
        [abs(a - b) for a, b in zip(prod["crossing_times"][:n_common], dns["crossing_times"][:n_common])],
        default=0.0)
    out["startup"] = startup_costs(cfg, reps, fresh and not quick)
    out["memory"] = memory_cost(nb, tb)
    out["machine"]["load_avg_end"] = os.getloadavg()
    out["targets"] = targets(out)
    return out


def targets(m: dict) -> list[dict]:
    """The issue's targets with the measured values (met: True/False; None if not measured)."""
    rhs = {r["N"]: r for r in m["rhs"]}
    runs, st, cfg = m["runs"], m["startup"], m["config"]
    nb = cfg["n_big"]
    big = runs[f"N{nb}_S650_t{cfg['t_big']:g}"]

    def t(name, value, bound, ratio=False):
        met = None if value is None else (value >= bound if ratio else value <= bound)
        return {"target": name, "value": value, "bound": bound, "met": met}

    r101 = rhs.get(101, {})
    per = [rhs[n]["production_s"]["median"] for n in (101, 1001) if n in rhs]
    return [
        t("RHS N=101 dense/production >= 100x", r101.get("ratio_dense_over_production"), 100.0, ratio=True),
        t("RHS N=1001 / N=101 <= 12x", per[1] / per[0] if len(per) == 2 else None, 12.0),
        t("N=101 S0=650 to the end < 1 s", runs["N101_S650_end"]["wall_s"]["median"], 1.0),
        t("N=101 S0=600 to the end < 3 s", runs["N101_S600_end"]["wall_s"]["median"], 3.0),
        t(f"N={nb} S0=650 to t={cfg['t_big']:g} s < 30 s", big["wall_s"]["median"], 30.0),
        t(f"N={nb} peak memory < 1 GB", m["memory"]["peak_rss_mb"], 1024.0),
        t("warm second process: first simulate start-up < 1 s", st["warm_startup_s"]["median"], 1.0),
        t("import tetherlib < 1 s", st["import_s"]["median"], 1.0),
        t("energy drift < 1e-6 and residual < 1e-6 m in every run",
          all(r["accurate"] for r in runs.values()), True, ratio=True),
    ]


def _fmt(s: dict | None, scale: float = 1.0, unit: str = "") -> str:
    if s is None:
        return "-"
    return f"{s['median'] * scale:.3g}{unit} [{s['min'] * scale:.3g}, {s['max'] * scale:.3g}]"


def report(m: dict) -> str:
    """The measurements as a readable table (median [min, max])."""
    mc = m["machine"]
    lines = [f"cores: {mc['cpu_count']} (usable {mc['usable_cores']}), load avg {mc['load_avg_start'][0]:.2f} "
             f"-> {mc['load_avg_end'][0]:.2f}; median [min, max] of {m['config']['reps']} repetitions", "",
             f"{'N':>5} | {'production us/RHS':>26} | {'from Python us':>12} | {'dense us/RHS':>26} | "
             f"{'LU only us':>10} | {'dense/prod':>10} | {'|da|/|a|':>8}"]
    for r in m["rhs"]:
        d = r.get("dense_s")
        lines.append(f"{r['N']:>5} | {_fmt(r['production_s'], 1e6):>26} | {r['production_pycall_s']['median'] * 1e6:>12.3g} | "
                     f"{_fmt(d, 1e6):>26} | {r['dense_lu_only_s']['median'] * 1e6 if d else float('nan'):>10.4g} | "
                     f"{r.get('ratio_dense_over_production', float('nan')):>10.4g} | {r.get('agreement_acc', float('nan')):>8.1e}")
    lines += ["", f"{'run':<36} | {'wall s':>24} | {'end':>12} | {'t_final':>8} | {'cross':>5} | {'RHS':>7} | "
              f"{'energy drift':>12} | {'residual m':>10}"]
    for name, r in m["runs"].items():
        lines.append(f"{name:<36} | {_fmt(r['wall_s']):>24} | {r['end']:>12} | {r['t_final']:>8.1f} | "
                     f"{r['crossings']:>5} | {r['rhs_evaluations']:>7} | {r['energy_drift']:>12.2e} | {r['max_residual_m']:>10.1e}")
    st, mem = m["startup"], m["memory"]
    lines += ["", f"whole run N=101 S0=650 to {m['config']['t_short']:g} s, dense (scipy) / production: {m['ratio_dense_over_production_run']:.4g}x; "
              f"crossing times agree to {m['dense_vs_production_crossing_dt_s']:.1e} s",
              f"import tetherlib: {_fmt(st['import_s'])} s (fresh cache: {_fmt(st['fresh_import_s'])} s)",
              f"second process, warm cache: first simulate {_fmt(st['warm_first_simulate_s'])} s, start-up {_fmt(st['warm_startup_s'])} s",
              f"one-time compile (empty NUMBA_CACHE_DIR): {_fmt(st['fresh_compile_s'])} s",
              f"peak memory N={mem['N']} to {mem['t_end']:.0f} s: {mem['peak_rss_mb']:.0f} MB "
              f"(after import {mem['rss_after_import_mb']:.0f} MB; {mem['method']})", "", "targets:"]
    for t in m["targets"]:
        flag = {True: "MET", False: "NOT MET", None: "n/a"}[t["met"]]
        v = t["value"]
        lines.append(f"  {flag:<8} {t['target']}: " + (f"{v:.4g}" if isinstance(v, float) else str(v)))
    return "\n".join(lines)


def run(args) -> int:
    for name in ("reps", "dense_reps"):
        v = getattr(args, name)
        if v is not None and v < 1:
            print(f"tetherlib bench: error: --{name.replace('_', '-')}={v} must be >= 1", file=sys.stderr)
            return 2
    m = measure(quick=args.quick, reps=args.reps, dense_reps=args.dense_reps, fresh=not args.no_fresh_compile)
    print(json.dumps(m) if args.json else report(m))
    return 0
