"""``SimulationResult.to_xarray`` and the netCDF-4 file (``save("run.nc")``, ``simulate --out run.nc``):
lossless round trips .nc <-> .npz, the layout a reader of another tool sees (dimensions, coordinates,
units, every parameter as an attribute, the event tables), the same checks as a .npz on load, bad
paths refused before a run; sweeps and records as tidy tables."""
import dataclasses
import json

import numpy as np
import pytest

xr = pytest.importorskip("xarray")

from tetherlib import MAST_6, SimulationResult, load, simulate  # noqa: E402
from tetherlib.analysis import sweeps, tables  # noqa: E402
from tetherlib.apps import cli  # noqa: E402
from tetherlib.apps.cli import main  # noqa: E402
from tetherlib.model.result import CAPTURE_DTYPE  # noqa: E402


@pytest.fixture(scope="module")
def result():
    r = simulate(MAST_6, 650.0, t_end=4000.0)  # crosses joints, reaches the subsatellite
    assert r.n_crossings > 0 and r.events.size > 0
    n, N = r.t.size, r.params.n_particles
    # string modes and a capture, as a slack-tether run has them: the tables' and bools' paths
    taut = np.random.default_rng(1).random((n, N - 1)) < 0.7
    captures = np.array([(1234.5, 3, 2.5, 1e-3, "the bend is too sharp")], dtype=CAPTURE_DTYPE)
    return dataclasses.replace(r, taut=taut, captures=captures)


def _same(a: SimulationResult, b: SimulationResult) -> None:
    for name in SimulationResult._ARRAYS:
        x, y = getattr(a, name), getattr(b, name)
        assert x.dtype == y.dtype and x.shape == y.shape, name
        assert x.tobytes() == y.tobytes(), name  # bit for bit, NaN included
    assert (a.params, a.S0, a.end, a.t_final, a.max_residual, a.stats) == \
        (b.params, b.S0, b.end, b.t_final, b.max_residual, b.stats)


def test_nc_and_npz_round_trips_are_lossless_and_equal(result, tmp_path):
    nc, npz = result.save(tmp_path / "run.nc"), result.save(tmp_path / "run.npz")
    assert nc.suffix == ".nc" and npz.suffix == ".npz"
    with open(nc, "rb") as f:
        assert f.read(8) == b"\x89HDF\r\n\x1a\n"  # netCDF-4 is HDF5
    from_nc, from_npz = load(nc), SimulationResult.load(npz)
    _same(result, from_nc)
    _same(from_nc, from_npz)
    _same(load(from_nc.save(tmp_path / "again.nc")), result)  # .nc -> result -> .nc
    assert from_nc.arrival_time == result.arrival_time and from_nc.n_crossings == result.n_crossings


def test_the_kind_of_file_is_told_by_its_content_not_its_name(result, tmp_path):
    nc = result.save(tmp_path / "run.nc")
    renamed = nc.rename(tmp_path / "run.data")
    _same(load(renamed), result)


def test_dataset_layout_units_and_attributes(result):
    ds = result.to_xarray()
    N, n = result.params.n_particles, result.t.size
    assert dict(ds.sizes) == {"time": n, "body": N + 1, "component": 2, "string": N - 1,
                              "crossing": result.n_crossings, "event": result.events.size, "capture": 1}
    assert ds["position"].dims == ("time", "body", "component")
    assert list(ds["component"].values) == ["X", "Y"]
    assert list(ds["body_name"].values[[0, N - 1, N]]) == ["mother", "subsatellite", "crawler"]
    assert list(ds["string"].values) == list(range(1, N))
    np.testing.assert_array_equal(ds["time"], result.t)
    np.testing.assert_array_equal(ds["position"].sel(body=N), result.positions[:, N])
    np.testing.assert_array_equal(ds["velocity"].values, result.Y[:, N + 1:])
    np.testing.assert_array_equal(ds["tension"].sel(string=2), result.tension[:, 1])
    assert ds["tension"].dims == ("time", "string") and ds["taut"].dims == ("time", "string")
    units = {"time": "s", "position": "m", "velocity": "m/s", "tension": "N", "energy": "J", "s": "m",
             "crossing_t": "s", "crossing_bend_angle": "rad", "event_t": "s", "capture_energy_lost": "J"}
    for name, unit in units.items():
        assert ds[name].attrs["units"] == unit, name
    for name, var in ds.data_vars.items():
        assert "long_name" in var.attrs and (var.dtype.kind in "UO" or "units" in var.attrs), name
    np.testing.assert_array_equal(ds["crossing_joint"], result.crossings["joint"])
    np.testing.assert_array_equal(ds["event_kind"], result.events["kind"])
    assert ds["capture_reason"].values[0] == "the bend is too sharp"
    for name, value in result.params.as_dict().items():  # every model parameter
        assert f"param_{name}" in ds.attrs, name
        if isinstance(value, float):
            assert ds.attrs[f"param_{name}"] == value
    assert ds.attrs["param_axial_stiffness"] == "none" and ds.attrs["param_length_units"] == "m"
    assert ds.attrs["end"] == result.end and ds.attrs["S0"] == 650.0
    assert json.loads(ds.attrs["tetherlib_meta"])["params"] == result.params.as_dict()


def test_another_tool_reads_the_file(result, tmp_path):
    """xarray alone (no tetherlib) opens the file with the layout of to_xarray."""
    nc = result.save(tmp_path / "run.nc")
    with xr.open_dataset(nc, engine="h5netcdf") as ds:
        np.testing.assert_array_equal(ds["s"], result.s)
        assert ds["s"].attrs["units"] == "m" and ds.attrs["param_n_particles"] == 6
        assert ds["taut"].dtype == bool and ds["event_kind"].values[0] == result.events["kind"][0]


def test_a_rigid_result_without_string_modes_round_trips(tmp_path):
    r = simulate(MAST_6, 600.0, t_end=300.0)
    assert r.taut.shape == (r.t.size, 0) and r.captures.size == 0
    assert "taut" not in r.to_xarray()
    _same(load(r.save(tmp_path / "short.nc")), r)


def _rewrite(src, dst, change):
    with xr.open_dataset(src, engine="h5netcdf", decode_times=False, mask_and_scale=False) as ds:
        out = change(ds.load())
    out.to_netcdf(dst, engine="h5netcdf")
    return dst


BAD = {
    "no metadata": (lambda ds: ds.drop_attrs(), "tetherlib_meta"),
    "metadata not JSON": (lambda ds: ds.assign_attrs(tetherlib_meta="{oops"), "not valid JSON"),
    "unknown parameter": (lambda ds: ds.assign_attrs(tetherlib_meta=json.dumps(
        {**json.loads(ds.attrs["tetherlib_meta"]), "params": {"warp": 9}})), "not TetherParams fields"),
    "no tension": (lambda ds: ds.drop_vars("tension"), "lacks the variable"),
    "no crossings": (lambda ds: ds.drop_vars([v for v in ds.data_vars if v.startswith("crossing_")]), "lacks"),
    "tension of another N": (lambda ds: ds.isel(string=slice(0, 3)), "'tension'"),
    "energy of another length": (lambda ds: ds.assign(energy=("t2", np.zeros(3))), "'energy'"),
    "velocity without position's shape": (lambda ds: ds.assign(
        velocity=(("time", "b2", "component"), np.zeros((ds.sizes["time"], 2, 2)))), "'velocity'"),
    "k beyond the strings": (lambda ds: ds.assign(k=ds["k"] + 100), "string indices outside"),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_malformed_nc_files_are_refused(result, tmp_path, case):
    change, word = BAD[case]
    bad = _rewrite(result.save(tmp_path / "run.nc"), tmp_path / "bad.nc", change)
    with pytest.raises(ValueError, match=word) as err:
        load(bad)
    assert str(bad) in str(err.value) and "\n" not in str(err.value)


def test_foreign_and_oversized_files_are_refused(result, tmp_path):
    xr.Dataset({"x": ("t", np.arange(3.0))}).to_netcdf(tmp_path / "foreign.nc", engine="h5netcdf")
    with pytest.raises(ValueError, match="tetherlib_meta"):
        load(tmp_path / "foreign.nc")
    (tmp_path / "text.nc").write_text("CDF? no")
    with pytest.raises(ValueError, match="not a .npz .* or a netCDF-4 file"):
        load(tmp_path / "text.nc")
    (tmp_path / "torn.nc").write_bytes(b"\x89HDF\r\n\x1a\n" + b"\0" * 50)
    with pytest.raises(ValueError, match="not a readable netCDF-4 file"):
        load(tmp_path / "torn.nc")
    nc = result.save(tmp_path / "run.nc")
    with pytest.raises(ValueError, match="above max_bytes"):
        load(nc, max_bytes=1000)


@pytest.mark.parametrize("where, word", [("folder/", "is a folder"), ("file.txt/run.nc", "is a file")])
def test_bad_paths_are_refused_before_writing(result, tmp_path, where, word):
    (tmp_path / "folder").mkdir()
    (tmp_path / "file.txt").write_text("x")
    with pytest.raises(ValueError, match=word):
        result.save(str(tmp_path / where) + ("" if where.endswith("/") else ""))


def test_cli_writes_nc_and_refuses_a_bad_out_before_the_run(capsys, tmp_path, monkeypatch):
    out = tmp_path / "sub" / "run.nc"
    assert main(["simulate", "--particles", "6", "--s0", "650", "--t-end", "500", "--out", str(out)]) == 0
    assert f"wrote {out}" in capsys.readouterr().out
    r = load(out)
    assert r.params.n_particles == 6 and r.t_final == 500.0
    (tmp_path / "file").write_text("x")
    def no_run(*args, **kwargs):
        raise AssertionError("the run started before --out was checked")

    monkeypatch.setattr(cli, "simulate", no_run)
    for bad in (tmp_path / "file" / "run.nc", tmp_path / "sub"):
        assert main(["simulate", "--particles", "6", "--s0", "650", "--out", str(bad)]) == 2
        assert "--out" in capsys.readouterr().err
    assert not (tmp_path / "sub.nc").exists()


RECORDS = [{"case_id": "a1", "S0": 600.0, "n_particles": 6, "end": "mother", "arrival_time": 3265.9, "ok": True},
           {"case_id": "b2", "S0": 650.0, "n_particles": 101, "end": "t_end", "arrival_time": None, "ok": False,
            "note": "late"}]


def test_records_to_a_tidy_frame_and_dataset():
    frame = tables.to_frame(RECORDS)
    assert list(frame.columns) == ["case_id", "S0", "n_particles", "end", "arrival_time", "ok", "note"]
    assert frame["n_particles"].dtype == np.int64 and frame["ok"].dtype == bool
    assert frame["arrival_time"].iloc[0] == 3265.9 and np.isnan(frame["arrival_time"].iloc[1])
    assert list(frame["note"]) == ["", "late"]
    assert frame.attrs["units"] == {"S0": "m", "arrival_time": "s"}
    ds = tables.to_dataset(RECORDS, units={"note": "text"})
    assert dict(ds.sizes) == {"case": 2} and list(ds["case_id"].values) == ["a1", "b2"]
    assert ds["S0"].attrs["units"] == "m" and ds["note"].attrs["units"] == "text"
    np.testing.assert_array_equal(ds["S0"], [600.0, 650.0])
    for bad in ({"S0": 1.0}, [1, 2], np.zeros(3), 5):
        with pytest.raises(ValueError):
            tables.to_frame(bad)


def test_a_sweep_as_a_frame_and_a_dataset(tmp_path):
    out = tmp_path / "s.jsonl"
    table = sweeps.sweep(sweeps.grid(n_particles=6, S0=[600.0, 650.0], t_end=300.0), out=out,
                         max_workers=1, progress=False)
    frame = sweeps.sweep_frame(table)
    assert len(frame) == 2 and list(frame["S0"]) == [600.0, 650.0]
    assert frame.attrs["units"]["t_final"] == "s" and list(frame["t_final"]) == [300.0, 300.0]
    from_file = sweeps.sweep_frame(out)  # the .jsonl the sweep wrote: the same cases
    assert sorted(from_file["case_id"]) == sorted(frame["case_id"])
    ds = sweeps.sweep_dataset(table)
    assert ds.sizes["case"] == 2 and ds["t_final"].attrs["units"] == "s"
