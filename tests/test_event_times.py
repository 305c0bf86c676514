"""Event times come from the integrator's dense output: the same for any output grid and every
entry point, and where the state at that time says they are."""
import json

import numpy as np
import pytest

from tetherlib import MAST, MAST_6, simulate
from tetherlib.analysis.sweeps import grid, sweep

#: the issue's case: the CLI once printed 580.599 s at --dt-out 10 and 580.606 s at 0.1
CONSERVE6 = MAST_6.with_(lumping="conserve")
GRIDS = (10.0, 1.0, 0.1, 700.0)


@pytest.fixture(scope="module")
def runs300():
    return {dt: simulate(CONSERVE6, 300.0, t_end=700.0, dt_out=dt, marks=(100.0, 250.0)) for dt in GRIDS}


def test_first_within_100m_does_not_depend_on_the_output_grid(runs300):
    times = [r.time_within(100.0) for r in runs300.values()]
    assert 570.0 < times[0] < 590.0
    assert max(times) - min(times) < 1e-6
    marks = [r.time_to_reach(250.0) for r in runs300.values()]
    assert 0.0 < marks[0] < times[0] and max(marks) - min(marks) < 1e-6


def test_a_mark_time_is_where_the_crawler_is_on_the_mark(runs300):
    # independent of the event search: integrate to exactly that time and look where the
    # crawler is (the final state is the integrator's own, on the dense output)
    t_mark = runs300[10.0].time_to_reach(250.0)
    at = simulate(CONSERVE6, 300.0, t_end=t_mark, dt_out=t_mark)
    sdot = abs(np.gradient(runs300[0.1].s, runs300[0.1].t)[np.searchsorted(runs300[0.1].t, t_mark)])
    assert abs(at.s[-1] - 250.0) < 1e-6 * sdot + 1e-9
    before = simulate(CONSERVE6, 300.0, t_end=t_mark - 1e-3, dt_out=1.0)
    assert before.s[-1] > 250.0


def test_a_joint_is_timed_by_its_crossing_and_an_unknown_mark_is_refused(runs300):
    r = runs300[10.0]
    first = r.crossings[r.crossings["joint"] == 1]
    assert first.size and r.time_to_reach(200.0) == first["t"][0]
    with pytest.raises(ValueError, match=r"marks=\(333"):
        r.time_to_reach(333.0)
    assert r.time_to_reach(900.0) is None  # a default mark never reached
    assert r.time_to_reach(300.0) == 0.0  # where it starts


def test_bad_marks_are_refused_before_the_run():
    for bad in ([-1.0], [1e4], [float("nan")], "abc", [0.0] * 1001):
        with pytest.raises(ValueError, match="mark"):
            simulate(CONSERVE6, 300.0, t_end=10.0, marks=bad)


def test_first_compression_of_the_rigid_tether_is_on_the_dense_output():
    runs = [simulate(MAST, 650.0, t_end=1700.0, dt_out=dt) for dt in (10.0, 1.0)]
    first = [r.slack()["first_time"] for r in runs]
    assert 1500.0 < first[0] < 1650.0 and abs(first[0] - first[1]) < 1e-6
    j = runs[0].slack()["first_string"]
    assert runs[0].slack()["first_string"] == runs[1].slack()["first_string"]
    # the 1 s grid brackets it: tension >= 0 in every string before, negative in j after
    r = runs[1]
    i = np.searchsorted(r.t, first[1])
    assert r.tension[i - 1].min() > 0.0 and r.tension[i, j - 1] < 0.0
    # at that instant the string's tension is zero (the state of a run ending there)
    at = simulate(MAST, 650.0, t_end=first[0], dt_out=first[0])
    assert abs(at.tension[-1, j - 1]) < 1e-9 * np.abs(at.tension[-1]).max()


def test_first_slack_of_the_elastic_tether_is_where_a_step_ends_at_the_switch():
    p = MAST_6.with_(tether="elastic", axial_stiffness=2e3)
    runs = [simulate(p, 300.0, t_end=450.0, dt_out=dt) for dt in (1.0, 0.01)]
    first = [r.slack()["first_time"] for r in runs]
    assert first[0] is not None and abs(first[0] - first[1]) < 1e-6
    r = runs[1]
    i = np.searchsorted(r.t, first[1])
    flags = r.slack_flags
    assert not flags[:i].any() and flags[i + 1].any()


def test_cli_sweep_and_api_agree_for_any_grid(capsys):
    from tetherlib.apps.cli import main

    api = simulate(CONSERVE6, 300.0, t_end=3000.0, dt_out=10.0).time_within(100.0)
    cli = []
    for dt in ("10", "0.1"):
        assert main(["simulate", "--particles", "6", "--lumping", "conserve", "--s0", "300", "--t-end", "3000",
                     "--dt-out", dt, "--json", "--sample-every", "1000"]) == 0
        cli.append(json.loads(capsys.readouterr().out)["first_within_100m"])
    table = sweep(grid(n_particles=6, lumping="conserve", S0=300.0, t_end=3000.0, dt_out=7.0), out=None,
                  executor="serial", progress=False)
    values = cli + [float(table["t_within_100m"][0]), api]
    assert max(values) - min(values) < 1e-6, values
