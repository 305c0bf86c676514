"""What runs write: output paths checked before a long run starts (so that its result is not
lost at the end), and JSON that never holds a NaN or Infinity token (which is not JSON)."""
from __future__ import annotations

import json
import math
import os
import re
from pathlib import Path

import numpy as np


def check_output_file(path, name: str = "out", suffix: str | None = None) -> Path:
    """The file a run will write, checked (and its missing folders created) before the run.

    Parameters
    ----------
    path : str or os.PathLike
        Where the run will write its file.
    name : str
        How the caller calls this path (``out``, ``--out``), for the messages.
    suffix : str or None
        Appended when ``path`` does not end with it, as ``numpy.savez`` does with ``.npz``.

    Returns
    -------
    Path
        The file that will be written. Its folder exists and a file can be created in it.

    Raises
    ------
    ValueError
        One line naming ``name``, the path and what is wrong: empty, a folder, not a regular
        file, below a file, or a place where this process cannot create or write a file.
    """
    if path is None or not os.fspath(path).strip():
        raise ValueError(f"{name}={path!r} is empty; give a file path, e.g. {name}=results/run{suffix or '.jsonl'}")
    given = os.fspath(path)
    p = Path(given).expanduser()
    if p.is_dir() or given.endswith(("/", os.sep)):  # checked before the suffix: "out" may be a folder
        raise ValueError(f"{name}={given!r} is a folder; give a file path inside it, e.g. {p / ('run' + (suffix or '.jsonl'))}")
    if suffix and p.suffix != suffix:
        p = p.with_name(p.name + suffix)
    if p.is_dir():
        raise ValueError(f"{name}={given!r} would write {str(p)!r}, which is a folder; give another file path")
    if p.exists() and not p.is_file():
        raise ValueError(f"{name}={given!r} is not a regular file (a device or a socket); give a file path")
    for parent in p.parents:  # the nearest existing ancestor must be a folder
        if parent.exists():
            if not parent.is_dir():
                raise ValueError(f"{name}={given!r} lies below {str(parent)!r}, which is a file, not a folder")
            break
    try:
        p.parent.mkdir(parents=True, exist_ok=True)
    except OSError as err:
        raise ValueError(f"{name}={given!r}: cannot create the folder {str(p.parent)!r} ({err.strerror})") from None
    try:
        if p.exists():
            with open(p, "ab"):  # appending nothing leaves the file as it is
                pass
        else:
            with open(p, "xb"):  # create and remove: what the run will do, done now
                pass
            p.unlink()
    except FileExistsError:  # created meanwhile by someone else: writable all the same
        pass
    except OSError as err:
        raise ValueError(f"{name}={given!r} cannot be written ({err.strerror})") from None
    return p


def finite_json(value, where: str = "") -> tuple[object, list[str]]:
    """``value`` (dicts, lists, numbers, numpy scalars and arrays) with every non-finite number
    replaced by None, and where those were (``samples[*].crawler``: list indices collapsed)."""
    bad: list[str] = []

    def walk(v, path):
        if isinstance(v, np.ndarray):
            v = v.tolist()
        elif isinstance(v, np.generic):
            v = v.item()
        if isinstance(v, float):
            if math.isfinite(v):
                return v
            bad.append(path)
            return None
        if isinstance(v, dict):
            return {k: walk(x, f"{path}.{k}" if path else str(k)) for k, x in v.items()}
        if isinstance(v, (list, tuple)):
            return [walk(x, f"{path}[{i}]") for i, x in enumerate(v)]
        return v

    clean = walk(value, where)
    return clean, list(dict.fromkeys(re.sub(r"\[\d+\]", "[*]", b) for b in bad))


def dumps_finite(value) -> tuple[str, list[str]]:
    """JSON text of ``value`` with non-finite numbers as null (see :func:`finite_json`), and
    where they were; ``allow_nan=False`` guarantees that no NaN or Infinity token is written."""
    clean, bad = finite_json(value)
    return json.dumps(clean, allow_nan=False), bad


#: the API's pointer to the partial result, meaningless where only the text is seen
_RESULT_HINT = re.compile(r";?\s*the partial result is on this exception's \.result\.?")


def plain_message(err: BaseException | str) -> str:
    """An exception's message for a record or a shell: one line, without the API's pointer to
    ``.result`` (a shell user or a sweep record has no exception object to look at)."""
    text = _RESULT_HINT.sub("", str(err)).strip()
    return " ".join(text.split())
