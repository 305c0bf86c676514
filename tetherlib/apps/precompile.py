"""``python -m tetherlib compile``: numba's one-time compile of the kernels, on two processes.

A fresh clone compiles some 200 kernels before its first run (about 3 minutes on one core of a
2-core machine; numba caches them on disk, ``tetherlib/core/__pycache__``, for every later
process). numba compiles one function at a time, callees first, in the process that first calls
it, so two processes starting at once (two pytest workers, two notebooks of ``make reproduce``)
both compile the same kernels. ``compile`` splits that work instead. ``kernels.manifest.json``
lists the kernels that a rigid, a driven and an elastic run compile, each with its argument
types, in the order numba compiled them (callees first); one process compiles the list from the
front, the other from the back (every kernel but the roots, then the roots from the back), and each
loads from numba's on-disk cache what the other has already written, so that they meet in the
middle. Each entry is claimed first (a file created once, in a folder of the two processes): an
entry the other process has claimed is left to it, so that the two never compile one kernel side
by side where they meet, nor the largest root (the DOP853 segment driver, ~17 s) twice at the end
(on an empty cache, two pairs of runs in turn: 137-145 s before, 135-138 s after). The machine code and
the numbers it gives are numba's usual ones: the manifest only says what to compile, and in which
order.

One compile of the same kernels runs at a time (:func:`one_compile_at_a_time`, a lock named by numba's
cache folder): a second one, started meanwhile, waits and then loads what the first wrote. It also
writes the bytecode of tetherlib's own modules (:func:`byte_compile_package`).

With a warm cache it loads the kernels and compiles nothing (a second or two). A manifest that no
longer fits the code (a kernel renamed or removed, its argument types changed) costs time, never
correctness: entries that do not resolve are skipped and counted, and what a run needs beyond the
list compiles when the run first calls it, as it always does. ``--record`` makes the manifest
again from a cold compile in a temporary ``NUMBA_CACHE_DIR`` (about 3 minutes); the slow test
``tests/test_precompile.py::test_the_manifest_is_what_the_runs_compile`` fails when it is out of date.
"""
from __future__ import annotations

import argparse
import base64
import contextlib
import fcntl
import hashlib
import importlib
import json
import os
import pickle
import subprocess
import sys
import tempfile
import time
import zlib
from datetime import datetime, timezone
from pathlib import Path

MANIFEST = Path(__file__).with_name("kernels.manifest.json")
#: the two ends the list is compiled from (``--jobs 2``); ``--jobs 1`` compiles it from the front
WAYS = ("forward", "backward")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Arguments of the ``compile`` sub-command."""
    parser.add_argument("--jobs", type=int, default=2,
                        help="processes: 2 (default) compiles the list from both ends, 1 from the front")
    parser.add_argument("--manifest", default=str(MANIFEST), help="the list of kernels (default: the package's)")
    parser.add_argument("--record", action="store_true",
                        help="make the manifest again from a cold compile of the reference runs (~3 min) "
                             "and write it to --manifest")


def run(args) -> int:
    """Compile the kernels (or record the manifest); prints one line; status 1 on failure."""
    if args.jobs not in (1, 2):
        print(f"tetherlib compile: error: --jobs={args.jobs}: 1 or 2 (the list is compiled from its two ends)",
              file=sys.stderr)
        return 2
    path = Path(args.manifest)
    try:
        if args.record:
            info = record(path)
            print(f"tetherlib compile: wrote {path} ({len(info['kernels'])} kernels, "
                  f"{info['compile_seconds']:.0f} s to compile in one process)")
            return 0
        stats = compile_kernels(jobs=args.jobs, manifest=path)
    except (OSError, ValueError, RuntimeError) as err:
        print(f"tetherlib compile: error: {err}", file=sys.stderr)
        return 1
    print(f"tetherlib compile: {summary(stats)}")
    return 0


def summary(stats: dict) -> str:
    """One line on what ``compile_kernels`` did."""
    if stats.get("note"):
        return stats["note"]
    return (f"{stats['kernels']} kernels ready in {stats['wall_s']:.1f} s on {stats['jobs']} "
            f"process{'es' if stats['jobs'] > 1 else ''} ({stats['compiled']} compiled, the rest loaded from "
            f"numba's cache; {stats['skipped']} manifest entries that no longer fit the code skipped)")


def load_manifest(path: Path = MANIFEST) -> dict:
    """The manifest as written by :func:`record`; ValueError naming the file when it is not one."""
    try:
        info = json.loads(Path(path).read_text())
        if not isinstance(info.get("kernels"), list):
            raise ValueError("no 'kernels' list")
    except OSError as err:
        raise ValueError(f"--manifest={str(path)!r}: {err.strerror or err}") from None
    except (json.JSONDecodeError, ValueError, AttributeError) as err:
        raise ValueError(f"--manifest={str(path)!r} is not a kernel manifest ({err}); "
                         "'python -m tetherlib compile --record' writes one") from None
    return info


def _arg_types(info: dict) -> list:
    """Every entry's argument types (numba types), or None for all when they do not unpickle."""
    try:
        types = pickle.loads(zlib.decompress(base64.b64decode(info["args"])))
    except Exception:  # another numba's types, or a type of tetherlib's that is gone
        return [None] * len(info["kernels"])
    return types if len(types) == len(info["kernels"]) else [None] * len(info["kernels"])


def compile_kernels(jobs: int = 2, manifest: Path = MANIFEST) -> dict:
    """Compile (or load from numba's cache) every kernel the manifest lists, on ``jobs`` processes.

    Returns a dict: kernels (entries), compiled (compiled here, not loaded), skipped (entries that
    no longer fit the code), wall_s, jobs; or {"note": why nothing was done} when the manifest was
    recorded with another numba (its pickled types would not load) or numba has nowhere to cache.
    """
    import numba

    info = load_manifest(manifest)
    if info.get("numba") != numba.__version__:
        return {"note": f"nothing compiled ahead: {manifest} was recorded with numba {info.get('numba')}, "
                        f"this is {numba.__version__}; the kernels compile when a run first calls them"}
    cache = _first_cache(info)
    if type(cache).__name__ == "NullCache":  # numba has nowhere to write it: compiling ahead would be lost
        return {"note": "nothing compiled ahead: numba cannot write its cache here (a read-only install? "
                        "NUMBA_CACHE_DIR names a writable folder); the kernels compile when a run first calls them"}
    byte_compile_package()
    with one_compile_at_a_time(getattr(cache, "_cache_path", None)):
        return _compile_all(info, jobs, manifest)


def _compile_all(info: dict, jobs: int, manifest: Path) -> dict:
    t0 = time.perf_counter()
    with tempfile.TemporaryDirectory(prefix="tetherlib-claims-") as claims:
        children = [subprocess.Popen([sys.executable, "-m", __name__, "--child", way, str(manifest), claims],
                                     stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
                    for way in WAYS[:jobs]]
        try:
            outs = [c.communicate() for c in children]
        except BaseException:  # Ctrl-C: numba writes its cache files whole, so stopping loses nothing written
            for c in children:
                c.kill()
            raise
    for c, (out, err) in zip(children, outs):
        if c.returncode != 0:
            raise RuntimeError(f"a compiling process failed (status {c.returncode}): {_last_line(err)}")
    parts = [json.loads(out.strip().splitlines()[-1]) for out, _ in outs]
    # every process finds the same entries that do not resolve; a compile that fails, only the one
    # that claimed the entry
    return {"kernels": len(info["kernels"]), "compiled": sum(p["compiled"] for p in parts),
            "skipped": parts[0]["unresolved"] + sum(p["failed"] for p in parts),
            "wall_s": time.perf_counter() - t0, "jobs": jobs}


def _last_line(text: str) -> str:
    """A child process's last line of stderr: what it failed with."""
    return (text.strip().splitlines() or ["(no output)"])[-1]


def byte_compile_package() -> bool:
    """Write the bytecode of tetherlib's own modules (``__pycache__/*.pyc`` beside them) where it is
    missing or stale; False when some could not be written (a read-only install: nothing else changes).

    The venv's packages are byte-compiled when they are installed (``Makefile``), tetherlib, installed
    from the clone, is not: where ``PYTHONDONTWRITEBYTECODE`` is set (as on this machine and its CI),
    every process compiled its ~100 modules again, ~0.3 s of each command line, test process and
    notebook kernel (``benchmarks/RESULTS.md``). A module edited later is compiled again in memory
    until the next ``tetherlib compile``: slower, never stale."""
    import compileall

    return bool(compileall.compile_dir(str(Path(__file__).resolve().parents[1]), quiet=2, workers=1))


def _first_cache(info: dict):
    """numba's cache of the manifest's first kernel that resolves (``_cache_path``: its folder,
    ``tetherlib/core/__pycache__`` or under ``NUMBA_CACHE_DIR``), or None when no entry resolves."""
    for entry in info["kernels"]:
        found = _resolve(entry, ())
        if found is not None:
            return getattr(found[0], "_cache", None)
    return None


@contextlib.contextmanager
def one_compile_at_a_time(folder: str | None):
    """Hold the lock of the kernels cached in ``folder`` (a file under the temporary folder, named by
    the folder's path) while compiling them; a second compile of the same kernels (two first commands
    in a fresh clone, ``make test`` beside ``make reproduce``) waits for the first and then loads what
    it wrote, instead of compiling every kernel beside it on the same cores. The lock goes with its
    process, however that ends (``flock``)."""
    if folder is None:
        yield
        return
    key = hashlib.sha1(os.path.realpath(folder).encode()).hexdigest()[:16]
    with open(Path(tempfile.gettempdir()) / f"tetherlib-compile-{key}.lock", "a+") as fh:
        try:
            fcntl.flock(fh, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            fh.seek(0)
            holder = fh.read().strip() or "?"
            print(f"tetherlib compile: waiting for another compile of these kernels (process {holder}) to "
                  "finish; its kernels are then loaded, not compiled again", file=sys.stderr, flush=True)
            fcntl.flock(fh, fcntl.LOCK_EX)
        fh.seek(0)
        fh.truncate()
        fh.write(str(os.getpid()))
        fh.flush()
        try:
            yield
        finally:
            fcntl.flock(fh, fcntl.LOCK_UN)


def _entries(info: dict, way: str) -> list[int]:
    """Indices of the entries one process compiles, in its order: all from the front; or from the
    back all but the roots, then the roots from the back. A root at the back calls kernels of the
    front (the right-hand side's tree): taken first, it would compile them beside the front process;
    once the two have met they are on disk."""
    kernels = info["kernels"]
    if way == "forward":
        return list(range(len(kernels)))
    back = list(reversed(range(len(kernels))))
    return [i for i in back if kernels[i]["depth"] >= 1] + [i for i in back if kernels[i]["depth"] == 0]


def _claim(claims: str, i: int) -> bool:
    """Whether this process takes entry i: the first to create its file in the folder ``claims`` does."""
    try:
        os.close(os.open(os.path.join(claims, str(i)), os.O_CREAT | os.O_EXCL | os.O_WRONLY))
    except FileExistsError:
        return False
    return True


def _resolve(entry: dict, args):
    """(dispatcher, argument types) of a manifest entry, or None when it no longer fits the code."""
    module, _, name = entry["kernel"].rpartition(".")
    try:
        disp = getattr(importlib.import_module(module), name)
    except (ImportError, AttributeError):  # a kernel renamed or removed: skip it
        return None
    if args is None or not hasattr(disp, "compile") or not hasattr(disp, "overloads"):
        return None
    return disp, tuple(args)


def _all_cached(found: list) -> bool:
    """Whether numba's cache already holds every root (kernel called from Python) of the manifest;
    then nothing is loaded, since a run loads its roots itself and their callees come linked in."""
    roots = [f for f in found if f is not None and f[2] == 0]
    for disp, args, _ in roots:
        cache = getattr(disp, "_cache", None)
        if cache is None or cache.load_overload(args, disp.targetctx) is None:
            return False
    return bool(roots)


def _child(way: str, manifest: str, claims: str) -> None:
    """One compiling process: prints {"compiled": n, "unresolved": m, "failed": k} as its last line
    (``claims``: the folder of :func:`_claim`)."""
    from numba.core import event

    compiled = [0]

    class _Count(event.Listener):
        def on_start(self, ev):
            pass

        def on_end(self, ev):
            # tetherlib's kernels, not numba's own overloads compiled inside them; a compile that failed
            # adds no overload (numba 0.68's Event.is_failed has its answer the wrong way round)
            disp = ev.data["dispatcher"]
            compiled[0] += (disp.py_func.__module__.startswith("tetherlib.")
                            and tuple(ev.data["args"]) in disp.overloads)

    event.register("numba:compile", _Count())
    import tetherlib.core  # noqa: F401  (drops a stale cache before anything loads from it)

    info = load_manifest(Path(manifest))
    found = [None if r is None else (*r, e["depth"])
             for e, r in ((e, _resolve(e, a)) for e, a in zip(info["kernels"], _arg_types(info)))]
    failed = 0
    if not _all_cached(found):
        for i in _entries(info, way):
            if found[i] is None or not _claim(claims, i):
                continue
            disp, args, _ = found[i]
            if args not in disp.overloads:
                try:
                    disp.compile(args)
                except Exception:  # types that no longer fit the kernel: the run compiles what it needs
                    failed += 1
    print(json.dumps({"compiled": compiled[0], "unresolved": sum(f is None for f in found), "failed": failed}))


def _reference_runs() -> None:
    """The runs whose kernels the manifest lists: a rigid run through its first crossings (the
    integrator with every tether model's branch, the crossing map and the capture), a driven
    climber (the drive's forces) and an elastic run (the Verlet integrator)."""
    from ..model.params import MAST
    from ..model.simulate import simulate

    simulate(MAST, 650.0, t_end=1000.0)
    simulate(MAST.with_(drive_speed=-0.5), MAST.length, t_end=30.0)
    simulate(MAST.with_(tether="elastic"), 650.0, t_end=2.0)


def _record_child(out: str) -> None:
    """Compile the reference runs on an empty cache, noting every kernel numba compiles."""
    from numba.core import event

    stack, done, arg_types = [], [], []

    class _Note(event.Listener):
        def on_start(self, ev):
            stack.append((ev.data["dispatcher"], ev.data["args"], time.perf_counter()))

        def on_end(self, ev):
            disp, args, t = stack.pop()
            f = disp.py_func
            # numba's own overloads (np.zeros and the like) compile inside their callers
            if f.__module__.startswith("tetherlib.") and "<locals>" not in f.__qualname__:
                done.append({"kernel": f"{f.__module__}.{f.__qualname__}", "depth": len(stack),
                             "seconds": round(time.perf_counter() - t, 2), "types": str(tuple(args))})
                arg_types.append(tuple(args))

    event.register("numba:compile", _Note())
    t0 = time.perf_counter()
    _reference_runs()
    blob = base64.b64encode(zlib.compress(pickle.dumps(arg_types), 9)).decode()
    Path(out).write_text(json.dumps({"seconds": time.perf_counter() - t0, "kernels": done, "args": blob}))


def record(path: Path = MANIFEST) -> dict:
    """Make the manifest again: a cold compile of the reference runs in an empty ``NUMBA_CACHE_DIR``."""
    import numba

    path = Path(path)
    if not path.parent.is_dir():
        raise ValueError(f"--manifest={str(path)!r}: the folder {str(path.parent)!r} does not exist")
    with tempfile.TemporaryDirectory(prefix="tetherlib-compile-") as tmp:
        raw = Path(tmp) / "raw.json"
        # the kernels' types do not depend on LLVM's optimisation: the recording compiles unoptimised
        # (214 s against 238 s) into a cache thrown away afterwards
        env = dict(os.environ, NUMBA_CACHE_DIR=str(Path(tmp) / "cache"), NUMBA_OPT="0")
        done = subprocess.run([sys.executable, "-m", __name__, "--record-child", str(raw)], env=env,
                              capture_output=True, text=True)
        if done.returncode != 0:
            raise RuntimeError(f"the recording run failed (status {done.returncode}): {_last_line(done.stderr)}")
        got = json.loads(raw.read_text())
    info = {"about": "kernels numba compiles for a rigid, a driven and an elastic run, callees first, with their argument "
                     "types (as text, and all of them pickled, zlib-compressed and base64-encoded in 'args'); written by 'python -m tetherlib compile --record', read by "
                     "'python -m tetherlib compile' (tetherlib/apps/precompile.py)",
            "numba": numba.__version__, "python": f"{sys.version_info.major}.{sys.version_info.minor}",
            "recorded": datetime.now(timezone.utc).strftime("%Y-%m-%d"),
            "compile_seconds": round(got["seconds"], 1), "kernels": got["kernels"], "args": got["args"]}
    path.write_text(json.dumps(info, indent=1) + "\n")
    return info


if __name__ == "__main__":
    if sys.argv[1] == "--child":
        _child(sys.argv[2], sys.argv[3], sys.argv[4])
    elif sys.argv[1] == "--record-child":
        _record_child(sys.argv[2])
