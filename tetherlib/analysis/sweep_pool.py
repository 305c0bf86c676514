"""Where a sweep's cases run: its own process pool (workers that end with the sweep, and that
survive a killed worker), or a caller's executor (a process pool, a dask ``Client``).

Workers end when the process that started them ends, however it ends (on Linux the kernel
sends them SIGKILL, ``prctl(PR_SET_PDEATHSIG)``; elsewhere they poll their parent's pid), and
they ignore Ctrl-C: the sweep itself handles it and ends them. When a worker dies (killed,
out of memory, crashed), ``concurrent.futures`` breaks the whole pool; then every case that was
running is run again alone in a new process (so that no other case is blamed), a case whose
process dies again is recorded as an error, and the cases not yet started go on in a new pool.
"""
from __future__ import annotations

import ctypes
import os
import shutil
import signal
import sys
import tempfile
import threading
import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from concurrent.futures.process import BrokenProcessPool

from ..model.outputs import plain_message

_PR_SET_PDEATHSIG = 1  # from <linux/prctl.h>
#: what a case's record says when its process died twice
DIED = "the worker process running this case died twice (killed, out of memory or crashed)"


def _poll_parent(parent: int) -> None:
    while True:
        time.sleep(0.5)
        if os.getppid() != parent:
            os._exit(1)


def _worker_init(parent: int) -> None:
    """Pool initializer: ignore Ctrl-C, and end this worker when ``parent`` ends."""
    if hasattr(signal, "pthread_sigmask"):  # blocked, so that no handler installed later sees it
        signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})
    armed = False
    if sys.platform.startswith("linux"):
        try:
            armed = ctypes.CDLL(None, use_errno=True).prctl(_PR_SET_PDEATHSIG, int(signal.SIGKILL)) == 0
        except (OSError, AttributeError):
            armed = False
    if os.getppid() != parent:  # the parent ended before the death signal was armed
        os._exit(1)
    if not armed:
        threading.Thread(target=_poll_parent, args=(parent,), daemon=True).start()


def _marked(run, case: dict, marker: str):
    """Run ``run(case)`` in a worker with a marker file present while it runs."""
    with open(marker, "w"):
        pass
    rec = run(case)
    os.remove(marker)
    return rec


def _pool(max_workers: int) -> ProcessPoolExecutor:
    return ProcessPoolExecutor(max_workers=max_workers, initializer=_worker_init, initargs=(os.getpid(),))


def _end(pool: ProcessPoolExecutor, kill: bool) -> None:
    if kill:  # an interrupted sweep abandons the cases in flight: end their workers now
        for proc in list((getattr(pool, "_processes", None) or {}).values()):
            proc.terminate()
    pool.shutdown(wait=True, cancel_futures=True)


def _round(run, pending: dict, keep, max_workers: int, markers: str) -> list[str]:
    """One pool over the pending cases; returns the ids of the cases in flight if the pool broke."""
    pool = _pool(max_workers)
    kill = True
    try:
        futures = {pool.submit(_marked, run, case, os.path.join(markers, cid)): cid
                   for cid, case in pending.items()}
        broken = False
        for fut in as_completed(futures):
            try:
                rec = fut.result()
            except BrokenProcessPool:
                broken = True
                break
            keep(rec)
            del pending[futures[fut]]
        for fut, cid in futures.items():  # finished before the break but not yet collected
            if broken and cid in pending and fut.done() and not fut.cancelled() and fut.exception() is None:
                keep(fut.result())
                del pending[cid]
        kill = False
    finally:
        _end(pool, kill)
    return [cid for cid in pending if os.path.exists(os.path.join(markers, cid))]


def _alone(run, case: dict, marker: str):
    """The record of ``case`` run alone in a new process, or None if that process died too."""
    pool = _pool(1)
    kill = True
    try:
        rec = pool.submit(_marked, run, case, marker).result()
        kill = False
        return rec
    except BrokenProcessPool:
        kill = False
        return None
    finally:
        _end(pool, kill)


def run_pool(run, cases: dict, keep, max_workers: int, failed) -> None:
    """Run every case of ``cases`` (id -> case) on a local pool, ``keep(record)`` as each finishes.

    ``run(case)`` makes a record and never raises; ``failed(case, reason)`` makes the error
    record of a case whose process died twice. KeyboardInterrupt ends the workers and propagates.
    """
    pending = dict(cases)
    markers = tempfile.mkdtemp(prefix="tetherlib-sweep-")
    idle_breaks = 0
    try:
        while pending:
            lost = _round(run, pending, keep, max_workers, markers)
            if not pending:
                break
            if not lost:  # the pool broke with no case running: a worker could not even start
                idle_breaks += 1
                if idle_breaks >= 3:
                    raise RuntimeError("the sweep's process pool broke three times before running any case "
                                       "(workers cannot start); finished cases are kept")
                continue
            idle_breaks = 0
            for cid in lost:
                marker = os.path.join(markers, cid)
                os.remove(marker)
                rec = _alone(run, pending[cid], marker)
                keep(failed(pending[cid], DIED) if rec is None else rec)
                del pending[cid]
    finally:
        shutil.rmtree(markers, ignore_errors=True)


def _as_completed(executor, futures):
    if type(executor).__module__.split(".")[0] == "distributed":
        from distributed import as_completed as dask_as_completed
        return dask_as_completed(futures)
    return as_completed(futures)


def run_on(executor, run, cases: dict, keep, failed) -> None:
    """Run the cases on a caller's executor (``run``, ``keep``, ``failed`` as in :func:`run_pool`).

    A case whose task raised (e.g. dask's ``KilledWorker``) is kept as an error record and the
    rest goes on; a broken ``concurrent.futures`` pool, which this function cannot replace,
    raises RuntimeError (the cases kept so far stay kept).
    """
    futures = {executor.submit(run, case): cid for cid, case in cases.items()}
    try:
        for fut in _as_completed(executor, futures):
            try:
                keep(fut.result())
            except BrokenProcessPool:
                raise RuntimeError("the executor's process pool broke (a worker died); the finished cases are "
                                   "kept: rerun with executor=None, whose pool survives a dead worker") from None
            except Exception as exc:  # this case failed, not the sweep
                keep(failed(cases[futures[fut]], f"{type(exc).__name__}: {plain_message(exc)}"))
    except BaseException:
        for fut in futures:
            fut.cancel()
        raise
