"""Issue 12 for ``python -m tetherlib simulate``: sizes refused before allocation (1), ``--out``
checked before the run (2), JSON without NaN tokens (3), Ctrl-C (5), one-line wording (10)."""
import json
import math
import os
import signal
import subprocess
import sys
import time

import numpy as np
import psutil
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from tetherlib import MAST_6, SimulationError, SimulationInterrupted, SimulationResult, simulate
from tetherlib.apps import cli
from tetherlib.model import simulate as simulate_module
from tetherlib.model.outputs import dumps_finite
from tetherlib.model.simulate import output_bytes

SETTINGS = settings(max_examples=150, deadline=None, database=None, derandomize=True)
BASE = ["simulate", "--particles", "6", "--s0", "600"]


def _strict(text: str):
    """json.loads that refuses NaN and Infinity tokens (they are not JSON)."""
    def bad(token):
        raise AssertionError(f"non-JSON token {token}")
    return json.loads(text, parse_constant=bad)


@pytest.fixture()
def no_run(monkeypatch):
    """simulate must not be called: every refusal comes before the run."""
    def refuse(*a, **k):
        raise AssertionError("simulate was called")
    monkeypatch.setattr(simulate_module, "simulate", refuse)
    monkeypatch.setattr(cli, "simulate", refuse)  # the CLI's own reference to it


def _refused(capsys, argv, *fragments):
    assert cli.main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1, err
    for f in fragments:
        assert f in err[0], err[0]
    return err[0]


# -- 1. resources --------------------------------------------------------------------------------
@pytest.mark.parametrize("extra, fragments", [
    (["--particles", "10000000"], ["--particles", "10000000", "1000000"]),
    (["--t-end", "1e12"], ["--t-end=1e+12", "GiB", "--max-output-gib=2"]),
    (["--t-end", "1e9"], ["--t-end=1e+09", "GiB"]),
    (["--sample-every", "1e-7"], ["refined from --dt-out=10 s to fall on --sample-every=1e-07 s"]),
    (["--dt-out", "1e-9"], ["output spacing of 1e-09 s", "GiB"]),
    (["--t-end", "1e9", "--dt-out", "1e6", "--json"], ["JSON samples", "--sample-every=500"]),
    (["--t-end", "1e308", "--dt-out", "1e-300"], ["unbounded"]),
    (["--max-output-gib", "0"], ["--max-output-gib=0.0", "> 0"]),
    (["--t-end", "nan"], ["--t-end=nan"]),
])
def test_oversized_runs_are_refused_before_allocation(capsys, no_run, extra, fragments):
    _refused(capsys, BASE + extra, *fragments)


def test_the_size_limit_is_overridable(capsys, no_run):
    # 2e6 samples of N=6 fit in 2 GiB; with a 0.1 GiB limit they do not
    _refused(capsys, BASE + ["--t-end", "2e7", "--max-output-gib", "0.1"], "--max-output-gib=0.1")
    with pytest.raises(AssertionError, match="simulate was called"):
        cli.main(BASE + ["--t-end", "2e7", "--max-output-gib", "3"])


@SETTINGS
@given(t_end=st.floats(1e-3, 1e13), dt_out=st.floats(1e-10, 1e7), every=st.floats(1e-8, 1e13),
       particles=st.integers(2, 2_000_000), as_json=st.booleans())
def test_every_accepted_run_fits_its_estimate(t_end, dt_out, every, particles, as_json):
    argv = ["simulate", "--particles", str(particles), "--s0", "600", "--t-end", repr(t_end),
            "--dt-out", repr(dt_out), "--sample-every", repr(every)] + (["--json"] if as_json else [])
    args = cli.build_parser().parse_args(argv)
    try:
        params, dt, limit, _ = cli._check_run(args)
    except ValueError as err:
        assert "\n" not in str(err) and ("--" in str(err) or "n_particles" in str(err))
        return
    need = output_bytes(particles, t_end, dt) + (t_end / every + 2) * cli.JSON_SAMPLE_BYTES * as_json
    assert need <= limit == 2 * 2**30
    assert dt <= dt_out * (1 + 1e-8)  # the refinement rounds within 1e-9 of a whole ratio
    if every < t_end:  # every JSON sample falls on the output grid
        assert abs(every / dt - round(every / dt)) < 1e-6 * max(1.0, every / dt)


# -- 2. output paths -------------------------------------------------------------------------------
@pytest.mark.parametrize("where, fragment", [
    ("", "is empty"), ("DIR", "is a folder"), ("DIR/", "is a folder"), ("FILE/run.npz", "which is a file"),
    ("FILE/deeper/run.npz", "which is a file"), ("/sys/run.npz", "cannot be written"),
])
def test_bad_out_is_refused_before_the_run(capsys, no_run, tmp_path, where, fragment):
    (tmp_path / "FILE").write_text("x")
    (tmp_path / "DIR").mkdir()
    target = where if where in ("", "/sys/run.npz") else str(tmp_path / where) + ("/" if where.endswith("/") else "")
    _refused(capsys, BASE + ["--out", target], "--out=", fragment)


def test_missing_folders_of_out_are_created(capsys, tmp_path):
    out = tmp_path / "new" / "deeper" / "run"
    assert cli.main(BASE + ["--t-end", "100", "--out", str(out)]) == 0
    back = SimulationResult.load(tmp_path / "new" / "deeper" / "run.npz")
    assert back.t_final == 100.0


# -- 3. JSON without NaN or Infinity ---------------------------------------------------------------
@pytest.fixture(scope="module")
def short_run():
    return simulate(MAST_6, 600.0, t_end=600.0)


@pytest.mark.filterwarnings("ignore:invalid value encountered:RuntimeWarning")  # the diagnostics of a NaN state
def test_non_finite_numbers_become_null_and_are_named(capsys, monkeypatch, short_run):
    bad = SimulationResult(**{f: getattr(short_run, f) for f in short_run.__dataclass_fields__})
    bad.energy = short_run.energy.copy()
    bad.energy[3] = np.nan
    bad.Y = short_run.Y.copy()
    bad.Y[-1, 0] = np.inf  # the mother's last position
    monkeypatch.setattr(cli, "simulate", lambda *a, **k: bad)
    assert cli.main(BASE + ["--json", "--t-end", "600"]) == 1
    d = _strict(capsys.readouterr().out)
    assert d["energy_drift"] is None and d["samples"][-1]["mother"][0] is None
    assert "not finite" in d["error"] and "energy_drift" in d["error"] and "samples[*].mother" in d["error"]
    assert d["samples"][0]["mother"][0] is not None


def test_a_normal_run_is_strict_json_with_nulls(capsys):
    assert cli.main(BASE + ["--json", "--t-end", "100"]) == 0
    d = _strict(capsys.readouterr().out)
    assert d["arrival_time"] is None and d["error"] is None and d["energy_drift"] < 1e-9


JSONISH = st.recursive(st.none() | st.booleans() | st.integers() | st.floats() | st.text(max_size=5),
                       lambda c: st.lists(c, max_size=4) | st.dictionaries(st.text(max_size=3), c, max_size=4),
                       max_leaves=30)


@SETTINGS
@given(JSONISH)
def test_dumps_finite_never_writes_a_nan_token(value):
    def count(v):
        if isinstance(v, float):
            return 0 if math.isfinite(v) else 1
        items = v.values() if isinstance(v, dict) else v if isinstance(v, list) else ()
        return sum(count(x) for x in items)

    text, bad = dumps_finite(value)
    back = _strict(text)
    assert count(back) == 0 and (count(value) == 0) == (bad == [])


# -- 5. Ctrl-C -------------------------------------------------------------------------------------
def test_interrupt_keeps_the_partial_result(capsys, monkeypatch, tmp_path, short_run):
    def interrupted(*a, **k):
        raise SimulationInterrupted("interrupted at t = 600 s (Ctrl-C); the partial result is on this "
                                    "exception's .result", short_run)
    monkeypatch.setattr(cli, "simulate", interrupted)
    out = tmp_path / "part.npz"
    assert cli.main(BASE + ["--out", str(out)]) == 130
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and ".result" not in err[0] and str(out) in err[0] and "600.0 s" in err[0]
    assert SimulationResult.load(out).t.size == short_run.t.size
    assert cli.main(BASE) == 130
    assert "give --out" in capsys.readouterr().err


@pytest.mark.slow  # ~5 s
def test_ctrl_c_in_a_real_run_exits_130_and_saves(tmp_path, short_run):
    # short_run has compiled the kernels into numba's cache: the child only loads them (a Ctrl-C
    # inside llvmlite's compile callback is swallowed by ctypes, out of tetherlib's reach)
    out = tmp_path / "sub" / "part.npz"
    cmd = [sys.executable, "-m", "tetherlib", "simulate", "--s0", "600", "--particles", "1001", "--out", str(out)]
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    ps = psutil.Process(proc.pid)
    deadline = time.time() + 60
    while ps.cpu_times().user < 3.0 and time.time() < deadline:  # well past the imports: simulating
        time.sleep(0.05)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err
    assert err.count("\n") == 1 and "Traceback" not in err and "interrupted at t =" in err
    part = SimulationResult.load(out)
    assert part.end == "interrupted" and 0.0 < part.t_final < 20000.0


def test_ctrl_c_while_the_package_imports_exits_130(tmp_path):
    # a stand-in numba whose import is interrupted, as a Ctrl-C during `import tetherlib` would be
    fake = tmp_path / "numba"
    fake.mkdir()
    (fake / "__init__.py").write_text("import os, signal, time\nos.kill(os.getpid(), signal.SIGINT)\ntime.sleep(5)\n")
    env = dict(os.environ, PYTHONPATH=str(tmp_path))
    p = subprocess.run([sys.executable, "-m", "tetherlib", "simulate", "--s0", "600"], env=env,
                       capture_output=True, text=True, timeout=60)
    assert p.returncode == 130 and p.stderr == "tetherlib: interrupted\n", p.stderr
    q = subprocess.run([sys.executable, "-c", "import tetherlib"], env=env, capture_output=True, text=True, timeout=60)
    assert q.returncode != 0 and "KeyboardInterrupt" in q.stderr  # from Python it stays an exception


# -- 10. wording -----------------------------------------------------------------------------------
def test_failures_never_mention_the_api_attribute(capsys, monkeypatch, short_run):
    def fails(*a, **k):
        raise SimulationError("step size underflow at t = 12 s; the partial result is on this exception's "
                              ".result", short_run)
    monkeypatch.setattr(cli, "simulate", fails)
    assert cli.main(BASE) == 1
    out = capsys.readouterr().out
    assert "FAILED: step size underflow at t = 12 s" in out and ".result" not in out
    assert cli.main(BASE + ["--json"]) == 1
    d = _strict(capsys.readouterr().out)
    assert d["error"] == "step size underflow at t = 12 s"


@pytest.mark.parametrize("argv, flag", [
    (["--particles", "1"], "--particles: n_particles=1"), (["--s0", "-3"], "--s0: S0=-3.0"),
    (["--m-sub", "-1"], "--m-sub: m_sub=-1.0"), (["--altitude", "1e300"], "--altitude: altitude=1e+300"),
])
def test_model_errors_name_the_flag(capsys, no_run, argv, flag):
    msg = _refused(capsys, BASE + argv, flag)
    assert math.isfinite(len(msg)) and "Traceback" not in msg
