"""A cache of whole runs on disk, shared by the notebooks of one ``tetherlib reproduce``.

A run is stored as the ``.npz`` file of its :class:`~tetherlib.model.result.SimulationResult`
(lossless: ``SimulationResult.save``), named by a hash of everything that makes it: every
parameter, ``S0`` and every keyword of ``simulate`` (arrays by their bytes), the code's
fingerprint (:func:`tetherlib.analysis.sweeps.code_fingerprint`: the core, the model, the
round-off perturbation, plus this module and the studies that call it) and the numpy, numba and
Python versions. Changed code or parameters are another key, never a stale hit.

The cache is off unless ``TETHERLIB_RUN_CACHE`` names a folder: ``tetherlib reproduce`` sets it for
its notebooks (``OUT/cache``, under the git-ignored ``results/``), so a notebook run again reuses
its slow runs; nbval (``make test``) does not set it, so every test computes its runs. Writes go
to a temporary file in the same folder, then ``os.replace``: two processes that make the same run
at once both write a whole file, and a reader never sees half of one. A file that cannot be read
is a miss (the run is made again and the file replaced). Delete the folder to empty the cache.
"""
from __future__ import annotations

import hashlib
import json
import os
import platform
import sys
import tempfile
from pathlib import Path

import numpy as np

from ..model.result import SimulationResult

#: the environment variable that turns the cache on: the folder of its files
ENV = "TETHERLIB_RUN_CACHE"


def cache_dir() -> Path | None:
    """The cache's folder (``TETHERLIB_RUN_CACHE``), or None when the cache is off."""
    value = os.environ.get(ENV, "").strip()
    return Path(value) if value else None


def _plain(value):
    """A JSON-able, exact stand-in for a keyword's value (floats by ``repr``, arrays by hash)."""
    if isinstance(value, np.ndarray):
        data = np.ascontiguousarray(value)
        return {"array": str(data.dtype), "shape": list(data.shape),
                "sha1": hashlib.sha1(data.tobytes()).hexdigest()}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    if isinstance(value, dict):
        return {str(k): _plain(value[k]) for k in sorted(value)}
    if isinstance(value, (bool, str)) or value is None:
        return value
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        return repr(float(value))
    raise TypeError(f"run cache: a keyword value of type {type(value).__name__} cannot be part of a key")


def run_key(params, S0, kwargs: dict) -> str:
    """The 20-hex-digit key of one run: parameters, start, keywords, code and versions.

    Raises
    ------
    TypeError
        A keyword value that has no exact plain form (a callable, an object).
    """
    import numba

    from .sweeps import code_fingerprint

    here = Path(__file__).resolve().parent
    text = json.dumps({"params": _plain(params.as_dict()), "S0": _plain(S0), "kwargs": _plain(kwargs),
                       "code": code_fingerprint(extra=(here / "run_cache.py", here / "elastic.py")),
                       "versions": [np.__version__, numba.__version__, platform.python_version(), sys.byteorder]},
                      sort_keys=True)
    return hashlib.sha1(text.encode()).hexdigest()[:20]


def load(key: str, folder: Path) -> SimulationResult | None:
    """The stored run of ``key``, or None (not stored, or a file that cannot be read)."""
    path = folder / f"{key}.npz"
    if not path.is_file():
        return None
    try:
        return SimulationResult.load(path)
    except (OSError, ValueError, KeyError, EOFError):
        return None


def store(key: str, folder: Path, result: SimulationResult) -> Path | None:
    """Write ``result`` as the run of ``key`` (temporary file, then ``os.replace``); the path, or
    None when the folder cannot be written (the cache is then skipped, the run is not lost)."""
    try:
        folder.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=f".{key}.", suffix=".npz", dir=folder)
        os.close(fd)
    except OSError:
        return None
    try:
        result.save(tmp)
        os.replace(tmp, folder / f"{key}.npz")
    except (OSError, ValueError):
        Path(tmp).unlink(missing_ok=True)
        return None
    return folder / f"{key}.npz"


def cached(make, params, S0, kwargs: dict, folder: Path | None = None) -> tuple[SimulationResult, bool]:
    """``make()`` (a run of ``params``, ``S0`` and ``kwargs``), or its stored copy.

    Parameters
    ----------
    make : callable
        Makes the run when it is not stored: returns a ``SimulationResult``; what it raises
        propagates and nothing is stored.
    params, S0, kwargs
        What the run is made of (the key, :func:`run_key`).
    folder : Path, optional
        The cache's folder; default :func:`cache_dir` (None: off, ``make()`` is called).

    Returns
    -------
    (SimulationResult, bool)
        The run, and whether it came from the cache.
    """
    folder = cache_dir() if folder is None else folder
    if folder is None:
        return make(), False
    try:
        key = run_key(params, S0, kwargs)
    except TypeError:  # a keyword without an exact plain form: not cached
        return make(), False
    hit = load(key, folder)
    if hit is not None:
        return hit, True
    result = make()
    store(key, folder, result)
    return result, False
