"""Command line of ``python -m tetherlib sweep``; the implementation is ``tetherlib.analysis.sweeps``.

Everything is checked before a case runs: the values of every axis, the number of cases
(``--max-cases``), ``--out`` (its folder is created; a second sweep on the same file refuses)
and the scheduler (``--connect-timeout``). Without ``--out`` nothing is written (the table is
printed only); with it, finished cases are kept there as they finish and the same command
resumes, saying how many cases it reused and marking their rows. Each row names its model (the
tether with EA and zeta, the drive). Cases done and the time left go to stderr (``--no-progress``:
not). Exit status: 0 all cases ran, 1 some failed, 2 refused, 130 Ctrl-C.
"""
from __future__ import annotations

import math
import sys
import warnings

import numpy as np

from ..analysis.sweeps import (
    MAX_CASES,
    PARAM_FIELDS,
    RUN_FIELDS,
    SweepFileBusy,
    grid,
    normalise_case,
    read_records,
    sweep,
)
from ..model.declare import PARAMS
from ..model.outputs import check_output_file, plain_message
from ..model.params import TetherParams
from .cli import add_param_arguments, compile_first, flagged, param_type

#: default of --connect-timeout, s
CONNECT_TIMEOUT = 10.0


def _count(text: str, flag: str) -> int:
    """Number of values of an axis ('600,650' or 'start:stop:count'), without building them."""
    if text.count(":") == 2:
        count = text.split(":")[2].strip()
        if not count.isdigit() or int(count) < 1:
            raise ValueError(f"{flag}={text!r}: the count of start:stop:count must be an integer >= 1")
        return int(count)
    return sum(1 for x in text.split(",") if x.strip())


def _floats(text: str, flag: str = "--s0") -> list[float]:
    """'600,650' or '590:610:5' (start:stop:count, inclusive) as floats."""
    try:
        if text.count(":") == 2:
            a, b, _ = text.split(":")
            return [float(x) for x in np.linspace(float(a), float(b), _count(text, flag))]
        return [float(x) for x in text.split(",") if x.strip()]
    except ValueError:
        raise ValueError(f"{flag}={text!r} is not a list of numbers ('600,650' or 'start:stop:count')") from None


def add_arguments(parser) -> None:
    """Arguments of the ``sweep`` sub-command."""
    parser.add_argument("--s0", required=True, help="S0 values, m: '600,650' or 'start:stop:count'")
    add_param_arguments(parser, as_lists=True)
    parser.add_argument("--t-end", type=float, default=RUN_FIELDS["t_end"],
                        help=f"end time of every case, s (default {RUN_FIELDS['t_end']:g})")
    parser.add_argument("--dt-out", type=float, default=RUN_FIELDS["dt_out"],
                        help=f"output spacing, s (default {RUN_FIELDS['dt_out']:g})")
    parser.add_argument("--out", default=None,
                        help="JSON-lines file the cases are written to as they finish, and resumed from when it "
                             "exists (default: none, the table is only printed and nothing is kept)")
    parser.add_argument("--workers", type=int, default=2, help="processes of the local pool (default 2)")
    parser.add_argument("--scheduler", default=None, help="address of a dask scheduler to run on instead")
    parser.add_argument("--connect-timeout", type=float, default=CONNECT_TIMEOUT,
                        help=f"s to wait for --scheduler to answer (default {CONNECT_TIMEOUT:g})")
    parser.add_argument("--max-cases", type=int, default=MAX_CASES,
                        help=f"refuse a grid of more cases (default {MAX_CASES})")
    parser.add_argument("--fresh", action="store_true", help="discard earlier results in --out")
    parser.add_argument("--no-progress", action="store_true",
                        help="no progress on stderr (cases done and time left: a bar on a terminal, else a "
                             "line every 30 s)")


def _warn_one_line(message, category, filename, lineno, file=None, line=None):
    print(f"tetherlib sweep: warning: {message}", file=sys.stderr)


def _cases(args) -> list[dict]:
    """The grid of the arguments, its size checked before any case is built."""
    if args.max_cases < 1:
        raise ValueError(f"--max-cases={args.max_cases} must be >= 1")
    texts = {"S0": ("--s0", args.s0)} | {p.name: (p.flag, getattr(args, p.name)) for p in PARAMS}
    sizes = {name: _count(text, flag) for name, (flag, text) in texts.items()}
    for name, n in sizes.items():
        if n == 0:
            raise ValueError(f"{texts[name][0]}={texts[name][1]!r} has no value")
    total = math.prod(sizes.values())
    if total > args.max_cases:
        axes = " x ".join(f"{texts[k][0]} {n}" for k, n in sizes.items() if n > 1)
        raise ValueError(f"the sweep has {total:g} cases ({axes}), above --max-cases={args.max_cases}; "
                         "use fewer values or raise --max-cases")
    types = {p.name: param_type(p.name) for p in PARAMS}
    axes = {}
    for name, (flag, text) in texts.items():
        if name == "S0":
            continue
        try:
            # "None" (the list default of a field unset by default, e.g. --drive-speed) leaves it unset
            axes[name] = [None if x.strip() == "None" else types[name](x.strip()) for x in text.split(",") if x.strip()]
        except ValueError:
            raise ValueError(f"{flag}={text!r} is not a comma list of {types[name].__name__} values") from None
    return grid(max_cases=args.max_cases, S0=_floats(args.s0), **axes, t_end=args.t_end, dt_out=args.dt_out)


def _client(args):
    """The dask client of --scheduler, or None; one clear error if it does not answer."""
    if not args.scheduler:
        return None
    if not args.connect_timeout > 0:
        raise ValueError(f"--connect-timeout={args.connect_timeout} must be > 0 s")
    from distributed import Client

    try:
        return Client(args.scheduler, timeout=args.connect_timeout)
    except (OSError, TimeoutError, ValueError, TypeError) as err:
        raise ValueError(f"--scheduler={args.scheduler!r} did not answer within --connect-timeout="
                         f"{args.connect_timeout:g} s ({type(err).__name__}); is a dask scheduler running there?") from None


def run(args) -> int:
    """Run the ``sweep`` sub-command; prints one line per case and a summary."""
    with warnings.catch_warnings():
        warnings.showwarning = _warn_one_line
        try:
            if args.workers < 1:
                raise ValueError(f"--workers={args.workers} must be >= 1")
            cases = _cases(args)
            if args.out is not None:
                check_output_file(args.out, "--out")
            client = _client(args)
            if client is None:  # (a dask cluster's workers have caches of their own)
                compile_first("sweep")
            try:
                table = sweep(cases, out=args.out, executor=client, max_workers=args.workers,
                              progress=not args.no_progress, resume=not args.fresh)
            finally:
                if client is not None:
                    client.close()
        except (ValueError, SweepFileBusy) as err:
            print(f"tetherlib sweep: error: {flagged(err)}", file=sys.stderr)
            return 2
        except RuntimeError as err:
            print(f"tetherlib sweep: error: {plain_message(err)}", file=sys.stderr)
            return 1
        except KeyboardInterrupt:
            if args.out is None:
                print("tetherlib sweep: interrupted; nothing kept (give --out FILE to keep finished cases "
                      "and resume)", file=sys.stderr)
            else:
                kept = len(read_records(args.out))
                print(f"tetherlib sweep: interrupted; {kept} finished cases kept in {args.out}; "
                      "run the same command again to resume", file=sys.stderr)
            return 130
    models = [model_label(case) for case in cases]
    tw = max(len("tether"), *(len(t) for t, _ in models))
    dw = max(len(d) for _, d in models) if any(d for _, d in models) else 0  # a drive column if any
    drive = f"{'drive':{dw}s} " if dw else ""
    print(f"{'N':>5} {'tether':{tw}s} {drive}{'lumping':8s} {'crossing':8s} {'gravity':7s} {'S0 (m)':>9s}  "
          f"{'end':12s} {'t_final (s)':>11s} {'crossings':>9s}")
    for (tether, driven), r in zip(models, table):
        drive = f"{driven or 'none':{dw}s} " if dw else ""
        print(f"{r['n_particles']:5d} {tether:{tw}s} {drive}{r['lumping']:8s} {r['crossing']:8s} {r['gravity']:7s} "
              f"{r['S0']:9.3f}  {r['end']:12s} {r['t_final']:11.1f} {r['n_crossings']:9d}"
              f"{'  (reused)' if r['reused'] else ''} {r['error']}".rstrip())
    n_err, n_reused = int(np.sum(table["error"] != "")), int(np.sum(table["reused"]))
    kept = (f"results in {args.out}" + (f" ({n_reused} reused from it)" if n_reused else "")
            if args.out is not None else "results not kept (give --out FILE to keep them and to resume)")
    print(f"{len(table)} cases, {n_err} failed; {kept}")
    return 1 if n_err else 0


def model_label(case: dict) -> tuple[str, str]:
    """The model of a case in a few words: the tether (``rigid``, ``elastic EA=5e+04 zeta=0.02``, ``slack e=0.94``)
    and the drive (``""`` for the free crawler, ``speed 0.1 m/s``, ``force 0.01 N mu=0.1``)."""
    full = normalise_case(case)
    p = TetherParams(**{k: full[k] for k in PARAM_FIELDS})
    tether = "rigid"
    if p.tether == "elastic":
        tether = f"elastic EA={p.EA:.2g} zeta={p.zeta:g}"
    elif p.tether == "slack":
        tether = f"slack e={p.e:g}"
    if p.drive == "speed":
        stop = f" stop {p.stop_at:g} m" if p.stop_at is not None else ""
        return tether, f"speed {p.drive_speed:g} m/s ramp {p.drive_ramp:g} s{stop}"
    if p.drive == "force":
        return tether, f"force {p.drive_force:g} N mu={p.friction:g} c={p.friction_viscous:g}"
    return tether, ""
