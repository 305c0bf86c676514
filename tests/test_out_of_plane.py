"""analysis.out_of_plane (notebook 17): rolled starts, the dumbbell check, the zero-crossing
frequency and the transit row, against closed forms and independent constructions."""
import math

import numpy as np
import pytest

from tetherlib import MAST, simulate
from tetherlib.analysis import dumbbell3d as db
from tetherlib.analysis import out_of_plane as oop
from tetherlib.model.initial import straight_state, turned_state
from tetherlib.model.roundoff import ENV

SMALL = MAST.with_(n_particles=11)


@pytest.fixture(autouse=True)
def _no_roundoff(monkeypatch):
    monkeypatch.delenv(ENV, raising=False)


def test_rolled_start_on_a_joint_is_the_turned_line_and_the_planar_start_at_zero_roll():
    S0 = 600.0  # joint 6 of N = 11
    Y0, k0 = oop.rolled_start(SMALL, S0, 0.0)
    planar = straight_state(SMALL, S0)
    assert np.max(np.abs(Y0[:, :2] - planar)) < 1e-12 and np.all(Y0[:, 2] == 0.0)
    roll = math.radians(20.0)
    Y, k = oop.rolled_start(SMALL, S0, roll)
    assert k == k0
    M = SMALL.n_particles + 1
    pos = Y[:M]
    # every body on one line through the centre of mass, at its arc length, rolled by 20 deg
    e = pos[0] - pos[SMALL.n_particles - 1]
    e = e / np.linalg.norm(e)
    assert np.allclose(e, [math.cos(roll), 0.0, math.sin(roll)], atol=1e-14)
    s = np.append(np.arange(SMALL.n_particles) * SMALL.string_length, S0)
    assert np.allclose(np.linalg.norm(pos - pos[0], axis=1), s, rtol=0, atol=1e-9)
    m = np.append(SMALL.tether_masses, SMALL.m_crawler)
    assert np.allclose(m @ pos / m.sum(), 0.0, atol=1e-12)
    assert np.all(Y[M:] == 0.0)


def test_rolled_start_off_a_joint_is_turned_state_and_large_rolls_are_refused():
    Y, k = oop.rolled_start(SMALL, 655.0, 0.2, pitch=0.1)
    Yt, kt = turned_state(SMALL, 655.0, 0.1, 0.2)
    assert k == kt and np.array_equal(Y, Yt)
    with pytest.raises(ValueError, match="60 deg"):
        oop.rolled_start(SMALL, 600.0, math.radians(61.0))


def test_rolled_start_follows_the_roundoff_perturbation_of_simulate(monkeypatch):
    monkeypatch.setenv(ENV, "1e-9")
    Y, _ = oop.rolled_start(SMALL, 600.0, 0.0)
    M = SMALL.n_particles + 1
    assert abs(np.linalg.norm(Y[SMALL.n_particles] - Y[0]) - 600.0 * (1 + 1e-9)) < 1e-10
    assert Y.shape == (2 * M, 3)


def test_upward_crossings_and_frequency_of_a_known_sine():
    t = np.linspace(0.0, 100.0, 2001)
    w, phase = 0.7, 0.3
    z = oop.upward_crossings(t, np.sin(w * t - phase))
    exact = (phase + 2.0 * math.pi * np.arange(z.size)) / w
    assert z.size == 12 and np.max(np.abs(z - exact)) < 1e-7
    assert abs(oop.frequency(t, np.sin(w * t - phase)) - w) < 1e-8
    with pytest.raises(ValueError):
        oop.frequency(t[:10], np.sin(w * t[:10] + 1.0))


def test_dumbbell_check_small_roll_at_2n_and_finite_roll_below_it():
    n = MAST.mean_motion
    small = oop.dumbbell_check(MAST, 0.0, 1e-4, orbits=2.0, samples_per_orbit=500)
    assert small.roll_error < 1e-10 and small.pitch_error < 1e-10
    assert abs(oop.frequency(small.result.t, small.roll) / n - 2.0) < 1e-6
    finite = oop.dumbbell_check(MAST, 0.0, math.radians(20.0), orbits=2.0, samples_per_orbit=500)
    assert finite.roll_error < 1e-8 and finite.pitch_error < 1e-8
    f = oop.frequency(finite.result.t, finite.roll) / n
    # against the angle equations integrated here on a finer grid of their own
    ang = db.integrate_angles(0.0, math.radians(20.0), 0.0, 0.0, n, float(finite.result.t[-1]),
                              t_eval=np.linspace(0.0, float(finite.result.t[-1]), 4001))
    assert abs(f - oop.frequency(ang.t, ang.roll) / n) < 1e-6 and 1.9 < f < 2.0
    assert np.max(np.abs(finite.pitch)) > 0.01  # the coupling: a pure roll drives the pitch


def test_transit_row_and_arc_difference_on_planar_and_rolled_runs():
    p = MAST.with_(n_particles=11)
    flat = simulate(p, 650.0, t_end=1000.0)
    r0 = simulate(p, None, initial=oop.rolled_start(p, 650.0, 0.0), t_end=1000.0)
    r20 = simulate(p, None, initial=oop.rolled_start(p, 650.0, math.radians(20.0)), t_end=1000.0)
    a, b = oop.transit_row(r0, 0.0), oop.transit_row(flat, 0.0)
    assert a["first_crossing"] == b["first_crossing"] and a["max_cross_track"] == 0.0
    assert a["crossings"] == int(np.sum(flat.crossings["t"] < (flat.time_within() or np.inf)))
    row = oop.transit_row(r20, math.radians(20.0))
    # the ends start L sin(roll) apart across the plane, the largest |Z| is at least the larger end's share
    h = np.abs(r20.cross_track[0, [0, p.n_particles - 1]])
    assert abs(h.sum() - p.length * math.sin(math.radians(20.0))) < 1e-9 and row["max_cross_track"] >= h.max()
    assert row["first_crossing"] > a["first_crossing"]  # the weaker along-tether pull
    t, ds = oop.arc_difference(r0, flat)
    assert t.size == flat.t.size and np.max(np.abs(ds)) < 1e-9
    t, ds = oop.arc_difference(r20, r0)
    assert ds[0] == 0.0 and np.all(ds[1:] <= 1e-9) and ds[-1] < -0.1  # the rolled crawler lags


@pytest.mark.parametrize("deg", [5.0, 10.0])
def test_finite_roll_frequency_is_the_lindstedt_closed_form(deg):
    """docs/model.md 15.7: started at rest at roll phi0 the roll librates at
    2n (1 - 9 phi0^2 / 52), the pitch it drives at 4n included (held pitch: 1 - phi0^2 / 4)."""
    n = MAST.mean_motion
    phi0 = math.radians(deg)
    T = 2.0 * math.pi / n
    t = np.linspace(0.0, 20.0 * T, 200001)
    ang = db.integrate_angles(0.0, phi0, 0.0, 0.0, n, float(t[-1]), t_eval=t)
    shift = oop.frequency(ang.t, ang.roll) / (2.0 * n) - 1.0
    closed = -9.0 * phi0 ** 2 / 52.0
    # the next term is O(phi0^4): 1 % of the shift at 10 deg
    assert abs(shift / closed - 1.0) < 0.01, (shift, closed)
    assert abs(shift / (-phi0 ** 2 / 4.0) - 1.0) > 0.2  # the held-pitch formula is visibly off


def test_the_slack_tethers_first_release_is_the_rigid_compression_onset_out_of_the_plane():
    rigid = MAST.with_(n_particles=21)
    slack = rigid.with_(tether="slack")
    roll = math.radians(20.0)
    r = simulate(rigid, None, initial=oop.rolled_start(rigid, 650.0, roll), t_end=2000.0)
    s = simulate(slack, None, initial=oop.rolled_start(slack, 650.0, roll), t_end=2000.0)
    t_rel, j_rel = oop.first_release(s)
    assert t_rel is not None and abs(t_rel - r.slack()["first_time"]) < 1e-6 and j_rel == r.slack()["first_string"]
    # on the rigid tether the same event is its first negative tension, where it would go slack
    assert oop.first_release(r) == (r.slack()["first_time"], r.slack()["first_string"])
