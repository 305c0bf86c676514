"""The driver every batch of independent runs shares (sweeps, ensembles): resume from the output
file, run the rest on an executor, keep each record as it finishes, show progress.

A *record* is a flat dict with at least ``case_id`` and ``code`` (the fingerprint of the source
that made it); ``run(case)`` makes one and never raises, ``failed(case, reason)`` makes the
error record of a case whose process died. What a record holds is the caller's business
(``tetherlib.analysis.sweeps.run_case``, ``tetherlib.analysis.ensemble.run_member``).
"""
from __future__ import annotations

from typing import Callable

from ..model.outputs import check_output_file
from . import sweep_files
from .progress import Progress
from .sweep_pool import run_on, run_pool


def run_records(cases: list[dict], ids: list[str], out, executor, *, run: Callable, failed: Callable,
                code: str, columns, max_workers: int = 2, progress: bool = True, resume: bool = True,
                retry_failed: bool = False, label: str = "sweep") -> list[dict]:
    """Run every case not already in ``out`` and return all records, in the order of ``ids``.

    Parameters
    ----------
    cases, ids : list
        Normalised cases and their stable ids (equal ids are run once).
    out : str or Path or None
        JSON-lines file of the records (None: nothing kept); checked, locked while running.
    executor : Executor or dask.distributed.Client or "serial" or None
        Where the cases run (None: a local process pool of ``max_workers``).
    run, failed : callable
        ``run(case) -> record`` (module level, picklable) and ``failed(case, reason) -> record``.
    code : str
        Fingerprint of the code making the records; stored records of other code are run again.
    columns : list of (name, dtype)
        Fields whose type is checked when a stored record is read.
    max_workers, progress, resume, retry_failed
        As in :func:`tetherlib.analysis.sweeps.sweep`.
    label : str
        Name shown by the progress bar ("sweep", "ensemble").

    Returns
    -------
    list of dict
        One record per id, each with ``reused`` (True: taken from ``out``).
    """
    if out is None:
        return _run(cases, ids, None, executor, max_workers, progress, {}, run, failed, label)
    out = check_output_file(out, "out")
    with sweep_files.WriteLock(out):
        if not resume and out.exists():
            out.unlink()
        done = sweep_files.resumable(out, code, set(ids), columns, retry_failed,
                                     report=progress) if resume else {}
        return _run(cases, ids, out, executor, max_workers, progress, done, run, failed, label)


def _run(cases, ids, out, executor, max_workers, progress, done, run, failed, label) -> list[dict]:
    todo = {}
    for cid, c in zip(ids, cases):
        if cid not in done:
            todo.setdefault(cid, c)
    reused = set(done)
    n_ids = len(set(ids))
    bar = Progress(n_ids, n_ids - len(todo), label) if progress and todo else None

    def keep(rec):
        done[rec["case_id"]] = rec
        if out is not None:
            sweep_files.append_record(out, rec)
        if bar is not None:
            bar.update(1)

    try:
        if todo and executor == "serial":
            for c in todo.values():
                keep(run(c))
        elif todo and executor is None:
            run_pool(run, todo, keep, max_workers, failed)
        elif todo:
            run_on(executor, run, todo, keep, failed)
    finally:
        if bar is not None:
            bar.close()
    return [dict(done[cid], reused=cid in reused) for cid in ids]
