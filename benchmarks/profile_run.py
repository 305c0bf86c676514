"""Where a whole ``simulate`` run spends its time: RHS, the rest of the integrator, Python.

    .venv/bin/python benchmarks/profile_run.py [--N 101] [--S0 650] [--t-end 20000] [--reps 3]
        [--integrator path/to/patched_integrator.py]

The run's wall time is split into (a) the integrator's calls (``integrate_segment``, timed by
wrapping it), of which (b) the RHS part is estimated as evaluations x the cost of one RHS in a
compiled loop (``tetherlib.apps.costs``), and (c) everything outside the integrator (set-up,
crossing maps, diagnostics, the result object). ``--integrator`` loads another copy of
``tetherlib/core/integrator.py`` (e.g. with a patch applied; its relative imports must be made
absolute) and runs it in place of the package's, alternating with it, so both are timed in the
same conditions.
"""
from __future__ import annotations

import argparse
import importlib.util
import statistics
import sys
import time
from pathlib import Path

import tetherlib as tl
from tetherlib.apps import costs
from tetherlib.core import integrator as pkg_integrator

PACKAGE_SEGMENT = pkg_integrator.integrate_segment  # simulate looks it up on the module per call


def _load(path: str):
    # registered under its file name: numba's on-disk cache finds the module again by name
    name = Path(path).stem
    spec = importlib.util.spec_from_file_location(name, path)
    mod = importlib.util.module_from_spec(spec)
    sys.modules[name] = mod
    spec.loader.exec_module(mod)
    return mod


def _rhs_cost(N: int) -> float:
    return costs.rhs_costs([N], dense_max=0, reps=3)[0]["production_s"]["median"]


def profile(mod, params, S0, t_end, reps):
    spent = {"t": 0.0}
    seg = mod.integrate_segment

    def timed(*a):
        t0 = time.perf_counter()
        out = seg(*a)
        spent["t"] += time.perf_counter() - t0
        return out

    pkg_integrator.integrate_segment = timed
    rows = []
    try:
        for _ in range(reps):
            spent["t"] = 0.0
            t0 = time.perf_counter()
            r = tl.simulate(params, S0, t_end=t_end)
            rows.append((time.perf_counter() - t0, spent["t"], r))
    finally:
        pkg_integrator.integrate_segment = PACKAGE_SEGMENT
    return rows


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--N", type=int, default=101)
    ap.add_argument("--S0", type=float, default=650.0)
    ap.add_argument("--t-end", type=float, default=20000.0)
    ap.add_argument("--reps", type=int, default=3)
    ap.add_argument("--integrator", default=None)
    a = ap.parse_args()
    p = tl.MAST.with_(n_particles=a.N)
    mods = {"package": pkg_integrator}
    if a.integrator:
        mods["patched"] = _load(a.integrator)
    for mod in mods.values():  # load or compile before timing
        profile(mod, tl.MAST_6, 650.0, 2000.0, 1)
    per_rhs = _rhs_cost(a.N)
    results = {name: [] for name in mods}
    for _ in range(a.reps):  # alternate, so that both see the same machine load
        for name, mod in mods.items():
            results[name] += profile(mod, p, a.S0, a.t_end, 1)
    print(f"N={a.N} S0={a.S0} t_end={a.t_end}: one RHS in a compiled loop {per_rhs * 1e6:.3g} us")
    for name, rows in results.items():
        wall = statistics.median(w for w, _, _ in rows)
        integ = statistics.median(s for _, s, _ in rows)
        r = rows[-1][2]
        nfev = r.stats["rhs_evaluations"]
        rhs = nfev * per_rhs
        print(f"{name:>8}: wall {wall:.3f} s [{min(w for w, _, _ in rows):.3f}, {max(w for w, _, _ in rows):.3f}]; "
              f"{nfev} RHS, {r.stats['steps']} steps, {wall / nfev * 1e6:.3g} us per RHS; "
              f"RHS {rhs / wall:.0%}, rest of integrator {(integ - rhs) / wall:.0%}, "
              f"outside the integrator {(wall - integ) / wall:.0%}; "
              f"end {r.end} at {r.t_final:.2f} s, {r.n_crossings} crossings, energy drift {r.energy_drift:.1e}")


if __name__ == "__main__":
    main()
