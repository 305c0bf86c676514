"""Time to results (issue 19, item 4): where a cold command line and a first run spend their time.

    .venv/bin/python benchmarks/time_to_results.py [--reps 3] [--compile] [--timings results/timings.json]

Prints measured numbers, no pass/fail:

- the cold ``python -m tetherlib simulate --particles 101 --s0 650 --t-end 1000 --json``, wall
  time of fresh processes (warm numba cache), median and range of ``--reps``;
- the same start-up split in a fresh process: ``import numpy``, ``import numba``, tetherlib and its
  command line, numba's target context (set up on the first call of any compiled function, it
  imports ``scipy.linalg`` to look for BLAS), the first ``simulate`` (cached kernels loaded) and a
  second one (the run alone);
- the notebooks' wall times: of a ``tetherlib reproduce`` run (``--timings``, its
  ``OUT/timings.json``) if given, and those the stored notebooks recorded for their cells;
- ``--compile``: the one-time compile of a rigid run on an empty numba cache (a temporary
  ``NUMBA_CACHE_DIR``) and the dispatchers it compiles, the slowest first (numba's compile
  events; times include the functions each one calls). Minutes on a busy machine.

Load averages are printed beside the numbers: on a shared 2-core machine they change the times
several-fold.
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
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
CLI = [sys.executable, "-m", "tetherlib", "simulate", "--particles", "101", "--s0", "650", "--t-end", "1000",
       "--json"]

SPLIT = r"""
import time
t0 = time.perf_counter()
import numpy
t1 = time.perf_counter()
import numba
t2 = time.perf_counter()
import tetherlib as tl
from tetherlib.apps import cli
t3 = time.perf_counter()
from numba.core.registry import cpu_target
cpu_target.target_context.refresh()
t4 = time.perf_counter()
tl.simulate(tl.MAST, 650.0, t_end=1000.0)
t5 = time.perf_counter()
tl.simulate(tl.MAST, 650.0, t_end=1000.0)
t6 = time.perf_counter()
import json
print(json.dumps({"import numpy": t1 - t0, "import numba": t2 - t1, "import tetherlib + cli": t3 - t2,
                  "numba target context": t4 - t3, "first simulate (kernels loaded)": t5 - t4,
                  "second simulate (the run)": t6 - t5}))
"""

COMPILE = r"""
import json, sys, time
from numba.core import event
spans, starts = [], {}
class Timer(event.Listener):
    def on_start(self, ev):
        starts[id(ev.data["dispatcher"]), str(ev.data["args"])] = time.perf_counter()
    def on_end(self, ev):
        d = ev.data["dispatcher"]
        t = starts.pop((id(d), str(ev.data["args"])), None)
        if t is not None:
            spans.append((time.perf_counter() - t, d.py_func.__module__ + "." + d.py_func.__qualname__))
event.register("numba:compile", Timer())
t0 = time.perf_counter()
import tetherlib as tl
tl.simulate(tl.MAST, 650.0, t_end=100.0)
print(json.dumps({"total": time.perf_counter() - t0, "spans": sorted(spans, reverse=True)}))
"""


def _load() -> str:
    return "load average " + " ".join(f"{x:.1f}" for x in os.getloadavg())


def _child(code: str, env=None) -> dict:
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT, env=env,
                         timeout=3600)
    if run.returncode != 0:
        raise RuntimeError(run.stderr[-2000:])
    return json.loads(run.stdout.strip().splitlines()[-1])


def cold_cli(reps: int) -> None:
    subprocess.run(CLI, capture_output=True, cwd=ROOT, check=True)  # the numba cache warm
    walls = []
    for _ in range(reps):
        t0 = time.perf_counter()
        subprocess.run(CLI, capture_output=True, cwd=ROOT, check=True)
        walls.append(time.perf_counter() - t0)
    print(f"cold CLI ({' '.join(CLI[1:])}): median {statistics.median(walls):.3f} s "
          f"(min {min(walls):.3f}, max {max(walls):.3f}, {reps} runs; {_load()})")
    splits = [_child(SPLIT) for _ in range(reps)]
    print("  start-up split, fresh process, median s:")
    for key in splits[0]:
        print(f"    {key:34s} {statistics.median(s[key] for s in splits):7.3f}")
    if os.environ.get("PYTHONDONTWRITEBYTECODE"):
        print("  (PYTHONDONTWRITEBYTECODE is set: tetherlib's modules are compiled to bytecode in every process)")


def notebook_times(timings: Path | None) -> None:
    sys.path.insert(0, str(ROOT))
    from tetherlib.apps import reproduce

    paths = reproduce.select(reproduce.NOTEBOOKS)
    measured = json.loads(timings.read_text()) if timings else {}
    print(f"{'notebook':32s} {'stored cells [s]':>16s}" + (f" {'reproduce [s]':>14s}" if measured else ""))
    stored_total = 0.0
    for p in paths:
        s = reproduce.stored_seconds(p)
        stored_total += s
        row = f"{p.name:32s} {s:16.1f}"
        if measured:
            row += f" {measured.get(p.name, float('nan')):14.1f}"
        print(row)
    print(f"{'sum':32s} {stored_total:16.1f}" + (f" {sum(measured.values()):14.1f}" if measured else ""))


def compile_cost() -> None:
    with tempfile.TemporaryDirectory(prefix="numba-empty-") as d:
        out = _child(COMPILE, env={**os.environ, "NUMBA_CACHE_DIR": d})
    print(f"one-time compile, rigid run on an empty cache: {out['total']:.1f} s, {len(out['spans'])} "
          f"dispatchers ({_load()}); slowest (inclusive):")
    for secs, name in out["spans"][:15]:
        print(f"  {secs:7.2f} s  {name}")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--reps", type=int, default=3)
    ap.add_argument("--compile", action="store_true", help="also measure the empty-cache compile (slow)")
    ap.add_argument("--timings", type=Path, default=None, help="timings.json of a tetherlib reproduce run")
    args = ap.parse_args(argv)
    if args.reps < 1:
        ap.error(f"--reps={args.reps} must be >= 1")
    cold_cli(args.reps)
    notebook_times(args.timings)
    if args.compile:
        compile_cost()
    return 0


if __name__ == "__main__":
    sys.exit(main())
