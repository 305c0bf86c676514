"""Command line: ``python -m tetherlib simulate|bench|reproduce|sweep ...``.

Bad arguments exit with status 2 and one line naming the problem (no traceback).
"""
from __future__ import annotations

import argparse
import importlib
import json
import math
import sys
import time

#: sub-commands provided by other modules: name -> (module, help). Each module has
#: ``add_arguments(parser)`` and ``run(args) -> int`` and is cheap to import.
EXTERNAL = {
    "bench": ("tetherlib.bench", "measure right-hand-side and whole-run costs (issue: performance)"),
    "reproduce": ("tetherlib.reproduce", "run every notebook headless, write figures and a report"),
    "sweep": ("tetherlib.sweep_cli", "run a grid of cases (S0, N, ...) on a process pool or Dask"),
}


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # one line, status 2, no usage dump
        self.exit(2, f"{self.prog}: error: {message}\n")


def _simulate_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--particles", type=int, default=101, help="number of particles N, end bodies included")
    p.add_argument("--s0", type=float, required=True, help="crawler's initial arc length from the mother, m")
    p.add_argument("--lumping", choices=["paper", "conserve"], default="paper")
    p.add_argument("--crossing", choices=["elastic", "plastic", "paper"], default="elastic")
    p.add_argument("--gravity", choices=["exact", "linear"], default="exact")
    p.add_argument("--altitude", type=float, default=400e3, help="orbit altitude, m")
    p.add_argument("--length", type=float, default=1000.0, help="tether length, m")
    p.add_argument("--line-density", type=float, default=0.0004, help="kg/m")
    p.add_argument("--m-mother", type=float, default=0.6, help="kg")
    p.add_argument("--m-sub", type=float, default=1.0, help="kg")
    p.add_argument("--m-crawler", type=float, default=1.0, help="kg")
    p.add_argument("--t-end", type=float, default=20000.0, help="s")
    p.add_argument("--dt-out", type=float, default=10.0, help="output grid spacing, s")
    p.add_argument("--sample-every", type=float, default=500.0, help="spacing of the JSON samples, s")
    p.add_argument("--out", default=None, help="write the full result to this .npz file")
    p.add_argument("--json", action="store_true", help="print one JSON object on stdout")


def _finite(x):
    return None if x is None or not math.isfinite(x) else float(x)


def samples(result, every: float) -> list[dict]:
    """Samples at t = 0, every ``every`` s and the final time (nearest output sample; exact when
    ``every`` is a multiple of the output spacing, as the CLI arranges)."""
    import numpy as np

    times = list(np.arange(0.0, result.t_final, every)) + [result.t_final]
    orb = result.orbiting
    N = result.params.n_particles
    out = []
    for tt in times:
        i = int(np.argmin(np.abs(result.t - tt)))
        if i + 1 < result.t.size and result.t[i + 1] == result.t[i]:
            i += 1
        out.append({
            "t": float(result.t[i]), "s": _finite(result.s[i]), "k": int(result.k[i]),
            "mother": [float(v) for v in orb[i, 0]],
            "subsatellite": [float(v) for v in orb[i, N - 1]],
            "crawler": [float(v) for v in orb[i, N]],
        })
    return out


def _run_simulate(args) -> int:
    from .comparison import approach_time
    from .params import TetherParams
    from .result import SimulationError
    from .simulate import simulate

    if not (args.sample_every > 0 and math.isfinite(args.sample_every)):
        print(f"tetherlib simulate: error: --sample-every={args.sample_every} must be > 0", file=sys.stderr)
        return 2
    if not (args.dt_out > 0 and math.isfinite(args.dt_out)):
        print(f"tetherlib simulate: error: --dt-out={args.dt_out} must be > 0", file=sys.stderr)
        return 2
    # output grid refined so that every sample time falls exactly on it
    args.dt_out = args.sample_every / max(1, math.ceil(args.sample_every / args.dt_out - 1e-9))
    try:
        params = TetherParams(
            altitude=args.altitude, length=args.length, line_density=args.line_density,
            m_mother=args.m_mother, m_sub=args.m_sub, m_crawler=args.m_crawler,
            n_particles=args.particles, lumping=args.lumping, gravity=args.gravity,
            crossing=args.crossing)
        t0 = time.perf_counter()
        try:
            res = simulate(params, args.s0, t_end=args.t_end, dt_out=args.dt_out)
            failed = None
        except SimulationError as err:
            res, failed = err.result, str(err)
        wall = time.perf_counter() - t0
    except ValueError as err:
        print(f"tetherlib simulate: error: {err}", file=sys.stderr)
        return 2
    if args.out:
        res.save(args.out)
    if args.json:
        print(json.dumps({
            "arrival_time": _finite(res.arrival_time),
            "arrival_end": res.end if res.arrival_time is not None else None,
            "end": res.end,
            "t_final": res.t_final,
            "crossings": res.n_crossings,
            "neutral_point": res.neutral_point,
            "samples": samples(res, args.sample_every),
            "energy_drift": res.energy_drift,
            "angular_momentum_drift": res.angular_momentum_drift,
            "max_constraint_residual": res.max_residual,
            "min_tension": res.min_tension,
            # well-conditioned companions of the arrival time (see README: slack and buckling)
            "first_negative_tension": res.slack()["first_time"],
            "first_within_100m": (approach_time(res, 100.0) if res.S0 is not None else None),
            "wall_time": wall,
            "error": failed,
            "params": params.as_dict(),
            "S0": args.s0,
        }))
    else:
        print(res.summary())
        print(f"wall time {wall:.2f} s")
        if failed:
            print(f"FAILED: {failed}")
    return 1 if failed else 0


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="tetherlib", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    p = sub.add_parser("simulate", help="simulate one case and report it")
    _simulate_arguments(p)
    p.set_defaults(run=_run_simulate)
    for name, (modname, help_) in EXTERNAL.items():
        p = sub.add_parser(name, help=help_)
        try:
            mod = importlib.import_module(modname)
        except ImportError:
            p.set_defaults(run=lambda args, _n=name: _missing(_n))
            continue
        mod.add_arguments(p)
        p.set_defaults(run=mod.run)
    return parser


def _missing(name: str) -> int:
    print(f"tetherlib {name}: error: this sub-command is not available in this build", file=sys.stderr)
    return 2


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    return int(args.run(args) or 0)
