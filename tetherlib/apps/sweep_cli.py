"""Command line of ``python -m tetherlib sweep``; the implementation is ``tetherlib.sweeps``.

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
    parser.add_argument("--s0", required=True, help="S0 values, m: '600,650' or 'start:stop:count'")
    parser.add_argument("--particles", default="101", help="N values: '6,11,101'")
    parser.add_argument("--lumping", default="paper", help="'paper', 'conserve' or both 'paper,conserve'")
    parser.add_argument("--crossing", default="elastic", help="'elastic', 'plastic', 'paper' (comma list)")
    parser.add_argument("--gravity", default="exact", help="'exact' or 'linear' (comma list)")
    parser.add_argument("--t-end", type=float, default=20000.0, help="s")
    parser.add_argument("--dt-out", type=float, default=50.0, help="s")
    parser.add_argument("--out", default="results/sweep.jsonl", help="JSON-lines output (resumed if it exists)")
    parser.add_argument("--workers", type=int, default=2, help="processes of the local pool")
    parser.add_argument("--scheduler", default=None, help="address of a dask scheduler to run on instead")
    parser.add_argument("--fresh", action="store_true", help="discard earlier results in --out")
    parser.add_argument("--no-progress", action="store_true")


def run(args) -> int:
    """Run the ``sweep`` sub-command; prints one line per case and a summary."""
    import numpy as np

    from .sweeps import grid, read_records, sweep

    try:
        try:
            s0s = _floats(args.s0)
        except ValueError:
            raise ValueError(f"--s0={args.s0!r} is not a list of numbers ('600,650' or 'start:stop:count')") from None
        try:
            ns = [int(x) for x in args.particles.split(",")]
        except ValueError:
            raise ValueError(f"--particles={args.particles!r} is not a list of integers ('6,101')") from None
        cases = grid(S0=s0s, n_particles=ns,
                     lumping=args.lumping.split(","), crossing=args.crossing.split(","),
                     gravity=args.gravity.split(","), t_end=args.t_end, dt_out=args.dt_out)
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
