"""J2 on an inclined orbit (docs/model.md 16.6): the inclination alone changes nothing, the J2
reference orbit's table and nodal regression, the invariants with the J2 potential, an
independent inertial-frame oracle, and the refusals."""
import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import tetherlib as tl
from tetherlib.core import j2 as cj2
from tetherlib.model import j2_orbit as jo
from tetherlib.model.params import TetherParams

ISS = dict(altitude=400e3, inclination=51.6)
DAY = 86400.0


def _gravity(p):
    mu, j2, re = p.mu, jo.J2_EARTH, p.r_earth

    def g(x):
        r = np.linalg.norm(x)
        return -mu * x / r**3 + np.array(cj2.accel_j2(x[0], x[1], x[2], mu, j2, re))
    return g


def _frames(p, ts, t_end):
    coef, par = jo.reference_table(p, t_end)
    out = np.zeros((ts.size, cj2.WS_ROWS, 3))
    cj2.frames(np.ascontiguousarray(ts, dtype=float), coef, par, p.mu, out)
    return out


def test_inclination_without_j2_gives_the_equatorial_numbers_exactly():
    p = tl.MAST.with_(n_particles=21)
    a = tl.simulate(p, 600.0, t_end=900.0, dt_out=30.0)
    b = tl.simulate(p.with_(inclination=51.6), 600.0, t_end=900.0, dt_out=30.0)
    assert np.array_equal(a.Y, b.Y) and np.array_equal(a.t, b.t)
    assert np.array_equal(a.energy, b.energy) and np.array_equal(a.tension, b.tension)


def test_reference_table_matches_the_ode_and_the_node_regresses_at_the_secular_rate():
    p = TetherParams(j2=True, **ISS)
    g = _gravity(p)
    r0, v0 = jo.initial_state(p)
    sol = solve_ivp(lambda t, y: np.concatenate([y[3:], g(y[:3])]), (0.0, DAY), np.concatenate([r0, v0]),
                    method="DOP853", rtol=1e-13, atol=1e-9, dense_output=True)
    ts = np.linspace(0.0, DAY, 8641) + 3.7  # off the nodes
    ts[-1] = DAY
    fr = _frames(p, ts, DAY)
    ref = sol.sol(ts).T
    assert np.max(np.abs(fr[:, cj2.WS_R] - ref[:, :3])) < 2e-5  # m, over a day (measured 4e-6)
    assert np.max(np.abs(fr[:, cj2.WS_V] - ref[:, 3:])) < 2e-8  # m/s
    # the polynomial as a free orbit: its residual g(R) - R'' is what every body also feels
    assert np.max(np.abs(fr[:, cj2.WS_RES])) < 1e-10
    # the ascending node's longitude from H = R x V: Omega = atan2(H_x, -H_y), a line fit over the
    # day (16 orbits) averages the short-period terms (~0.03 deg) out
    R, V = fr[:, cj2.WS_R], fr[:, cj2.WS_V]
    H = np.cross(R, V)
    node = np.unwrap(np.arctan2(H[:, 0], -H[:, 1]))
    rate = np.polyfit(ts, node, 1)[0]
    # the secular rate is the mean elements': the osculating a, e, i averaged over the day (the
    # start's osculating a is 5.9 km above the mean, 0.46 % in the rate); what is left is O(J2^2, e J2)
    r = np.linalg.norm(R, axis=1)
    a_osc = 1.0 / (2.0 / r - np.sum(V * V, axis=1) / p.mu)
    h = np.linalg.norm(H, axis=1)
    a = a_osc.mean()
    e = np.sqrt(np.maximum(1.0 - h**2 / (p.mu * a_osc), 0.0)).mean()
    inc = np.arccos(H[:, 2] / h).mean()
    want = jo.secular_node_rate(p.mu, a, e, inc, p.r_earth)
    assert rate == pytest.approx(want, rel=3e-3), (rate, want)  # measured 1.0e-3
    assert math.degrees(rate) * DAY == pytest.approx(-5.0, abs=0.05)  # the ISS's ~5 deg/day


def _dumbbell():
    return TetherParams(n_particles=2, line_density=0.0, j2=True, **ISS)


def test_dumbbell_conserves_the_inertial_energy_and_polar_angular_momentum():
    p = _dumbbell()
    T = 2.0 * math.pi / p.mean_motion
    r = tl.simulate(p, None, t_end=3.0 * T, dt_out=T / 40.0)
    assert r.dims == 3 and np.max(np.abs(r.cross_track)) > 0.1  # J2 tilts it out of the plane
    # measured 2.4e-8 / 1.5e-8 over 3 orbits at the default tolerances, 8e-9 at rtol 1e-13: the
    # inertial energy sees the centre of mass's velocity error du through V_o . du (7.6 km/s: 1e-12
    # m/s is 4e-9 of M n^2 L^2), and the frame's origin rounded to a double (~5e-10 m) sets a floor
    assert r.energy_drift < 5e-8, r.energy_drift
    assert r.angular_momentum_drift < 5e-8, r.angular_momentum_drift
    assert r.max_residual < 1e-8


def test_tether_with_crawler_conserves_the_inertial_energy_and_polar_angular_momentum():
    p = tl.MAST.with_(n_particles=21, j2=True, **ISS)
    r = tl.simulate(p, 650.0, t_end=3000.0, dt_out=20.0)
    assert r.dims == 3 and r.n_crossings >= 1
    assert r.energy_drift < 5e-8, r.energy_drift  # the dumbbell's bound (above)
    assert r.angular_momentum_drift < 5e-8, r.angular_momentum_drift
    assert r.max_residual < 1e-6


# the elastic case is ~35 s (make test-slow)
@pytest.mark.parametrize("tether", [pytest.param("elastic", marks=pytest.mark.slow), "slack"])
def test_the_other_tether_models_close_their_balance_with_j2(tether):
    # the elastic tether's strain energy and damping, the slack tether's impacts, booked as without J2.
    # The elastic one at EA = 2e3 N: its axial mode 5x slower than at the default 5e4 N, so 5x fewer
    # steps (34 s instead of 212 s); it stores 25x the strain energy and goes slack in this run
    changes = {"axial_stiffness": 2e3} if tether == "elastic" else {}
    p = tl.MAST.with_(n_particles=21, tether=tether, j2=True, **ISS, **changes)
    r = tl.simulate(p, 650.0, t_end=3000.0, dt_out=20.0)
    assert r.dims == 3 and r.n_crossings >= 1
    if tether == "elastic":
        assert r.slack_flags.any() and not r.slack_flags.all()
    assert r.energy_drift < 5e-8, r.energy_drift  # measured 2.0e-8 (elastic), 6.1e-9 (slack)
    assert r.angular_momentum_drift < 5e-8, r.angular_momentum_drift


def test_dumbbell_against_an_inertial_frame_oracle():
    """The dumbbell integrated directly in the Earth-centred inertial frame under central + J2
    gravity (one rod, its multiplier in closed form), by scipy, against tetherlib's run in the
    LVLH frame of the J2 reference orbit."""
    p = _dumbbell()
    T = 2.0 * math.pi / p.mean_motion
    t_end = 3.0 * T
    r = tl.simulate(p, None, t_end=t_end, dt_out=T / 20.0, rtol=1e-12)
    pos, vel = r.inertial()
    m, L, g = r.masses[:2], p.length, _gravity(p)

    def f(t, y):
        p1, p2, v1, v2 = y[:3], y[3:6], y[6:9], y[9:]
        d, dd = p2 - p1, v2 - v1
        g1, g2 = g(p1), g(p2)
        lam = (d @ (g2 - g1) + dd @ dd) / (L * L * (1.0 / m[0] + 1.0 / m[1]))
        return np.concatenate([v1, v2, g1 + lam * d / m[0], g2 - lam * d / m[1]])

    y0 = np.concatenate([pos[0, 0], pos[0, 1], vel[0, 0], vel[0, 1]])
    sol = solve_ivp(f, (0.0, t_end), y0, method="DOP853", rtol=1e-13, atol=1e-10, t_eval=r.t)
    P1, P2 = sol.y[:3].T, sol.y[3:6].T
    # in the LVLH frame of the reference table: rho = C^T (P - R)
    fr = r.j2_frames()
    axes, R = fr[:, cj2.WS_X:cj2.WS_Z + 1], fr[:, cj2.WS_R]
    rho1 = np.einsum("nkc,nc->nk", axes, P1 - R)
    rho2 = np.einsum("nkc,nc->nk", axes, P2 - R)
    assert np.max(np.abs(rho1 - r.Y[:, 0])) < 1e-5 and np.max(np.abs(rho2 - r.Y[:, 1])) < 1e-5
    # the rod's direction does not carry the oracle's error of the absolute orbit
    assert np.max(np.abs((rho2 - rho1) - (r.Y[:, 1] - r.Y[:, 0]))) < 1e-7
    assert np.max(np.abs(r.Y[:, :2, 2])) > 0.1  # and it did leave the plane


@pytest.mark.parametrize("kw, word", [
    (dict(inclination=180.5), "inclination"),
    (dict(inclination=-1.0), "inclination"),
    (dict(j2=True, gravity="linear"), "gravity"),
    (dict(j2=True, corotation=True), "corotation"),  # the air's rotation needs an atmosphere
    (dict(j2=True, crossing="paper"), "crossing"),
    (dict(j2="yes"), "j2"),
])
def test_bad_input_is_refused_in_one_line(kw, word):
    with pytest.raises(ValueError) as e:
        TetherParams(**kw)
    assert word in str(e.value) and "\n" not in str(e.value)


def test_j2_refuses_a_planar_initial_state_and_verlet():
    p = tl.MAST.with_(n_particles=5, tether="elastic", j2=True)
    Y0 = tl.simulate(p.with_(j2=False), None, t_end=1.0, dt_out=1.0).Y[0]
    with pytest.raises(ValueError, match="j2=True needs a 3D state"):
        tl.simulate(p, None, t_end=10.0, initial=(Y0, 0))
    with pytest.raises(ValueError, match="j2=True"):
        tl.simulate(p, None, t_end=10.0, method="verlet")


def test_the_j2_study_table():
    from tetherlib.analysis.j2_study import j2_libration
    df = j2_libration(t_end=6000.0)
    kepler, j2 = df.iloc[0], df.iloc[1]
    assert (kepler["case"], j2["case"]) == ("Kepler", "J2") and bool(j2["j2"]) and not bool(kepler["j2"])
    # without J2 the straight start stays straight and in the plane; J2 moves it out
    assert kepler["roll_amplitude_deg"] == 0.0 and kepler["max_abs_Z_m"] == 0.0
    assert kepler["pitch_amplitude_deg"] < 1e-3 and kepler["nodal_regression_deg_per_day"] == 0.0
    assert j2["roll_amplitude_deg"] > 0.01 and j2["max_abs_Z_m"] > 0.1 and j2["pitch_amplitude_deg"] > 0.01
    assert -6.0 < j2["nodal_regression_deg_per_day"] < -4.0  # one orbit: short-period terms left in
    assert j2["energy_drift"] < 5e-8 and j2["angular_momentum_drift"] < 5e-8


@pytest.mark.parametrize("tether, drive", [("rigid", dict(drive_speed=0.3, drive_ramp=300.0)),
                                           ("rigid", dict(drive_force=0.002)),
                                           ("slack", dict(drive_speed=0.3, drive_ramp=300.0))])
def test_driven_climber_with_j2_closes_the_balance(tether, drive):
    """The drive in the J2 frame: the drive's rows take this frame's applied accelerations; the
    inertial energy with the J2 potential and the drive's work booked."""
    p = tl.MAST.with_(n_particles=21, altitude=400e3, inclination=51.6, j2=True, tether=tether, **drive)
    r = tl.simulate(p, 600.0, t_end=2000.0, dt_out=10.0)
    assert r.end == "subsatellite"
    assert r.energy_drift < 5e-8 and r.max_residual < 1e-6
    assert abs(r.drive_work[-1]) > 1e3 * r.energy_drift * r.energy_scale  # the booking matters
    assert np.max(np.abs(r.Y[:, :, 2])) > 0.1  # J2 moved it out of the plane
    if tether == "slack":
        assert np.all(r.tension >= 0.0)
