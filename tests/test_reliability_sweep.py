"""Issue 12 for sweeps: the grid size refused before it is built (1), ``--out`` checked (2), no NaN
token in records (3), any line of a sweep file tolerated, older layouts not resumed, a lock,
append-only repair, workers that die with the sweep, a killed worker costing one case, an
unreachable scheduler (6)."""
import json
import os
import signal
import socket
import subprocess
import sys
import time
import warnings

import psutil
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from tetherlib.analysis import sweep_files, sweep_pool, sweeps
from tetherlib.analysis.sweeps import (SweepFileBusy, SweepFileWarning, grid, normalise_case, read_records,
                                       run_case, sweep)

SHORT = grid(n_particles=6, S0=[590.0, 650.0], t_end=300.0)  # neither arrives: arrival_time is null


def _cli(*argv, timeout=120):
    return subprocess.run([sys.executable, "-m", "tetherlib", "sweep", *argv], capture_output=True, text=True,
                          timeout=timeout)


def _one_line_refusal(p, *fragments):
    err = p.stderr.strip().splitlines()
    assert p.returncode == 2 and len(err) == 1 and "Traceback" not in p.stderr, p.stderr
    for f in fragments:
        assert f in err[0], err[0]


def _strict_lines(path):
    def bad(token):
        raise AssertionError(f"non-JSON token {token} in {path}")
    return [json.loads(line, parse_constant=bad) for line in path.read_text().splitlines()]


# -- 1. size of the grid ---------------------------------------------------------------------------
def test_a_huge_s0_range_is_refused_before_building_cases(tmp_path):
    t0 = time.perf_counter()
    p = _cli("--s0", "0:1000:100000000", "--out", str(tmp_path / "x.jsonl"))
    _one_line_refusal(p, "1e+08 cases", "--max-cases=100000")
    assert time.perf_counter() - t0 < 30 and not (tmp_path / "x.jsonl").exists()


def test_the_product_of_the_axes_counts_and_the_limit_is_a_flag(tmp_path):
    p = _cli("--s0", "600:610:40", "--particles", "6,11,21", "--max-cases", "100", "--out", str(tmp_path / "x.jsonl"))
    _one_line_refusal(p, "120 cases", "--s0 40 x --particles 3", "--max-cases=100")


def test_grid_refuses_before_building():
    with pytest.raises(ValueError, match="1e\\+12 cases"):
        grid(S0=list(range(10**6)), n_particles=list(range(2, 10**6 + 2)))
    assert len(grid(max_cases=4, S0=[1.0, 2.0], n_particles=[6, 11])) == 4


@pytest.mark.parametrize("s0, fragment", [("0:1000:1e8", "integer >= 1"), ("0:1000:0", "integer >= 1"),
                                          ("a:b:3", "not a list of numbers"), (",", "has no value")])
def test_bad_ranges_are_one_line(tmp_path, s0, fragment):
    from tetherlib.apps import sweep_cli
    from tetherlib.apps.cli import build_parser

    args = build_parser().parse_args(["sweep", "--s0", s0, "--out", str(tmp_path / "x.jsonl")])
    with pytest.raises(ValueError, match=fragment):
        sweep_cli._cases(args)


# -- 2. output path --------------------------------------------------------------------------------
@pytest.mark.parametrize("where, fragment", [("", "is empty"), ("DIR", "is a folder"),
                                             ("FILE/s.jsonl", "which is a file"), ("/sys/s.jsonl", "cannot be written")])
def test_bad_out_is_refused_before_any_case(tmp_path, where, fragment):
    (tmp_path / "FILE").write_text("x")
    (tmp_path / "DIR").mkdir()
    target = where if where in ("", "/sys/s.jsonl") else str(tmp_path / where)
    with pytest.raises(ValueError, match=fragment):
        sweep(SHORT, out=target, executor="serial", progress=False)


def test_missing_folders_of_out_are_created(tmp_path):
    out = tmp_path / "a" / "b" / "s.jsonl"
    sweep(SHORT[:1], out=out, executor="serial", progress=False)
    assert len(read_records(out)) == 1


# -- 3. records hold no NaN ------------------------------------------------------------------------
def test_records_are_strict_json_with_nulls(tmp_path):
    out = tmp_path / "s.jsonl"
    table = sweep(SHORT, out=out, executor="serial", progress=False)
    recs = _strict_lines(out)
    assert [r["arrival_time"] for r in recs] == [None, None] and all(r["error"] == "" for r in recs)
    assert all(table["arrival_time"] != table["arrival_time"])  # NaN in the table, null in the file


def test_a_non_finite_result_is_null_and_named():
    rec = sweeps._finite_record({"case_id": "x", "code": "y", "end": "mother", "error": "",
                                 "energy_drift": float("nan"), "min_tension": float("-inf"), "t_final": 5.0})
    assert rec["energy_drift"] is None and rec["min_tension"] is None and rec["end"] == "failed"
    assert rec["error"] == "not finite: energy_drift, min_tension"


# -- 6. any line tolerated -------------------------------------------------------------------------
GOOD = {"case_id": "a" * 16, "code": "c" * 12, "n_particles": 6}
LINES = ['{"case_id": "torn', "[1, 2]", "123", "null", '"text"', "{}", '{"case_id": "x"}',
         '{"case_id": 5, "code": "c"}', json.dumps({**GOOD, "n_particles": "six"}),
         json.dumps({**GOOD, "arrival_time": "soon"}), json.dumps({**GOOD, "n_particles": True}),
         "\udcff\udcfe not utf-8", "[" * 100_000, json.dumps(GOOD)]


def test_every_kind_of_bad_line_is_skipped_with_file_and_line(tmp_path):
    path = tmp_path / "bad.jsonl"
    path.write_bytes("\n".join(LINES).encode("utf-8", "surrogateescape") + b"\n")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        recs = read_records(path)
    assert recs == [GOOD]
    msgs = [str(w.message) for w in caught if w.category is SweepFileWarning]
    assert len(msgs) == sweep_files.MAX_WARNINGS + 1  # ten named lines, then a count
    assert msgs[0].startswith(f"{path}:1: line skipped: not JSON")
    assert msgs[1] == f"{path}:2: line skipped: a JSON list, not an object"
    assert msgs[-1] == f"{path}: {len(LINES) - 1} lines skipped in all (3 more not shown)"
    assert any("n_particles='six' is not an integer" in m for m in msgs)


@settings(max_examples=100, deadline=None, database=None, derandomize=True)
@given(st.lists(st.one_of(st.text(), st.builds(json.dumps, st.recursive(
    st.none() | st.booleans() | st.floats() | st.text(),
    lambda c: st.lists(c) | st.dictionaries(st.sampled_from(["case_id", "code", "S0", "end", "x"]), c))))))
def test_no_line_can_break_reading(tmp_path_factory, lines):
    path = tmp_path_factory.mktemp("fuzz") / "f.jsonl"
    path.write_text("\n".join(lines), encoding="utf-8", errors="surrogatepass")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        recs = read_records(path)
    assert all(isinstance(r, dict) and isinstance(r["case_id"], str) and isinstance(r["code"], str) for r in recs)
    sweeps.to_table(recs)  # and every record that is kept fits the table


def test_resume_over_a_corrupt_file_runs_only_the_rest(tmp_path):
    out = tmp_path / "s.jsonl"
    sweep(SHORT[:1], out=out, executor="serial", progress=False)
    first = read_records(out)[0]
    with open(out, "a") as fh:
        fh.write("\n".join(LINES[1:8]) + "\n" + LINES[0])  # junk, then a torn last line
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", SweepFileWarning)
        sweep(SHORT, out=out, executor="serial", progress=False)
        recs = read_records(out)
    assert [r["case_id"] for r in recs] == [first["case_id"], sweeps.case_id(normalise_case(SHORT[1]))]
    assert recs[0]["wall_time"] == first["wall_time"]


def test_records_of_an_older_layout_are_not_resumed(tmp_path, monkeypatch):
    out = tmp_path / "s.jsonl"
    sweep(SHORT[:1], out=out, executor="serial", progress=False)
    code = sweeps.code_fingerprint()
    monkeypatch.setattr(sweeps, "RECORD_LAYOUT", sweeps.RECORD_LAYOUT + 1)
    assert sweeps.code_fingerprint() != code  # the layout is part of the fingerprint
    sweep(SHORT[:1], out=out, executor="serial", progress=False)
    assert [r["code"] for r in read_records(out)] == [code, sweeps.code_fingerprint()]  # run again


def test_a_second_writer_is_refused_clearly(tmp_path):
    out = tmp_path / "s.jsonl"
    with sweep_files.WriteLock(out):
        with pytest.raises(SweepFileBusy, match=f"another sweep \\(pid {os.getpid()}"):
            sweep(SHORT[:1], out=out, executor="serial", progress=False)
        p = _cli("--s0", "600", "--particles", "6", "--out", str(out))
        _one_line_refusal(p, "being written by another sweep", str(os.getpid()))
    assert not out.exists() or read_records(out) == []
    sweep(SHORT[:1], out=out, executor="serial", progress=False)  # free again once released
    assert len(read_records(out)) == 1


def test_the_torn_line_repair_only_appends(tmp_path):
    out = tmp_path / "s.jsonl"
    before = (json.dumps(GOOD) + "\n" + '{"case_id": "torn').encode()
    out.write_bytes(before)
    sweep_files.end_torn_line(out)
    assert out.read_bytes() == before + b"\n"
    sweep_files.end_torn_line(out)
    assert out.read_bytes() == before + b"\n"  # a whole last line is left alone


# -- 6. the pool -----------------------------------------------------------------------------------
def _fake_run(case):
    """A stand-in for run_case: kills its own worker for S0 = 2, and once (per marker) for S0 = 3."""
    if case["S0"] == 2.0 or (case["S0"] == 3.0 and not os.path.exists(case["marker"])):
        if case["S0"] == 3.0:
            open(case["marker"], "w").close()
        os.kill(os.getpid(), signal.SIGKILL)
    time.sleep(0.05)
    return {"case_id": str(case["S0"]), "error": "", "pid": os.getpid()}


def test_a_killed_worker_costs_one_case_and_a_flaky_one_is_retried(tmp_path):
    cases = {str(float(s)): {"S0": float(s), "marker": str(tmp_path / "once")} for s in range(1, 9)}
    kept = []
    sweep_pool.run_pool(_fake_run, cases, kept.append, 2, lambda case, why: {"case_id": str(case["S0"]), "error": why})
    by_id = {r["case_id"]: r for r in kept}
    assert sorted(by_id) == sorted(cases) and len(kept) == len(cases)  # every case once
    assert by_id["2.0"]["error"] == sweep_pool.DIED
    assert by_id["3.0"]["error"] == ""  # died once, then ran alone
    assert all(r["error"] == "" for k, r in by_id.items() if k != "2.0")


def _children_busy(proc, n, deadline):
    while time.time() < deadline:
        kids = psutil.Process(proc.pid).children()
        busy = [k for k in kids if k.cpu_times().user > 0.3]
        if len(busy) >= n:
            return kids
        time.sleep(0.1)
    raise AssertionError("the sweep's workers did not start")


def test_workers_die_with_a_killed_sweep(tmp_path):
    out = tmp_path / "k.jsonl"
    proc = subprocess.Popen([sys.executable, "-m", "tetherlib", "sweep", "--s0", "600,601", "--particles", "201",
                             "--workers", "2", "--no-progress", "--out", str(out)],
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    kids = _children_busy(proc, 2, time.time() + 60)
    proc.kill()
    proc.wait(timeout=10)
    deadline = time.time() + 5
    while time.time() < deadline and any(_alive(k) for k in kids):
        time.sleep(0.1)
    assert not any(_alive(k) for k in kids), [k.pid for k in kids if _alive(k)]


def _alive(proc) -> bool:
    """Running (a zombie waiting for a reaper that may never come, in a container, is dead)."""
    try:
        return proc.status() != psutil.STATUS_ZOMBIE
    except psutil.NoSuchProcess:
        return False


@pytest.mark.slow  # ~12 s: a pool of worker processes, one killed
def test_a_worker_killed_from_outside_does_not_stop_the_sweep(tmp_path):
    out = tmp_path / "w.jsonl"
    proc = subprocess.Popen([sys.executable, "-m", "tetherlib", "sweep", "--s0", "590:596:4", "--particles", "101",
                             "--workers", "2", "--no-progress", "--out", str(out)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    victim = _children_busy(proc, 1, time.time() + 60)[0]
    victim.kill()
    stdout, stderr = proc.communicate(timeout=120)
    assert proc.returncode == 0, stderr
    recs = read_records(out)
    assert len(recs) == 4 and all(r["error"] == "" and r["end"] == "mother" for r in recs)
    assert "4 cases, 0 failed" in stdout


def test_an_unreachable_scheduler_is_one_line_and_fast(tmp_path):
    with socket.socket() as s:  # a port nobody listens on
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    t0 = time.perf_counter()
    p = _cli("--s0", "600", "--particles", "6", "--scheduler", f"tcp://127.0.0.1:{port}", "--connect-timeout", "1",
             "--out", str(tmp_path / "x.jsonl"))
    _one_line_refusal(p, f"--scheduler='tcp://127.0.0.1:{port}' did not answer within --connect-timeout=1 s")
    assert time.perf_counter() - t0 < 20


def test_run_case_never_leaves_a_nan():
    rec = run_case(normalise_case({"n_particles": 6, "S0": 650.0, "t_end": 50.0}))
    json.dumps(rec, allow_nan=False)
    assert rec["arrival_time"] is None and rec["t_within_100m"] is None
