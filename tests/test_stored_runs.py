"""Runs stored with the repository (``tetherlib.analysis.stored_runs``): off unless
TETHERLIB_STORED_RUNS is set, written only when recomputing, read back identical and without a run,
named by parameters, start and keywords but not by the code, a broken file refused; and the
repository's stored runs are what today's code makes (slow: one of them made again)."""
import json
import math

import numpy as np
import pytest

import tetherlib as tl
from tetherlib.analysis import elastic as el
from tetherlib.analysis import stored_runs
from tetherlib.model.params import TetherParams

P6 = tl.MAST_6.with_(tether="elastic", axial_stiffness=5e4, damping_ratio=0.02)
KW = {"t_end": 30.0, "dt_out": 5.0}


@pytest.fixture(autouse=True)
def _plain_environment(monkeypatch):
    monkeypatch.delenv("TETHERLIB_RUN_CACHE", raising=False)
    monkeypatch.delenv(stored_runs.RECOMPUTE_ENV, raising=False)


def test_off_without_the_variable(monkeypatch, counted, tmp_path):
    monkeypatch.delenv(stored_runs.ENV, raising=False)
    el.run(P6, 650.0, stored=True, **KW)
    el.run(P6, 650.0, stored=True, **KW)
    assert len(counted) == 2


def test_written_only_when_recomputing_then_read_back_without_a_run(monkeypatch, counted, tmp_path):
    monkeypatch.setenv(stored_runs.ENV, str(tmp_path))
    a, _ = el.run(P6, 650.0, stored=True, **KW)  # not stored, not recomputing: made, nothing written
    assert list(tmp_path.iterdir()) == [] and len(counted) == 1
    monkeypatch.setenv(stored_runs.RECOMPUTE_ENV, "1")
    b, _ = el.run(P6, 650.0, stored=True, **KW)
    assert len(counted) == 2
    name = stored_runs.key(P6, 650.0, KW)
    assert sorted(p.name for p in tmp_path.iterdir()) == [f"{name}.json", f"{name}.npz"]  # no temporary file
    meta = json.loads((tmp_path / f"{name}.json").read_text())
    assert meta["S0"] == 650.0 and meta["kwargs"] == KW and meta["params"]["axial_stiffness"] == 5e4
    assert {"commit", "date", "code", "versions", "machine", "wall_time_s"} <= set(meta)
    monkeypatch.delenv(stored_runs.RECOMPUTE_ENV)
    c, _ = el.run(P6, 650.0, stored=True, **KW)
    assert len(counted) == 2  # loaded, not made
    assert np.array_equal(c.Y, b.Y) and np.array_equal(c.t, b.t) and c.end == b.end
    assert np.array_equal(a.Y, b.Y)
    assert b.stats["stored_run"]["name"] == name and c.stats["stored_run"]["name"] == name
    assert stored_runs.report([a, c]) == (f"stored run {name}: elastic tether, N = 6, made at commit {meta['commit']} "
                                          f"on {meta['date']} ({meta['wall_time_s']} s, {meta['machine']})")
    el.run(P6, 650.0, **KW)  # stored=False: never loaded
    assert len(counted) == 3


def test_the_name_is_the_run_not_the_code(monkeypatch):
    base = stored_runs.key(P6, 650.0, KW)
    import tetherlib.analysis.sweeps as sw
    monkeypatch.setattr(sw, "code_fingerprint", lambda *a, **k: "another code")
    assert stored_runs.key(P6, 650.0, KW) == base
    assert stored_runs.key(P6.with_(axial_stiffness=6e4), 650.0, KW) != base
    assert stored_runs.key(P6, 600.0, KW) != base
    assert stored_runs.key(P6, 650.0, {**KW, "t_end": 31.0}) != base
    Y0 = np.zeros((4, 2))
    assert stored_runs.key(P6, None, {"initial": (Y0, 0)}) != stored_runs.key(P6, None, {"initial": (Y0 + 1e-9, 0)})


def test_a_broken_stored_file_is_refused(monkeypatch, counted, tmp_path):
    monkeypatch.setenv(stored_runs.ENV, str(tmp_path))
    name = stored_runs.key(P6, 650.0, KW)
    (tmp_path / f"{name}.npz").write_bytes(b"not a result")
    with pytest.raises(ValueError, match="recompute-stored"):
        el.run(P6, 650.0, stored=True, **KW)
    assert counted == []


# -- the repository's stored runs ------------------------------------------------------------

STORED = sorted(stored_runs.DEFAULT_FOLDER.glob("*.json"))


def _rebuilt(meta):
    """(params, S0, kwargs) of a stored run, or None when a keyword was an array (known by hash only)."""
    def plain(v):
        return isinstance(v, (float, int, str, bool)) or v is None
    if not all(plain(v) for v in meta["kwargs"].values()):
        return None
    return TetherParams(**meta["params"]), meta["S0"], dict(meta["kwargs"])


@pytest.mark.parametrize("path", STORED, ids=[p.stem for p in STORED])
def test_every_stored_run_is_named_by_what_it_is(path):
    meta = json.loads(path.read_text())
    if path.with_suffix(".jsonl").is_file():  # an ensemble's table: as many members as it was made of
        from tetherlib.analysis import ensemble as ens
        table, info = ens.stored(path.with_suffix(".jsonl"))
        assert info["members"] == meta["kwargs"]["members"] == len(table)
        assert np.array_equal(table["member"], np.arange(len(table)))
    else:
        r = tl.SimulationResult.load(path.with_suffix(".npz"))
        assert r.params.as_dict() == TetherParams(**meta["params"]).as_dict()
    rebuilt = _rebuilt(meta)
    if rebuilt is not None:
        assert stored_runs.key(*rebuilt) == path.stem


def _shortest_stored(goes_slack: bool):
    """(path, params, S0, kwargs, stored result) of the shortest stored run without array keywords
    whose strings go slack (or never do), by the wall time it took; None when there is none."""
    best = None
    for p in STORED:
        meta = json.loads(p.read_text())
        rebuilt = _rebuilt(meta)
        if rebuilt is None or not p.with_suffix(".npz").is_file():
            continue
        if best is not None and meta["wall_time_s"] >= best[0]:
            continue
        old = tl.SimulationResult.load(p.with_suffix(".npz"))
        if (old.slack()["first_time"] is not None) == goes_slack:
            best = (meta["wall_time_s"], p, *rebuilt, old)
    return None if best is None else best[1:]


@pytest.mark.slow
@pytest.mark.parametrize("goes_slack", [True, False], ids=["goes slack", "stays taut"])
def test_the_code_still_makes_a_stored_run(monkeypatch, goes_slack):
    """The shortest stored run without array keywords, made again, against its file: every body to
    1e-9 m until the first string goes slack (after it the motion is chaotic: another CPU's last
    bits grow into visible differences, so later times are a sample and not compared), or over the
    whole run for one whose strings stay taut (notebook 12's rigid limit)."""
    monkeypatch.delenv("TETHERLIB_ROUNDOFF", raising=False)
    found = _shortest_stored(goes_slack)
    assert found is not None, f"no stored run that {'goes slack' if goes_slack else 'stays taut'} can be rebuilt"
    path, params, S0, kwargs, old = found
    new = tl.simulate(params, S0, **kwargs)
    t_slack = old.slack()["first_time"]
    if goes_slack:
        assert t_slack > 100.0
        assert new.slack()["first_time"] == pytest.approx(t_slack, abs=1e-6)
    else:
        assert new.slack()["first_time"] is None and new.end == old.end
        t_slack = math.inf
    ga, gb = ~old.is_event & (old.t < t_slack), ~new.is_event & (new.t < t_slack)
    assert np.array_equal(old.t[ga], new.t[gb])
    assert float(np.max(np.abs(old.positions[ga] - new.positions[gb]))) < 1e-9
    assert math.isfinite(new.t_final)


def test_an_ensemble_is_stored_only_when_recomputing_and_read_back_without_runs(monkeypatch, tmp_path):
    from tetherlib.analysis import ensemble as ens
    monkeypatch.delenv(stored_runs.RECOMPUTE_ENV, raising=False)
    monkeypatch.setenv(stored_runs.ENV, str(tmp_path))
    args = (tl.MAST_6, 650.0, 2, 1e-6)
    kw = {"t_end": 200.0, "max_workers": 1, "progress": False, "stored": True}
    a = ens.ensemble(*args, **kw)
    assert list(tmp_path.iterdir()) == []  # not stored, not recomputing: made, nothing written
    monkeypatch.setenv(stored_runs.RECOMPUTE_ENV, "1")
    b = ens.ensemble(*args, **kw)
    files = sorted(p.suffix for p in tmp_path.iterdir())
    assert files == [".json", ".jsonl"]
    monkeypatch.delenv(stored_runs.RECOMPUTE_ENV)
    calls = []

    def ran(*args, **kwargs):
        calls.append(1)
        raise RuntimeError("members ran")

    monkeypatch.setattr(ens, "run_records", ran)
    c = ens.ensemble(*args, **kw)
    assert calls == []  # loaded, nothing run
    for col in ("member", "end", "arrival_time", "t_final", "s_final"):
        nan = b[col].dtype.kind == "f"
        assert np.array_equal(b[col], c[col], equal_nan=nan) and np.array_equal(a[col], c[col], equal_nan=nan)
    meta = json.loads(next(tmp_path.glob("*.json")).read_text())
    assert meta["kwargs"]["members"] == 2 and meta["S0"] == 650.0
    with pytest.raises(ValueError, match="out=.* with stored=True"):
        ens.ensemble(*args, **kw, out=tmp_path / "mine.jsonl")
    with pytest.raises(RuntimeError, match="members ran"):  # another perturbation: another name, not stored
        ens.ensemble(tl.MAST_6, 650.0, 2, 2e-6, t_end=200.0, max_workers=1, progress=False, stored=True)
    assert calls == [1]
