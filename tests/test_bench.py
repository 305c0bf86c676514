"""The bench CLI in its quick mode: it runs and reports every key (no timing asserts)."""
import json
import subprocess
import sys

import pytest

from tetherlib.apps import bench, costs


@pytest.fixture(scope="module")
def quick():
    out = subprocess.run([sys.executable, "-m", "tetherlib", "bench", "--quick", "--json"],
                         capture_output=True, text=True, timeout=600)
    assert out.returncode == 0, out.stderr
    return json.loads(out.stdout)


def test_json_has_every_measurement(quick):
    for key in ("machine", "config", "rhs", "runs", "ratio_dense_over_production_run",
                "dense_vs_production_crossing_dt_s", "startup", "memory", "targets"):
        assert key in quick
    assert quick["machine"]["cpu_count"] >= 1
    assert [r["N"] for r in quick["rhs"]] == bench.QUICK["ns"]
    for r in quick["rhs"]:
        for key in ("production_s", "production_pycall_s", "dense_s", "dense_lu_only_s"):
            assert set(r[key]) == {"median", "min", "max", "n"}
            assert 0.0 < r[key]["min"] <= r[key]["median"] <= r[key]["max"]
        # the production kernel must reproduce the dense oracle on the benchmarked state
        assert r["agreement_acc"] < 1e-9 and r["agreement_lambda"] < 1e-9
    st = quick["startup"]
    assert st["import_s"]["median"] > 0.0 and st["warm_first_simulate_s"]["median"] > 0.0
    mem = quick["memory"]
    assert mem["peak_rss_mb"] >= mem["rss_before_mb"] > 0.0 and mem["traced_peak_mb"] > 0.0


def test_every_run_reports_its_accuracy(quick):
    runs = quick["runs"]
    assert len(runs) == 7
    for r in runs.values():
        for key in ("wall_s", "end", "t_final", "crossings", "rhs_evaluations", "energy_drift",
                    "max_residual_m", "accurate"):
            assert key in r
        assert r["energy_drift"] < costs.ENERGY_BOUND and r["max_residual_m"] < costs.RESIDUAL_BOUND
    # the production run and the scipy-driven ones integrate the same problem to the same end
    short = [r for name, r in runs.items() if name.startswith("N101_S650_t")]
    assert len(short) == 3 and len({(r["end"], r["t_final"], r["crossings"]) for r in short}) == 1
    assert quick["dense_vs_production_crossing_dt_s"] < 1e-6


def test_targets_and_readable_report(quick):
    names = [t["target"] for t in quick["targets"]]
    assert any("import" in n for n in names) and any("memory" in n for n in names)
    assert all(t["met"] in (True, False, None) for t in quick["targets"])
    text = bench.report(quick)
    assert "targets:" in text and "cores:" in text and "dense/prod" in text


def test_bad_repetitions():
    out = subprocess.run([sys.executable, "-m", "tetherlib", "bench", "--reps", "0"],
                         capture_output=True, text=True, timeout=120)
    assert out.returncode == 2 and "--reps=0" in out.stderr


def test_import_is_cheap():
    code = ("import sys, tetherlib; before = set(sys.modules); import tetherlib.apps.bench; "
            "print(sorted(m for m in set(sys.modules) - before if m.startswith(('scipy', 'tetherlib'))))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.stdout.strip() == "['tetherlib.apps', 'tetherlib.apps.bench']"
