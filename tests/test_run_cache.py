"""The run cache (``tetherlib.analysis.run_cache``): off unless TETHERLIB_RUN_CACHE is set, a
stored run reads back identical, every parameter, keyword and the code are part of the key, a bad
file is a miss, and a write is atomic (no temporary file left behind)."""
import numpy as np
import pytest

import tetherlib as tl
from tetherlib.analysis import elastic as el
from tetherlib.analysis import run_cache
from tetherlib.model.result import SimulationResult

P6 = tl.MAST_6.with_(tether="elastic", axial_stiffness=5e4, damping_ratio=0.02)
KW = {"t_end": 30.0, "dt_out": 5.0}


def test_off_without_the_variable(monkeypatch, counted):
    monkeypatch.delenv(run_cache.ENV, raising=False)
    assert run_cache.cache_dir() is None
    el.run(P6, 650.0, **KW)
    el.run(P6, 650.0, **KW)
    assert len(counted) == 2


def test_a_stored_run_reads_back_identical(monkeypatch, tmp_path, counted):
    monkeypatch.setenv(run_cache.ENV, str(tmp_path / "cache"))
    a, msg_a = el.run(P6, 650.0, **KW)
    b, msg_b = el.run(P6, 650.0, **KW)
    assert len(counted) == 1 and msg_a == msg_b == ""
    for name in SimulationResult._ARRAYS:
        x, y = getattr(a, name), getattr(b, name)
        assert x.dtype == y.dtype and x.shape == y.shape, name
        if x.dtype.names:
            assert x.tobytes() == y.tobytes(), name
        else:
            assert np.array_equal(x, y, equal_nan=True), name
    assert (a.params, a.S0, a.end, a.t_final, a.max_residual) == (b.params, b.S0, b.end, b.t_final, b.max_residual)
    assert a.stats == b.stats and a.time_within(100.0) == b.time_within(100.0)
    files = list((tmp_path / "cache").iterdir())
    assert len(files) == 1 and files[0].suffix == ".npz" and not files[0].name.startswith(".")


def test_the_key_holds_every_input(monkeypatch):
    base = run_cache.run_key(P6, 650.0, KW)
    assert run_cache.run_key(P6, 650.0, dict(KW)) == base
    others = [run_cache.run_key(P6.with_(axial_stiffness=5e4 * (1 + 1e-15)), 650.0, KW),
              run_cache.run_key(P6, 650.0 + 1e-13, KW),
              run_cache.run_key(P6, 650.0, {**KW, "t_end": 31.0}),
              run_cache.run_key(P6, 650.0, {**KW, "rtol": 1e-10}),
              run_cache.run_key(P6, None, {**KW, "initial": (np.zeros((3, 2)), 0)}),
              run_cache.run_key(P6, None, {**KW, "initial": (np.ones((3, 2)), 0)})]
    assert len({base, *others}) == 1 + len(others)
    monkeypatch.setenv("TETHERLIB_ROUNDOFF", "1e-12")  # a perturbed run is another computation
    assert run_cache.run_key(P6, 650.0, KW) != base


def test_the_code_is_part_of_the_key(monkeypatch):
    from tetherlib.analysis import sweeps

    base = run_cache.run_key(P6, 650.0, KW)
    monkeypatch.setattr(sweeps, "code_fingerprint", lambda extra=(): "another-code")
    assert run_cache.run_key(P6, 650.0, KW) != base


def test_a_bad_file_is_a_miss_and_is_replaced(monkeypatch, tmp_path, counted):
    folder = tmp_path / "cache"
    monkeypatch.setenv(run_cache.ENV, str(folder))
    key = run_cache.run_key(P6, 650.0, KW)
    folder.mkdir()
    (folder / f"{key}.npz").write_bytes(b"not a zip file")
    r, _ = el.run(P6, 650.0, **KW)
    assert len(counted) == 1
    assert run_cache.load(key, folder) is not None and run_cache.load(key, folder).t_final == r.t_final
    assert sorted(p.name for p in folder.iterdir()) == [f"{key}.npz"]


def test_a_failed_run_is_not_stored(monkeypatch, tmp_path):
    monkeypatch.setenv(run_cache.ENV, str(tmp_path / "cache"))

    def make():
        raise tl.SimulationError("failed", None)

    with pytest.raises(tl.SimulationError):
        run_cache.cached(make, P6, 650.0, KW)
    assert not (tmp_path / "cache").exists() or not any((tmp_path / "cache").iterdir())


def test_a_keyword_without_a_plain_form_is_run_not_cached(tmp_path):
    r, hit = run_cache.cached(lambda: "made", P6, 650.0, {"callback": print}, folder=tmp_path)
    assert (r, hit) == ("made", False) and not any(tmp_path.iterdir())


def test_the_rigid_limit_reuses_its_elastic_runs(monkeypatch, tmp_path, counted):
    monkeypatch.setenv(run_cache.ENV, str(tmp_path / "cache"))
    a = el.rigid_limit(P6, 650.0, [1e4, 5e4], t_end=20.0, dt_out=5.0)
    n = len(counted)
    b = el.rigid_limit(P6, 650.0, [1e4, 5e4], t_end=20.0, dt_out=5.0)
    assert n == 3 and len(counted) == n + 1  # the second time only the rigid run is made again
    assert a.tobytes() == b.tobytes()
