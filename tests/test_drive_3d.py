"""The crawler's drive in three components (issue 18; ``docs/model.md`` 15.9): the speed drive's
row and the force drive's friction in the O(N) rigid solve and on the elastic tether, against
the planar runs, the dense oracle, the energy balance, and the Coulomb root's definition."""
import math

import numpy as np
import pytest
from scipy.optimize import brentq

from tetherlib import MAST, MAST_6, build_system, simulate
from tetherlib.analysis.out_of_plane import rolled_start
from tetherlib.core import drive as cd
from tetherlib.core import rigid_drive
from tetherlib.core.dynamics import residual
from tetherlib.model.initial import turned_state
from tetherlib.reference import dense
from test_reference_3d import random_3d_state

DEG = math.pi / 180.0
SPEED = {"drive_speed": 0.3}
FORCE = {"drive_force": -1e-3, "friction": 0.3, "friction_viscous": 5e-3}


def _lift(Y):
    return np.hstack([Y, np.zeros((Y.shape[0], 1))])


def _rel(a, b):
    return float(np.linalg.norm(a - b) / np.linalg.norm(b))


# -- 1. a planar start in three columns is the planar run ----------------------------------------

@pytest.mark.parametrize("tether, drive, S0, t_end", [
    ("rigid", SPEED, 600.0, 700.0),
    ("slack", SPEED, 600.0, 1400.0),
    ("rigid", FORCE, 700.0, 1500.0),
    ("elastic", {"drive_speed": -0.5}, 1000.0, 500.0),
    ("elastic", {"drive_force": 0.01, "friction": 0.1, "friction_viscous": 0.01}, 500.0, 800.0),
])
def test_planar_driven_start_in_three_columns_is_the_planar_run(tether, drive, S0, t_end):
    base = {"rigid": MAST.with_(n_particles=21), "slack": MAST.with_(n_particles=21, tether="slack"),
            "elastic": MAST_6.with_(tether="elastic")}[tether]
    p = base.with_(**drive)
    first = simulate(p, S0, t_end=1.0)
    Y0, k0 = first.Y[0], int(first.k[0])
    kw = dict(t_end=t_end, dt_out=50.0) if tether != "elastic" else dict(t_end=t_end, dt_out=50.0, rtol=1e-10, atol=1e-8)
    r2 = simulate(p, None, initial=(Y0, k0), **kw)
    r3 = simulate(p, None, initial=(_lift(Y0), k0), **kw)
    assert r3.Y.shape[2] == 3 and np.all(r3.Y[..., 2] == 0.0)
    assert r3.t.shape == r2.t.shape and np.max(np.abs(r3.Y[..., :2] - r2.Y)) <= 1e-9
    assert np.array_equal(r3.Y[..., :2], r2.Y) and np.array_equal(r3.drive_force, r2.drive_force)
    assert np.array_equal(r3.tension, r2.tension)
    assert abs(r3.s[-1] - S0) > 50.0  # the crawler went somewhere
    if tether == "slack":
        assert r2.stats["snaps"] >= 1 and r3.stats["snaps"] == r2.stats["snaps"]  # through slack phases


# -- 2. driven 3D runs: balance, residual, the prescribed arc length ----------------------------

@pytest.fixture(scope="module")
def rolled_speed_run():
    p = MAST.with_(n_particles=21, **SPEED)
    Y0, k0 = rolled_start(p, 600.0, 15 * DEG)
    return p, simulate(p, None, initial=(Y0, k0), t_end=1400.0, dt_out=20.0)


def test_rolled_speed_drive_transit_keeps_the_profile_the_constraints_and_the_balance(rolled_speed_run):
    p, r = rolled_speed_run
    assert r.end == "subsatellite" and r.arrival_time == pytest.approx(400.0 / 0.3, abs=1e-6)
    assert np.max(np.abs(r.Y[:, :p.n_particles, 2])) > 100.0  # out of the plane
    on = r.k > 0
    s_p, _, _ = cd_prescribed(r, p)
    assert np.max(np.abs(r.s[on] - s_p[on])) < 1e-9
    assert np.max(r.residual) < 1e-9
    assert abs(r.energy[-1] - r.energy[0]) > 1e-3 * r.energy_scale  # the drive changed the energy
    assert r.energy_drift < 1e-8  # and its work accounts for it
    assert np.max(np.abs(r.drive_force)) > 1e-5


def cd_prescribed(r, p):
    from tetherlib.model import drive as md
    par = build_system(p, S0=600.0).drive_par
    return md.prescribed(par, r.t)


def test_rolled_force_drive_closes_the_balance_with_friction():
    p = MAST.with_(n_particles=21, **FORCE)
    S0 = 700.0
    Y0, k0 = rolled_start(p, S0, 15 * DEG, pitch=0.05)
    r = simulate(p, None, initial=(Y0, k0), t_end=3000.0, dt_out=50.0)
    assert np.max(np.abs(r.Y[:, :21, 2])) > 100.0
    assert abs(r.energy[-1] - r.energy[0]) > 1e-3 * r.energy_scale
    assert r.energy_drift < 1e-8
    assert np.max(r.residual) < 1e-7
    # independent: the thrust's work is F times the distance slid along the tether
    assert r.drive_work[-1] == pytest.approx(-1e-3 * (r.s[-1] - S0), rel=1e-8)
    assert r.friction_loss[-1] > 1e-4 * r.energy_scale and np.all(np.diff(r.friction_loss) >= -1e-15)


def test_rolled_slack_tether_with_a_speed_drive_keeps_its_balance():
    p = MAST.with_(n_particles=21, tether="slack", **SPEED)
    r = simulate(p, None, initial=turned_state(p, 600.0, 0.0, 20 * DEG), t_end=1400.0, dt_out=10.0)
    assert r.end == "subsatellite" and r.stats["snaps"] >= 1
    assert np.abs(r.Y[:, :21, 2]).max() > 100.0
    assert np.all(r.tension >= 0.0)
    on = r.k > 0
    s_p, _, _ = cd_prescribed(r, p)
    assert np.max(np.abs(r.s[on] - s_p[on])) < 1e-9
    assert abs(r.energy[-1] - r.energy[0]) > 1e-3 * r.energy_scale
    assert r.energy_drift < 1e-6  # the impacts' losses and the drive's work in them booked (the slack bound)


def _elastic_rolled(p, S0, roll):
    """The planar stretched start (at rest), turned rigidly about the flight direction by roll."""
    first = simulate(p, S0, t_end=1.0)
    Y, k0 = first.Y[0], int(first.k[0])
    c, s = math.cos(roll), math.sin(roll)
    R = np.array([[c, 0.0, -s], [0.0, 1.0, 0.0], [s, 0.0, c]])
    return _lift(Y) @ R.T, k0


@pytest.mark.parametrize("drive", [{"drive_speed": 0.3, "drive_ramp": 300.0},
                                   {"drive_force": 0.01, "friction": 0.1, "friction_viscous": 0.01}])
def test_rolled_elastic_driven_run_closes_its_balance(drive):
    p = MAST_6.with_(tether="elastic", damping_ratio=0.05, **drive)
    Y0, k0 = _elastic_rolled(p, 400.0, 15 * DEG)
    r = simulate(p, None, initial=(Y0, k0), t_end=1500.0, dt_out=25.0, rtol=1e-10, atol=1e-8)
    assert np.max(np.abs(r.Y[:, :6, 2])) > 100.0
    assert abs(r.s[-1] - 400.0) > 100.0
    assert r.energy_drift < 1e-7  # the planar 6-mass elastic climber's bound
    assert np.max(r.residual) < 1e-7
    if "drive_speed" in drive:
        s_p, _, _ = cd_prescribed_at(r, p, 400.0)
        on = r.k > 0
        assert np.max(np.abs(r.s[on] - s_p[on])) < 1e-7


def cd_prescribed_at(r, p, S0):
    from tetherlib.model import drive as md
    return md.prescribed(build_system(p, S0=S0).drive_par, r.t)


# -- 3. the O(N) solve against the dense oracle on random 3D driven states ---------------------

@pytest.mark.parametrize("N", [2, 3, 6, 21])
@pytest.mark.parametrize("drive", ["speed", "force"])
def test_3d_driven_accelerations_match_the_dense_oracle(N, drive):
    fields = ({"drive_speed": 0.4, "drive_ramp": 200.0} if drive == "speed"
              else {"drive_force": -0.01, "friction": 0.3, "friction_viscous": 0.01})
    p = MAST.with_(n_particles=N, **fields)
    rng = np.random.default_rng(7 * N + len(drive))
    M = N + 1
    for k in sorted({1, N - 1, max(1, N // 2)}):
        for spread in (0.3, 1.2):
            Y = random_3d_state(rng, N, p.string_length, k, spread=spread, speed=0.3)
            S0 = (k - 1) * p.string_length + float(np.dot(Y[N] - Y[k - 1], Y[k] - Y[k - 1])) / p.string_length
            sys = build_system(p, S0=S0 - 3.0, dims=3)  # 3 m off the profile: chi != 0 is fine here
            assert sys.lam.shape == (N + 3,) and sys.ws.shape[0] == 9
            acc = np.zeros((M, 3))
            rigid_drive.accel(57.0, Y[:M], Y[M:], k, sys, acc)
            ad, ld = dense.driven_accelerations(Y[:M], Y[M:], k, sys, 57.0)
            assert _rel(acc, ad) <= 1e-10
            assert _rel(sys.lam, ld) <= 1e-10
            assert abs(sys.lam[N + 1] - ld[-2]) <= 1e-10 * (abs(ld[-2]) + 1e-6)  # the drive force
            if drive == "force":  # the friction force, Coulomb consistent with the 3D normal force
                assert abs(ld[-1]) > 1e-6 and abs(sys.lam[-1] - ld[-1]) <= 1e-10 * abs(ld[-1])


# -- 4. the Coulomb root -----------------------------------------------------------------------

def _brute_roots(a, l0, beta, gmax):
    """Every g >= 0 with g = |l0 + a beta g| (f = a g), by a fine scan and brentq."""
    h = lambda g: g - float(np.linalg.norm(l0 + a * beta * g))
    gs = np.linspace(0.0, gmax, 20001)
    hs = gs - np.linalg.norm(l0[None, :] + a * beta[None, :] * gs[:, None], axis=1)  # h on the whole scan
    out = [gs[i] for i in range(gs.size) if hs[i] == 0.0]
    for i in np.nonzero(np.sign(hs[:-1]) * np.sign(hs[1:]) < 0)[0]:
        out.append(brentq(h, gs[i], gs[i + 1], xtol=1e-15, rtol=1e-15))
    return sorted(out)


def test_coulomb_root_solves_its_definition_on_random_two_vectors():
    rng = np.random.default_rng(19)
    n_unique = n_two = n_none = 0
    for _ in range(400):
        l0 = rng.normal(0.0, 1.0, 2)
        beta = rng.normal(0.0, 1.0, 2)
        a = rng.choice([-1.0, 1.0]) * 10.0 ** rng.uniform(-2.0, 0.5)
        g = cd.coulomb_root(a, l0[0], l0[1], beta[0], beta[1])
        A = 1.0 - a * a * float(beta @ beta)
        gmax = 10.0 * (float(np.linalg.norm(l0)) / max(abs(A), 1e-3) + 1.0)
        roots = _brute_roots(a, l0, beta, gmax)
        if math.isnan(g):
            assert roots == [] or A <= 0.0 and a * float(l0 @ beta) >= 0.0
            n_none += 1
            continue
        assert roots, (a, l0, beta)
        assert g == pytest.approx(roots[0], rel=1e-9, abs=1e-12)  # the smallest root
        assert abs(g - float(np.linalg.norm(l0 + a * beta * g))) <= 1e-12 * (1.0 + g)
        if A > 0.0:
            assert len(roots) == 1
            n_unique += 1
        else:
            n_two += len(roots) == 2
    assert n_unique > 100 and n_two > 5 and n_none > 5  # every branch was taken


def test_coulomb_root_reduces_to_the_planar_formula():
    par = np.zeros(cd.N_PAR)
    par[cd.PAR_MU], par[cd.PAR_CREEP] = 0.4, 1e-3
    rng = np.random.default_rng(2)
    for _ in range(200):
        l0, beta, ell, sdot = rng.normal(), rng.normal(), rng.uniform(5, 50), rng.normal(0, 2e-3)
        planar = cd.coulomb(l0, beta, ell, sdot, par)
        # the same problem turned in the plane of the two multipliers: a 3D state's numbers
        c, s = math.cos(0.7), math.sin(0.7)
        turned = cd.coulomb2(c * l0, s * l0, c * beta, s * beta, ell, sdot, par)
        if math.isnan(planar):
            assert math.isnan(turned)
        else:
            assert turned == pytest.approx(planar, rel=1e-12, abs=1e-300)
        assert cd.coulomb2(l0, 0.0, beta, 0.0, ell, sdot, par) == planar or math.isnan(planar)


# -- 5. what is still refused -------------------------------------------------------------------

def test_still_refused_in_3d():
    elastic = MAST_6.with_(tether="elastic", drive_speed=0.3, drive_ramp=100.0)
    with pytest.raises(ValueError, match="tether='elastic'"):
        turned_state(elastic, 600.0, 0.0, 0.2)
    # the elastic tether's drive runs with DOP853 only, in the plane as in 3D
    Y0, k0 = _elastic_rolled(elastic, 400.0, 0.2)
    with pytest.raises(ValueError, match="method='verlet'"):
        simulate(elastic, None, initial=(Y0, k0), t_end=10.0, method="verlet")
    rigid = MAST.with_(n_particles=11, **SPEED)
    Y0, k0 = turned_state(rigid, 600.0, 0.0, 0.2)
    with pytest.raises(ValueError, match="crossing='paper'"):
        simulate(rigid.with_(drive_speed=None, crossing="paper"), None,
                 initial=turned_state(rigid.with_(drive_speed=None), 600.0, 0.0, 0.2), t_end=10.0)
    # a 3D start that does not slide at the profile's speed
    Y0[2 * 11 + 1] -= 0.01 * (Y0[11 - 1] - Y0[0]) / np.linalg.norm(Y0[11 - 1] - Y0[0])
    with pytest.raises(ValueError, match="drive_ramp"):
        simulate(rigid, None, initial=(Y0, k0), t_end=10.0)


def test_turned_driven_start_is_on_every_constraint_and_slides_at_the_profile_speed():
    p = MAST.with_(n_particles=21, **SPEED)
    Y0, k0 = turned_state(p, 600.0, 0.1, 0.3, 0.2 * p.mean_motion, -0.1 * p.mean_motion)
    sys = build_system(p, S0=600.0, dims=3)
    M = 22
    assert residual(Y0, k0, sys) < 1e-12
    assert cd.slip_speed(Y0[:M], Y0[M:], k0, 21) == pytest.approx(0.3, rel=1e-12)
    m = 1.0 / sys.minv
    assert np.linalg.norm(m @ Y0[M:]) < 1e-12 * m.sum()  # the centre of mass at rest
    G = cd.speed_gradients(Y0[:M], k0, 21, (600.0 - (k0 - 1) * p.string_length) / p.string_length)
    rate = (np.dot(G[0:3], Y0[M + 21]) + np.dot(G[3:6], Y0[M + k0]) + np.dot(G[6:9], Y0[M + k0 - 1]))
    assert rate == pytest.approx(0.3 / p.string_length * p.string_length ** 2, rel=1e-10)


@pytest.mark.parametrize("drive", ["speed", "force"])
def test_3d_elastic_driven_accelerations_match_the_dense_oracle(drive):
    from tetherlib.core import elastic_drive

    fields = ({"drive_speed": 0.4, "drive_ramp": 200.0} if drive == "speed"
              else {"drive_force": -0.01, "friction": 0.3, "friction_viscous": 0.01})
    N = 6
    p = MAST_6.with_(tether="elastic", damping_ratio=0.05, **fields)
    rng = np.random.default_rng(23 + len(drive))
    M = N + 1
    for k in (1, 3, 5):
        Y = random_3d_state(rng, N, p.string_length * 1.002, k, spread=0.8, speed=0.3)  # stretched
        sys = build_system(p, S0=(k - 0.5) * p.string_length, dims=3)
        acc = np.zeros((M, 3))
        elastic_drive.accel(57.0, Y[:M], Y[M:], k, sys, acc)
        ad, ld = dense.driven_accelerations(Y[:M], Y[M:], k, sys, 57.0, elastic=(p.EA, p.zeta))
        assert _rel(acc, ad) <= 1e-9
        assert _rel(sys.lam[N - 1:], ld) <= 1e-9
        if drive == "force":
            assert abs(ld[-1]) > 1e-6
