"""Runs too slow to make in every ``make reproduce``, stored with the repository.

A study asks for such a run with ``stored=True`` (:func:`tetherlib.analysis.elastic.run`). While
``TETHERLIB_STORED_RUNS`` names a folder (``tetherlib reproduce`` and the notebooks' nbval set it to
``notebooks/stored``, :data:`DEFAULT_FOLDER`), a run found there is loaded instead of made. The
file is named by a hash of every parameter, ``S0`` and every keyword of ``simulate`` (arrays by
their bytes), not of the code: the numbers a notebook prints from it are the file's, the same on
every machine (a chaotic run made on another CPU turns its last bits into visible digits). Beside
each run's ``.npz`` (``SimulationResult.save``, lossless) a ``.json`` file says where it comes from:
the git commit, the date, the code's fingerprint, the versions, the machine and the wall time.

The stored runs are what the code makes, not a substitute for it:

- ``tetherlib reproduce --recompute-stored`` (``TETHERLIB_RECOMPUTE_STORED=1``) makes every stored
  run again and rewrites its files; only then are files written;
- ``tests/test_stored_runs.py`` (marked slow, part of ``make test-all``: CI) makes one of them
  again and compares it with its file, so code that no longer makes the stored numbers fails CI;
- a run that is not in the folder (other parameters, the variable unset) is made as usual.
"""
from __future__ import annotations

import hashlib
import json
import os
import platform
import subprocess
import tempfile
import time
from datetime import datetime, timezone
from pathlib import Path

from ..model.result import SimulationResult
from .run_cache import _plain

#: the environment variable naming the folder of stored runs (unset: none are loaded)
ENV = "TETHERLIB_STORED_RUNS"
#: set to 1: make the stored runs again and rewrite their files
RECOMPUTE_ENV = "TETHERLIB_RECOMPUTE_STORED"
#: the repository's folder of stored runs
DEFAULT_FOLDER = Path(__file__).resolve().parents[2] / "notebooks" / "stored"

def folder() -> Path | None:
    """The folder of stored runs (``TETHERLIB_STORED_RUNS``), or None when stored runs are off."""
    value = os.environ.get(ENV, "").strip()
    return Path(value) if value else None


def recomputing() -> bool:
    """Whether stored runs are being made again (``TETHERLIB_RECOMPUTE_STORED=1``)."""
    return os.environ.get(RECOMPUTE_ENV, "").strip() == "1"


def key(params, S0, kwargs: dict) -> str:
    """The 20-hex-digit name of a stored run: parameters, start and keywords (not the code).

    The parameters enter by the fields that differ from ``TetherParams()``'s defaults, so that a
    parameter added later (at a default that changes nothing) keeps the name; a default that changes
    renames every run stored at the old value (``tests/test_stored_runs.py`` then says so).

    Raises
    ------
    TypeError
        A keyword value without an exact plain form (a callable, an object).
    """
    default = type(params)().as_dict()
    changed = {name: value for name, value in params.as_dict().items() if default.get(name, object()) != value}
    text = json.dumps({"params": _plain(changed), "S0": _plain(S0), "kwargs": _plain(kwargs)}, sort_keys=True)
    return hashlib.sha1(text.encode()).hexdigest()[:20]


def _commit() -> str:
    try:
        out = subprocess.run(["git", "rev-parse", "--short=12", "HEAD"], capture_output=True, text=True,
                             cwd=Path(__file__).resolve().parent, timeout=10)
        dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"], capture_output=True,
                               text=True, cwd=Path(__file__).resolve().parent, timeout=10)
    except (OSError, subprocess.SubprocessError):
        return "unknown"
    if out.returncode != 0:
        return "unknown"
    return out.stdout.strip() + ("+changes" if dirty.stdout.strip() else "")


def _literal(value):
    """``value`` as JSON that reads back as the same keyword (floats exactly); an array by its
    hash (``run_cache._plain``): such a run can be loaded by its key, not rebuilt from the file."""
    if isinstance(value, dict):
        return {str(k): _literal(v) for k, v in sorted(value.items())}
    if isinstance(value, (list, tuple)):
        return [_literal(v) for v in value]
    if isinstance(value, float):
        return value
    return _plain(value)


def provenance(params, S0, kwargs: dict, wall: float) -> dict:
    """Where a run made now comes from: commit, date, code fingerprint, versions, machine, wall time (s)."""
    import numba
    import numpy as np

    from .sweeps import code_fingerprint

    return {"params": params.as_dict(), "S0": S0, "kwargs": _literal(kwargs), "commit": _commit(),
            "date": datetime.now(timezone.utc).strftime("%Y-%m-%d %H:%M UTC"), "code": code_fingerprint(),
            "versions": {"numpy": np.__version__, "numba": numba.__version__, "python": platform.python_version()},
            "machine": f"{platform.machine()} {platform.processor() or platform.system()}, {os.cpu_count()} CPUs",
            "wall_time_s": round(wall, 1)}


def load(name: str, where: Path) -> tuple[SimulationResult, dict] | None:
    """The stored run ``name`` and its provenance, or None when it is not stored.

    Raises
    ------
    ValueError
        A stored file that cannot be read (a broken or foreign file is not silently made again:
        the repository's copy is wrong and must be recomputed).
    """
    npz, meta = where / f"{name}.npz", where / f"{name}.json"
    if not npz.is_file():
        return None
    try:
        return SimulationResult.load(npz), json.loads(meta.read_text())
    except (OSError, ValueError, KeyError, EOFError) as err:
        raise ValueError(f"stored run {npz} cannot be read ({err}); make it again with "
                         f"'python -m tetherlib reproduce --recompute-stored'") from err


def write_provenance(path: Path, meta: dict) -> None:
    """Write a stored result's provenance (:func:`provenance`) beside it, atomically."""
    _atomic(Path(path), lambda p: Path(p).write_text(json.dumps(meta, indent=1)))


def _atomic(path: Path, write) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.stem}.", suffix=path.suffix, dir=path.parent)
    os.close(fd)
    try:
        write(tmp)
        os.chmod(tmp, 0o644)  # mkstemp's 0600 is for secrets; these are the repository's files
        os.replace(tmp, path)
    finally:
        Path(tmp).unlink(missing_ok=True)


def _write(name: str, where: Path, result: SimulationResult, meta: dict) -> None:
    _atomic(where / f"{name}.npz", result.save)
    write_provenance(where / f"{name}.json", meta)


def stored(make, params, S0, kwargs: dict) -> tuple[SimulationResult, bool]:
    """``make()`` (a run of ``params``, ``S0`` and ``kwargs``), or its stored copy.

    Returns
    -------
    (SimulationResult, bool)
        The run, and whether it was loaded from its stored file.
    """
    where = folder()
    if where is None:
        return make(), False
    name = key(params, S0, kwargs)
    if not recomputing():
        hit = load(name, where)
        if hit is None:
            return make(), False
        result, meta = hit
    else:
        t0 = time.perf_counter()
        result = make()
        meta = provenance(params, S0, kwargs, time.perf_counter() - t0)
        _write(name, where, result, meta)
    # the result says where it comes from (kept through pickling to a worker's parent and ``save``)
    result.stats["stored_run"] = {"name": name, **{k: meta.get(k) for k in ("commit", "date", "wall_time_s", "machine")}}
    return result, not recomputing()


def report(results) -> str:
    """One line per result of ``results`` that is a stored run: its name and where it comes from."""
    lines = []
    for r in results:
        meta = r.stats.get("stored_run")
        if meta:
            lines.append(f"stored run {meta['name']}: {r.params.tether} tether, N = {r.params.n_particles}, "
                         f"made at commit {meta['commit']} on {meta['date']} ({meta['wall_time_s']} s, {meta['machine']})")
    return "\n".join(lines) if lines else "no stored run used"

