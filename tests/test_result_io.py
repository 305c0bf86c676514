"""``SimulationResult.save`` / ``load``: lossless round trip; every malformed file is refused with a
ValueError naming what is wrong, before its arrays are allocated; older files still load."""
import io
import json
import zipfile

import numpy as np
import pytest

from tetherlib import MAST_6, SimulationResult, simulate
from tetherlib.model import result_file
from tetherlib.model.result import CROSSING_DTYPE


@pytest.fixture(scope="module")
def result():
    return simulate(MAST_6, 650.0, t_end=4000.0)  # crosses joints, reaches the subsatellite


@pytest.fixture()
def saved(result, tmp_path):
    return result.save(tmp_path / "run.npz")


def _members(path) -> dict:
    with np.load(path, allow_pickle=False) as z:
        return {k: z[k] for k in z.files}


def _write(path, members: dict):
    np.savez(path, **members)
    return path


def test_round_trip_is_lossless(result, saved):
    back = SimulationResult.load(saved)
    assert result.n_crossings > 0 and result.end == "subsatellite"
    for name in SimulationResult._ARRAYS:
        a, b = getattr(result, name), getattr(back, name)
        assert a.dtype == b.dtype and a.shape == b.shape, name
        assert a.tobytes() == b.tobytes(), name  # bit for bit, NaN included
    for name in ("S0", "end", "t_final", "max_residual", "stats", "params"):
        assert getattr(back, name) == getattr(result, name), name
    assert back.body("crawler").tobytes() == result.body("crawler").tobytes()


def test_save_appends_npz_and_creates_folders(result, tmp_path):
    p = result.save(tmp_path / "new" / "folder" / "run")
    assert p == tmp_path / "new" / "folder" / "run.npz" and p.is_file()


@pytest.mark.parametrize("where, word", [("", "empty"), ("DIR", "folder"), ("FILE/x.npz", "which is a file")])
def test_save_refuses_bad_paths(result, tmp_path, where, word):
    (tmp_path / "FILE").write_text("x")
    (tmp_path / "DIR").mkdir()
    target = where if where == "" else str(tmp_path / where)
    with pytest.raises(ValueError, match=word):
        result.save(target)


def test_older_files_without_the_work_arrays_load_as_zeros(result, saved, tmp_path):
    m = _members(saved)
    added = [a for a in SimulationResult._ARRAYS if a not in result_file.REQUIRED_ARRAYS]
    assert {"dissipated", "drive_work", "friction_loss"} <= set(added)
    for a in added:
        del m[a]
    back = SimulationResult.load(_write(tmp_path / "old.npz", m))
    for a in added:
        if a in ("events", "captures"):  # a table: an older file has none
            assert getattr(back, a).dtype == getattr(result, a).dtype and getattr(back, a).size == 0
            continue
        if a == "taut":  # no string modes (not the slack tether)
            assert back.taut.shape == (result.t.size, 0)
            continue
        if a == "captured":  # never captured
            assert back.captured.shape == (result.t.size,) and np.all(back.captured == -1)
            continue
        assert getattr(back, a).shape == (result.t.size,) and not getattr(back, a).any()
    assert back.t.tobytes() == result.t.tobytes()


def test_older_crossing_table_gets_todays_fields(saved, tmp_path):
    m = _members(saved)
    old = m["crossings"][["t", "joint", "direction"]]  # an older, narrower crossing log
    m["crossings"] = np.array(old.tolist(), dtype=[("t", "f8"), ("joint", "i8"), ("direction", "i8")])
    back = SimulationResult.load(_write(tmp_path / "narrow.npz", m))
    assert back.crossings.dtype == CROSSING_DTYPE
    assert np.array_equal(back.crossings["joint"], m["crossings"]["joint"])
    assert not back.crossings["bend_angle"].any()


def _meta(m) -> dict:
    return json.loads(str(m["meta"]))


def _with_meta(m, **changes):
    meta = _meta(m)
    for k, v in changes.items():
        if isinstance(v, dict) and isinstance(meta.get(k), dict):
            meta[k] = {**meta[k], **v}
        else:
            meta[k] = v
    return {**m, "meta": np.array(json.dumps(meta))}


BAD = {
    "foreign npz": (lambda m: {"a": np.zeros(3)}, "lacks the array"),
    "no meta": (lambda m: {k: v for k, v in m.items() if k != "meta"}, "meta"),
    "meta not JSON": (lambda m: {**m, "meta": np.array("{not json")}, "not valid JSON"),
    "meta a list": (lambda m: {**m, "meta": np.array("[1, 2]")}, "not an object"),
    "meta a number array": (lambda m: {**m, "meta": np.zeros(3)}, "not one JSON string"),
    "meta lacks end": (lambda m: {**m, "meta": np.array(json.dumps({k: v for k, v in _meta(m).items() if k != "end"}))},
                       "lacks 'end'"),
    "end a number": (lambda m: _with_meta(m, end=3), "end=3"),
    "S0 a string": (lambda m: _with_meta(m, S0="600"), "S0="),
    "N = 11 over N = 6 arrays": (lambda m: _with_meta(m, params={"n_particles": 11}), "n_particles=11"),
    "unknown param": (lambda m: _with_meta(m, params={"warp": 9}), "warp"),
    "bad param value": (lambda m: _with_meta(m, params={"m_sub": -1.0}), "m_sub=-1.0"),
    "Y of the wrong shape": (lambda m: {**m, "Y": m["Y"][:, :-2]}, "'Y'"),
    "t two-dimensional": (lambda m: {**m, "t": m["t"][:, None]}, "'t'"),
    "k of floats": (lambda m: {**m, "k": m["k"].astype(float)}, "'k'"),
    "k beyond the strings": (lambda m: {**m, "k": m["k"] + 7}, "string indices"),
    "tension one row short": (lambda m: {**m, "tension": m["tension"][:-1]}, "'tension'"),
    "crossings not a table": (lambda m: {**m, "crossings": np.zeros(3)}, "'crossings'"),
    "strings as energy": (lambda m: {**m, "energy": m["energy"].astype(str)}, "'energy'"),
}


@pytest.mark.parametrize("case", list(BAD), ids=list(BAD))
def test_malformed_files_are_refused(saved, tmp_path, case):
    make, word = BAD[case]
    bad = _write(tmp_path / "bad.npz", make(_members(saved)))
    with pytest.raises(ValueError, match=word) as err:
        SimulationResult.load(bad)
    assert str(bad) in str(err.value) and "\n" not in str(err.value)


def test_npy_and_text_files_are_refused(tmp_path):
    np.save(tmp_path / "one.npy", np.zeros(3))
    (tmp_path / "notes.npz").write_text("hello")
    with pytest.raises(ValueError, match=r"\.npy file"):
        SimulationResult.load(tmp_path / "one.npy")
    with pytest.raises(ValueError, match="not a .npz"):
        SimulationResult.load(tmp_path / "notes.npz")
    with pytest.raises(FileNotFoundError):
        SimulationResult.load(tmp_path / "missing.npz")


def _header(shape, dtype="<f8") -> bytes:
    """A .npy version 1.0 header for an array of ``shape`` (what a crafted file would claim)."""
    buf = io.BytesIO()
    np.lib.format.write_array_header_1_0(buf, {"descr": dtype, "fortran_order": False, "shape": shape})
    return buf.getvalue()


def test_a_crafted_huge_shape_is_refused_before_allocation(saved, tmp_path):
    # the 't' member claims 400 million samples (3.2 GB) but holds 3 MB
    src = zipfile.ZipFile(saved)
    bad = tmp_path / "huge.npz"
    with zipfile.ZipFile(bad, "w") as z:
        for info in src.infolist():
            data = src.read(info)
            if info.filename == "t.npy":
                data = _header((400_000_000,)) + b"\0" * 3_000_000
            z.writestr(info.filename, data)
    with pytest.raises(ValueError, match=r"claims shape \(400000000,\)"):
        SimulationResult.load(bad)


def test_a_compressed_member_beyond_the_memory_limit_is_refused(saved, tmp_path):
    # a deflated member that expands far beyond its file (a zip bomb), checked from its header
    src = zipfile.ZipFile(saved)
    n = 2_000_000  # 16 MB of zeros in a few kB
    bad = tmp_path / "bomb.npz"
    with zipfile.ZipFile(bad, "w", compression=zipfile.ZIP_DEFLATED) as z:
        for info in src.infolist():
            data = src.read(info)
            if info.filename == "t.npy":
                data = _header((n,)) + bytes(8 * n)
            z.writestr(info.filename, data)
    assert bad.stat().st_size < 1e6
    with pytest.raises(ValueError, match=r"would take 0.015 GiB, above max_bytes="):
        SimulationResult.load(bad, max_bytes=10e6)
    assert result_file.MAX_LOAD_BYTES == 2 * 2**30  # the documented default
