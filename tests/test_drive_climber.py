"""The climber's closed form (rigid tether, linear gravity), libration measures, legs, CLI and sweep."""
import json
import subprocess
import sys

import numpy as np
import pytest

from tetherlib import MAST, simulate
from tetherlib.analysis import climber as cl
from tetherlib.analysis.sweeps import sweep

RIGID2 = MAST.with_(n_particles=2, gravity="linear")


@pytest.mark.parametrize("speed, upward, ramp, soft", [
    (0.5, True, 0.0, False), (0.25, True, 600.0, True), (2.0, False, 0.0, False), (0.3, False, 900.0, True)])
def test_pitch_follows_the_angular_momentum_closed_form(speed, upward, ramp, soft):
    p, S0 = cl.climb(RIGID2, speed, upward=upward, ramp=ramp, soft=soft)
    r = simulate(p, S0, t_end=1e5, dt_out=10.0)
    assert r.end == ("mother" if upward else "subsatellite")
    if soft:  # it comes to rest at the end body: on time to ~1 s, there to 1e-9 L
        assert cl.transit_time(p, S0) - 2.0 <= r.t_final <= cl.transit_time(p, S0)
        assert abs(r.s[-1] - (0.0 if upward else p.length)) < 1e-9 * p.length
    else:
        assert r.t_final == pytest.approx(cl.transit_time(p, S0), abs=1e-6)
    theta, _ = cl.pitch(r)
    closed = cl.pitch_closed_form(p, S0, r.t)
    assert np.max(np.abs(theta)) > 0.02  # the climber makes the tether librate
    assert np.max(np.abs(theta - closed)) < 1e-6  # over the whole transit, rad


def test_amplitude_left_is_the_libration_after_docking():
    # the amplitude from (theta, rate) at arrival is what the docked dumbbell then shows
    p, S0 = cl.climb(RIGID2, 0.5)
    r = simulate(p, S0, t_end=1e5)
    a = cl.amplitude_left(r)
    q, Y = cl.docked(r)
    assert q.m_mother == pytest.approx(p.m_mother + p.m_crawler) and q.drive == "none"
    f = simulate(q, None, initial=(Y, 0), t_end=1.05 * cl.libration_period(q), dt_out=5.0)
    theta, _ = cl.pitch(f)
    assert a > 0.1 and cl.observed_amplitude(f.t, theta) == pytest.approx(a, abs=2e-4)
    assert f.energy_drift < 1e-9


@pytest.mark.parametrize("speed", [0.1, 0.5, 2.0])
def test_first_order_estimate_of_the_libration_left(speed):
    p, S0 = cl.climb(RIGID2, speed)
    exact = cl.amplitude_left(simulate(p, S0, t_end=1e5))
    assert cl.amplitude_estimate(p, S0) == pytest.approx(exact, rel=0.1)


def test_legs_closed_form_matches_the_chained_runs():
    legs, S0 = cl.pause_legs(RIGID2, 0.3, 300.0, 455.5, 700.0)
    runs = cl.simulate_legs(legs, S0)
    assert [r.end for r in runs] == ["stop", "t_end", "mother"]
    t, theta, rate = cl.legs_closed_form(legs, S0)
    th_end, rate_end = cl.pitch(runs[-1])
    assert t[-1] == pytest.approx(sum(d for _, d in legs))
    assert abs(theta[-1] - th_end[-1]) < 1e-6 and abs(rate[-1] - rate_end[-1]) < 1e-9
    held, p_len = runs[1], RIGID2.length
    assert abs(held.S0 - 455.5) < 1e-9 and np.max(np.abs(held.s - held.S0)) < 1e-11 * p_len  # held, to rtol


def test_climber_arguments():
    with pytest.raises(ValueError, match="speed=-0.5"):
        cl.climb(MAST, -0.5)
    with pytest.raises(ValueError, match="needs the speed drive"):
        cl.pitch_closed_form(MAST, 600.0, [0.0, 1.0])
    with pytest.raises(ValueError, match="docking needs a crawler at an end body"):
        cl.docked(simulate(MAST.with_(n_particles=6, drive_speed=0.5, stop_at=700.5), 600.5, t_end=1e4))


def _cli(*argv):
    return subprocess.run([sys.executable, "-m", "tetherlib", *argv], capture_output=True, text=True)


def test_cli_simulate_reports_the_drive():
    p = _cli("simulate", "--s0", "1000", "--particles", "11", "--drive-speed", "-0.5", "--t-end", "3000", "--json")
    assert p.returncode == 0, p.stderr
    d = json.loads(p.stdout)
    assert d["end"] == "mother" and abs(d["arrival_time"] - 2000.0) < 1e-6
    assert d["params"]["drive"] == "speed" and d["params"]["drive_speed"] == -0.5
    assert d["drive_work"] != 0.0 and d["max_drive_force"] > 0.0
    assert d["friction_loss"] is None  # friction belongs to the force drive
    assert d["energy_drift"] < 1e-8


@pytest.mark.parametrize("argv, fragment", [
    (["--drive-speed", "0.5", "--drive-force", "0.1"], "two drives at once"),
    (["--drive-force", "0.1", "--stop-at", "300"], "--stop-at"),
    (["--drive-speed", "0.5", "--stop-at", "2000"], "outside the tether"),
    (["--friction", "0.2"], "--friction"),
])
def test_cli_bad_drive_one_line(argv, fragment):
    p = _cli("simulate", "--s0", "500", "--particles", "11", *argv)
    err = p.stderr.strip().splitlines()
    assert p.returncode == 2 and len(err) == 1 and fragment in err[0] and "Traceback" not in p.stderr


def test_sweep_runs_driven_cases(tmp_path):
    cases = [{"n_particles": 6, "S0": 1000.0, "drive_speed": v, "t_end": 5000.0} for v in (-0.5, -1.0)]
    table = sweep(cases, out=tmp_path / "s.jsonl", executor="serial", progress=False)
    assert sorted(table["arrival_time"]) == pytest.approx([1000.0, 2000.0], abs=1e-6)
    assert set(table["drive"]) == {"speed"}


@pytest.mark.slow  # ~40 s: two driven transits of 101 masses
def test_pause_designed_on_the_closed_form_removes_the_rigid_libration():
    from tetherlib.analysis import climber_study as cs

    rigid = MAST.with_(n_particles=2)
    d = cs.design_pause(rigid, 0.3, ramp=500.0, max_pause=cl.libration_period(rigid))
    assert d["without"] > 0.1 and d["amplitude"] < 1e-3
    runs = cl.simulate_legs(d["legs"], d["S0"])
    assert runs[-1].end == "mother"
    assert cl.amplitude_left(runs[-1]) == pytest.approx(d["amplitude"], abs=1e-5)  # the simulation agrees
    left, free = cs.libration_left(runs[-1])
    assert left < 2e-3 and free.end == "t_end"


def test_climber_figures_and_explorer():
    import matplotlib
    from matplotlib.figure import Figure

    from tetherlib.analysis import climber_study as cs
    from tetherlib.views import climber_figures as cf
    from tetherlib.views.climber_widgets import climber_explorer

    before = dict(matplotlib.rcParams)
    table, runs = cs.transit_table(MAST.with_(n_particles=2), [0.5], directions=(True,))
    r = runs[(True, 0.5)]
    legs, S0 = cs.transit_legs(MAST.with_(n_particles=2), 0.5)
    t, th, _ = cl.legs_closed_form(legs, S0)
    figs = [cf.plot_pitch_histories({"0.5": r["runs"]}, {"0.5": (t, th)}),
            cf.plot_libration_vs_speed({"closed": (np.array([0.4, 0.5]), np.array([0.2, 0.27]))},
                                       {"sim": (table["speed"], table["amplitude"])}, 3206.0, 1000.0, 1000.0),
            cf.plot_pause(r["runs"], r["runs"], {"plain": (t, th)}, {"plain": r["free"]}),
            cf.plot_climb(r["runs"], (t, th))]
    assert all(isinstance(f, Figure) for f in figs) and dict(matplotlib.rcParams) == before
    ex = climber_explorer(MAST, speed=0.5, N=2, ramp=0.0)
    assert ex.result() is not None and ex.output.outputs and "mother" in ex.status.value
    ex.controls["ramp"].value = 2000.0
    ex.controls["speed"].value = 1.0  # ramps longer than the transit allows: a clear status, no figure
    assert "invalid setting" in ex.status.value and not ex.output.outputs
