"""The kernels compiled without numba's reference counting (``tetherlib.core.jit``)."""
import ast
import json
import os
import subprocess
import sys
from pathlib import Path

from numba.core import types

import tetherlib.core
from tetherlib.apps import precompile as pc
from tetherlib.core import jit

CORE = Path(tetherlib.core.__file__).parent

# runs through every model and event whose kernels hold arrays: crossings of the free and the
# driven crawler (the contact matrix), the slack tether's snaps and a capture, the elastic
# tether's Verlet steps, drag on an eccentric orbit, the 3D chain with J2; then numba's count of
# the arrays it allocated and freed (NUMBA_NRT_STATS), the results deleted
RUNS = """
import gc, json
import tetherlib as tl
from tetherlib.model.initial import turned_state
from numba.core.runtime import rtsys
small = tl.MAST.with_(n_particles=11)
j2 = small.with_(j2=True, inclination=0.5, atmosphere="exponential")

def runs():
    yield tl.simulate(small, S0=650.0, t_end=1500.0)  # three crossings
    yield tl.simulate(small.with_(drive_speed=1.0), S0=650.0, t_end=300.0)
    yield tl.simulate(tl.MAST.with_(n_particles=21, tether="slack", drive_force=0.002), t_end=1300.0)
    yield tl.simulate(small.with_(tether="elastic"), S0=650.0, t_end=30.0)
    yield tl.simulate(small.with_(atmosphere="msis", eccentricity=0.01), S0=650.0, t_end=300.0)
    yield tl.simulate(j2, None, initial=turned_state(j2, 650.0, 0.1, 0.05), t_end=300.0)

for r in runs():  # the first of each compiled (loaded) before counting
    del r
gc.collect()
before = rtsys.get_allocation_stats()
events = []
for r in runs():
    events.append([len(r.crossings), len(r.captures)])
    del r
gc.collect()
after = rtsys.get_allocation_stats()
print(json.dumps({"events": events, **{f: getattr(after, f) - getattr(before, f) for f in after._fields}}))
"""


def _counted(code: str, cache=None) -> dict:
    env = dict(os.environ, NUMBA_NRT_STATS="1")
    if cache is not None:  # a script's own kernels: numba caches them beside it, not in the package's cache
        (cache / "script.py").write_text(code)
        env["NUMBA_CACHE_DIR"] = str(cache / "numba")
    cmd = [sys.executable, str(cache / "script.py")] if cache is not None else [sys.executable, "-c", code]
    out = subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=600)
    assert out.returncode == 0, out.stderr[-3000:]
    return json.loads(out.stdout.strip().splitlines()[-1])


def test_every_array_a_run_allocates_is_freed():
    stats = _counted(RUNS)
    crossings, captures = (sum(e[i] for e in stats["events"]) for i in (0, 1))
    assert crossings >= 7 and captures >= 1, stats["events"]  # the runs reached the events they are for
    assert stats["alloc"] > 0, stats  # the count works: the runs allocated their work arrays
    assert stats["alloc"] == stats["free"] and stats["mi_alloc"] == stats["mi_free"], stats


def test_the_count_sees_an_array_a_kernel_without_counting_never_releases(tmp_path):
    # the failure the test above is for: an array returned into a kernel compiled without counting
    leaky = """
import json, numpy as np
from numba.core.runtime import rtsys
from tetherlib.core.jit import allocating_kernel, kernel

@allocating_kernel
def pair(n):
    return np.zeros(n), np.ones(n)

@kernel
def uses(n):
    a, b = pair(n)
    return a[0] + b[0]

uses(3)
before = rtsys.get_allocation_stats()
uses(3)
after = rtsys.get_allocation_stats()
print(json.dumps({f: getattr(after, f) - getattr(before, f) for f in after._fields}))
"""
    stats = _counted(leaky, tmp_path)
    assert stats["mi_alloc"] == 2 and stats["mi_free"] == 0, stats


def _decorators(fn: ast.FunctionDef) -> list:
    return [d.func.id if isinstance(d, ast.Call) else getattr(d, "id", getattr(d, "attr", None))
            for d in fn.decorator_list]


def test_every_kernel_states_whether_it_counts_references():
    # numba lets a callee inherit its first caller's choice: a bare njit in core would compile
    # without counting when a kernel without it calls it first, and fail if it allocates
    found = 0
    for path in sorted(CORE.glob("*.py")):
        if path.name == "jit.py":
            continue
        tree = ast.parse(path.read_text())
        assert "njit" not in {getattr(n, "id", None) for n in ast.walk(tree)}, path.name
        for fn in (n for n in tree.body if isinstance(n, ast.FunctionDef)):
            found += bool({"kernel", "allocating_kernel"} & set(_decorators(fn)))
    assert found == len(jit.UNCOUNTED) + len(jit.COUNTED) > 200
    assert 10 <= len(jit.COUNTED) < len(jit.UNCOUNTED) / 5  # counting is the exception


def _holds_array(t) -> bool:
    return isinstance(t, types.Array) or (isinstance(t, types.BaseTuple) and any(map(_holds_array, t.types)))


def test_no_kernel_without_counting_returns_an_array():
    # numba lets such a kernel return views of its arguments; a caller that counts would then
    # release them once too often, and free the argument (a System's work array, say) under it.
    # Inlined kernels are lowered in their callers: they may. Every kernel the manifest lists
    # (compiled by ``tetherlib compile``: loaded from numba's cache here)
    info = pc.load_manifest()
    uncounted = {id(d) for d in jit.UNCOUNTED}
    checked = 0
    for entry, args in zip(info["kernels"], pc._arg_types(info)):
        found = pc._resolve(entry, args)
        if found is None:  # a kernel renamed or removed since the manifest was recorded
            continue
        disp, args = found
        if id(disp) not in uncounted or disp.targetoptions.get("inline") == "always":
            continue
        try:
            disp.compile(args)
        except TypeError:  # an entry the code changed under (``tetherlib compile --record`` renews them)
            continue
        returned = disp.overloads[args].signature.return_type
        assert not _holds_array(returned), (entry["kernel"], returned)
        checked += 1
    assert checked > 150
