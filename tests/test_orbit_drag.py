"""Issue 17: the eccentric reference orbit and air drag against independent closed forms.

The oracles: the classical libration equation of a dumbbell on an eccentric orbit (integrated
in the true anomaly by scipy, ``analysis.orbit_closed_forms``), the equilibrium tilt of a
dumbbell under differential drag, the textbook decay rate of a circular orbit, and the energy
balance with the drag's work and the frame's booked.
"""
import math

import numpy as np
import pytest

import tetherlib as tl
from tetherlib.analysis import orbit_closed_forms as ocf
from tetherlib.analysis.dumbbell3d import dumbbell_start
from tetherlib.core.environment import reference_state
from tetherlib.model.system import build_system, orbit_elements

DUMBBELL = tl.MAST.with_(n_particles=2, line_density=0.0)


def _pitch(r):
    """Pitch (rad) of the dumbbell: the mother's direction from the subsatellite, from the local
    vertical toward the flight direction."""
    d = r.Y[:, 0, :2] - r.Y[:, 1, :2]
    return np.arctan2(d[:, 1], d[:, 0])


def _start(p, pitch):
    Y = dumbbell_start(p.m_mother, p.m_sub, p.length, pitch, 0.0)
    return Y[:, :2].copy()


@pytest.mark.parametrize("e, theta0", [(0.01, 0.0), (0.1, 0.0), (0.05, 0.2)])
def test_eccentric_dumbbell_follows_the_classical_libration_equation(e, theta0):
    p = DUMBBELL.with_(gravity="linear", eccentricity=e)
    T = 2.0 * math.pi / p.mean_motion
    r = tl.simulate(p, None, initial=(_start(p, theta0), 0), t_end=3.0 * T, dt_out=T / 200.0)
    nu = r.reference_orbit()[:, 4]
    theta = ocf.eccentric_pitch(nu, e, theta0)
    err = np.max(np.abs(np.unwrap(_pitch(r)) - theta))
    assert err < 1e-7, err
    assert np.max(np.abs(theta)) > 0.5 * e  # the forcing moved it: the check is not on a resting tether
    assert r.energy_drift < 1e-9  # the Jacobi function with the frame's work booked
    assert abs(r.frame_work).max() > 1e3 * r.energy_drift * r.energy_scale


def test_reference_orbit_is_keplerian():
    p = DUMBBELL.with_(eccentricity=0.3, true_anomaly=1.0)
    orbit = orbit_elements(p)
    r0, rd0, w0, _, nu0 = reference_state(0.0, orbit, p.mu)
    a, e = p.semi_major_axis, 0.3
    pr = a * (1 - e * e)
    assert nu0 == pytest.approx(1.0, abs=1e-14)
    assert r0 == pytest.approx(pr / (1 + e * math.cos(1.0)), rel=1e-14)
    assert w0 == pytest.approx(math.sqrt(p.mu * pr) / r0**2, rel=1e-13)
    assert rd0 == pytest.approx(math.sqrt(p.mu / pr) * e * math.sin(1.0), rel=1e-12)
    # one period later the same point, and nu'' is the derivative of nu' (central differences)
    T = 2.0 * math.pi / p.mean_motion
    assert reference_state(T, orbit, p.mu)[4] == pytest.approx(1.0 + 2.0 * math.pi, abs=1e-9)
    h = 1e-2
    t = 700.0
    wd_num = (reference_state(t + h, orbit, p.mu)[2] - reference_state(t - h, orbit, p.mu)[2]) / (2 * h)
    assert reference_state(t, orbit, p.mu)[3] == pytest.approx(wd_num, rel=1e-6)


def test_eccentric_exact_gravity_conserves_inertial_energy_and_angular_momentum():
    p = tl.MAST.with_(n_particles=11, eccentricity=0.05)
    r = tl.simulate(p, 600.0, t_end=3000.0, dt_out=10.0)
    assert r.energy_drift < 1e-9
    assert r.angular_momentum_drift < 1e-9
    assert r.n_crossings >= 0 and r.t_final > 0.0


def test_circular_orbit_through_the_environment_path_is_todays_run():
    """Air of zero density turns on the generic path (time-dependent frame code, drag loop):
    it must give today's run to round-off."""
    p = tl.MAST.with_(n_particles=21)
    base = tl.simulate(p, 600.0, t_end=1500.0, dt_out=10.0)
    env = tl.simulate(p.with_(atmosphere="constant", air_density=0.0), 600.0, t_end=1500.0, dt_out=10.0)
    assert env.t.shape == base.t.shape
    assert np.max(np.abs(env.Y[:, :, :] - base.Y)) < 1e-9
    assert build_system(p).env == 0 and build_system(p.with_(atmosphere="constant", air_density=0.0)).env == 2


def test_dumbbell_tilt_under_differential_drag_is_the_closed_form():
    p = DUMBBELL.with_(gravity="linear", atmosphere="constant", air_density=1e-10, area_mother=0.0,
                       area_sub=0.05, area_crawler=0.0)
    th_eq = ocf.drag_tilt(p)
    assert 0.05 < th_eq < 0.2
    T = 2.0 * math.pi / p.mean_motion
    r = tl.simulate(p, None, initial=(_start(p, th_eq), 0), t_end=2.0 * T, dt_out=T / 100.0)
    dev = np.max(np.abs(_pitch(r) - th_eq))
    # started at rest at the closed form's tilt, it librates about it with the closed form's error
    assert dev < 0.01 * th_eq, (dev, th_eq)
    # a start 20 % off librates visibly: the check can fail
    r2 = tl.simulate(p, None, initial=(_start(p, 0.8 * th_eq), 0), t_end=T, dt_out=T / 100.0)
    assert np.max(np.abs(_pitch(r2) - th_eq)) > 0.15 * th_eq
    assert r.energy_drift < 1e-9
    assert r.drag_work[-1] < 0.0


def test_centre_of_mass_decays_at_the_textbook_rate():
    p = DUMBBELL.with_(atmosphere="constant", air_density=1e-11, area_mother=0.02, area_sub=0.03,
                       area_crawler=0.0)
    T = 2.0 * math.pi / p.mean_motion
    r = tl.simulate(p, None, t_end=4.0 * T, dt_out=T / 50.0)
    pos, vel = r.inertial()
    m = r.masses[:2]
    cm_r = np.einsum("nic,i->nc", pos[:, :2], m) / m.sum()
    cm_v = np.einsum("nic,i->nc", vel[:, :2], m) / m.sum()
    a = ocf.osculating_semi_major_axis(cm_r, cm_v, p.mu)
    slope = np.polyfit(r.t, a, 1)[0]
    cd = p.drag["drag_coefficient"]
    want = ocf.decay_rate(p, 1e-11, cd * (0.02 + 0.03) / m.sum())
    assert slope == pytest.approx(want, rel=2e-3), (slope, want)
    assert r.energy_drift < 1e-9  # inertial energy with the drag's inertial work booked


def test_drag_on_the_101_mass_tether_with_crawler_closes_the_balance():
    p = tl.MAST.with_(atmosphere="exponential", eccentricity=0.001)
    r = tl.simulate(p, 650.0, t_end=1200.0, dt_out=10.0)
    assert r.drag_work[-1] < 0.0
    assert r.energy_drift < 1e-8
    assert r.max_residual < 1e-6


def test_three_dimensional_state_with_drag_runs_the_planar_numbers():
    p = tl.MAST.with_(n_particles=11, atmosphere="exponential")
    r2 = tl.simulate(p, 600.0, t_end=800.0, dt_out=10.0)
    from tetherlib.model.initial import starting_string, straight_state
    Y = straight_state(p, 600.0)
    k, _ = starting_string(p, 600.0, Y)
    Y3 = np.column_stack([Y, np.zeros(Y.shape[0])])
    r3 = tl.simulate(p, None, initial=(Y3, k), t_end=800.0, dt_out=10.0)
    assert np.max(np.abs(r3.Y[:, :, :2] - r2.Y)) < 1e-9
    assert np.max(np.abs(r3.Y[:, :, 2])) == 0.0


@pytest.mark.parametrize("changes, words", [
    ({"eccentricity": 1.0}, "eccentricity=1.0"),
    ({"eccentricity": -0.1}, "eccentricity=-0.1"),
    ({"atmosphere": "msis", "altitude": 60e3}, "altitude=60000.0"),
    ({"atmosphere": "constant", "air_density": -1.0}, "air_density=-1.0"),
    ({"atmosphere": "exponential", "area_sub": -0.01}, "area_sub=-0.01"),
    ({"atmosphere": "exponential", "eccentricity": 0.2}, "eccentricity=0.2"),
    ({"air_density": 1e-12}, "air_density"),
    ({"true_anomaly": 0.5}, "true_anomaly"),
])
def test_bad_orbit_and_air_are_refused_before_the_run(changes, words):
    with pytest.raises(ValueError, match=words):
        p = tl.MAST.with_(**changes)
        tl.simulate(p, 600.0, t_end=10.0)


def test_verlet_is_refused_with_air_and_the_elastic_default_is_dop853():
    p = tl.MAST.with_(n_particles=6, tether="elastic", atmosphere="constant", air_density=1e-12)
    with pytest.raises(ValueError, match="verlet"):
        tl.simulate(p, 300.0, t_end=10.0, method="verlet")
    r = tl.simulate(p, 300.0, t_end=50.0, dt_out=10.0)
    assert r.stats.get("method", "dop853") == "dop853"
    assert r.energy_drift < 1e-8


@pytest.mark.parametrize("changes", [
    {"tether": "slack", "atmosphere": "exponential"},
    pytest.param({"tether": "elastic", "atmosphere": "exponential"}, marks=pytest.mark.slow),  # ~14 s
    {"drive_speed": 0.3, "drive_ramp": 500.0, "atmosphere": "msis"},
    {"drive_force": 0.001, "friction": 0.1, "atmosphere": "msis", "gravity": "linear"},
])
def test_every_tether_model_and_drive_runs_on_the_eccentric_orbit_with_air(changes):
    p = tl.MAST.with_(n_particles=11, eccentricity=0.01, **changes)
    r = tl.simulate(p, 300.0, t_end=800.0, dt_out=10.0)
    assert r.drag_work[-1] != 0.0
    if p.gravity == "linear":
        assert r.frame_work[-1] != 0.0
    # the balance closes as well as the same model's does on the circular orbit without air (the
    # elastic tether's DOP853 run is at 7e-9 there); with exact gravity the drag's work is ~1e2
    # M n^2 L^2, so a booking error would show as a drift of order one
    plain = tl.simulate(p.with_(eccentricity=0.0, atmosphere="none", air_density=None, f107=None, f107a=None,
                                ap=None), 300.0, t_end=800.0, dt_out=10.0)
    booked = abs(r.drag_work[-1]) + abs(r.frame_work[-1])
    assert booked > (10.0 * r.energy_scale if p.gravity == "exact" else 1e3 * r.energy_drift * r.energy_scale)
    assert r.energy_drift < max(1e-8, 3.0 * plain.energy_drift), (r.energy_drift, plain.energy_drift)
