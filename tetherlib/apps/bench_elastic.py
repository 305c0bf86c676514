"""The elastic tether's whole-run rows of ``python -m tetherlib bench --elastic-only`` (issues 9, 16).

Measured in one process, side by side: the rigid and the elastic tether (EA = 5e4 N, zeta = 0.02,
the default Verlet integrator), N = 101, from S0 = 600 m and 650 m, each to its end, one run each
(an elastic run takes minutes). Per run: wall and CPU time (s; on a shared machine the CPU time is
the steadier of the two), steps and the steps at the small step (``verlet``'s policy), events
(releases and snaps of strings, joint crossings, captures) per simulated second, the energy
balance and the smallest tension at the output times. ``--quick`` runs N = 6.
"""
from __future__ import annotations

import os
import time

from ..model.params import MAST
from ..model.result import SimulationError
from ..model.simulate import simulate

FULL = {"N": 101, "starts": (600.0, 650.0), "t_end": 20000.0}
QUICK = {"N": 6, "starts": (600.0, 650.0), "t_end": 4000.0}
#: the issue's bound on the elastic N = 101, S0 = 600 m run to its end, s (wall)
TARGET_S = 60.0


def _run(params, S0: float, t_end: float) -> dict:
    """One whole run: its costs, its counts per simulated second and its checks."""
    w0, c0 = time.perf_counter(), time.process_time()
    try:
        r = simulate(params, S0, t_end=t_end)
    except SimulationError as err:  # measured all the same: the row says how it ended
        r = err.result
    wall, cpu = time.perf_counter() - w0, time.process_time() - c0
    st = r.stats
    per = 1.0 / r.t_final if r.t_final > 0 else float("nan")
    switches = st.get("releases", 0) + st.get("snaps", 0)
    events = switches + r.n_crossings + r.captures.size
    return {"wall_s": wall, "cpu_s": cpu, "end": r.end, "t_final": float(r.t_final),
            "steps": int(st["steps"]), "small_steps": int(st.get("small_steps", 0)),
            "releases": int(st.get("releases", 0)), "snaps": int(st.get("snaps", 0)),
            "crossings": int(r.n_crossings), "captures": int(r.captures.size),
            "steps_per_s": st["steps"] * per, "events_per_s": events * per, "switches_per_s": switches * per,
            "energy_drift": float(r.energy_drift), "min_tension": float(r.min_tension)}


def elastic_full_costs(quick: bool = False) -> dict:
    """Rigid and elastic runs to the end from each start, and the elastic / rigid ratios."""
    cfg = QUICK if quick else FULL
    N, te = cfg["N"], cfg["t_end"]
    rigid_p, elastic_p = MAST.with_(n_particles=N), MAST.with_(n_particles=N, tether="elastic")
    simulate(elastic_p.with_(n_particles=6), 650.0, t_end=1700.0)  # load the cached kernels of both models
    simulate(rigid_p, 650.0, t_end=te)
    out = {"config": dict(cfg, quick=quick), "load_avg_start": os.getloadavg(), "runs": []}
    for S0 in cfg["starts"]:
        rigid, elastic = _run(rigid_p, S0, te), _run(elastic_p, S0, te)
        out["runs"].append({"S0": S0, "rigid": rigid, "elastic": elastic,
                            "ratio_wall": elastic["wall_s"] / rigid["wall_s"],
                            "ratio_cpu": elastic["cpu_s"] / max(rigid["cpu_s"], 1e-9)})
    out["load_avg_end"] = os.getloadavg()
    return out


def lines(m: dict, markdown: bool = False) -> list[str]:
    """The rows as text (or Markdown) lines, with the issue's bound."""
    c = m["config"]
    bar = "|" if markdown else " "
    out = ["", f"elastic tether (EA = 5e4 N, zeta = 0.02, Verlet), N = {c['N']}, to its end, beside the rigid one "
               f"in the same process (one run each; load average {m['load_avg_start'][0]:.1f} at the start, "
               f"{m['load_avg_end'][0]:.1f} at the end):", ""]
    head = ["S0 m", "model", "wall s", "CPU s", "end", "steps", "small steps", "steps/s", "events/s",
            "switches/s", "energy drift", "min tension N"]
    out.append(bar + bar.join(f" {h} " for h in head) + bar)
    if markdown:
        out.append("|---:|---|---:|---:|---|---:|---:|---:|---:|---:|---:|---:|")
    for row in m["runs"]:
        for name in ("rigid", "elastic"):
            r = row[name]
            cells = [f"{row['S0']:g}", name, f"{r['wall_s']:.3g}", f"{r['cpu_s']:.3g}",
                     f"{r['end']} at {r['t_final']:.1f} s", str(r["steps"]), str(r["small_steps"]),
                     f"{r['steps_per_s']:.3g}", f"{r['events_per_s']:.3g}", f"{r['switches_per_s']:.3g}",
                     f"{r['energy_drift']:.1e}", f"{r['min_tension']:.2e}"]
            out.append(bar + bar.join(f" {x} " for x in cells) + bar)
    out.append("")
    for row in m["runs"]:
        e = row["elastic"]
        verdict = ""
        if row["S0"] == 600.0 and c["N"] == 101:
            verdict = f" (bound {TARGET_S:g} s wall: {'met' if e['wall_s'] <= TARGET_S else 'NOT met'})"
        out.append(f"S0 = {row['S0']:g} m: elastic / rigid {row['ratio_wall']:.0f}x wall, {row['ratio_cpu']:.0f}x CPU; "
                   f"elastic {e['wall_s']:.1f} s wall{verdict}.")
    return out
