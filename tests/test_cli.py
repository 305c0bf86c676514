"""The command line contract of `python -m tetherlib simulate`."""
import json
import subprocess
import sys

import numpy as np
import pytest

from tetherlib import MAST_6, SimulationResult, simulate
from tetherlib.apps.cli import main

KEYS = {"arrival_time", "arrival_end", "t_final", "crossings", "neutral_point", "samples", "energy_drift",
        "angular_momentum_drift", "max_constraint_residual", "min_tension", "wall_time"}


def _json(capsys, argv):
    assert main(argv) == 0
    return json.loads(capsys.readouterr().out)


def test_json_contract(capsys, tmp_path):
    out = tmp_path / "run.npz"
    d = _json(capsys, ["simulate", "--particles", "6", "--s0", "600", "--json", "--out", str(out)])
    assert KEYS <= d.keys()
    ref = simulate(MAST_6, 600.0)
    assert d["arrival_end"] == "mother" and d["arrival_time"] == pytest.approx(ref.arrival_time, rel=1e-12)
    assert d["crossings"] == ref.n_crossings and d["neutral_point"] == pytest.approx(MAST_6.neutral_point)
    assert d["energy_drift"] < 1e-7 and d["max_constraint_residual"] < 1e-6
    assert d["first_negative_tension"] is None  # the six-mass tether never pushes
    assert 0.0 < d["first_within_100m"] < d["arrival_time"]
    ts = [s["t"] for s in d["samples"]]
    assert ts[0] == 0.0 and ts[-1] == d["t_final"] and ts[1] == 500.0
    assert np.all(np.diff(ts) > 0)
    first = d["samples"][0]
    assert first["k"] == 3 and first["s"] == pytest.approx(600.0)
    assert first["mother"][1] < 0 < first["subsatellite"][1]  # z toward the Earth: mother on top
    assert set(first) == {"t", "s", "k", "mother", "subsatellite", "crawler"}
    back = SimulationResult.load(out)
    assert back.t_final == d["t_final"]


def test_options_reach_the_model(capsys):
    d = _json(capsys, ["simulate", "--particles", "6", "--s0", "650", "--crossing", "plastic", "--gravity", "linear",
                       "--lumping", "conserve", "--m-crawler", "2.0", "--t-end", "1500", "--sample-every", "1000", "--json"])
    assert d["params"]["crossing"] == "plastic" and d["params"]["gravity"] == "linear"
    assert d["params"]["lumping"] == "conserve" and d["params"]["m_crawler"] == 2.0
    assert [s["t"] for s in d["samples"]] == [0.0, 1000.0, 1500.0]


def test_no_arrival_gives_nulls(capsys):
    d = _json(capsys, ["simulate", "--particles", "6", "--s0", "650", "--t-end", "100", "--json"])
    assert d["arrival_time"] is None and d["arrival_end"] is None and d["t_final"] == 100.0


@pytest.mark.parametrize("argv,fragment", [
    (["simulate", "--particles", "1", "--s0", "600"], "n_particles=1"),
    (["simulate", "--particles", "6", "--s0", "-3"], "S0=-3.0"),
    (["simulate", "--particles", "6", "--s0", "600", "--crossing", "sticky"], "--crossing"),
    (["simulate", "--particles", "6"], "--s0"),
    (["simulate", "--particles", "6", "--s0", "600", "--t-end", "0"], "--t-end=0.0"),
    (["simulate", "--particles", "6", "--s0", "600", "--m-sub", "-1"], "m_sub=-1.0"),
    (["simulate", "--particles", "6", "--s0", "600", "--sample-every", "0"], "--sample-every"),
    (["simulate", "--particles", "six", "--s0", "600"], "--particles"),
])
def test_bad_arguments_one_line_status_2(argv, fragment):
    p = subprocess.run([sys.executable, "-m", "tetherlib", *argv], capture_output=True, text=True)
    assert p.returncode == 2
    err = p.stderr.strip().splitlines()
    assert len(err) == 1 and fragment in err[0] and "Traceback" not in p.stderr


def test_samples_fall_exactly_on_sample_every(capsys):
    d = _json(capsys, ["simulate", "--particles", "6", "--s0", "650", "--sample-every", "333", "--dt-out", "100",
                       "--json"])
    ts = [s["t"] for s in d["samples"]]
    assert ts[:-1] == [333.0 * i for i in range(len(ts) - 1)] and ts[-1] == d["t_final"]


@pytest.fixture()
def fresh_cache(monkeypatch):
    """This process found numba's cache empty (``tetherlib.core.CACHE_NOTE`` set); the compile
    ahead (``precompile.compile_kernels``) recorded instead of run."""
    import tetherlib.core
    from tetherlib.apps import precompile

    calls = []

    def fake(jobs=2, manifest=precompile.MANIFEST):
        calls.append(jobs)
        return {"kernels": 239, "compiled": 239, "skipped": 0, "wall_s": 140.0, "jobs": jobs}

    monkeypatch.setattr(tetherlib.core, "CACHE_NOTE", "tetherlib: numba's cache ... is empty\n")
    monkeypatch.setattr(precompile, "compile_kernels", fake)
    return calls


def test_a_first_run_on_an_empty_cache_compiles_on_two_processes_first(fresh_cache, capsys, monkeypatch):
    import tetherlib.core

    monkeypatch.setattr("os.cpu_count", lambda: 2)
    d = _json(capsys, ["simulate", "--particles", "6", "--s0", "600", "--t-end", "10", "--json"])
    assert d["t_final"] == 10.0 and fresh_cache == [2]
    assert tetherlib.core.CACHE_NOTE is None  # once per process
    _json(capsys, ["simulate", "--particles", "6", "--s0", "600", "--t-end", "10", "--json"])
    assert fresh_cache == [2]


def test_a_warm_cache_compiles_nothing_ahead(fresh_cache, capsys, monkeypatch):
    monkeypatch.setattr("tetherlib.core.CACHE_NOTE", None)
    _json(capsys, ["simulate", "--particles", "6", "--s0", "600", "--t-end", "10", "--json"])
    assert fresh_cache == []


def test_bad_input_is_refused_before_the_compile(fresh_cache, capsys):
    assert main(["simulate", "--particles", "6", "--s0", "-5", "--t-end", "10"]) == 2
    assert fresh_cache == [] and "--s0" in capsys.readouterr().err


def test_a_failed_compile_ahead_leaves_the_run_to_compile(fresh_cache, capsys, monkeypatch):
    from tetherlib.apps import precompile

    def broken(jobs=2, manifest=None):
        raise RuntimeError("a compiling process failed (status 1): MemoryError")

    monkeypatch.setattr(precompile, "compile_kernels", broken)
    assert main(["simulate", "--particles", "6", "--s0", "600", "--t-end", "10", "--json"]) == 0
    captured = capsys.readouterr()
    assert json.loads(captured.out)["t_final"] == 10.0
    assert "the compile ahead failed (a compiling process failed (status 1): MemoryError)" in captured.err


def test_one_core_compiles_ahead_on_one_process(fresh_cache, capsys, monkeypatch):
    monkeypatch.setattr("os.cpu_count", lambda: 1)
    assert main(["simulate", "--particles", "6", "--s0", "600", "--t-end", "10", "--json"]) == 0
    assert fresh_cache == [1] and "compiling the kernels first, once, on 1 process (" in capsys.readouterr().err


@pytest.mark.parametrize("argv", [
    ["sweep", "--s0", "600", "--particles", "6", "--t-end", "10", "--workers", "1", "--no-progress"],
    ["ensemble", "--s0", "600", "--particles", "6", "--members", "2", "--perturb", "1e-6", "--t-end", "10",
     "--workers", "1", "--no-progress"],
])
def test_sweeps_and_ensembles_compile_ahead_for_their_workers(fresh_cache, capsys, monkeypatch, argv):
    monkeypatch.setattr("os.cpu_count", lambda: 2)
    assert main(argv) == 0
    assert fresh_cache == [2] and f"tetherlib {argv[0]}: compiling the kernels first" in capsys.readouterr().err


def test_the_app_compiles_ahead_after_its_checks(fresh_cache, capsys, monkeypatch):
    from tetherlib.apps import app

    monkeypatch.setattr("os.cpu_count", lambda: 2)

    assert main(["app", "--port", "70000", "--no-browser"]) == 2  # refused first: nothing compiled
    assert fresh_cache == []

    class _Exited:  # a Voila that exits at once: the command stops there, after the compile ahead
        returncode = 3

        def poll(self):
            return 3

    monkeypatch.setattr(app.subprocess, "Popen", lambda *a, **k: _Exited())
    monkeypatch.setattr(app, "stop", lambda proc: None)
    assert main(["app", "--no-browser"]) == 1
    assert fresh_cache == [2]
    assert "Voila exited with status 3" in capsys.readouterr().err
