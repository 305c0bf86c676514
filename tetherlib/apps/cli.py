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
    "bench": ("tetherlib.apps.bench", "measure right-hand-side and whole-run costs"),
    "reproduce": ("tetherlib.apps.reproduce", "run every notebook headless, write figures and a report"),
    "sweep": ("tetherlib.apps.sweep_cli", "run a grid of cases (S0, N, ...) on a process pool or Dask"),
}

#: TetherParams field -> (flag, help); choices and defaults come from the model
PARAM_FLAGS = {
    "n_particles": ("--particles", "number of particles N, end bodies included"),
    "lumping": ("--lumping", "tether mass lumping"),
    "crossing": ("--crossing", "joint-crossing map"),
    "gravity": ("--gravity", "gravity model"),
    "altitude": ("--altitude", "orbit altitude, m"),
    "length": ("--length", "tether length, m"),
    "line_density": ("--line-density", "tether line density, kg/m"),
    "m_mother": ("--m-mother", "mother satellite mass, kg"),
    "m_sub": ("--m-sub", "subsatellite mass, kg"),
    "m_crawler": ("--m-crawler", "crawler mass, kg"),
}


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # one line, status 2, no usage dump
        self.exit(2, f"{self.prog}: error: {message}\n")


def add_param_arguments(p: argparse.ArgumentParser, as_lists: bool = False) -> None:
    """One flag per ``TetherParams`` field of ``PARAM_FLAGS``, choices and defaults from the model.

    ``as_lists``: the flags take comma-separated lists (for sweeps), parsed by the caller.
    """
    from dataclasses import fields

    from ..model.options import OPTIONS
    from ..model.params import TetherParams

    defaults = {f.name: f.default for f in fields(TetherParams) if f.init}
    for name, (flag, help_) in PARAM_FLAGS.items():
        d = defaults[name]
        if as_lists:
            extra = f" (comma list of: {', '.join(OPTIONS[name])})" if name in OPTIONS else " (comma list)"
            p.add_argument(flag, dest=name, default=str(d), help=f"{help_}{extra}; default {d}")
        elif name in OPTIONS:
            p.add_argument(flag, dest=name, choices=list(OPTIONS[name]), default=d, help=f"{help_} (default {d})")
        else:
            p.add_argument(flag, dest=name, type=type(d), default=d, help=f"{help_} (default {d})")


def _simulate_arguments(p: argparse.ArgumentParser) -> None:
    from ..model import options as opt

    p.add_argument("--s0", type=float, required=True, help="crawler's initial arc length from the mother, m")
    add_param_arguments(p)
    p.add_argument("--t-end", type=float, default=opt.T_END, help=f"s (default {opt.T_END:g})")
    p.add_argument("--dt-out", type=float, default=opt.DT_OUT, help=f"output grid spacing, s (default {opt.DT_OUT:g})")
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
    from ..model.params import TetherParams
    from ..model.result import SimulationError
    from ..model.simulate import simulate

    if not (args.sample_every > 0 and math.isfinite(args.sample_every)):
        print(f"tetherlib simulate: error: --sample-every={args.sample_every} must be > 0", file=sys.stderr)
        return 2
    if not (args.dt_out > 0 and math.isfinite(args.dt_out)):
        print(f"tetherlib simulate: error: --dt-out={args.dt_out} must be > 0", file=sys.stderr)
        return 2
    # output grid refined so that every sample time falls exactly on it
    args.dt_out = args.sample_every / max(1, math.ceil(args.sample_every / args.dt_out - 1e-9))
    try:
        params = TetherParams(**{name: getattr(args, name) for name in PARAM_FLAGS})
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
            "first_within_100m": (res.time_within(100.0) if res.S0 is not None else None),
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
