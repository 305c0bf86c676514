"""Parameter sweeps: a grid of cases run through an executor, results kept as they finish.

A *case* is a dict of ``TetherParams`` fields plus ``S0`` and ``t_end`` (and optionally
``dt_out``, ``rtol``, ``atol``). Each finished case is appended as one JSON line to the output
``.jsonl`` file, keyed by a stable case id (a hash of the case), so that a sweep interrupted
midway keeps what it finished and a rerun with the same output file only runs the rest.

The executor is anything with ``submit(fn, *args)`` returning futures: a
``concurrent.futures.ProcessPoolExecutor`` by default, or a ``dask.distributed.Client`` (the
same code then runs on a Dask cluster). Heavy imports (dask, tqdm) happen inside functions.
"""
from __future__ import annotations

import hashlib
import itertools
import json
import math
import os
import sys
import time
from dataclasses import fields
from pathlib import Path

import numpy as np

from ..model import options as opt
from ..model.params import TetherParams

PARAM_FIELDS = tuple(f.name for f in fields(TetherParams) if f.init)
#: run fields of a case and their defaults (a sweep keeps a coarser output grid than simulate)
RUN_FIELDS = {"S0": None, "t_end": opt.T_END, "dt_out": 50.0, "rtol": opt.RTOL, "atol": opt.ATOL}
#: version of the record layout (the keys a record holds); bump it when they change
RECORD_LAYOUT = 2
#: (name, numpy dtype) of every column of the result table, case fields first
OUTPUT_COLUMNS = [
    ("end", "U12"), ("arrival_time", "f8"), ("t_final", "f8"), ("n_crossings", "i8"),
    ("energy_drift", "f8"), ("angular_momentum_drift", "f8"), ("max_residual", "f8"),
    ("min_tension", "f8"), ("neutral_point", "f8"), ("t_within_100m", "f8"), ("wall_time", "f8"), ("error", "U200"),
]
_DEFAULTS = TetherParams().as_dict()


def grid(**axes) -> list[dict]:
    """All combinations of the given axes (each a value or a list of values) as case dicts.

    >>> grid(n_particles=[6, 11], S0=600.0)  # two cases
    """
    names = list(axes)
    values = [v if isinstance(v, (list, tuple, np.ndarray)) else [v] for v in axes.values()]
    return [dict(zip(names, (x.item() if isinstance(x, np.generic) else x for x in combo)))
            for combo in itertools.product(*values)]


def normalise_case(case) -> dict:
    """A complete, validated case (every field filled in); ValueError for a bad case."""
    if not isinstance(case, dict):
        raise ValueError(f"case={case!r} is not a dict; give a dict of TetherParams fields, S0 and t_end")
    unknown = set(case) - set(PARAM_FIELDS) - set(RUN_FIELDS)
    if unknown:
        raise ValueError(f"case field(s) {sorted(unknown)} not allowed; allowed: "
                         f"{', '.join(PARAM_FIELDS + tuple(RUN_FIELDS))}")
    full = {k: case.get(k, _DEFAULTS[k]) for k in PARAM_FIELDS}
    params = TetherParams(**full)  # validates, names the bad field
    full = params.as_dict()
    for k, default in RUN_FIELDS.items():
        full[k] = case.get(k, default)
    from ..model.initial import check_s0
    from ..model.params import _check_positive
    full["S0"] = None if full["S0"] is None else check_s0(params, full["S0"])
    for k in ("t_end", "dt_out", "rtol", "atol"):
        full[k] = _check_positive(k, full[k])
    return full


#: the packages whose source decides a record's numbers: the kernels and the model layer, and
#: this module (it computes the record)
_RECORD_SOURCES = ("core", "model")


def code_fingerprint() -> str:
    """12-hex-digit hash of the source that makes a record and of the record layout.

    Every ``.py`` file of ``tetherlib.core`` and ``tetherlib.model`` and this module, by
    relative path and content, plus ``RECORD_LAYOUT``: a stored record made by other code or
    in another layout is not resumed.
    """
    h = hashlib.sha1(f"layout {RECORD_LAYOUT}\n".encode())
    pkg = Path(__file__).resolve().parent.parent
    files = sorted(f for d in _RECORD_SOURCES for f in (pkg / d).rglob("*.py"))
    for f in files + [Path(__file__).resolve()]:
        h.update(str(f.relative_to(pkg)).encode() + b"\0" + f.read_bytes())
    return h.hexdigest()[:12]


def case_id(case: dict) -> str:
    """Stable 16-hex-digit id of a (normalised) case: the same physics gives the same id."""
    text = json.dumps({k: case[k] for k in sorted(case)}, sort_keys=True, default=float)
    return hashlib.sha1(text.encode()).hexdigest()[:16]


def run_case(case: dict) -> dict:
    """Run one normalised case (in a worker) and return its flat record; never raises."""
    from ..model.result import SimulationError
    from ..model.simulate import simulate

    rec = dict(case)
    rec["case_id"] = case_id(case)
    rec["code"] = code_fingerprint()
    params = TetherParams(**{k: case[k] for k in PARAM_FIELDS})
    t0 = time.perf_counter()
    res, err = None, ""
    try:
        res = simulate(params, case["S0"], t_end=case["t_end"], dt_out=case["dt_out"],
                       rtol=case["rtol"], atol=case["atol"])
    except SimulationError as exc:
        res, err = exc.result, str(exc)
    except Exception as exc:  # a record, not a crash: the sweep goes on
        err = f"{type(exc).__name__}: {exc}"
    rec["wall_time"] = time.perf_counter() - t0
    rec["error"] = err[:200]
    rec["neutral_point"] = params.neutral_point
    if res is None:
        rec.update(end="failed", arrival_time=math.nan, t_final=math.nan, n_crossings=-1,
                   t_within_100m=math.nan,
                   energy_drift=math.nan, angular_momentum_drift=math.nan,
                   max_residual=math.nan, min_tension=math.nan)
        return rec
    rec.update(end="failed" if err else res.end,
               arrival_time=math.nan if res.arrival_time is None else float(res.arrival_time),
               t_final=float(res.t_final), n_crossings=int(res.n_crossings),
               energy_drift=float(res.energy_drift),
               angular_momentum_drift=float(res.angular_momentum_drift),
               max_residual=float(res.max_residual), min_tension=float(res.min_tension))
    # first time within 100 m of the end body the crawler heads for: well-conditioned where the
    # arrival itself is not (the late phase near an end body is chaotic)
    rec["t_within_100m"] = math.nan
    if case["S0"] is not None:
        t100 = res.time_within(100.0)
        rec["t_within_100m"] = math.nan if t100 is None else float(t100)
    return rec


def read_records(path) -> list[dict]:
    """Records of a sweep's ``.jsonl`` file; a torn last line (interrupted write) is skipped."""
    path = Path(path)
    if not path.exists():
        return []
    out = []
    with open(path) as fh:
        for line in fh:
            try:
                out.append(json.loads(line))
            except json.JSONDecodeError:
                continue
    return out


def to_table(records: list[dict]) -> np.ndarray:
    """Records as a structured numpy array (one row per case; NaN for missing numbers)."""
    cols = [("case_id", "U16")]
    for k in PARAM_FIELDS:
        cols.append((k, "U12" if isinstance(_DEFAULTS[k], str) else
                     ("i8" if k == "n_particles" else "f8")))
    cols += [(k, "f8") for k in RUN_FIELDS] + OUTPUT_COLUMNS
    table = np.zeros(len(records), dtype=cols)
    for i, rec in enumerate(records):
        for name, dt in cols:
            v = rec.get(name)
            if v is None:
                v = math.nan if dt == "f8" else (-1 if dt == "i8" else "")
            table[name][i] = v
    return table


def _as_completed(executor, futures):
    if type(executor).__module__.split(".")[0] == "distributed":
        from distributed import as_completed
        return as_completed(futures)
    from concurrent.futures import as_completed
    return as_completed(futures)


def sweep(cases, out="results/sweep.jsonl", executor=None, *, max_workers: int = 2,
          progress: bool = True, resume: bool = True, retry_failed: bool = False) -> np.ndarray:
    """Run every case of a grid on an executor and return the table of all of them.

    Parameters
    ----------
    cases : list of dict
        Each a dict of TetherParams fields plus ``S0`` (m), ``t_end`` (s) and optionally
        ``dt_out`` (s), ``rtol``, ``atol``; missing fields take Table 1 defaults. See ``grid``.
    out : str or Path or None
        JSON-lines file the records are appended to as cases finish (None: keep nothing).
    executor : Executor or dask.distributed.Client or None
        Anything whose ``submit`` returns futures. None: a local process pool of
        ``max_workers`` processes, shut down at the end. ``"serial"``: run in this process.
    max_workers : int
        Processes of the default pool (>= 1).
    progress : bool
        Show a tqdm progress bar over cases.
    resume : bool
        Skip cases whose id is already in ``out`` (a rerun after an interruption), if the
        stored record was made by the same simulator source (``code_fingerprint``).
    retry_failed : bool
        With ``resume``, run again cases whose stored record has an error.

    Returns
    -------
    numpy structured array
        One row per requested case, in the order of ``cases`` (columns: ``to_table``).
    """
    if isinstance(cases, dict):
        cases = [cases]
    if not isinstance(cases, (list, tuple)) or not cases:
        raise ValueError(f"cases={cases!r}: give a non-empty list of case dicts")
    if isinstance(max_workers, bool) or not isinstance(max_workers, int) or max_workers < 1:
        raise ValueError(f"max_workers={max_workers!r} must be an integer >= 1")
    if executor is not None and executor != "serial" and not hasattr(executor, "submit"):
        raise ValueError(f"executor={executor!r} has no submit(); give an Executor, a dask Client, "
                         "'serial' or None")
    norm = [normalise_case(c) for c in cases]
    ids = [case_id(c) for c in norm]
    done: dict[str, dict] = {}
    if out is not None:
        out = Path(out)
        out.parent.mkdir(parents=True, exist_ok=True)
        if resume and out.exists() and out.stat().st_size:
            with open(out, "rb+") as fh:  # end a line torn by an interruption
                fh.seek(-1, os.SEEK_END)
                if fh.read(1) != b"\n":
                    fh.write(b"\n")
        if resume:
            code = code_fingerprint()
            for rec in read_records(out):
                if (retry_failed and rec.get("error")) or rec.get("code") != code:
                    continue
                done[rec["case_id"]] = rec
        elif out.exists():
            out.unlink()
    todo = {}
    for cid, c in zip(ids, norm):
        if cid not in done:
            todo.setdefault(cid, c)
    bar = None
    if progress:
        from tqdm.auto import tqdm
        bar = tqdm(total=len(set(ids)), initial=len(set(ids)) - len(todo), unit="case",
                   desc="sweep", file=sys.stderr)

    def keep(rec):
        done[rec["case_id"]] = rec
        if out is not None:
            with open(out, "a") as fh:
                fh.write(json.dumps(rec) + "\n")
                fh.flush()
                os.fsync(fh.fileno())
        if bar is not None:
            bar.update(1)

    own = None
    try:
        if todo and executor == "serial":
            for c in todo.values():
                keep(run_case(c))
        elif todo:
            if executor is None:
                from concurrent.futures import ProcessPoolExecutor
                own = executor = ProcessPoolExecutor(max_workers=max_workers)
            futures = [executor.submit(run_case, c) for c in todo.values()]
            try:
                for fut in _as_completed(executor, futures):
                    keep(fut.result())
            except BaseException:
                for fut in futures:
                    fut.cancel()
                raise
    finally:
        if own is not None:
            own.shutdown(wait=True, cancel_futures=True)
        if bar is not None:
            bar.close()
    return to_table([done[cid] for cid in ids])
