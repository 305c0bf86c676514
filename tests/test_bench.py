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


@pytest.mark.slow  # the quick bench, ~20 s, once for these four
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


@pytest.mark.slow  # the quick bench, ~20 s, once for these four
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


@pytest.mark.slow  # the quick bench, ~20 s, once for these
def test_orbit_and_air_whole_runs(quick):
    er = quick["env_runs"]
    assert set(er["cases"]) == set(costs.ENV_RUNS)
    for name, r in er["cases"].items():
        # the balance books the drag's work: it closes with the air on as without it
        assert r["energy_drift"] < costs.ENERGY_BOUND and r["max_residual_m"] < costs.RESIDUAL_BOUND, name
        if name != "circular":
            for what in ("wall", "per_rhs", "steps"):
                assert er[f"ratio_{name}_{what}"] > 0.0
    text = bench.report(quick)
    assert "orbit and air (issue 17), whole runs" in text and "drag_code" in text
    assert "| orbit and air, N=101" in bench.markdown(quick)


@pytest.mark.slow  # the quick bench, ~20 s, once for these four
def test_targets_and_readable_report(quick):
    names = [t["target"] for t in quick["targets"]]
    assert any("import" in n for n in names) and any("memory" in n for n in names)
    assert all(t["met"] in (True, False, None) for t in quick["targets"])
    for t in quick["targets"]:  # measured at 60 s, not to the end: never MET
        if "to the end" in t["target"]:
            assert t["met"] is None and "not measured in --quick" in t["note"]
    text = bench.report(quick)
    assert "targets:" in text and "cores:" in text and "dense/prod" in text
    lines = [ln for ln in text.splitlines() if "to the end <" in ln]
    assert len(lines) == 2 and all(ln.split()[0] == "n/a" and "not measured in --quick" in ln for ln in lines)
    assert "not measured in --quick" in bench.markdown(quick)


def test_bad_repetitions():
    out = subprocess.run([sys.executable, "-m", "tetherlib", "bench", "--reps", "0"],
                         capture_output=True, text=True, timeout=120)
    assert out.returncode == 2 and "--reps=0" in out.stderr


def test_import_is_cheap():
    code = ("import sys, tetherlib; before = set(sys.modules); import tetherlib.apps.bench; "
            "print(sorted(m for m in set(sys.modules) - before if m.startswith(('scipy', 'tetherlib'))))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.stdout.strip() == "['tetherlib.apps', 'tetherlib.apps.bench']"


def _measured(cfg: dict, quick: bool, end: str = "mother") -> dict:
    """A made-up measurement in the layout of ``bench.measure`` (every value within its target)."""
    stat = {"median": 0.01, "min": 0.01, "max": 0.01, "n": 1}
    run = {"wall_s": stat, "end": end, "t_final": cfg["t_end"], "accurate": True, "crossings": 3,
           "rhs_evaluations": 100, "s_per_rhs": 1e-6, "energy_drift": 1e-9, "max_residual_m": 1e-12}
    rhs = [{"N": n, "production_s": {**stat, "median": 1e-6 * n}, "production_pycall_s": stat, "dense_s": stat,
            "dense_lu_only_s": stat, "ratio_dense_over_production": 500.0, "agreement_acc": 1e-12,
            "ratio_eccentric_drag_over_circular": 1.2} for n in cfg["ns"]]
    env = {"S0": 650.0, "t_end": cfg["t_short"], "cases": {}, "ratio_eccentric_wall": 1.01,
           "ratio_drag_code_wall": 1.2, "ratio_eccentric_drag_per_rhs": 1.3}
    m = {"machine": {"cpu_count": 2, "usable_cores": 2, "load_avg_start": (0.1,) * 3, "load_avg_end": (0.1,) * 3},
         "config": dict(cfg, quick=quick, reps=1), "rhs": rhs,
         "runs": {"N101_S650_end": run, "N101_S600_end": run, f"N{cfg['n_big']}_S650_t{cfg['t_big']:g}": run},
         "integrator_overhead": {}, "ratio_dense_over_production_run": 100.0, "dense_vs_production_crossing_dt_s": 0.0,
         "env_runs": env, "startup": {k: stat for k in ("warm_startup_s", "import_s", "fresh_import_s", "warm_first_simulate_s",
                                       "fresh_compile_s")},
         "memory": {"N": cfg["n_big"], "t_end": cfg["t_big"], "peak_rss_mb": 100.0, "rss_before_mb": 90.0,
                    "traced_peak_mb": 5.0}}
    m["targets"] = bench.targets(m)
    return m


def test_quick_never_claims_a_target_it_did_not_measure():
    ts = {t["target"]: t for t in bench.targets(_measured(bench.QUICK, quick=True))}
    for name in ("N=101 S0=650 to the end < 1 s", "N=101 S0=600 to the end < 3 s",
                 "N=1001 S0=650 to t=1000 s < 30 s", "N=1001 peak memory < 1 GB",
                 "RHS N=101 dense/production >= 100x", "RHS N=1001 / N=101 <= 12x",
                 *(n for n in ts if n.startswith("whole run N=101"))):
        assert ts[name]["met"] is None and ts[name]["note"].startswith("not measured in --quick"), name
    assert "ran at t_end=60" in ts["N=101 S0=650 to the end < 1 s"]["note"]
    assert ts["import tetherlib < 1 s"]["met"] is True  # the same measurement at any size
    m = _measured(bench.QUICK, quick=True)
    for text, word in ((bench.report(m), "n/a"), (bench.markdown(m), "n/a")):
        lines = [ln for ln in text.splitlines() if "to the end <" in ln]
        assert len(lines) == 2 and all(word in ln and "not measured in --quick" in ln for ln in lines), lines
        assert all("MET" not in ln and "yes" not in ln for ln in lines)


def test_full_size_targets_are_judged_and_a_run_that_did_not_arrive_is_not():
    ts = {t["target"]: t for t in bench.targets(_measured(bench.FULL, quick=False))}
    assert all(t["met"] is True for t in ts.values()), [t for t in ts.values() if t["met"] is not True]
    assert sum(n.startswith("whole run N=101") for n in ts) == 3
    m = _measured(bench.FULL, quick=False)
    m["env_runs"]["ratio_drag_code_wall"] = 1.6
    ts = {t["target"]: t for t in bench.targets(m)}
    assert ts["whole run N=101 S0=650 to 1000 s, the drag's code on air of zero density <= 1.5x"]["met"] is False
    del m["env_runs"]  # a measurement from before these rows: nothing claimed
    assert not any(t["target"].startswith("whole run N=101") for t in bench.targets(m))
    ts = {t["target"]: t for t in bench.targets(_measured(bench.FULL, quick=False, end="t_end"))}
    t = ts["N=101 S0=600 to the end < 3 s"]
    assert t["met"] is None and "not at an end body" in t["note"]


def test_from_json_judges_the_targets_again(tmp_path, capsys):
    from tetherlib.apps.cli import main

    m = _measured(bench.QUICK, quick=True)
    for t in m["targets"]:
        t["met"], t["note"] = True, None  # as an older version wrote it
    (tmp_path / "old.json").write_text(json.dumps(m))
    assert main(["bench", "--from-json", str(tmp_path / "old.json")]) == 0
    lines = [ln for ln in capsys.readouterr().out.splitlines() if "to the end <" in ln]
    assert len(lines) == 2 and all(ln.split()[0] == "n/a" for ln in lines)
    (tmp_path / "other.json").write_text("{}")
    assert main(["bench", "--from-json", str(tmp_path / "other.json")]) == 2


@pytest.mark.slow  # the quick bench, ~20 s, once for these four
def test_elastic_rows_have_headers(quick):
    text = bench.report(quick).splitlines()
    start = text.index(next(ln for ln in text if ln.startswith("elastic tether")))
    section = text[start:text.index("targets:")]
    headers = [ln for ln in section if "us/RHS" in ln or "wall s" in ln]
    assert len(headers) == 3, section  # RHS, whole runs, cost against EA: each table has its header
    for header in headers:  # the first row under each header has as many columns
        row = section[section.index(header) + 1]
        assert row.count("|") == header.count("|") >= 2, (header, row)
    n_rows = len(quick["elastic"]["rhs"]) + len(quick["elastic"]["runs"]) + len(quick["elastic"]["vs_EA"])
    assert sum(ln.count("|") >= 2 for ln in section) == n_rows + 3


@pytest.mark.slow  # ~8 s: four elastic and rigid runs of 6 masses to an end body
def test_elastic_only_quick_reports_both_starts_beside_the_rigid_tether():
    # issue 16: the elastic whole runs with their counts per simulated second and their checks
    out = subprocess.run([sys.executable, "-m", "tetherlib", "bench", "--elastic-only", "--quick", "--json"],
                         capture_output=True, text=True, check=True)
    m = json.loads(out.stdout)["elastic_tether"]
    assert [row["S0"] for row in m["runs"]] == [600.0, 650.0]
    for row in m["runs"]:
        el, rg = row["elastic"], row["rigid"]
        assert el["end"] in ("mother", "subsatellite") and rg["end"] in ("mother", "subsatellite")
        assert el["min_tension"] >= 0.0 and el["energy_drift"] < 1e-6
        assert 0 < el["small_steps"] < el["steps"] and el["releases"] > 0
        assert el["steps_per_s"] == pytest.approx(el["steps"] / el["t_final"])
    from tetherlib.apps import bench_elastic
    text = "\n".join(bench_elastic.lines(m, markdown=True))
    assert text.count("| elastic |") == 2 and "elastic / rigid" in text


@pytest.mark.slow  # ~3 s
def test_3d_only_quick_times_both_layouts_and_the_rolled_start():
    # issue 18: RHS, driven RHS and whole runs planar vs three columns, the planar start's numbers kept
    out = subprocess.run([sys.executable, "-m", "tetherlib", "bench", "--3d-only", "--quick", "--json"],
                         capture_output=True, text=True, check=True)
    m = json.loads(out.stdout)["three_d"]
    assert [r["N"] for r in m["rhs"]] == [6, 21]
    for r in m["rhs"]:
        assert r["production_2d_s"]["median"] > 0.0 and r["ratio_3d_over_planar"] > 0.0
    assert m["driven"]["driven_3d_s"]["median"] > 0.0
    for r in m["runs"]:
        assert r["same_as_planar"]  # the planar start in three columns is the planar run
        assert r["3d_planar"]["steps"] == r["planar"]["steps"]
        assert r["3d_planar"]["max_abs_Z_m"] == 0.0 and r["3d_rolled"]["max_abs_Z_m"] > 1.0  # out of the plane
        assert r["3d_rolled"]["energy_drift"] < 1e-6
    from tetherlib.apps import bench_3d
    text = "\n".join(bench_3d.lines(m, markdown=True))
    assert "| speed drive, N = 21 |" in text and text.count("same numbers") == 1
