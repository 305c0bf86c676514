"""What `simulate` tells its reader: the model that ran, how it ended and why, the file it wrote,
a progress bar on a terminal only; the help texts; the short repr and `tetherlib.load`."""
import fcntl
import json
import os
import pty
import select
import struct
import subprocess
import sys
import termios

import numpy as np
import pytest

import tetherlib as tl
from tetherlib.apps.cli import main


def _run(capsys, argv):
    status = main(argv)
    out, err = capsys.readouterr()
    return status, out, err


@pytest.fixture(scope="module")
def held_run():
    """The plastic map leaves the crawler no speed past joint 97 near the subsatellite (t ~ 1605 s):
    it is held there by the fold, let go, and reaches the subsatellite."""
    return tl.simulate(tl.MAST.with_(crossing="plastic"), 650.0)


def test_text_names_the_elastic_model_and_its_parameters(capsys):
    status, out, _ = _run(capsys, ["simulate", "--particles", "6", "--s0", "650", "--t-end", "200", "--tether",
                                   "elastic", "--axial-stiffness", "4e4", "--damping-ratio", "0.05"])
    assert status == 0
    model = out.splitlines()[0]
    assert model.startswith("model: elastic tether (EA = 4e+04 N, zeta = 0.05), N = 6"), model
    assert "free crawler" in model and "slack:" in out and "tension: no string pushed" not in out


def test_text_names_the_drive(capsys):
    status, out, _ = _run(capsys, ["simulate", "--particles", "6", "--s0", "600", "--t-end", "100",
                                   "--drive-speed", "-0.2", "--drive-ramp", "50"])
    assert status == 0
    assert "rigid tether" in out.splitlines()[0]
    assert "speed drive 0.2 m/s toward the mother, ramps 50 s" in out.splitlines()[0]
    assert "drive: work" in out


def test_a_held_crawler_gives_joint_and_reason_in_text_and_json(capsys, held_run):
    first = held_run.captures[0]
    assert held_run.end == "subsatellite" and first["joint"] == 97
    argv = ["simulate", "--s0", "650", "--crossing", "plastic"]
    status, out, _ = _run(capsys, argv)
    assert status == 0
    line = next(line for line in out.splitlines() if line.startswith("captures: "))
    assert "joint 97" in line and first["reason"] in line and "J" in line, line
    status, out, _ = _run(capsys, argv + ["--json"])
    d = json.loads(out)
    assert d["end"] == "subsatellite" and d["stuck"] is None
    assert len(d["captures"]) == len(held_run.captures) and d["captures"][0]["joint"] == 97
    assert d["captures"][0]["reason"] == first["reason"] and d["impact_loss"] > 0.0


def test_keys_that_do_not_apply_are_null(capsys):
    base = ["simulate", "--particles", "6", "--s0", "650", "--t-end", "300", "--json"]
    rigid = json.loads(_run(capsys, base)[1])
    elastic = json.loads(_run(capsys, base + ["--tether", "elastic"])[1])
    forced = json.loads(_run(capsys, base + ["--drive-force", "0.001", "--friction", "0.1"])[1])
    assert set(rigid) == set(elastic) == set(forced)  # one schema; what does not apply is null
    assert elastic["first_negative_tension"] is None and rigid["first_slack"] is None
    assert rigid["model"] == {"tether": "rigid", "EA": None, "zeta": None, "restitution": None, "crossing": "elastic",
                              "gravity": "exact", "lumping": "paper", "n_particles": 6, "drive": "none",
                              "eccentricity": 0.0, "true_anomaly": 0.0, "atmosphere": "none", "drag": None}
    assert elastic["model"]["EA"] == tl.model.options.AXIAL_STIFFNESS and elastic["model"]["zeta"] == 0.02
    for d in (rigid, elastic):  # no drive: no drive work, force or friction
        assert d["drive_work"] is None and d["max_drive_force"] is None and d["friction_loss"] is None
        assert d["stuck"] is None
    assert forced["drive_work"] != 0.0 and forced["friction_loss"] > 0.0
    assert forced["model"]["drive"] == "force" and forced["model"]["force"] == 0.001


@pytest.mark.parametrize("as_json", [False, True])
def test_out_says_where_it_wrote(capsys, tmp_path, as_json):
    out = tmp_path / "run"
    status, stdout, stderr = _run(capsys, ["simulate", "--particles", "6", "--s0", "650", "--t-end", "50",
                                           "--out", str(out)] + ["--json"] * as_json)
    assert status == 0
    line = f"wrote {out}.npz"
    if as_json:  # stdout stays one JSON object
        assert json.loads(stdout)["t_final"] == 50.0 and line in stderr
    else:
        assert line in stdout.splitlines()[-1]
    assert tl.load(f"{out}.npz").t_final == 50.0


def _with_stderr_on_a_terminal(argv) -> str:
    """Run the CLI with stderr on a pseudo-terminal; what the terminal showed."""
    master, slave = pty.openpty()
    # a terminal 100 columns wide (a new pty has none, and tqdm then draws an empty bar)
    fcntl.ioctl(slave, termios.TIOCSWINSZ, struct.pack("HHHH", 40, 100, 0, 0))
    proc = subprocess.Popen([sys.executable, "-m", "tetherlib", *argv], stdout=subprocess.DEVNULL,
                            stderr=slave, stdin=subprocess.DEVNULL)
    os.close(slave)
    chunks = []
    while True:
        ready, _, _ = select.select([master], [], [], 120)
        if not ready:
            break
        try:
            data = os.read(master, 4096)
        except OSError:  # the terminal's other end closed: the process is done
            break
        if not data:
            break
        chunks.append(data)
    os.close(master)
    assert proc.wait(60) == 0
    return b"".join(chunks).decode(errors="replace")


@pytest.mark.slow  # ~6 s: runs on a pseudo-terminal
def test_progress_bar_on_a_terminal_only():
    argv = ["simulate", "--particles", "6", "--s0", "650", "--t-end", "3000"]
    shown = _with_stderr_on_a_terminal(argv)
    assert "simulate:" in shown and "%" in shown and "s/s" in shown, shown
    assert "simulate:" not in _with_stderr_on_a_terminal(argv + ["--no-progress"])
    piped = subprocess.run([sys.executable, "-m", "tetherlib", *argv], capture_output=True, text=True)
    assert piped.returncode == 0 and piped.stderr == ""


def test_help_texts():
    top = subprocess.run([sys.executable, "-m", "tetherlib", "--help"], capture_output=True, text=True).stdout
    assert "``" not in top and "app" in top.split("positional arguments")[0]
    sim = subprocess.run([sys.executable, "-m", "tetherlib", "simulate", "--help"], capture_output=True,
                         text=True).stdout
    flat = " ".join(sim.split())
    assert "not given" not in flat and ") (default" not in flat
    assert "--no-progress no progress bar" in flat
    sweep = " ".join(subprocess.run([sys.executable, "-m", "tetherlib", "sweep", "--help"], capture_output=True,
                                    text=True).stdout.split())
    assert "--no-progress no progress on stderr (cases done and time left" in sweep and "default None" not in sweep


def test_short_repr_and_load(tmp_path, held_run):
    text = repr(held_run)
    assert len(text) < 200 and text.count("\n") <= 1, text
    assert "N=101" in text and "'subsatellite'" in text and f"{held_run.n_crossings} crossings" in text
    assert str(held_run) == text  # print(result) is the short form too; summary() is the long one
    path = held_run.save(tmp_path / "r.npz")
    back = tl.load(path)
    assert repr(back) == text and np.array_equal(back.captures, held_run.captures)
    with pytest.raises(ValueError, match="max_bytes|larger|memory"):
        tl.load(path, max_bytes=10)
