"""Parameter sweeps: a grid of cases run through an executor, results kept as they finish.

A *case* is a dict of ``TetherParams`` fields plus ``S0`` and ``t_end`` (and optionally
``dt_out``, ``rtol``, ``atol``). Each finished case is appended as one JSON line to the output
``.jsonl`` file, keyed by a stable case id (a hash of the case), so that a sweep interrupted
midway keeps what it finished and a rerun with the same output file only runs the rest. The
file is read tolerating any line and written under a lock (``tetherlib.analysis.sweep_files``):
a second sweep on the same file refuses with ``SweepFileBusy``. Records hold no NaN: a number
that does not apply (no arrival) is null, and a non-finite result is null and named in ``error``.

The executor is anything with ``submit(fn, *args)`` returning futures: a local process pool by
default (``tetherlib.analysis.sweep_pool``: its workers end with the sweep, and a killed worker
costs one case, retried once alone, not the sweep), or a ``dask.distributed.Client`` (the same
code then runs on a Dask cluster). Heavy imports (dask, tqdm) happen inside functions.
"""
from __future__ import annotations

import hashlib
import itertools
import json
import math
import time
from pathlib import Path

import numpy as np

from ..model import options as opt
from ..model.declare import NAMES, PARAM
from ..model.initial import check_s0
from ..model.outputs import finite_json, plain_message
from ..model.params import TetherParams, _check_positive
from ..model.result import SimulationError
from ..model.roundoff import perturbation
from ..model.simulate import simulate
from . import sweep_files
from .sweep_files import SweepFileBusy, SweepFileWarning  # noqa: F401 -- part of this module's API
from .sweep_run import run_records

#: the sweep axes: every TetherParams field, as declared (``tetherlib.model.declare``)
PARAM_FIELDS = NAMES
#: run fields of a case and their defaults (a sweep keeps a coarser output grid than simulate)
RUN_FIELDS = {"S0": None, "t_end": opt.T_END, "dt_out": 50.0, "rtol": opt.RTOL, "atol": opt.ATOL}
#: version of the record layout (the keys a record holds and how values are written); bump it
#: when they change. 3: null, never NaN, for missing numbers; non-finite results named in error
RECORD_LAYOUT = 5
#: default limit on the number of cases of one grid (``max_cases``)
MAX_CASES = 100_000
#: (name, numpy dtype) of every column of the result table, case fields first
OUTPUT_COLUMNS = [
    ("end", "U12"), ("arrival_time", "f8"), ("t_final", "f8"), ("n_crossings", "i8"),
    ("energy_drift", "f8"), ("angular_momentum_drift", "f8"), ("max_residual", "f8"),
    ("min_tension", "f8"), ("neutral_point", "f8"), ("t_within_100m", "f8"), ("first_slack", "f8"),
    ("drive_work", "f8"),
    ("max_drive_force", "f8"), ("friction_loss", "f8"), ("dissipated", "f8"), ("wall_time", "f8"),
    ("error", "U200"),
    # not stored in the file: True for a case taken from the file of an earlier run (resumed)
    ("reused", "?"),
]


def grid(max_cases: int = MAX_CASES, **axes) -> list[dict]:
    """All combinations of the given axes (each a value or a list of values) as case dicts.

    ``max_cases``: refuse (ValueError, before building any case) a grid of more cases.

    >>> grid(n_particles=[6, 11], S0=600.0)  # two cases
    """
    names = list(axes)
    values = [v if isinstance(v, (list, tuple, np.ndarray)) else [v] for v in axes.values()]
    count = math.prod(len(v) for v in values)
    if count > max_cases:
        sizes = " x ".join(f"{n} {len(v)}" for n, v in zip(names, values) if len(v) > 1)
        raise ValueError(f"the grid has {count:g} cases ({sizes}), above max_cases={max_cases}; "
                         "use fewer values or raise max_cases")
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
    # only the given fields: the rest take the dataclass defaults (an unset drive is inferred)
    params = TetherParams(**{k: case[k] for k in PARAM_FIELDS if k in case})  # validates, names the bad field
    full = params.as_dict()
    for k, default in RUN_FIELDS.items():
        full[k] = case.get(k, default)
    full["S0"] = None if full["S0"] is None else check_s0(params, full["S0"])
    for k in ("t_end", "dt_out", "rtol", "atol"):
        full[k] = _check_positive(k, full[k])
    return full


#: the packages whose source decides a record's numbers: the kernels and the model layer, and
#: this module (it computes the record)
_RECORD_SOURCES = ("core", "model")


def code_fingerprint(extra: tuple = ()) -> str:
    """12-hex-digit hash of the source that makes a record and of the record layout.

    Every ``.py`` file of ``tetherlib.core`` and ``tetherlib.model`` and this module, by
    relative path and content, plus ``RECORD_LAYOUT``: a stored record made by other code or
    in another layout is not resumed. ``extra``: more source files (Paths) that shape the
    record (an ensemble's module).
    """
    # a perturbed run (tetherlib.model.roundoff) is another computation: its records are its own
    h = hashlib.sha1(f"layout {RECORD_LAYOUT}\nroundoff {perturbation()!r}\n".encode())
    pkg = Path(__file__).resolve().parent.parent
    files = sorted(f for d in _RECORD_SOURCES for f in (pkg / d).rglob("*.py"))
    for f in files + [Path(__file__).resolve()] + [Path(x).resolve() for x in extra]:
        h.update(str(f.relative_to(pkg)).encode() + b"\0" + f.read_bytes())
    return h.hexdigest()[:12]


def case_id(case: dict) -> str:
    """Stable 16-hex-digit id of a (normalised) case: the same physics gives the same id."""
    text = json.dumps({k: case[k] for k in sorted(case)}, sort_keys=True, default=float)
    return hashlib.sha1(text.encode()).hexdigest()[:16]


def run_case(case: dict) -> dict:
    """Run one normalised case (in a worker) and return its flat record; never raises.

    Numbers that do not apply (no arrival, never within 100 m, no result) are None; a
    non-finite result is None too, and named in ``error``.
    """
    return record_of(case, lambda params: simulate(params, case["S0"], t_end=case["t_end"], dt_out=case["dt_out"],
                                                   rtol=case["rtol"], atol=case["atol"]))


def record_of(case: dict, runner, code: str | None = None, more=None) -> dict:
    """The flat record of ``case`` computed by ``runner(params) -> SimulationResult``; never raises.

    ``code``: the fingerprint stored (default :func:`code_fingerprint`); ``more(res) -> dict``:
    further fields taken from the result (called only when there is one). What ``run_case``
    stores, for callers that start a run otherwise (``tetherlib.analysis.ensemble``).
    """
    rec = dict(case)
    rec["case_id"] = case_id(case)
    rec["code"] = code_fingerprint() if code is None else code
    params = TetherParams(**{k: case[k] for k in PARAM_FIELDS})
    t0 = time.perf_counter()
    res, err = None, ""
    try:
        res = runner(params)
    except SimulationError as exc:
        res, err = exc.result, plain_message(exc)
    except Exception as exc:  # a record, not a crash: the sweep goes on
        err = f"{type(exc).__name__}: {plain_message(exc)}"
    rec["wall_time"] = time.perf_counter() - t0
    rec["error"] = err[:200]
    rec["neutral_point"] = params.neutral_point
    if res is None:
        rec.update(end="failed", arrival_time=None, t_final=None, n_crossings=-1, t_within_100m=None, first_slack=None,
                   energy_drift=None, angular_momentum_drift=None, max_residual=None, min_tension=None)
        return rec
    rec.update(end="failed" if err else res.end,
               arrival_time=None if res.arrival_time is None else float(res.arrival_time),
               t_final=float(res.t_final), n_crossings=int(res.n_crossings),
               energy_drift=float(res.energy_drift),
               angular_momentum_drift=float(res.angular_momentum_drift),
               max_residual=float(res.max_residual), min_tension=float(res.min_tension),
               drive_work=float(res.drive_work[-1]), max_drive_force=float(res.max_drive_force),
               friction_loss=float(res.friction_loss[-1]), dissipated=float(res.dissipated[-1]))
    # first time within 100 m of the end body the crawler heads for: well-conditioned where the
    # arrival itself is not (the late phase near an end body is chaotic)
    rec["t_within_100m"] = None
    # first negative tension (rigid) or first slack string: where the chaotic late phase begins
    rec["first_slack"] = res.slack()["first_time"]
    if res.S0 is not None:
        t100 = res.time_within(100.0)
        rec["t_within_100m"] = None if t100 is None else float(t100)
    if more is not None:
        rec.update(more(res))
    return _finite_record(rec)


def _finite_record(rec: dict) -> dict:
    """The record with non-finite numbers as None, each named in its error field."""
    clean, bad = finite_json(rec)
    if bad:
        note = f"not finite: {', '.join(bad)}"
        clean["error"] = (f"{clean['error']}; {note}" if clean["error"] else note)[:200]
        clean["end"] = "failed"
    return clean


def failed_record(case: dict, reason: str) -> dict:
    """The record of a case that produced no result, with ``reason`` as its error."""
    rec = dict(case, case_id=case_id(case), code=code_fingerprint(), wall_time=None, error=reason[:200],
               neutral_point=TetherParams(**{k: case[k] for k in PARAM_FIELDS}).neutral_point)
    rec.update(end="failed", arrival_time=None, t_final=None, n_crossings=-1, t_within_100m=None,
               energy_drift=None, angular_momentum_drift=None, max_residual=None, min_tension=None)
    return rec


def table_columns() -> list[tuple[str, str]]:
    """(name, numpy dtype) of every column of the result table, case fields first."""
    cols = [("case_id", "U16")]
    for k in PARAM_FIELDS:
        cols.append((k, {"choice": "U12", "int": "i8", "real": "f8", "bool": "?"}[PARAM[k].kind]))
    return cols + [(k, "f8") for k in RUN_FIELDS] + OUTPUT_COLUMNS


def read_records(path) -> list[dict]:
    """Records of a sweep's ``.jsonl`` file. Lines that are not records (torn by an interrupted
    write, not JSON objects, without ``case_id`` and ``code``, fields of the wrong type) are
    skipped, each with a ``SweepFileWarning`` naming the file and the line number."""
    return sweep_files.read_records(path, table_columns())


def to_table(records: list[dict], cols: list | None = None) -> np.ndarray:
    """Records as a structured numpy array (one row per case; NaN for missing numbers); ``cols``:
    the (name, dtype) columns (default :func:`table_columns`)."""
    cols = table_columns() if cols is None else cols
    table = np.zeros(len(records), dtype=cols)
    for i, rec in enumerate(records):
        for name, dt in cols:
            v = rec.get(name)
            if v is None:
                v = math.nan if dt == "f8" else (-1 if dt == "i8" else (False if dt == "?" else ""))
            table[name][i] = v
    return table


def _typed(source) -> np.ndarray:
    """A sweep's table from the table itself, its records, or its ``.jsonl`` file."""
    if isinstance(source, np.ndarray):
        return source
    if isinstance(source, (str, Path)):
        return to_table(read_records(source))
    return to_table(list(source))


def sweep_frame(source):
    """A sweep's results as a tidy ``pandas.DataFrame``: one row per case, one column per field.

    Parameters
    ----------
    source : numpy structured array, list of dict, str or Path
        The table :func:`sweep` returns, its records, or the ``.jsonl`` file it wrote.

    Returns
    -------
    pandas.DataFrame
        Columns of :func:`table_columns` (units in ``frame.attrs["units"]``; missing numbers NaN).
    """
    from .tables import to_frame

    return to_frame(_typed(source))


def sweep_dataset(source):
    """A sweep's results as an ``xarray.Dataset`` on dimension ``case`` (``case_id`` a
    coordinate; ``units`` on every variable where known); ``source`` as for :func:`sweep_frame`."""
    from .tables import to_dataset

    return to_dataset(_typed(source), dim="case")


def sweep(cases, out=None, executor=None, *, max_workers: int = 2,
          progress: bool = True, resume: bool = True, retry_failed: bool = False) -> np.ndarray:
    """Run every case of a grid on an executor and return the table of all of them.

    Parameters
    ----------
    cases : list of dict
        Each a dict of TetherParams fields plus ``S0`` (m), ``t_end`` (s) and optionally
        ``dt_out`` (s), ``rtol``, ``atol``; missing fields take Table 1 defaults. See ``grid``.
    out : str or Path or None
        JSON-lines file the records are appended to as cases finish (default None: keep
        nothing, nothing is written); checked (and its folder created) before any case runs,
        and locked while the sweep runs (``<out>.lock``, removed at the end).
    executor : Executor or dask.distributed.Client or None
        Anything whose ``submit`` returns futures. None: a local process pool of
        ``max_workers`` processes, shut down at the end. ``"serial"``: run in this process.
    max_workers : int
        Processes of the default pool (>= 1).
    progress : bool
        Show cases done and the time left on stderr (``tetherlib.analysis.progress``: a bar on
        a terminal or in Jupyter, else a line every 30 s), and how many cases were reused.
    resume : bool
        Skip cases whose id is already in ``out`` (a rerun after an interruption), if the
        stored record was made by the same simulator source and record layout
        (``code_fingerprint``); the table's ``reused`` column marks them.
    retry_failed : bool
        With ``resume``, run again cases whose stored record has an error.

    Returns
    -------
    numpy structured array
        One row per requested case, in the order of ``cases`` (columns: ``to_table``).

    Raises
    ------
    ValueError
        A bad case or argument, or an ``out`` that cannot be written; before any case runs.
    SweepFileBusy
        Another sweep is writing ``out``.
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
    recs = run_records(norm, [case_id(c) for c in norm], out, executor, run=run_case, failed=failed_record,
                       code=code_fingerprint(), columns=table_columns(), max_workers=max_workers,
                       progress=progress, resume=resume, retry_failed=retry_failed, label="sweep")
    return to_table(recs)
