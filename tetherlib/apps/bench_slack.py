"""The slack tether's rows of ``python -m tetherlib bench`` (issue 16, performance).

Measured in one process, side by side: the rigid and the slack tether, N = 101, S0 = 600 m, each
to its end (``reps`` repetitions, median), with the slack run's steps, events (releases, snaps,
joint crossings, captures) and impacts (snaps) per simulated second; and the wall time of a
64-member slack ensemble, N = 101, S0 = 650 m to the end, on a local pool of ``workers``
processes (``tetherlib.analysis.ensemble``, S0 perturbed by 1e-6 m). ``--quick`` runs everything
at N = 6 and a few members.
"""
from __future__ import annotations

import os
import time

import numpy as np

from ..analysis.ensemble import ensemble
from ..analysis.ensemble_summary import summarise
from ..model.params import MAST
from ..model.result import SimulationError
from ..model.simulate import simulate

FULL = {"N": 101, "S0": 600.0, "t_end": 20000.0, "ens_N": 101, "ens_S0": 650.0, "members": 64}
QUICK = {"N": 6, "S0": 600.0, "t_end": 4000.0, "ens_N": 6, "ens_S0": 650.0, "members": 4}
#: the issue's bounds: slack / rigid whole-run cost, and the 64-member ensemble's wall time (s)
RATIO_BOUND, ENSEMBLE_BOUND = 5.0, 600.0


def _run(params, S0: float, t_end: float, reps: int) -> dict:
    walls = []
    for _ in range(reps):
        t0 = time.perf_counter()
        try:
            r = simulate(params, S0, t_end=t_end)
        except SimulationError as err:
            r = err.result
        walls.append(time.perf_counter() - t0)
    st = r.stats
    events = st.get("releases", 0) + st.get("snaps", 0) + r.n_crossings + r.captures.size
    per = 1.0 / r.t_final if r.t_final > 0 else float("nan")
    return {"wall_s": float(np.median(walls)), "wall_min_s": min(walls), "wall_max_s": max(walls),
            "end": r.end, "t_final": float(r.t_final), "steps": int(st["steps"]),
            "rhs_evaluations": int(st["rhs_evaluations"]), "events": int(events),
            "impacts": int(st.get("snaps", 0)), "releases": int(st.get("releases", 0)),
            "crossings": int(r.n_crossings), "captures": int(r.captures.size),
            "steps_per_s": st["steps"] * per, "events_per_s": events * per, "impacts_per_s": st.get("snaps", 0) * per,
            "energy_drift": float(r.energy_drift)}


def slack_costs(quick: bool = False, reps: int = 3, workers: int = 2) -> dict:
    """The slack rows: rigid and slack runs to the end, their ratio, the ensemble's wall time."""
    cfg = QUICK if quick else FULL
    N, S0, te = cfg["N"], cfg["S0"], cfg["t_end"]
    rigid_p, slack_p = MAST.with_(n_particles=N), MAST.with_(n_particles=N, tether="slack")
    _run(slack_p, S0, te, 1)  # load the cached kernels of both models (every path of a whole run)
    _run(rigid_p, S0, te, 1)
    out = {"config": dict(cfg, reps=reps, workers=workers, quick=quick), "load_avg_start": os.getloadavg()}
    out["rigid"] = _run(rigid_p, S0, te, reps)
    out["slack"] = _run(slack_p, S0, te, reps)
    out["ratio_slack_over_rigid"] = out["slack"]["wall_s"] / out["rigid"]["wall_s"]
    t0 = time.perf_counter()
    table = ensemble(MAST.with_(n_particles=cfg["ens_N"], tether="slack"), cfg["ens_S0"], cfg["members"], 1e-6,
                     t_end=te, max_workers=workers, progress=False)
    wall = time.perf_counter() - t0
    s = summarise(table)
    out["ensemble"] = {"wall_s": wall, "members": cfg["members"], "workers": workers, "ends": s["ends"],
                       "arrival": s["arrival"], "member_wall_s_median": float(np.nanmedian(table["wall_time"]))}
    out["load_avg_end"] = os.getloadavg()
    return out


def lines(m: dict, markdown: bool = False) -> list[str]:
    """The slack rows as text (or Markdown) lines, with the two bounds of the issue."""
    c, e = m["config"], m["ensemble"]
    bar = "|" if markdown else " "
    out = ["", f"slack tether, N = {c['N']}, S0 = {c['S0']:g} m to its end, beside the rigid one in the same process "
               f"(median of {c['reps']}; load average {m['load_avg_start'][0]:.1f} at the start, "
               f"{m['load_avg_end'][0]:.1f} at the end):", ""]
    head = ["model", "wall s", "end", "steps", "steps/s", "events/s", "impacts/s", "energy drift"]
    out.append(bar + bar.join(f" {h} " for h in head) + bar)
    if markdown:
        out.append("|---|---:|---|---:|---:|---:|---:|---:|")
    for name in ("rigid", "slack"):
        r = m[name]
        cells = [name, f"{r['wall_s']:.3g} ({r['wall_min_s']:.3g}-{r['wall_max_s']:.3g})",
                 f"{r['end']} at {r['t_final']:.1f} s", str(r["steps"]), f"{r['steps_per_s']:.3g}",
                 f"{r['events_per_s']:.3g}", f"{r['impacts_per_s']:.3g}", f"{r['energy_drift']:.1e}"]
        out.append(bar + bar.join(f" {x} " for x in cells) + bar)
    ratio = m["ratio_slack_over_rigid"]
    q = None if e["arrival"] is None else {int(k): v for k, v in e["arrival"].items()}  # keys: str in JSON
    dist = "no arrival" if q is None else f"arrival median {q[50]:.0f} s, 5-95 % {q[5]:.0f}-{q[95]:.0f} s"
    ends = ", ".join(f"{k} {v}" for k, v in e["ends"].items() if v)
    out += ["", f"slack / rigid wall time: {ratio:.2f}x (bound {RATIO_BOUND:g}x: "
                f"{'met' if ratio <= RATIO_BOUND else 'NOT met'}).",
            f"ensemble of {e['members']} slack members, N = {c['ens_N']}, S0 = {c['ens_S0']:g} m to the end on "
            f"{e['workers']} processes: {e['wall_s']:.1f} s wall (bound {ENSEMBLE_BOUND:g} s: "
            f"{'met' if e['wall_s'] <= ENSEMBLE_BOUND else 'NOT met'}; median member {e['member_wall_s_median']:.2f} s); "
            f"ends: {ends}; {dist}."]
    return out
