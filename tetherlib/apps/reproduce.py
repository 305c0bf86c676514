"""``python -m tetherlib reproduce``: run every notebook headless, collect figures, build the site.

Every ``notebooks/*.ipynb`` runs in sorted order (notebooks added later are included
automatically) with papermill, from the notebooks folder as working directory, so that relative
paths behave as in JupyterLab. ``-p NAME VALUE`` reaches every notebook whose ``parameters`` cell
defines NAME; a notebook with a ``fig_dir`` parameter writes its figures straight into
``OUT/figures``, and any other ``*.png`` path parameter's file is copied there afterwards. The
executed notebooks go to ``OUT/notebooks`` and the documentation site, built from them without
executing them again, to ``OUT/site`` (:mod:`tetherlib.apps.site`). ``--inplace`` instead re-executes
the notebooks where they are (``make notebooks``), so the stored outputs match the code.

The notebooks run on ``--jobs`` worker processes (default 2), one papermill (or nbclient) run per
process, the longest first (the times of the previous run in ``OUT/timings.json``, else those the
stored notebook recorded for its cells); the executed notebooks, the figures and the printed summary
do not depend on the order in which they finish: the time table printed at the end lists every
notebook by name, and the site is built after all have run. The notebooks' kernels get
``TETHERLIB_RUN_CACHE=OUT/cache`` (:mod:`tetherlib.analysis.run_cache`: slow runs stored, keyed by
parameters and the code's fingerprint, reused by the next run); ``--no-cache`` turns it off. They
also get ``TETHERLIB_STORED_RUNS=notebooks/stored`` (:mod:`tetherlib.analysis.stored_runs`: the runs
too slow for every reproduce, stored with the repository and checked against the code by a slow
test); ``--no-stored`` makes those runs again, ``--recompute-stored`` makes them and rewrites the files.
"""
from __future__ import annotations

import argparse
import ast
import contextlib
import functools
import json
import math
import os
import shutil
import sys
import tempfile
import time
from datetime import datetime
from pathlib import Path

NOTEBOOKS = Path(__file__).resolve().parents[2] / "notebooks"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--out", default="results", help="output folder (default: results/)")
    parser.add_argument("-p", "--parameter", nargs=2, action="append", default=[],
                        metavar=("NAME", "VALUE"),
                        help="set a notebook parameter (Python literal), in every notebook that has it")
    parser.add_argument("--notebooks", default=str(NOTEBOOKS), help="folder of the notebooks")
    parser.add_argument("--only", action="append", default=[], metavar="NAME",
                        help="run only notebooks whose file name contains NAME (repeatable)")
    parser.add_argument("--no-site", "--no-report", dest="no_site", action="store_true",
                        help="do not build the documentation site (make docs builds it later)")
    parser.add_argument("--dry-run", action="store_true",
                        help="list the notebooks and the parameters each would get; run nothing")
    parser.add_argument("--inplace", action="store_true",
                        help="re-execute the notebooks in place (stored outputs), no site")
    parser.add_argument("--timeout", type=float, default=900.0, help="per-cell timeout, s")
    parser.add_argument("--no-cache", action="store_true",
                        help="make every run again: no run cache (by default the notebooks share slow runs "
                             "through OUT/cache, keyed by parameters and code; deleting it empties it)")
    parser.add_argument("--no-stored", action="store_true",
                        help="make the runs stored with the repository (notebooks/stored/) again instead of "
                             "loading them; nothing is written there")
    parser.add_argument("--recompute-stored", action="store_true",
                        help="make the stored runs again and rewrite their files in notebooks/stored/ "
                             "(with their provenance), then run the notebooks on them")
    parser.add_argument("--jobs", type=int, default=DEFAULT_JOBS,
                        help=f"notebooks run at the same time, each in a worker process (default {DEFAULT_JOBS}; "
                             "1: one after the other in this process)")


#: notebooks run at the same time by default (the machine the targets are measured on has 2 cores)
DEFAULT_JOBS = 2


#: longest ``-p`` value, characters: a longer one is refused, not parsed
MAX_VALUE_CHARS = 10_000
_NO_DEFAULT = object()  # a parameter whose default is not a literal: any value is passed on


def parse_value(text: str, name: str = "VALUE"):
    """A ``-p`` value: a Python literal (600.0, 101, 'paper', [1, 2]) or else the plain string.

    ValueError for a value longer than ``MAX_VALUE_CHARS`` or too deeply nested to parse.
    """
    if len(text) > MAX_VALUE_CHARS:
        raise ValueError(f"-p {name}: the value has {len(text)} characters; at most {MAX_VALUE_CHARS} are allowed")
    try:
        return ast.literal_eval(text)
    except (ValueError, SyntaxError):
        return text
    except (MemoryError, RecursionError):
        raise ValueError(f"-p {name} {text[:30]!r}...: the value is nested too deeply to parse") from None


def _default(source: str):
    """A parameter's default value from its source text (``_NO_DEFAULT`` if not a literal)."""
    try:
        return ast.literal_eval(source)
    except (ValueError, SyntaxError, MemoryError, RecursionError, TypeError):
        return _NO_DEFAULT


def conform(name: str, value, source: str, notebook: str):
    """``value`` for a parameter whose default is ``source``: an int becomes a float where the
    default is a float; ValueError when the types differ otherwise (None: any value)."""
    default = _default(source)
    if default is _NO_DEFAULT or default is None:
        return value
    if type(default) is float and type(value) is int:
        return float(value)
    if type(value) is not type(default):
        raise ValueError(f"-p {name} {value!r}: {notebook} has {name} = {source} ({type(default).__name__}); "
                         f"a {type(value).__name__} is not allowed")
    return value


def select(folder: Path, only=()) -> list[Path]:
    """The notebooks to run, sorted by name."""
    if not folder.is_dir():
        raise ValueError(f"--notebooks={str(folder)!r} is not a folder")
    paths = sorted(p for p in folder.glob("*.ipynb") if not p.name.startswith("."))
    if only:
        paths = [p for p in paths if any(o in p.name for o in only)]
    return paths


def notebook_parameters(path: Path) -> dict:
    """Names and default values (their source text) of the notebook's ``parameters`` cell."""
    return dict(_inspect(str(path), path.stat().st_mtime_ns))


@functools.lru_cache(maxsize=256)
def _inspect(path: str, mtime_ns: int) -> tuple:
    import papermill

    return tuple((name, spec["default"]) for name, spec in papermill.inspect_notebook(path).items())


def plans(paths: list[Path], overrides: dict, fig_dir: Path) -> dict:
    """The parameters of every notebook (:func:`plan`); ValueError, before anything runs, for a
    name that no selected notebook has (the message lists the known ones) or a wrong type."""
    known = set().union(*(notebook_parameters(p) for p in paths))
    unknown = sorted(set(overrides) - known)
    if unknown:
        name = unknown[0]
        for path in paths:  # assigned in the cell, but papermill cannot read its line
            line = assigned_lines(path).get(name)
            if line is not None:
                raise ValueError(f"-p {name}: {path.name} sets {name} on line {line[0]} of its parameters "
                                 f"cell, but papermill cannot read that line ({line[1]!r}; one '=' a line, "
                                 "comments included); fix the line")
        raise ValueError(f"-p {name}: no selected notebook has a parameter {name!r}; "
                         f"known: {', '.join(sorted(known))}")
    return {path: plan(path, overrides, fig_dir) for path in paths}


def assigned_lines(path: Path) -> dict:
    """Every name the notebook's ``parameters`` cell assigns, as Python reads it (not papermill):
    name -> (line number in the cell, the line)."""
    import nbformat

    for cell in nbformat.read(path, as_version=4).cells:
        if "parameters" in cell.metadata.get("tags", []):
            lines = cell.source.splitlines()
            try:
                tree = ast.parse(cell.source)
            except SyntaxError:
                return {}
            return {t.id: (node.lineno, lines[node.lineno - 1]) for node in tree.body
                    if isinstance(node, ast.Assign) for t in node.targets if isinstance(t, ast.Name)}
    return {}


def failure(err: BaseException, path: Path) -> str:
    """One line on a failed notebook: the exception's name and message and the cell that raised."""
    ename = getattr(err, "ename", None)
    if ename:  # papermill's PapermillExecutionError and nbclient's CellExecutionError carry it
        source = getattr(err, "source", "") or ""
        if not source and str(err).count("------------------") >= 2:  # nbclient quotes the cell
            source = str(err).split("------------------")[1].strip("\n")
        lines = [line for line in source.splitlines() if line.strip()]
        index = getattr(err, "cell_index", "?")
        try:  # the index in the notebook as stored, not counting the injected-parameters cell
            import nbformat
            cells = nbformat.read(path, as_version=4).cells
            index = next(i for i, c in enumerate(cells) if c.source == source)
        except (StopIteration, OSError, ValueError):
            pass
        evalue = " ".join(str(getattr(err, "evalue", "")).split())[:200]
        return f"{ename}{': ' + evalue if evalue else ''} in cell {index} ({lines[0] if lines else ''!r})"
    text = next((line.strip() for line in str(err).splitlines() if line.strip()), "")
    return f"{type(err).__name__}: {text[:200]}" if text else type(err).__name__


def plan(path: Path, overrides: dict, fig_dir: Path) -> dict:
    """Parameters to pass to one notebook: the overrides it has (their types checked against its
    defaults, see :func:`conform`), and ``fig_dir`` if it has one."""
    have = notebook_parameters(path)
    params = {k: conform(k, v, have[k], path.name) for k, v in overrides.items() if k in have}
    if "fig_dir" in have:
        params["fig_dir"] = str(fig_dir)
    return params


def _pngs_named(path: Path, params: dict, cwd: Path) -> list[Path]:
    """Figure files named by the notebook's parameters (for notebooks without ``fig_dir``)."""
    out = []
    for name, default in notebook_parameters(path).items():
        value = params.get(name, default)
        value = value.strip("'\"") if isinstance(value, str) else value
        if isinstance(value, str) and value.endswith(".png"):
            out.append((cwd / value).resolve())
    return out


@contextlib.contextmanager
def kernel_sockets():
    """A traitlets ``Config`` for the kernels started meanwhile: Unix sockets in a folder of their
    own instead of TCP ports (POSIX; elsewhere jupyter_client's defaults).

    jupyter_client picks a kernel's five TCP ports by binding port 0 and letting go; another process
    that starts a kernel at the same moment (the second worker of ``--jobs 2``, a test worker running
    nbval) can be handed the same port, and the kernel then dies before it replies ("Address already
    in use"; seen in CI). A socket path in a fresh folder cannot be taken by anyone else.
    """
    from traitlets.config import Config

    quiet = {"NotebookClient": {"kernel_manager_class": quiet_shutdown_manager()}}
    if os.name != "posix":
        yield Config(quiet)
        return
    # short prefix: a Unix socket path must stay under ~100 bytes
    with tempfile.TemporaryDirectory(prefix="tlk-") as folder:
        yield Config({**quiet, "KernelManager": {"transport": "ipc", "ip": os.path.join(folder, "k")}})


@functools.cache
def quiet_shutdown_manager() -> type:
    """nbclient's kernel manager, except that a kernel is shut down without the SIGINT that
    jupyter_client sends it first.

    The kernel of a notebook whose cells have all run is idle, so the interrupt stops nothing; but
    when it lands while ipykernel is still inside a message handler, the kernel writes
    ``[IPKernelApp] ERROR | KeyboardInterrupt caught in kernel.`` to the terminal (one notebook in
    ten to twenty of a ``make reproduce``), an error line for a run that went well. A kernel still busy
    (a cell past its timeout) does not answer the shutdown request and is killed after jupyter_client's
    ``shutdown_wait_time`` instead. Every other interrupt (nbclient's own, on a timeout) is sent.
    """
    from jupyter_client import AsyncKernelManager

    class QuietShutdownKernelManager(AsyncKernelManager):
        async def _async_interrupt_kernel(self) -> None:
            if self.shutting_down:  # set by shutdown_kernel before it interrupts
                return
            await super()._async_interrupt_kernel()

    return QuietShutdownKernelManager


def execute_inplace(path: Path, timeout: float) -> None:
    """Run ``path`` from its folder and write it back with its outputs: no widget state, and each
    widget view replaced by the explorer's hint (a stored view could only show an error)."""
    import nbformat
    from nbclient import NotebookClient

    from ..views.explorer import hint_only  # matplotlib and ipywidgets: only when executing

    nb = nbformat.read(path, as_version=4)
    with kernel_sockets() as config:
        NotebookClient(nb, timeout=timeout, kernel_name="python3", config=config,
                       resources={"metadata": {"path": str(path.parent)}}).execute()
    hint_only(nb)
    nbformat.write(nb, path)


def _error(message) -> int:
    print(f"tetherlib reproduce: error: {message}", file=sys.stderr)
    return 2


def stored_seconds(path: Path) -> float:
    """Seconds the stored notebook's cells took when it was last executed (nbclient records each
    cell's start and reply in ``metadata.execution``); 0.0 when it recorded none."""
    import nbformat

    try:
        cells = nbformat.read(path, as_version=4).cells
    except (OSError, ValueError):
        return 0.0
    total = 0.0
    for cell in cells:
        ex = cell.get("metadata", {}).get("execution", {})
        start, end = ex.get("iopub.execute_input"), ex.get("shell.execute_reply")
        if start and end:
            try:
                total += (datetime.fromisoformat(end.replace("Z", "+00:00"))
                          - datetime.fromisoformat(start.replace("Z", "+00:00"))).total_seconds()
            except ValueError:
                continue
    return max(total, 0.0)


def expected_seconds(paths: list[Path], previous: Path | None = None) -> dict:
    """How long each notebook is expected to take, s: its time in ``previous`` (the
    ``timings.json`` of an earlier run) if there, else :func:`stored_seconds`."""
    known = {}
    if previous is not None and previous.is_file():
        try:
            data = json.loads(previous.read_text())
            known = {k: float(v) for k, v in data.items() if isinstance(v, (int, float))}
        except (OSError, ValueError, AttributeError):
            known = {}
    return {p: known.get(p.name, stored_seconds(p)) for p in paths}


def longest_first(paths: list[Path], expected: dict) -> list[Path]:
    """``paths`` in the order to start them: the longest expected first (ties by name), so that
    the slowest notebook does not start last and leave one worker idle at the end."""
    return sorted(paths, key=lambda p: (-expected.get(p, 0.0), p.name))


def _execute_one(job: tuple) -> tuple:
    """Run one notebook (in a worker process or in this one): ``job`` is (path, target or None for
    in place, parameters, timeout). Returns (name, seconds, error line or None); never raises."""
    path, target, params, timeout = job
    path = Path(path)
    t0 = time.perf_counter()
    error = None
    try:
        if target is None:
            execute_inplace(path, timeout)
        else:
            import papermill

            with kernel_sockets() as config:
                papermill.execute_notebook(str(path), str(target), parameters=params, cwd=str(path.parent),
                                           kernel_name="python3", progress_bar=False, execution_timeout=timeout,
                                           config=config)
    except Exception as err:  # noqa: BLE001 -- papermill raises its own types; reported, the others go on
        error = failure(err, path)
    return path.name, time.perf_counter() - t0, error


def execute_all(jobs: list[tuple], workers: int, done=None) -> dict:
    """Run every job of :func:`_execute_one` on ``workers`` processes (1: here, in order), in the
    order given; ``done(name, seconds, error)`` is called as each finishes (in the order they
    finish). Returns name -> (seconds, error or None)."""
    results = {}

    def finished(res):
        results[res[0]] = res[1:]
        if done is not None:
            done(*res)

    if workers == 1 or len(jobs) < 2:
        for job in jobs:
            finished(_execute_one(job))
        return results
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor, as_completed

    # spawn: a clean interpreter per worker (no threads or open kernels inherited from this one)
    pool = ProcessPoolExecutor(max_workers=min(workers, len(jobs)), mp_context=multiprocessing.get_context("spawn"))
    try:
        futures = [pool.submit(_execute_one, job) for job in jobs]
        for fut in as_completed(futures):
            finished(fut.result())
    finally:
        pool.shutdown(wait=True, cancel_futures=True)
    return results


def time_table(timings: dict, failed=(), extra: dict | None = None) -> str:
    """The per-notebook wall times as a table, by notebook name, then ``extra`` rows (label -> s)."""
    lines = [f"{'notebook':40s} {'wall [s]':>8s}"]
    for name in sorted(timings):
        lines.append(f"{name:40s} {timings[name]:8.1f}{'  FAILED' if name in failed else ''}")
    for label, secs in (extra or {}).items():
        lines.append(f"{label:40s} {secs:8.1f}")
    return "\n".join(lines)


def run(args) -> int:
    t_start = time.perf_counter()  # the total in the time table counts the checks and the plans too
    from tqdm.auto import tqdm

    if not (args.timeout > 0 and math.isfinite(args.timeout)):
        return _error(f"--timeout={args.timeout} must be a finite number of seconds > 0")
    if not 1 <= args.jobs <= 64:
        return _error(f"--jobs={args.jobs} must be between 1 and 64")
    if args.inplace and args.parameter:
        return _error("-p is not applied with --inplace (the stored notebooks run with their own parameters)")
    try:
        paths = select(Path(args.notebooks), args.only)
    except ValueError as err:
        return _error(err)
    if not paths:
        return _error("no notebooks selected")
    out = Path(args.out).resolve()
    if out.exists() and not out.is_dir():
        return _error(f"--out={args.out!r} is a file; give a folder")
    fig_dir, nb_dir = out / "figures", out / "notebooks"
    try:
        overrides = {name: parse_value(value, name) for name, value in args.parameter}
        planned = plans(paths, overrides, fig_dir)
    except ValueError as err:
        return _error(err)
    if args.dry_run:
        for path in paths:
            print(f"{path.name}: {planned[path]}")
        return 0
    if args.no_stored and args.recompute_stored:
        return _error("--no-stored and --recompute-stored: give one of them")
    previous = None if args.inplace else out / "timings.json"
    from ..analysis import run_cache, stored_runs

    stored = None if args.no_stored else Path(args.notebooks).resolve() / "stored"
    # a fresh run cache would hand back the runs being recomputed
    cache = None if args.no_cache or args.recompute_stored else out / "cache"
    with _environment(run_cache.ENV, cache), _environment(stored_runs.ENV, stored), \
            _environment(stored_runs.RECOMPUTE_ENV, "1" if args.recompute_stored else None, force=True):
        return _execute(args, paths, planned, out, fig_dir, nb_dir, previous, t_start, tqdm)


@contextlib.contextmanager
def _environment(name: str, value, force: bool = False):
    """The variable ``name`` set to ``value`` for the notebook kernels started meanwhile (left as it
    is when already set, unless ``force``; None: unset, what it turns on off), restored afterwards."""
    old = os.environ.get(name)
    if value is None:
        os.environ.pop(name, None)
    elif old is None or force:
        os.environ[name] = str(value)
    try:
        yield
    finally:
        if old is None:
            os.environ.pop(name, None)
        else:
            os.environ[name] = old


def _execute(args, paths, planned, out, fig_dir, nb_dir, previous, t_start, tqdm) -> int:
    order = longest_first(paths, expected_seconds(paths, previous))
    bar = tqdm(total=len(paths), desc="notebooks", unit="nb")

    def done(name, secs, error):
        bar.update()
        bar.set_postfix_str(name)
        if error is not None:
            tqdm.write(f"{name}: FAILED: {error}{' (not written)' if args.inplace else ''}")

    if args.inplace:
        results = execute_all([(str(p), None, {}, args.timeout) for p in order], args.jobs, done)
        bar.close()
        timings = {name: secs for name, (secs, _) in results.items()}
        failed = sorted(name for name, (_, err) in results.items() if err is not None)
        print(time_table(timings, failed, {"total (wall)": time.perf_counter() - t_start}))
        if failed:
            print(f"tetherlib reproduce: {len(failed)} notebook(s) failed: {', '.join(failed)}", file=sys.stderr)
            return 1
        return 0

    fig_dir.mkdir(parents=True, exist_ok=True)
    nb_dir.mkdir(parents=True, exist_ok=True)
    results = execute_all([(str(p), str(nb_dir / p.name), planned[p], args.timeout) for p in order], args.jobs, done)
    bar.close()
    timings = {p.name: results[p.name][0] for p in paths}  # by name: the same file whatever finished first
    failed = [p.name for p in paths if results[p.name][1] is not None]
    executed = [nb_dir / p.name for p in paths if (nb_dir / p.name).exists()]
    for path in paths:
        for png in _pngs_named(path, planned[path], path.parent):
            if png.exists() and png.parent != fig_dir:
                shutil.copy2(png, fig_dir / png.name)
    (out / "timings.json").write_text(json.dumps(timings, indent=1))
    t_notebooks = time.perf_counter() - t_start
    print(f"figures: {fig_dir} ({len(list(fig_dir.glob('*.png')))} PNG files)")
    extra = {f"all notebooks (wall, {min(args.jobs, len(paths))} at a time)": t_notebooks}
    status = 0
    if not args.no_site and executed:
        from . import site

        t0 = time.perf_counter()
        try:
            index = site.build(out / "site", Path(args.notebooks), nb_dir)
        except RuntimeError as err:
            print(f"tetherlib reproduce: the site could not be built: {err}", file=sys.stderr)
            status = 1
        else:
            print(f"site: {index} (serve it with python -m http.server -d {out / 'site'}, or open the file)")
        extra["site"] = time.perf_counter() - t0
    extra["total (wall)"] = time.perf_counter() - t_start
    print(time_table(timings, failed, extra))
    if failed:
        print(f"tetherlib reproduce: {len(failed)} notebook(s) failed: {', '.join(failed)}", file=sys.stderr)
        return 1
    return status
