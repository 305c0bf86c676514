"""The kernels' cache is dropped as a whole when a kernel source changes, and says so
(``tetherlib.core._drop_stale_kernel_cache``): numba would keep a caller compiled against the old
code of a callee in another file. Run on a folder of its own, never on the package's cache."""
import pytest

from tetherlib.core import _drop_stale_kernel_cache as drop


@pytest.fixture()
def package(tmp_path, monkeypatch):
    monkeypatch.delenv("NUMBA_CACHE_DIR", raising=False)
    core, apps = tmp_path / "core", tmp_path / "apps"
    for d in (core, apps):
        (d / "__pycache__").mkdir(parents=True)
    (core / "a.py").write_text("x = 1\n")
    (core / "b.py").write_text("y = 2\n")
    (apps / "costs.py").write_text("z = 3\n")
    return core, apps


def _cached(d, name):
    for ext in (".nbi", ".nbc"):
        (d / "__pycache__" / f"{name}{ext}").write_bytes(b"kernel")
    (d / "__pycache__" / f"{name}.cpython-311.pyc").write_bytes(b"bytecode")


def _run(core, apps):
    lines = []
    return drop(core, (apps / "costs.py",), lines.append), lines


def test_an_empty_cache_is_told_once(package):
    core, apps = package
    line, printed = _run(core, apps)
    assert printed == [line] and "is empty: nothing compiled yet" in line and "tetherlib compile" in line
    assert line.endswith("\n") and line.count("\n") == 1
    assert (core / "__pycache__" / "kernels.sha1").exists()
    assert _run(core, apps) == (None, [])  # the same sources: silent, nothing dropped


@pytest.mark.parametrize("edit", ["core", "extra", "new file"])
def test_an_edit_drops_every_kernel_and_says_so(package, edit):
    core, apps = package
    _run(core, apps)
    _cached(core, "a.run-1.py311")
    _cached(apps, "costs.rows-2.py311")
    assert _run(core, apps) == (None, [])  # kernels cached since: kept
    assert len(list(core.glob("__pycache__/*.nb?"))) == 2
    if edit == "core":
        (core / "b.py").write_text("y = 3\n")
    elif edit == "extra":
        (apps / "costs.py").write_text("z = 4\n")
    else:
        (core / "c.py").write_text("w = 0\n")
    line, printed = _run(core, apps)
    assert printed == [line] and "was dropped: a kernel source changed" in line
    assert not list(core.glob("__pycache__/*.nb?")) and not list(apps.glob("__pycache__/*.nb?"))
    # the bytecode is Python's, not numba's: kept
    assert (core / "__pycache__" / "a.run-1.py311.cpython-311.pyc").exists()
    assert _run(core, apps) == (None, [])


def test_a_cache_elsewhere_is_the_users(package, monkeypatch):
    core, apps = package
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(core.parent / "elsewhere"))
    _cached(core, "a.run-1.py311")
    assert _run(core, apps) == (None, [])
    assert not (core / "__pycache__" / "kernels.sha1").exists()
    assert len(list(core.glob("__pycache__/*.nb?"))) == 2


def test_the_default_extra_is_the_packages_costs_module(package):
    # ``extra`` left out: apps/costs.py beside the folder's package (whose kernels are cached too)
    core, apps = package
    lines = []
    assert drop(core, note=lines.append) is not None
    _cached(apps, "costs.rows-2.py311")
    assert drop(core, note=lines.append) is None
    (apps / "costs.py").write_text("z = 4\n")
    line = drop(core, note=lines.append)
    assert "was dropped" in line and not list(apps.glob("__pycache__/*.nb?"))
