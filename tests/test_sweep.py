"""Sweeps: process pool, dask LocalCluster, resume after interruption, bad input."""
import json
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from tetherlib.analysis.sweeps import SweepFileWarning, case_id, grid, normalise_case, read_records, sweep

CASES = grid(n_particles=[6], S0=[590.0, 610.0], t_end=20000.0)


def _check_physics(table):
    # the crawler leaves toward the end body on its side of the neutral point (604.17 m)
    assert list(table["end"]) == ["mother", "subsatellite"]
    assert np.all(table["energy_drift"] < 1e-7)
    assert np.all(table["error"] == "")


def test_process_pool(tmp_path):
    out = tmp_path / "s.jsonl"
    table = sweep(CASES, out=out, progress=False)
    _check_physics(table)
    assert len(read_records(out)) == 2


def test_same_as_serial(tmp_path):
    a = sweep(CASES, out=None, executor="serial", progress=False)
    b = sweep(CASES, out=tmp_path / "b.jsonl", progress=False)
    assert np.array_equal(a["arrival_time"], b["arrival_time"])


@pytest.mark.slow  # ~5 s: a local Dask cluster
def test_dask_local_cluster(tmp_path):
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None, memory_limit="1GiB") as cluster, \
            distributed.Client(cluster) as client:
        table = sweep(CASES, out=tmp_path / "d.jsonl", executor=client, progress=False)
    _check_physics(table)


def test_resume_skips_finished(tmp_path):
    out = tmp_path / "r.jsonl"
    sweep(CASES[:1], out=out, progress=False)
    first = read_records(out)[0]
    with open(out, "a") as fh:
        fh.write('{"case_id": "torn')  # a write cut by an interruption
    with pytest.warns(SweepFileWarning, match=r"r\.jsonl:2: line skipped: not JSON"):
        table = sweep(CASES, out=out, progress=False)
    with pytest.warns(SweepFileWarning, match=r"r\.jsonl:2: line skipped"):
        recs = read_records(out)
    assert len(recs) == 2  # one old, one new; the torn line is ignored
    assert recs[0]["wall_time"] == first["wall_time"]  # not recomputed
    _check_physics(table)


@pytest.mark.slow  # ~4 s
def test_interrupted_cli_resumes(tmp_path):
    out = tmp_path / "cli.jsonl"
    cmd = [sys.executable, "-m", "tetherlib", "sweep", "--s0", "560:640:9", "--particles", "6,21",
           "--workers", "1", "--out", str(out), "--no-progress"]
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                            start_new_session=True)
    deadline = time.time() + 120
    while time.time() < deadline and len(read_records(out)) < 2:
        time.sleep(0.2)
    os.killpg(proc.pid, signal.SIGINT)
    proc.wait(timeout=60)
    kept = {r["case_id"]: r["wall_time"] for r in read_records(out)}
    assert 2 <= len(kept) < 18
    done = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    recs = read_records(out)
    assert len({r["case_id"] for r in recs}) == 18
    for r in recs:
        if r["case_id"] in kept:
            assert r["wall_time"] == kept[r["case_id"]]
    assert len(recs) == 18  # finished cases were not run twice


@pytest.mark.parametrize("bad, word", [
    ({"n_particles": 1}, "n_particles"), ({"S0": 2000.0}, "S0"), ({"speed": 1.0}, "speed"),
    ({"lumping": "odd"}, "lumping"), ({"t_end": -1.0}, "t_end"), ("nope", "case")])
def test_bad_case(bad, word, tmp_path):
    with pytest.raises(ValueError, match=word):
        sweep([bad], out=tmp_path / "x.jsonl", progress=False)
    assert not (tmp_path / "x.jsonl").exists() or read_records(tmp_path / "x.jsonl") == []


def test_bad_arguments(tmp_path):
    with pytest.raises(ValueError, match="cases"):
        sweep([], out=None)
    with pytest.raises(ValueError, match="max_workers"):
        sweep(CASES, out=None, max_workers=0)
    with pytest.raises(ValueError, match="executor"):
        sweep(CASES, out=None, executor=object())


def test_case_id_stable():
    a = normalise_case({"S0": 600.0})
    b = normalise_case({"S0": 600, "n_particles": 101})
    assert case_id(a) == case_id(b)
    assert case_id(a) != case_id(normalise_case({"S0": 600.5}))
    json.dumps(a)


def test_cli_bad_input():
    r = subprocess.run([sys.executable, "-m", "tetherlib", "sweep", "--s0", "abc", "--out", "/dev/null"],
                       capture_output=True, text=True)
    assert r.returncode == 2 and "--s0" in r.stderr


def test_package_level_sweep_callable():
    # the issue asks for tetherlib.sweep(...); building the CLI (which imports sweep_cli) keeps it
    import tetherlib
    import tetherlib.apps.cli

    tetherlib.apps.cli.build_parser()
    table = tetherlib.sweep(CASES[:1], out=None, executor="serial", progress=False)
    assert table["end"][0] == "mother"


def test_stale_records_are_not_resumed(tmp_path):
    out = tmp_path / "stale.jsonl"
    sweep(CASES[:1], out=out, progress=False)
    rec = read_records(out)[0]
    rec["code"] = "other-source"
    rec["arrival_time"] = 1.0  # a record from other code must not be trusted
    out.write_text(json.dumps(rec) + "\n")
    table = sweep(CASES[:1], out=out, progress=False)
    assert table["arrival_time"][0] > 1000.0


@pytest.mark.parametrize("S0", [50.0, 150.0, 590.0, 650.0, 950.0, 1000.0])
def test_cli_and_sweep_agree_on_the_first_time_within_100m(S0, capsys):
    # one definition (SimulationResult.time_within): a start already within 100 m counts as 0 s
    from tetherlib.apps.cli import main

    table = sweep(grid(n_particles=6, S0=S0, dt_out=10.0), out=None, executor="serial", progress=False)
    assert main(["simulate", "--particles", "6", "--s0", str(S0), "--json", "--sample-every", "500"]) == 0
    cli = json.loads(capsys.readouterr().out)["first_within_100m"]
    swept = float(table["t_within_100m"][0])
    assert cli is not None and np.isfinite(swept)
    assert cli == swept
    if S0 in (50.0, 950.0, 1000.0):
        assert cli == 0.0
