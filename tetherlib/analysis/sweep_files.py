"""The JSON-lines file of a sweep: read line by line tolerating anything, written under a lock.

One record (a JSON object) a line. Reading skips, with a :class:`SweepFileWarning` naming the file
and the line number, every line that is not a usable record: not JSON (a line torn by an
interrupted write, a foreign line), JSON that is not an object, an object without the string
fields ``case_id`` and ``code``, or a field of the wrong type. Writing only appends, and only
while holding an exclusive lock on the sidecar file ``<out>.lock`` (``fcntl.flock``; the lock
is dropped by the system when its holder ends, however it ends), so that a second sweep on the
same file refuses at once (:class:`SweepFileBusy`) instead of running every case twice. The
lock file is removed when its sweep ends (a killed sweep leaves it behind; it is harmless, the
next sweep takes it over).
"""
from __future__ import annotations

import json
import os
import sys
import warnings
from pathlib import Path

from ..model.outputs import dumps_finite

try:
    import fcntl
except ImportError:  # not POSIX: sweeps still run, without the lock
    fcntl = None

#: warnings printed for skipped lines of one file; the rest are counted in one more warning
MAX_WARNINGS = 10


class SweepFileWarning(UserWarning):
    """A line of a sweep file was skipped (the message names the file and the line)."""


class SweepFileBusy(RuntimeError):
    """Another sweep holds the lock of the output file."""


def _type_ok(value, dtype: str) -> bool:
    if value is None:
        return True
    if dtype.startswith("U"):
        return isinstance(value, str)
    if dtype == "?":
        return isinstance(value, bool)
    if isinstance(value, bool):
        return False
    return isinstance(value, int) if dtype == "i8" else isinstance(value, (int, float))


def check_record(rec, columns=()) -> str | None:
    """Why a parsed line is not a usable record, or None if it is.

    ``columns``: (name, numpy dtype string) of the fields whose type is checked when present
    (``U..``: a string, ``i8``: an integer, ``f8``: a number; null is allowed for every one).
    """
    if not isinstance(rec, dict):
        return f"a JSON {type(rec).__name__}, not an object"
    for key in ("case_id", "code"):
        if not isinstance(rec.get(key), str):
            return f"{key}={rec.get(key)!r}: a record needs a string {key}"
    for name, dtype in columns:
        if name in rec and not _type_ok(rec[name], dtype):
            want = ("a string" if dtype.startswith("U") else "an integer" if dtype == "i8"
                    else "true or false" if dtype == "?" else "a number")
            return f"{name}={rec[name]!r} is not {want} or null"
    return None


def read_records(path, columns=()) -> list[dict]:
    """The usable records of a sweep file, in file order; skipped lines are warned about.

    ``columns`` as in :func:`check_record`. A missing file has no records.
    """
    path = Path(path)
    if not path.is_file():
        return []
    out, skipped = [], 0
    with open(path, "rb") as fh:
        for lineno, raw in enumerate(fh, 1):
            if not raw.strip():
                continue
            try:
                rec = json.loads(raw)
            except (ValueError, RecursionError):
                why = "not JSON (a line torn by an interrupted write, or not a sweep record)"
            else:
                why = check_record(rec, columns)
            if why is None:
                out.append(rec)
                continue
            skipped += 1
            if skipped <= MAX_WARNINGS:
                warnings.warn(f"{path}:{lineno}: line skipped: {why}", SweepFileWarning, stacklevel=2)
    if skipped > MAX_WARNINGS:
        warnings.warn(f"{path}: {skipped} lines skipped in all ({skipped - MAX_WARNINGS} more not shown)",
                      SweepFileWarning, stacklevel=2)
    return out


class WriteLock:
    """Exclusive writer's lock of a sweep file, held as a context (the holder's pid in the lock file)."""

    def __init__(self, path):
        self.path = Path(path)
        self.lock_path = self.path.with_name(self.path.name + ".lock")
        self._fh = None

    def __enter__(self) -> "WriteLock":
        if fcntl is None:
            return self
        while True:
            fh = open(self.lock_path, "a+")
            try:
                fcntl.flock(fh, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except OSError:
                fh.seek(0)
                holder = fh.read().strip() or "?"
                fh.close()
                raise SweepFileBusy(f"out={str(self.path)!r} is being written by another sweep (pid {holder}, lock "
                                    f"{self.lock_path.name}); wait for it to finish or give another out") from None
            # the sweep that held it may have removed the lock file between our open and our
            # lock (see __exit__): a lock on a removed file locks nothing, so take the new file
            try:
                same = os.stat(self.lock_path).st_ino == os.fstat(fh.fileno()).st_ino
            except FileNotFoundError:
                same = False
            if same:
                break
            fh.close()
        fh.seek(0)
        fh.truncate()
        fh.write(f"{os.getpid()}\n")
        fh.flush()
        self._fh = fh
        return self

    def __exit__(self, *exc) -> bool:
        if self._fh is not None:
            # removed while still locked, so that no other sweep can hold a lock on this file
            # while it still has its name (one that opened it meanwhile sees it gone, above)
            try:
                self.lock_path.unlink()
            except FileNotFoundError:
                pass
            fcntl.flock(self._fh, fcntl.LOCK_UN)
            self._fh.close()
            self._fh = None
        return False


def end_torn_line(path) -> None:
    """End a last line torn by an interrupted write, by appending a newline (never rewriting)."""
    path = Path(path)
    if not path.is_file() or path.stat().st_size == 0:
        return
    with open(path, "rb") as fh:
        fh.seek(-1, os.SEEK_END)
        last = fh.read(1)
    if last != b"\n":
        with open(path, "ab") as fh:
            fh.write(b"\n")


def append_record(path, rec: dict) -> None:
    """Append one record as a JSON line (no NaN token: non-finite numbers become null), synced."""
    text, _ = dumps_finite(rec)
    with open(path, "a", encoding="utf-8") as fh:
        fh.write(text + "\n")
        fh.flush()
        os.fsync(fh.fileno())


def resumable(path, code: str, wanted: set, columns=(), retry_failed: bool = False, report: bool = False) -> dict:
    """The records of ``path`` a resumed sweep takes instead of running their cases again: made
    by ``code`` (``sweeps.code_fingerprint``) and, with ``retry_failed``, without an error.

    ``report``: say on stderr how many of the ``wanted`` case ids are reused and how many stored
    ones are run again (made by other code, or failed with ``retry_failed``). Returns case id -> record.
    """
    end_torn_line(path)
    done, stale = {}, set()
    for rec in read_records(path, columns):
        if rec["code"] == code and not (retry_failed and rec.get("error")):
            done[rec["case_id"]] = rec
        elif rec["case_id"] in wanted:
            stale.add(rec["case_id"])
    stale -= set(done)
    reused = len(wanted & set(done))
    if report and (reused or stale):
        again = f"; {len(stale)} stored ones run again (other code, or failed)" if stale else ""
        print(f"sweep: {reused} of {len(wanted)} cases reused from {path}{again}; {len(wanted) - reused} to run",
              file=sys.stderr, flush=True)
    return done
