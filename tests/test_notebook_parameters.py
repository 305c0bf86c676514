"""Every parameter of every notebook can be set with ``reproduce -p``, and papermill reads every
parameters cell without a warning.

The parameters are enumerated as Python reads the cell (``ast``), not as papermill does: a line
papermill cannot parse would otherwise drop out of the list instead of failing the test. Each
notebook gets one ``reproduce --only NAME --dry-run`` with a ``-p`` for every one of its
parameters, a value of the default's type (numbers changed, so that the plan shows the value was
passed; strings and lists as they are). Nothing is executed.
"""
import ast
import subprocess
import sys
from pathlib import Path

import pytest

from tetherlib.apps.reproduce import NOTEBOOKS, assigned_lines, select

PATHS = select(NOTEBOOKS)


def _value(default):
    """A value of the default's type for ``-p`` (bool before int: a bool is an int)."""
    if isinstance(default, bool):
        return not default
    if isinstance(default, (int, float)):
        return default + 1
    return default


def _defaults(path: Path) -> dict:
    params = {}
    for name, (_, line) in assigned_lines(path).items():
        params[name] = ast.literal_eval(ast.parse(line).body[0].value)
    return params


def test_every_notebook_has_parameters():
    assert len(PATHS) >= 13
    counts = {p.name: len(_defaults(p)) for p in PATHS}
    assert all(n >= 1 for n in counts.values()), counts
    assert sum(counts.values()) >= 81  # the count when issue 21 was filed


@pytest.fixture(scope="module")
def dry_runs():
    """One dry run per notebook with every parameter set, run side by side: path -> (values, run)."""
    procs = {}
    for path in PATHS:
        values = {name: _value(d) for name, d in _defaults(path).items()}
        argv = [sys.executable, "-m", "tetherlib", "reproduce", "--only", path.name, "--dry-run"]
        for name, v in values.items():
            argv += ["-p", name, repr(v)]
        procs[path] = (values, subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True))
    done = {}
    for path, (values, proc) in procs.items():
        out, err = proc.communicate(timeout=300)
        done[path] = (values, proc.returncode, out, err)
    return done


@pytest.mark.slow  # ~45 s: a dry run of every notebook, one process each
@pytest.mark.parametrize("path", PATHS, ids=[p.name for p in PATHS])
def test_every_parameter_is_accepted_and_reaches_the_notebook(dry_runs, path):
    values, status, out, err = dry_runs[path]
    assert "Unable to parse" not in err + out, err  # papermill read every line of the cell
    assert status == 0 and "error" not in err, err
    line = next(ln for ln in out.splitlines() if ln.startswith(path.name + ": "))
    planned = ast.literal_eval(line.split(": ", 1)[1])
    for name, v in values.items():
        if name == "fig_dir":  # reproduce points it at OUT/figures whatever is given
            assert planned[name].endswith("figures")
        else:
            assert planned[name] == v, (name, planned.get(name), v)
    assert set(planned) == set(values)
