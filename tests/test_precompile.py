"""The kernels compiled ahead of the first run, on two processes (``python -m tetherlib compile``)."""
import base64
import json
import os
import pickle
import subprocess
import sys
import threading
import time
import zlib

import numba
import pytest

from tetherlib.apps import precompile as pc

INFO = pc.load_manifest()


def _compile(tmp_path, manifest, *flags):
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path / "cache"))
    return subprocess.run([sys.executable, "-m", "tetherlib", "compile", "--manifest", str(manifest), *flags],
                          env=env, capture_output=True, text=True, timeout=300)


def test_every_entry_names_a_kernel_and_its_types():
    assert INFO["numba"] == numba.__version__
    assert len(INFO["kernels"]) > 100
    types = pc._arg_types(INFO)
    for entry, args in zip(INFO["kernels"], types):
        found = pc._resolve(entry, args)
        assert found is not None, entry["kernel"]
        disp, args = found
        assert str(args) == entry["types"], entry["kernel"]
    # callees first: numba finishes a root (a kernel called from Python) after every kernel nested in it
    assert INFO["kernels"][-1]["depth"] == 0
    kernels = [e["kernel"] for e in INFO["kernels"]]
    assert "tetherlib.core.integrator.integrate_segment" in kernels and "tetherlib.core.verlet" in " ".join(kernels)


def test_the_back_end_takes_the_roots_last():
    forward, backward = pc._entries(INFO, "forward"), pc._entries(INFO, "backward")
    assert forward == list(range(len(INFO["kernels"])))
    assert sorted(backward) == forward
    depth = [INFO["kernels"][i]["depth"] for i in backward]
    n_roots = depth.count(0)
    assert 0 < n_roots < len(depth) and min(depth[:-n_roots]) >= 1 and set(depth[-n_roots:]) == {0}
    assert backward[:-n_roots] == sorted(backward[:-n_roots], reverse=True)
    assert backward[-n_roots:] == sorted(backward[-n_roots:], reverse=True)


def test_an_entry_is_claimed_once(tmp_path):
    assert pc._claim(str(tmp_path), 7) and not pc._claim(str(tmp_path), 7)  # the other process leaves it
    assert pc._claim(str(tmp_path), 8)


def _small_manifest(tmp_path):
    """The cheapest leaf of the manifest, a kernel that does not exist, and the leaf again on types it
    does not accept."""
    ks, types = INFO["kernels"], pc._arg_types(INFO)
    # a leaf (nothing compiled inside it: the entry before it is no deeper) on plain numbers
    leaves = [i for i, e in enumerate(ks) if e["depth"] >= 1 and i > 0 and ks[i - 1]["depth"] <= e["depth"]
              and set(e["types"].strip("(),").replace(" ", "").split(",")) <= {"float64", "int64"}]
    i = min(leaves, key=lambda i: ks[i]["seconds"])
    leaf = ks[i]
    gone = dict(leaf, kernel="tetherlib.core.geometry.no_such_kernel")
    wrong = (numba.types.none,) * len(types[i])
    blob = base64.b64encode(zlib.compress(pickle.dumps([types[i], types[i], wrong]))).decode()
    path = tmp_path / "manifest.json"
    path.write_text(json.dumps(dict(INFO, kernels=[leaf, gone, leaf], args=blob)))
    return path, leaf


@pytest.mark.slow  # ~7 s (make test runs the compile command itself)
def test_it_compiles_once_then_loads_and_skips_what_no_longer_fits(tmp_path):
    path, leaf = _small_manifest(tmp_path)
    first = _compile(tmp_path, path, "--jobs", "1")
    assert first.returncode == 0, first.stderr
    assert "3 kernels ready" in first.stdout and "(1 compiled" in first.stdout and "2 manifest entries" in first.stdout
    module = leaf["kernel"].rsplit(".", 2)[-2]
    cached = list((tmp_path / "cache").rglob(f"{module}.*.nbi"))
    assert cached, "numba wrote no cache index for the compiled kernel"
    again = _compile(tmp_path, path, "--jobs", "2")
    assert again.returncode == 0, again.stderr
    assert "(0 compiled" in again.stdout and "on 2 processes" in again.stdout


def test_a_manifest_of_another_numba_compiles_nothing(tmp_path):
    path = tmp_path / "manifest.json"
    path.write_text(json.dumps(dict(INFO, numba="0.1.0")))
    done = _compile(tmp_path, path)
    assert done.returncode == 0, done.stderr
    assert "recorded with numba 0.1.0" in done.stdout and "compile when a run first calls them" in done.stdout
    assert not list(tmp_path.rglob("*.nbi")), "a kernel was compiled"


@pytest.mark.parametrize("flags, status, words", [
    (("--jobs", "3"), 2, "--jobs=3: 1 or 2"),
    (("--jobs", "0"), 2, "--jobs=0: 1 or 2"),
])
def test_bad_jobs_refused(tmp_path, flags, status, words):
    done = _compile(tmp_path, pc.MANIFEST, *flags)
    assert done.returncode == status and words in done.stderr and done.stdout == ""


def test_a_file_that_is_no_manifest_refused(tmp_path):
    path = tmp_path / "notes.json"
    path.write_text('{"kernels": 3}')
    done = _compile(tmp_path, path)
    assert done.returncode == 1 and "is not a kernel manifest" in done.stderr and str(path) in done.stderr
    absent = _compile(tmp_path, tmp_path / "m.json")
    assert absent.returncode == 1 and f"--manifest={str(tmp_path / 'm.json')!r}: No such file" in absent.stderr
    missing = _compile(tmp_path, tmp_path / "nothing" / "m.json", "--record")
    assert missing.returncode == 1 and "does not exist" in missing.stderr


@pytest.mark.slow
def test_the_manifest_is_what_the_runs_compile(tmp_path):
    """A cold compile of the reference runs (~3 min): the committed list must be what it compiles."""
    fresh = pc.record(tmp_path / "manifest.json")

    def keys(info):
        return {(e["kernel"], e["types"]) for e in info["kernels"]}

    stale, missing = keys(INFO) - keys(fresh), keys(fresh) - keys(INFO)
    assert not stale and not missing, (
        f"tetherlib/apps/kernels.manifest.json is out of date ({len(stale)} entries the runs no longer compile, "
        f"{len(missing)} it lacks): run 'python -m tetherlib compile --record'")


def test_nothing_compiled_ahead_where_numba_cannot_cache(monkeypatch):
    from numba.core.caching import NullCache

    first = pc._resolve(INFO["kernels"][0], pc._arg_types(INFO)[0])[0]
    monkeypatch.setattr(first, "_cache", NullCache())
    stats = pc.compile_kernels(jobs=2)
    assert "numba cannot write its cache here" in stats["note"] and "kernels" not in stats


def _hold(folder, held, release):
    with pc.one_compile_at_a_time(folder):
        held.set()
        release.wait(10)


def test_a_second_compile_of_the_same_kernels_waits_for_the_first(tmp_path, capsys):
    held, release, order = threading.Event(), threading.Event(), []
    first = threading.Thread(target=_hold, args=(str(tmp_path), held, release))
    first.start()
    assert held.wait(10)

    def second():
        with pc.one_compile_at_a_time(str(tmp_path)):
            order.append("second")

    waiting = threading.Thread(target=second)
    waiting.start()
    waiting.join(0.5)
    assert waiting.is_alive() and order == []  # it waits while the first holds the lock
    release.set()
    first.join(10)
    waiting.join(10)
    assert order == ["second"]
    err = capsys.readouterr().err
    assert f"waiting for another compile of these kernels (process {os.getpid()})" in err


def test_compiles_of_other_cache_folders_do_not_wait(tmp_path):
    held, release, done = threading.Event(), threading.Event(), []
    first = threading.Thread(target=_hold, args=(str(tmp_path / "a"), held, release))
    first.start()
    assert held.wait(10)

    def other():
        with pc.one_compile_at_a_time(str(tmp_path / "b")):
            done.append(True)

    t = threading.Thread(target=other)
    t.start()
    t.join(5)
    release.set()
    first.join(10)
    assert done == [True]


def test_compile_kernels_waits_for_a_compile_of_its_cache_folder(monkeypatch):
    folder = pc._first_cache(INFO)._cache_path
    assert folder is not None and os.path.isdir(folder)
    calls = []
    monkeypatch.setattr(pc, "_compile_all", lambda info, jobs, manifest: calls.append(jobs) or {"compiled": 0})
    held, release, out = threading.Event(), threading.Event(), []
    first = threading.Thread(target=_hold, args=(folder, held, release))
    first.start()
    assert held.wait(10)
    second = threading.Thread(target=lambda: out.append(pc.compile_kernels(jobs=2)))
    second.start()
    second.join(0.5)
    assert second.is_alive() and calls == []
    release.set()
    first.join(10)
    second.join(10)
    assert calls == [2] and out == [{"compiled": 0}]


def test_the_package_is_byte_compiled(monkeypatch):
    import importlib.util

    import tetherlib.apps.params_cli as mod

    pyc = importlib.util.cache_from_source(mod.__file__)
    if os.path.exists(pyc):
        os.remove(pyc)
    assert pc.byte_compile_package()
    assert os.path.exists(pyc) and os.path.getmtime(pyc) >= os.path.getmtime(mod.__file__)
    # and the compile command does it before the kernels
    seen = []
    monkeypatch.setattr(pc, "byte_compile_package", lambda: seen.append("bytecode") or True)
    monkeypatch.setattr(pc, "_compile_all", lambda info, jobs, manifest: seen.append("kernels") or {})
    pc.compile_kernels(jobs=1)
    assert seen == ["bytecode", "kernels"]
