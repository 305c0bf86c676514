"""Command line of ``python -m tetherlib ensemble``; the implementation is ``tetherlib.analysis.ensemble``.

``python -m tetherlib ensemble --particles 101 --s0 600 --members 64 --perturb 1e-6 [any simulate
flag] [--json]``: twin runs of one case, member i started with its own perturbation (``--kind``
s0 in m, speed in m/s, state in m; ``--seed``). Everything is checked before a member runs (the
model's flags, --members, --perturb, --out, the scheduler); a refusal is one line naming the flag,
its value and what is allowed (status 2). With ``--out`` finished members are kept as they finish
and the same command resumes. Prints the members' ends, the fraction reaching each end body, the
arrival-time quantiles (5/25/50/75/95 %) and the first-within-100 m spread; ``--json``: one JSON
object with the summary and one record per member. Status 0: every member ran, 1: some failed,
2: refused, 130: Ctrl-C (finished members kept in --out).
"""
from __future__ import annotations

import sys
import warnings

import numpy as np

from ..analysis import ensemble as ens
from ..analysis.ensemble_summary import records, summarise, text
from ..analysis.sweeps import SweepFileBusy, read_records
from ..model import options as opt
from ..model.outputs import check_output_file, dumps_finite, plain_message
from .cli import add_param_arguments, compile_first, flagged, params_of
from .sweep_cli import CONNECT_TIMEOUT, _client

#: ensemble() argument -> flag, for messages
_FLAGS = {"members": "--members", "perturb": "--perturb", "kind": "--kind", "seed": "--seed",
          "out": "--out", "max_steps": "--max-steps", "t_end": "--t-end", "dt_out": "--dt-out", "rtol": "--rtol"}


def add_arguments(parser) -> None:
    """Arguments of the ``ensemble`` sub-command (the model's flags are simulate's)."""
    parser.add_argument("--s0", type=float, required=True, help="crawler's nominal start, m from the mother")
    add_param_arguments(parser)
    parser.add_argument("--members", type=int, default=64, help=f"number of members, 1 ... {ens.MAX_MEMBERS} "
                        "(default 64)")
    parser.add_argument("--perturb", type=float, default=1e-6,
                        help="size of the perturbation, m (--kind s0, state) or m/s (speed) (default 1e-6)")
    parser.add_argument("--kind", choices=ens.KINDS, default="s0",
                        help="what is perturbed: s0 (start, m), speed (crawler's initial speed, m/s), state "
                             "(along-track offsets of the particles, m) (default s0)")
    parser.add_argument("--seed", type=int, default=0, help="seed of the members' draws (default 0)")
    parser.add_argument("--t-end", type=float, default=opt.T_END, help=f"s (default {opt.T_END:g})")
    parser.add_argument("--dt-out", type=float, default=50.0, help="output spacing, s (default 50; event times "
                        "come from the dense output)")
    parser.add_argument("--rtol", type=float, default=opt.RTOL, help=f"integrator tolerance (default {opt.RTOL:g})")
    parser.add_argument("--max-steps", type=int, default=ens.MAX_STEPS,
                        help=f"step budget of every member; a member that uses it up is failed (default {ens.MAX_STEPS})")
    parser.add_argument("--out", default=None, help="JSON-lines file the members are written to as they finish, "
                        "and resumed from when it exists (default: none)")
    parser.add_argument("--workers", type=int, default=2, help="processes of the local pool (default 2)")
    parser.add_argument("--scheduler", default=None, help="address of a dask scheduler to run on instead")
    parser.add_argument("--connect-timeout", type=float, default=CONNECT_TIMEOUT,
                        help=f"s to wait for --scheduler to answer (default {CONNECT_TIMEOUT:g})")
    parser.add_argument("--fresh", action="store_true", help="discard earlier members in --out")
    parser.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    parser.add_argument("--no-progress", action="store_true", help="no progress on stderr")


def _message(err) -> str:
    msg = flagged(err)
    name = msg.split("=", 1)[0]
    return f"{_FLAGS[name]}: {msg}" if name in _FLAGS else msg


def run(args) -> int:
    """Run the ``ensemble`` sub-command."""
    with warnings.catch_warnings():
        warnings.simplefilter("always")
        try:
            if args.workers < 1:
                raise ValueError(f"--workers={args.workers} must be >= 1")
            params = params_of(args)
            ens.member_cases(params, args.s0, args.members, args.perturb, args.kind, args.seed,
                             args.t_end, args.dt_out, args.rtol, max_steps=args.max_steps)  # every check, before anything runs
            if args.out is not None:
                check_output_file(args.out, "--out")
            client = _client(args)
            if client is None:  # (a dask cluster's workers have caches of their own)
                compile_first("ensemble")
            try:
                table = ens.ensemble(params, args.s0, args.members, args.perturb, args.kind, args.seed,
                                     t_end=args.t_end, dt_out=args.dt_out, rtol=args.rtol,
                                     max_steps=args.max_steps, out=args.out,
                                     executor=client, max_workers=args.workers, progress=not args.no_progress,
                                     resume=not args.fresh)
            finally:
                if client is not None:
                    client.close()
        except (ValueError, SweepFileBusy) as err:
            print(f"tetherlib ensemble: error: {_message(err)}", file=sys.stderr)
            return 2
        except RuntimeError as err:
            print(f"tetherlib ensemble: error: {plain_message(err)}", file=sys.stderr)
            return 1
        except KeyboardInterrupt:
            kept = (f"{len(read_records(args.out))} finished members kept in {args.out}; run the same command "
                    "again to resume") if args.out else "nothing kept (give --out FILE to keep finished members)"
            print(f"tetherlib ensemble: interrupted; {kept}", file=sys.stderr)
            return 130
    summary = summarise(table)
    n_failed = summary["ends"]["failed"]
    if args.json:
        print(dumps_finite({"summary": summary, "members": records(table)})[0])
    else:
        print(text(summary, digits=1))
        reused = int(np.sum(table["reused"]))
        print(f"results in {args.out}" + (f" ({reused} members reused from it)" if reused else "")
              if args.out else "results not kept (give --out FILE to keep them and to resume)")
    return 1 if n_failed else 0
