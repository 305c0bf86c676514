"""Command line: ``python -m tetherlib simulate|app|bench|reproduce|sweep|ensemble|params ...``.

Bad arguments exit with status 2 and one line naming the problem (no traceback), before
anything runs: ``simulate`` checks the parameters, the memory the output and the JSON samples
would take (``--max-output-gib``) and ``--out`` (missing folders are created). Status 1: the run
failed (its partial result is still reported and saved), a number came out non-finite (null in
the JSON, named in its ``error``), or ``--out`` could not be written. Ctrl-C: status 130, one
line, the partial result written to ``--out`` when given.
"""
from __future__ import annotations

import argparse
import importlib
import math
import os
import sys
import time

from ..model import options as opt
from ..model.declare import GROUPS, PARAM, PARAMS, Param
from ..model.initial import check_s0
from ..model.outputs import check_output_file, dumps_finite, plain_message
from ..model.param_docs import interval
from ..model.params import TetherParams, _check_positive
from ..model.result import SimulationError, SimulationInterrupted
from ..model.simulate import MAX_OUTPUT_BYTES, output_bytes, simulate
from .run_report import json_report, text_report

#: sub-commands provided by other modules: name -> (module, help). Each module has
#: ``add_arguments(parser)`` and ``run(args) -> int`` and is cheap to import.
EXTERNAL = {
    "app": ("tetherlib.apps.app", "serve the explorer as a web app (Voila) on 127.0.0.1"),
    "bench": ("tetherlib.apps.bench", "measure right-hand-side and whole-run costs"),
    "docs": ("tetherlib.apps.site", "build the documentation site (Sphinx) from the executed notebooks"),
    "reproduce": ("tetherlib.apps.reproduce", "run every notebook headless, write figures and the documentation site"),
    "sweep": ("tetherlib.apps.sweep_cli", "run a grid of cases (S0, N, ...) on a process pool or Dask"),
    "ensemble": ("tetherlib.apps.ensemble_cli", "twin runs with tiny perturbations of the start: arrival "
                 "distributions"),
    "compile": ("tetherlib.apps.precompile", "compile the numba kernels ahead of the first run, on two processes"),
    "params": ("tetherlib.apps.params_cli", "print, write or check the parameter table (docs/parameters.md)"),
}

#: TetherParams field -> (flag, help), from the declaration (``tetherlib.model.declare``)
PARAM_FLAGS = {p.name: (p.flag, p.help) for p in PARAMS}

#: the top-level help's description (plain text: argparse prints it as it is)
DESCRIPTION = ("tetherlib: a flexible space tether with a crawler mass (Fujii et al.). Sub-commands: "
               f"{', '.join(['simulate', *EXTERNAL])}; 'python -m tetherlib COMMAND --help' for each.")


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # one line, status 2, no usage dump
        self.exit(2, f"{self.prog}: error: {message}\n")


def param_help(p: Param, as_lists: bool = False) -> str:
    """A flag's help from the declaration: what it is, the unit, the range, the default, and the
    model it belongs to."""
    parts = [interval(p)] if p.kind != "choice" else ([", ".join(p.choices)] if as_lists else [])
    if p.default is not None:
        parts.append(f"default {p.default if isinstance(p.default, (str, bool)) else format(p.default, '.12g')}")
    elif p.unset is not None:
        parts.append(f"default {p.unset:g} ({p.unset_from})")
    elif p.unset_from:
        parts.append(f"default: {p.unset_from}")
    if p.when is not None:
        parts.append(f"{'needed' if p.needed else 'only'} with {p.when.flags()}")
    text = f"{p.help}{f', {p.unit}' if p.unit else ''} ({'; '.join(parts)})" + ("; a comma list" if as_lists else "")
    return text.replace("%", "%%")


def add_param_arguments(p: argparse.ArgumentParser, as_lists: bool = False) -> None:
    """One flag per ``TetherParams`` field, in one argument group per group of the declaration
    (``tetherlib.model.declare``): its help, choices, type and default from there.

    ``as_lists``: the flags take comma-separated lists (for sweeps), parsed by the caller.
    """
    for group in GROUPS:
        g = p.add_argument_group(f"{group} parameters")
        for param in (q for q in PARAMS if q.group == group):
            kw = {"dest": param.name, "help": param_help(param, as_lists)}
            if param.kind == "real" or param.kind == "int":
                kw["metavar"] = param.label.split()[-1].upper() if param.label else param.name.upper()
            if as_lists:
                g.add_argument(param.flag, default=str(param.default), **kw)
            elif param.kind == "choice":
                g.add_argument(param.flag, choices=list(param.choices), default=param.default, **kw)
            else:
                g.add_argument(param.flag, type=param_type(param.name), default=param.default, **kw)


def param_type(name: str) -> type:
    """The type a flag's value is parsed as: int, float, or str for an option."""
    return {"int": int, "real": float, "choice": str, "bool": _bool}[PARAM[name].kind]


def _bool(text: str) -> bool:
    """A flag's True/False: true, false, on, off, yes, no, 1, 0 (any case)."""
    t = str(text).strip().lower()
    if t in ("true", "on", "yes", "1"):
        return True
    if t in ("false", "off", "no", "0"):
        return False
    raise argparse.ArgumentTypeError(f"{text!r} is not true or false")


def params_of(args) -> TetherParams:
    """The ``TetherParams`` of parsed arguments (every declared field has its flag)."""
    return TetherParams(**{name: getattr(args, name) for name in PARAM})


def _simulate_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--s0", type=float, required=True, help="crawler's initial arc length from the mother, m")
    add_param_arguments(p)
    p.add_argument("--t-end", type=float, default=opt.T_END, help=f"s (default {opt.T_END:g})")
    p.add_argument("--dt-out", type=float, default=opt.DT_OUT, help=f"output grid spacing, s (default {opt.DT_OUT:g})")
    p.add_argument("--sample-every", type=float, default=500.0, help="spacing of the JSON samples, s (default 500)")
    p.add_argument("--out", default=None,
                   help="write the full result to this file: netCDF-4 if it ends in .nc (xarray's layout), "
                        "else .npz (appended if missing); folders are created; read it back with "
                        "tetherlib.load(path)")
    p.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    p.add_argument("--no-progress", action="store_true",
                   help="no progress bar (it is shown on stderr only when stderr is a terminal)")
    p.add_argument("--max-output-gib", type=float, default=MAX_OUTPUT_BYTES / 2**30,
                   help=f"refuse a run whose output would take more memory, GiB (default {MAX_OUTPUT_BYTES / 2**30:g})")


#: memory one JSON sample takes while the output is made, bytes (its dict, the clean copy and
#: the text; measured ~1.6 kB), for the size check before the run
JSON_SAMPLE_BYTES = 2048


#: run fields of the API as the flags that set them, for messages
_RUN_FLAGS = {"S0": "--s0", "t_end": "--t-end", "dt_out": "--dt-out"}


def flagged(message) -> str:
    """An error for a shell user: one line, without the API's ``.result`` pointer, and prefixed
    with the flag when it starts with a model field (``--particles: n_particles=1 must be ...``)."""
    text = plain_message(message)
    flags = {**_RUN_FLAGS, **{name: flag for name, (flag, _) in PARAM_FLAGS.items()}}
    name = text.split("=", 1)[0]
    return f"{flags[name]}: {text}" if name in flags else text


def _error(message) -> int:
    print(f"tetherlib simulate: error: {flagged(message)}", file=sys.stderr)
    return 2


def _check_run(args):
    """Every check of a simulate command before it runs: (params, output spacing, size limit).

    The output grid is refined so that every JSON sample falls on it; its size and that of
    the JSON samples are estimated here, before anything is allocated.
    """
    for flag, value in (("--t-end", args.t_end), ("--dt-out", args.dt_out), ("--sample-every", args.sample_every),
                        ("--max-output-gib", args.max_output_gib)):
        if not (value > 0 and math.isfinite(value)):
            raise ValueError(f"{flag}={value} must be a finite number > 0")
    params = params_of(args)
    check_s0(params, args.s0)
    t_end = _check_positive("t_end", args.t_end)
    every, dt = args.sample_every, args.dt_out
    if every < t_end and every / dt < 1e15:  # else only t = 0 and the end are sampled: exact already
        dt = every / max(1, math.ceil(every / dt - 1e-9))
    limit = args.max_output_gib * 2**30
    need = output_bytes(params.n_particles, t_end, dt) if t_end / dt < 1e15 else math.inf
    n_json = t_end / every + 2.0 if args.json else 0.0
    need += n_json * JSON_SAMPLE_BYTES
    if need > limit:
        refined = f" (refined from --dt-out={args.dt_out:g} s to fall on --sample-every={every:g} s)" if dt < args.dt_out else ""
        js = f" and {n_json:.3g} JSON samples (--sample-every={every:g} s)" if args.json else ""
        size = f"~{need / 2**30:.3g} GiB" if need < 2**80 else "an unbounded amount of memory"
        raise ValueError(f"--t-end={t_end:g} s at an output spacing of {dt:g} s{refined} with --particles="
                         f"{params.n_particles}{js} needs {size}, above --max-output-gib="
                         f"{args.max_output_gib:g}; lower --t-end or --particles, raise --dt-out or "
                         "--sample-every, or raise --max-output-gib")
    out = None if args.out is None else check_output_file(
        args.out, "--out", ".nc" if str(args.out).endswith(".nc") else ".npz")
    return params, dt, limit, out


def compile_first(command: str) -> dict | None:
    """Compile every kernel on two processes (``python -m tetherlib compile``) before the first run
    of a command, when this process found numba's cache empty or dropped it (``tetherlib.core.CACHE_NOTE``).

    Otherwise the run compiles the kernels itself, in its own process: a first ``simulate`` in a
    fresh clone took 230 s on one core of this 2-core machine, and 130 s with the compile ahead on
    two (``benchmarks/RESULTS.md``); a sweep's or an ensemble's workers would each compile them all,
    side by side. Called after the command's checks, so that bad input is refused at
    once. A compile that fails leaves the run to compile what it needs, as it would have. Returns
    ``compile_kernels``'s stats, or None when nothing was done.
    """
    from .. import core

    if core.CACHE_NOTE is None:
        return None
    core.CACHE_NOTE = None  # once per process
    from . import precompile

    jobs = 2 if (os.cpu_count() or 1) >= 2 else 1
    print(f"tetherlib {command}: compiling the kernels first, once, on {jobs} process{'es' if jobs > 1 else ''} "
          "(python -m tetherlib compile)", file=sys.stderr, flush=True)
    try:
        stats = precompile.compile_kernels(jobs=jobs)
    except (OSError, ValueError, RuntimeError) as err:
        print(f"tetherlib {command}: the compile ahead failed ({plain_message(err)}); the run compiles the "
              "kernels it needs itself", file=sys.stderr)
        return None
    print(f"tetherlib {command}: {precompile.summary(stats)}", file=sys.stderr)
    return stats


def _save(res, out) -> str | None:
    """Write the result to ``out`` (checked before the run); the error text if that failed."""
    try:
        res.save(out)
    except (OSError, ValueError) as err:
        return f"could not write --out={str(out)!r}: {err}"
    return None


def _run_simulate(args) -> int:
    try:
        params, dt_out, limit, out = _check_run(args)
    except ValueError as err:
        return _error(err)
    # a bar over simulated time with the time left, for a person at a terminal only: a log file
    # or a pipe would get a carriage-return animation
    progress = not args.no_progress and sys.stderr.isatty()
    compile_first("simulate")
    t0 = time.perf_counter()
    try:
        res = simulate(params, args.s0, t_end=args.t_end, dt_out=dt_out, max_output_bytes=limit, progress=progress)
        failed = None
    except SimulationError as err:
        res, failed = err.result, plain_message(err)
        if res is None:  # nothing computed: nothing to report or save
            print(f"tetherlib simulate: error: {failed}", file=sys.stderr)
            return 1
    except SimulationInterrupted as err:
        res = err.result
        kept = "nothing saved (give --out to keep the partial result)"
        if out is not None and res is not None:
            problem = _save(res, out)
            kept = problem or f"the partial result ({res.t.size} samples) is in {out}"
        at = f" at t = {res.t_final:.1f} s" if res is not None else ""
        print(f"tetherlib simulate: interrupted{at}; {kept}", file=sys.stderr)
        return 130
    except ValueError as err:
        return _error(err)
    wall = time.perf_counter() - t0
    problem = None if out is None else _save(res, out)
    text, d, error = json_report(res, args, params, wall, failed)
    if args.json:
        print(text)
    else:
        print(text_report(res, d, wall, error))
    if problem:
        print(f"tetherlib simulate: error: {problem}", file=sys.stderr)
    elif out is not None:  # on stderr with --json, so that stdout stays one JSON object
        print(f"tetherlib simulate: wrote {out} ({res.t.size} samples; tetherlib.load to read it)",
              file=sys.stderr if args.json else sys.stdout)
    return 1 if error or problem else 0


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="tetherlib", description=DESCRIPTION)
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
    """Run the command line; returns the exit status (130 after Ctrl-C, with one line; 141 when
    the reader of stdout went away, e.g. ``| head``, without a traceback)."""
    try:
        args = build_parser().parse_args(argv)
        return int(args.run(args) or 0)
    except KeyboardInterrupt:
        print("tetherlib: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        # stdout's reader has gone: point stdout at /dev/null so that the flush at exit is quiet
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 141
