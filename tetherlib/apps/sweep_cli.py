"""Command line of ``python -m tetherlib sweep``; the implementation is ``tetherlib.analysis.sweeps``.

Cheap to import: numpy and the simulator are imported when the command runs.
"""
from __future__ import annotations

import sys


def _floats(text: str) -> list[float]:
    """'600,650' or '590:610:5' (start:stop:count, inclusive) as floats."""
    import numpy as np

    if text.count(":") == 2:
        a, b, c = text.split(":")
        return [float(x) for x in np.linspace(float(a), float(b), int(c))]
    return [float(x) for x in text.split(",") if x.strip()]


def add_arguments(parser) -> None:
    """Arguments of the ``sweep`` sub-command."""
    from ..analysis.sweeps import RUN_FIELDS
    from .cli import add_param_arguments

    parser.add_argument("--s0", required=True, help="S0 values, m: '600,650' or 'start:stop:count'")
    add_param_arguments(parser, as_lists=True)
    parser.add_argument("--t-end", type=float, default=RUN_FIELDS["t_end"], help="s")
    parser.add_argument("--dt-out", type=float, default=RUN_FIELDS["dt_out"], help="s")
    parser.add_argument("--out", default="results/sweep.jsonl", help="JSON-lines output (resumed if it exists)")
    parser.add_argument("--workers", type=int, default=2, help="processes of the local pool")
    parser.add_argument("--scheduler", default=None, help="address of a dask scheduler to run on instead")
    parser.add_argument("--fresh", action="store_true", help="discard earlier results in --out")
    parser.add_argument("--no-progress", action="store_true")


def run(args) -> int:
    """Run the ``sweep`` sub-command; prints one line per case and a summary."""
    import numpy as np

    from dataclasses import fields

    from ..analysis.sweeps import grid, read_records, sweep
    from ..model.params import TetherParams
    from .cli import PARAM_FLAGS

    types = {f.name: type(f.default) for f in fields(TetherParams) if f.init}
    try:
        try:
            s0s = _floats(args.s0)
        except ValueError:
            raise ValueError(f"--s0={args.s0!r} is not a list of numbers ('600,650' or 'start:stop:count')") from None
        axes = {}
        for name, (flag, _) in PARAM_FLAGS.items():
            text = getattr(args, name)
            try:
                axes[name] = [types[name](x.strip()) for x in text.split(",") if x.strip()]
            except ValueError:
                raise ValueError(f"{flag}={text!r} is not a comma list of {types[name].__name__} values") from None
        cases = grid(S0=s0s, **axes, t_end=args.t_end, dt_out=args.dt_out)
        client = None
        if args.scheduler:
            from distributed import Client
            client = Client(args.scheduler)
        try:
            table = sweep(cases, out=args.out, executor=client, max_workers=args.workers,
                          progress=not args.no_progress, resume=not args.fresh)
        finally:
            if client is not None:
                client.close()
    except ValueError as err:
        print(f"tetherlib sweep: error: {err}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        kept = len(read_records(args.out))
        print(f"tetherlib sweep: interrupted; {kept} finished cases kept in {args.out}; "
              "run the same command again to resume", file=sys.stderr)
        return 130
    for r in table:
        print(f"N={r['n_particles']:4d} {r['lumping']:8s} {r['crossing']:8s} {r['gravity']:6s} "
              f"S0={r['S0']:9.3f} -> {r['end']:12s} t={r['t_final']:9.1f} s "
              f"crossings={r['n_crossings']:4d} {r['error']}")
    n_err = int(np.sum(table["error"] != ""))
    print(f"{len(table)} cases, {n_err} failed; results in {args.out}")
    return 1 if n_err else 0
