"""The three-component rows of ``python -m tetherlib bench`` (issue 18, performance).

One code path carries two or three columns. Measured in one process, interleaved so that a shared
machine's load falls on every case alike:

- right-hand sides at N = 101 and 1001 (``costs.rhs_3d_costs``): the planar layout, the same
  state with a zero Z column, and the chain turned 0.3 rad out of the plane;
- the driven right-hand side (speed drive, 0.3 m/s; issue 18's drive in 3D) at N = 101: planar,
  three columns planar, turned;
- whole runs: N = 101, S0 = 600 m to the end and N = 1001, S0 = 650 m to 1000 s, each started
  planar (two columns), planar in three columns (the same numbers: the planar run's) and rolled
  5 deg out of the plane (``analysis.out_of_plane.rolled_start``).

"Today's" planar kernels before issue 18 are not in this tree: the planar layout through the one
code path is what a planar user runs (``docs/model.md`` 15.9 measured the old kernels beside it).
``--quick`` runs N = 6 and 21 with short runs.
"""
from __future__ import annotations

import math
import os
import time

import numpy as np

from ..analysis.out_of_plane import rolled_start
from ..model.initial import starting_string, straight_state
from ..model.params import MAST
from ..model.result import SimulationError
from ..model.simulate import simulate
from ..model.system import build_system
from .costs import _rhs_loop, _state, _stats, interleaved, rhs_3d_costs

FULL = {"ns": (101, 1001), "runs": ((101, 600.0, 20000.0), (1001, 650.0, 1000.0)), "drive_N": 101}
QUICK = {"ns": (6, 21), "runs": ((6, 600.0, 2000.0), (21, 650.0, 300.0)), "drive_N": 21}
ROLL_DEG = 5.0  #: deg, the rolled start of the whole runs
DRIVE_SPEED = 0.3  #: m/s, the speed drive of the driven right-hand side


def _calls(Z, F, k, sy) -> int:
    _rhs_loop(Z, F, k, sy, 10)
    t0 = time.perf_counter()
    _rhs_loop(Z, F, k, sy, 100)
    return max(100, int(0.1 / max((time.perf_counter() - t0) / 100, 1e-9)))


def driven_rhs_costs(N: int, reps: int) -> dict:
    """Seconds per right-hand side of the speed-driven crawler: planar, three columns planar and
    turned 0.3 rad about X (interleaved), and the ratios to the planar one."""
    p0, Y, k = _state(N)
    p = p0.with_(drive_speed=DRIVE_SPEED)
    c, s = math.cos(0.3), math.sin(0.3)
    Y3 = np.column_stack([Y, np.zeros(Y.shape[0])])
    turned = Y3 @ np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]]).T
    work = []
    for name, Z0, dims in (("driven_2d_s", Y, 2), ("driven_3d_planar_s", Y3, 3), ("driven_3d_s", turned, 3)):
        sy = build_system(p, S0=600.0, dims=dims)
        Z = np.vstack([Z0, np.zeros((sy.n_acc, dims))])
        work.append((name, Z, np.empty_like(Z), sy))
    out = interleaved(work, k, _calls(work[0][1], work[0][2], k, work[0][3]), reps)
    base = out["driven_2d_s"]["median"]
    out["ratio_driven_3d_planar_over_planar"] = out["driven_3d_planar_s"]["median"] / base
    out["ratio_driven_3d_over_planar"] = out["driven_3d_s"]["median"] / base
    return out


def _whole(params, S0: float, t_end: float, initial) -> tuple[float, object]:
    t0 = time.perf_counter()
    try:
        r = simulate(params, None if initial is not None else S0, initial=initial, t_end=t_end)
    except SimulationError as err:  # measured all the same: the row says how it ended
        r = err.result
    return time.perf_counter() - t0, r


def whole_run_costs(N: int, S0: float, t_end: float, reps: int) -> dict:
    """Whole runs (warm kernels) started planar, planar in three columns and rolled by
    ``ROLL_DEG``, interleaved, median of ``reps``; their ends, steps, energy drifts and ratios."""
    p = MAST.with_(n_particles=N)
    Y = straight_state(p, S0)
    k, _ = starting_string(p, S0, Y)
    starts = {"planar": None, "3d_planar": (np.column_stack([Y, np.zeros(Y.shape[0])]), k),
              "3d_rolled": rolled_start(p, S0, math.radians(ROLL_DEG))}
    walls = {name: [] for name in starts}
    last = {}
    for name, initial in starts.items():  # load the cached kernels of both layouts first
        _whole(p, S0, min(t_end, 10.0), initial)
    for _ in range(reps):
        for name, initial in starts.items():
            w, r = _whole(p, S0, t_end, initial)
            walls[name].append(w)
            last[name] = r
    out = {"N": N, "S0": S0, "t_end": t_end}
    for name, r in last.items():
        out[name] = {"wall_s": _stats(walls[name]), "end": r.end, "t_final": float(r.t_final),
                     "steps": int(r.stats["steps"]), "crossings": int(r.n_crossings),
                     "energy_drift": float(r.energy_drift),
                     "max_abs_Z_m": float(np.max(np.abs(r.Y[..., 2]))) if r.Y.shape[-1] == 3 else 0.0}
    base = out["planar"]["wall_s"]["median"]
    for name in ("3d_planar", "3d_rolled"):
        out[f"ratio_{name}_over_planar"] = out[name]["wall_s"]["median"] / base
    out["same_as_planar"] = bool(np.array_equal(last["3d_planar"].Y[..., :2], last["planar"].Y))
    return out


def costs_3d(quick: bool = False, reps: int = 3) -> dict:
    """Every three-component row (module docstring), as one dict (what ``--json`` prints)."""
    cfg = QUICK if quick else FULL
    out = {"config": {"ns": list(cfg["ns"]), "runs": [list(r) for r in cfg["runs"]], "reps": reps,
                      "quick": quick, "roll_deg": ROLL_DEG, "drive_speed": DRIVE_SPEED},
           "load_avg_start": os.getloadavg(), "rhs": [], "runs": []}
    for N in cfg["ns"]:
        p, Y, k = _state(N)
        sy = build_system(p)
        F = np.empty_like(Y)
        out["rhs"].append(dict({"N": N}, **rhs_3d_costs(p, Y, k, _calls(Y, F, k, sy), reps)))
    out["driven"] = dict({"N": cfg["drive_N"]}, **driven_rhs_costs(cfg["drive_N"], reps))
    for N, S0, t_end in cfg["runs"]:
        out["runs"].append(whole_run_costs(N, S0, t_end, reps))
    out["load_avg_end"] = os.getloadavg()
    return out


def lines(m: dict, markdown: bool = False) -> list[str]:
    """The rows as text (or Markdown) lines, with the issue's bound of 1.3x."""
    bar = "|" if markdown else " "

    def row(cells):
        return bar + bar.join(f" {c} " for c in cells) + bar

    us = lambda s: f"{s['median'] * 1e6:.3g}"  # noqa: E731
    out = ["", f"three components (issue 18), one process, interleaved, median of {m['config']['reps']} "
               f"(load average {m['load_avg_start'][0]:.1f} at the start, {m['load_avg_end'][0]:.1f} at the end):",
           "", row(["RHS", "planar us", "3 columns, planar", "3 columns, turned 0.3 rad"])]
    if markdown:
        out.append("|---|---:|---:|---:|")
    for r in m["rhs"]:
        out.append(row([f"N = {r['N']}", us(r["production_2d_s"]),
                        f"{us(r['production_3d_planar_s'])} ({r['ratio_3d_planar_over_planar']:.2f}x)",
                        f"{us(r['production_3d_s'])} ({r['ratio_3d_over_planar']:.2f}x)"]))
    d = m["driven"]
    out.append(row([f"speed drive, N = {d['N']}", us(d["driven_2d_s"]),
                    f"{us(d['driven_3d_planar_s'])} ({d['ratio_driven_3d_planar_over_planar']:.2f}x)",
                    f"{us(d['driven_3d_s'])} ({d['ratio_driven_3d_over_planar']:.2f}x)"]))
    out += ["", row(["whole run", "planar s", "3 columns, planar", f"rolled {m['config']['roll_deg']:g} deg",
                     "same numbers"])]
    if markdown:
        out.append("|---|---:|---:|---:|---|")
    for r in m["runs"]:
        w = {name: r[name]["wall_s"]["median"] for name in ("planar", "3d_planar", "3d_rolled")}
        out.append(row([f"N = {r['N']}, S0 = {r['S0']:g} m to {r['t_end']:g} s ({r['planar']['end']} at "
                        f"{r['planar']['t_final']:.0f} s; rolled: {r['3d_rolled']['end']} at "
                        f"{r['3d_rolled']['t_final']:.0f} s)", f"{w['planar']:.3g}",
                        f"{w['3d_planar']:.3g} ({r['ratio_3d_planar_over_planar']:.2f}x)",
                        f"{w['3d_rolled']:.3g} ({r['ratio_3d_rolled_over_planar']:.2f}x)",
                        "yes" if r["same_as_planar"] else "NO"]))
    worst = max(r["ratio_3d_planar_over_planar"] for r in m["runs"])
    out += ["", f"a planar start in three columns: at most {worst:.2f}x the planar layout's whole run "
                f"(bound 1.3x: {'met' if worst <= 1.3 else 'NOT met'})."]
    return out
