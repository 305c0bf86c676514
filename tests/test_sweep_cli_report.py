"""What `sweep` leaves behind and tells: nothing written without --out, no lock left, resumed
cases counted and marked, each row's model named, cases done and time left on stderr."""
import subprocess
import sys
import time

import pytest

from tetherlib.analysis import progress as pg
from tetherlib.analysis import sweep_files
from tetherlib.analysis.sweeps import grid, sweep

AXES = ["--s0", "600,650", "--particles", "6", "--t-end", "300"]


def _cli(*argv, cwd):
    return subprocess.run([sys.executable, "-m", "tetherlib", "sweep", *argv], capture_output=True, text=True,
                          timeout=300, cwd=cwd)


def test_without_out_nothing_is_written(tmp_path):
    p = _cli(*AXES, "--no-progress", cwd=tmp_path)
    assert p.returncode == 0, p.stderr
    assert list(tmp_path.iterdir()) == []  # no results/ folder, no file, no lock
    assert "results not kept (give --out FILE" in p.stdout.splitlines()[-1]
    assert p.stderr == ""  # --no-progress: nothing on stderr


@pytest.mark.slow  # ~5 s: two sweeps in child processes
def test_rows_name_their_model_and_a_resumed_sweep_says_what_it_reused(tmp_path):
    out = tmp_path / "s.jsonl"
    first = _cli(*AXES, "--tether", "rigid,elastic", "--out", str(out), cwd=tmp_path)
    assert first.returncode == 0, first.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["s.jsonl"]  # the lock is gone
    rows = first.stdout.splitlines()[1:-1]
    assert len(rows) == 4
    assert sum(" rigid " in r for r in rows) == 2 and sum(" elastic EA=5e+04 zeta=0.02 " in r for r in rows) == 2
    assert "reused" not in first.stdout and "reused" not in first.stderr
    assert "sweep: 4/4 cases done" in first.stderr  # stderr is a pipe here: a plain line, no bar

    again = _cli("--s0", "600,650,700", "--particles", "6", "--t-end", "300", "--tether", "rigid,elastic",
                 "--out", str(out), cwd=tmp_path)
    assert again.returncode == 0, again.stderr
    assert "sweep: 4 of 6 cases reused from" in again.stderr and "2 to run" in again.stderr
    rows = again.stdout.splitlines()[1:-1]
    assert [("(reused)" in r) for r in rows] == [True, True, True, True, False, False]
    assert "(4 reused from it)" in again.stdout.splitlines()[-1]
    assert not (tmp_path / "s.jsonl.lock").exists()


def test_the_table_marks_reused_cases(tmp_path):
    out = tmp_path / "s.jsonl"
    cases = grid(n_particles=6, S0=[600.0, 650.0], t_end=100.0)
    assert not sweep(cases[:1], out=out, executor="serial", progress=False)["reused"].any()
    assert list(sweep(cases, out=out, executor="serial", progress=False)["reused"]) == [True, False]
    assert list(sweep(cases, out=out, executor="serial", progress=False, resume=False)["reused"]) == [False, False]


def test_a_lock_left_by_a_killed_sweep_does_not_block(tmp_path):
    out = tmp_path / "s.jsonl"
    lock = tmp_path / "s.jsonl.lock"
    lock.write_text("12345\n")  # what a sweep killed with SIGKILL leaves: a file, no lock held
    with sweep_files.WriteLock(out):
        assert lock.read_text().strip() != "12345"
    assert not lock.exists()


def test_progress_lines_give_cases_done_and_time_left(capsys, monkeypatch):
    monkeypatch.setattr(pg, "watched", lambda stream=None: False)
    bar = pg.Progress(10, initial=2, desc="sweep", every=0.0)
    time.sleep(0.05)
    bar.update(2)
    line = capsys.readouterr().err.strip()
    assert line.startswith("sweep: 4/10 cases done, 0 s elapsed, about 0 s left"), line
    bar.t0 -= 100.0  # as if the two cases had taken 100 s: 6 more take about 300 s
    assert bar.line() == "sweep: 4/10 cases done, 1 min 40 s elapsed, about 5 min 00 s left"
    bar.update(6)
    bar.close()
    assert capsys.readouterr().err.strip().splitlines()[-1].startswith("sweep: 10/10 cases done, 1 min 40 s")


def test_independent_runs_report_their_progress(capsys, monkeypatch):
    import tetherlib as tl
    from tetherlib.analysis import elastic as el

    monkeypatch.setattr(pg, "watched", lambda stream=None: False)
    jobs = [(tl.MAST_6, s0, {"t_end": 50.0}) for s0 in (600.0, 650.0)]
    runs = el.run_all(jobs, workers=1, progress=True)
    assert [r.S0 for r, _ in runs] == [600.0, 650.0]
    assert capsys.readouterr().err.strip().splitlines()[-1].startswith("runs: 2/2 runs done")
    el.run_all(jobs, workers=1)
    assert capsys.readouterr().err == ""  # off by default (the notebooks)
