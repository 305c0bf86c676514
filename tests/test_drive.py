"""The driven crawler (speed and force drives): kernels against the dense oracle, runs against
the prescribed profile, the energy balance, the crossing and closed forms (docs/model.md)."""
import math
import zlib

import numpy as np
import pytest

from tetherlib import MAST, build_system, simulate
from tetherlib.core import drive as cd
from tetherlib.core.crossing import CROSSED, cross_joint
from tetherlib.core.dynamics import residual, rhs
from tetherlib.model import drive as md
from tetherlib.model import invariants as inv
from tetherlib.model.initial import straight_state
from tetherlib.reference.dense import driven_accelerations, prescribed
from helpers import random_consistent_state

DRIVES = {
    "speed": {"drive_speed": 0.4, "drive_ramp": 200.0},
    "force": {"drive_force": 0.02},
    "friction": {"drive_force": -0.01, "friction": 0.5, "friction_viscous": 0.01},
}


def _rhs(params, S0, Y, k, t):
    """Production accelerations and multipliers (with the drive's slots) of a bare state at t."""
    sys = build_system(params, S0=S0)
    M = sys.minv.size
    Yc = np.vstack([Y, np.zeros((2, 2))])
    Yc[2 * M + 1, 1] = t  # the clock
    F = np.zeros_like(Yc)
    rhs(t, Yc, F, k, sys)
    return F[M:2 * M], sys.lam.copy(), sys


@pytest.mark.parametrize("N", [2, 3, 6, 21])
@pytest.mark.parametrize("kind", list(DRIVES))
@pytest.mark.parametrize("gravity", ["exact", "linear"])
def test_two_row_solve_matches_dense_oracle(N, kind, gravity):
    rng = np.random.default_rng(zlib.crc32(f"{N} {kind} {gravity}".encode()))
    p = MAST.with_(n_particles=N, gravity=gravity, **DRIVES[kind])
    friction = 0.0
    for _ in range(3):
        Y, k = random_consistent_state(rng, N, p.string_length, speed=0.3)
        S0, t = (k - 1) * p.string_length + 3.0, 57.0  # a profile that is ramping at t
        acc, lam, sys = _rhs(p, S0, Y, k, t)
        ad, ld = driven_accelerations(Y[:N + 1], Y[N + 1:], k, sys, t)
        assert np.linalg.norm(acc - ad) <= 1e-11 * np.linalg.norm(ad)
        assert np.max(np.abs(lam[:N] - ld[:N])) <= 1e-11 * np.max(np.abs(ld[:N]))
        assert abs(lam[N] - ld[N]) <= 1e-11 * abs(ld[N])  # the drive force
        assert abs(lam[N + 1] - ld[N + 1]) <= 1e-11 * max(abs(ld[N + 1]), 1e-6)  # friction
        friction = max(friction, abs(ld[N + 1]))
    assert friction > 1e-5 if kind == "friction" else friction == 0.0  # friction acted (or not)


def test_coulomb_friction_is_consistent_with_its_normal_force():
    # the friction force of the solve equals -mu |N| tanh(sdot / v) - c sdot with the normal force
    # N = |lam_psi| |d| of the same solve: the implicit equation is solved, not lagged
    rng = np.random.default_rng(7)
    p = MAST.with_(n_particles=11, drive_force=0.003, friction=0.8, friction_viscous=0.002)
    for _ in range(5):
        Y, k = random_consistent_state(rng, 11, p.string_length, speed=0.3)
        _, lam, sys = _rhs(p, 0.0, Y, k, 0.0)
        pos, vel = Y[:12], Y[12:]
        sdot = cd.slip_speed(pos, vel, k, 11)
        ell = np.linalg.norm(pos[k] - pos[k - 1])
        expect = -0.8 * abs(lam[10]) * ell * math.tanh(sdot / sys.drive_par[cd.PAR_CREEP]) - 0.002 * sdot
        assert abs(lam[12] - expect) <= 1e-13
        assert abs(lam[12]) > 1e-6


def test_dense_profile_is_the_kernel_profile():
    # two writings of the (1 - cos) ramps and the stop (dense: as integrals of the ramp shape)
    p = MAST.with_(drive_speed=-0.3, drive_ramp=400.0, stop_at=100.0)
    par = md.parameters(p, 900.0)
    t_stop = md.stop_time(-0.3, 400.0, 900.0, 100.0)
    for t in np.concatenate([np.linspace(0.0, t_stop + 100.0, 997), [399.999, 400.0, t_stop - 400.0, t_stop]]):
        a, b = np.array(cd.profile(t, par)), np.array(prescribed(t, par))
        assert np.allclose(a, b, rtol=0.0, atol=1e-11), t
    assert cd.profile(t_stop, par)[0] == 100.0 and cd.profile(0.0, par)[:2] == (900.0, 0.0)


def test_climber_arrives_at_L_over_V():
    # subsatellite to mother at 0.5 m/s on the 101-mass tether: L / 0.5 = 2000 s
    p = MAST.with_(drive_speed=-0.5)
    r = simulate(p, p.length, t_end=3000.0)
    assert r.end == "mother" and abs(r.t_final - 2000.0) < 1e-6
    assert r.n_crossings == 99 and np.all(r.crossings["direction"] == -1)
    assert np.nanmax(np.abs(r.s - r.prescribed_s)) < 1e-9
    assert np.allclose(r.crossings["sdot_after"], -0.5, rtol=0.0, atol=1e-12)  # the speed it keeps
    assert r.energy_drift < 1e-8 and r.max_drive_force > 1e-3


def test_profile_ramps_and_stop_are_followed():
    p = MAST.with_(n_particles=21, drive_speed=0.5, drive_ramp=300.0, stop_at=705.0)
    r = simulate(p, 105.0, t_end=5000.0)
    assert r.end == "stop" and r.t_final == pytest.approx(600.0 / 0.5 + 300.0, abs=1e-9)
    assert np.max(np.abs(r.s - r.prescribed_s)) < 1e-9
    assert abs(r.s[-1] - 705.0) < 1e-9
    assert np.all(r.residual < 1e-9)
    M = 22
    sdot_end = cd.slip_speed(r.Y[-1, :M], r.Y[-1, M:], int(r.k[-1]), 21)
    assert abs(sdot_end) < 1e-9  # at rest relative to the tether at the stop


@pytest.mark.parametrize("kind", ["speed", "force"])
def test_drive_work_closes_the_energy_balance(kind):
    if kind == "speed":
        p, S0 = MAST.with_(n_particles=21, drive_speed=-0.4, drive_ramp=500.0), 950.0
    else:
        p, S0 = MAST.with_(n_particles=21, drive_force=-1e-3, friction=0.3, friction_viscous=5e-3), 700.0
    r = simulate(p, S0, t_end=4000.0)
    scale = r.energy_scale
    assert abs(r.energy[-1] - r.energy[0]) > 1e-3 * scale  # the drive changed the energy
    assert r.energy_drift < 1e-8  # and its work (less friction) accounts for it
    if kind == "force":
        # independent: the thrust's work is F times the distance slid along the tether
        assert r.drive_work[-1] == pytest.approx(-1e-3 * (r.s[-1] - S0), rel=1e-8)
        assert r.friction_loss[-1] > 1e-4 * scale and np.all(np.diff(r.friction_loss) >= -1e-15)


def test_zero_speed_holds_the_crawler():
    lin = MAST.with_(gravity="linear", drive_speed=0.0)
    sn = lin.neutral_point
    # an equilibrium at the neutral point stays there: crawler, and a straight tether
    r = simulate(lin, sn, t_end=20000.0, dt_out=100.0)
    N = lin.n_particles
    assert r.end == "t_end"
    assert np.max(np.abs(r.s - sn)) < 1e-9
    assert np.max(np.abs(r.Y[:, :N + 1, 1])) < 1e-6  # no along-track motion of any body, m
    # off the neutral point the free crawler escapes; held, it stays, pulled by the gradient
    free = simulate(lin.with_(drive_speed=None), sn + 5.0, t_end=6000.0, dt_out=100.0)
    held = simulate(lin, sn + 5.0, t_end=6000.0, dt_out=100.0)
    assert abs(free.s[-1] - (sn + 5.0)) > 5.0
    assert np.max(np.abs(held.s - (sn + 5.0))) < 1e-9
    # at t = 0 everything is at rest: the drive holds the crawler against 3 n^2 m_c X_c (closed form)
    Xc = held.Y[0, N, 0]
    assert held.drive_force[0] == pytest.approx(3.0 * lin.mean_motion**2 * lin.m_crawler * Xc, rel=1e-9)


def test_initial_state_moves_the_crawler_with_the_centre_of_mass_at_rest():
    p = MAST.with_(n_particles=11, drive_speed=0.7)
    S0 = 333.0
    Y = md.start_moving(p, straight_state(p, S0), 0.7)
    m = build_system(p).m
    assert np.allclose(inv.centre_of_mass(Y, m), 0.0, atol=1e-12)
    M = 12
    assert np.allclose(np.einsum("ic,i->c", Y[M:], m), 0.0, atol=1e-15)  # Hill-frame momentum
    k = 4
    assert cd.slip_speed(Y[:M], Y[M:], k, 11) == pytest.approx(0.7, rel=1e-14)
    sys = build_system(p, S0=S0)
    assert residual(np.vstack([Y, np.zeros((2, 2))]), k, sys) < 1e-12
    r = simulate(p, S0, t_end=10.0, dt_out=10.0)
    assert np.array_equal(r.Y[0], Y)


def test_speed_crossing_keeps_speed_and_conserves_momentum():
    rng = np.random.default_rng(11)
    N, J = 8, 4
    p = MAST.with_(n_particles=N, drive_speed=0.6)
    Lc = p.string_length
    for _ in range(4):
        Y, k = random_consistent_state(rng, N, Lc, k=J, speed=0.2)
        M = N + 1
        e = (Y[J] - Y[J - 1]) / Lc
        Y[N] = Y[J]  # the crawler at the joint, sliding along string J at 0.45 m/s (not 0.6)
        Y[M + N] = Y[M + J] + 0.45 * e
        sys = build_system(p, S0=J * Lc - 0.6 * 30.0)  # on the profile at t = 30 s
        t = 30.0
        Z = np.vstack([Y, [[0.0, 0.0], [0.0, t]]])
        new, sdot, status = cross_joint(t, Z, J, True, sys)
        assert new == J + 1 and status == CROSSED and sdot == pytest.approx(0.6)
        pre, post = Y, Z[:2 * M]
        m = sys.m
        e_new = (post[J + 1] - post[J]) / Lc
        u0, u1 = pre[M + N] - pre[M + J], post[M + N] - post[M + J]
        assert np.allclose(u1, 0.6 * e_new, atol=1e-12)  # the prescribed speed along the new string
        assert np.allclose(inv.linear_momentum(post, m, p.mean_motion), inv.linear_momentum(pre, m, p.mean_motion),
                           atol=1e-14)
        dH = inv.angular_momentum(post, m, p.mean_motion, p.orbit_radius) - inv.angular_momentum(
            pre, m, p.mean_motion, p.orbit_radius)
        assert abs(dH) < 1e-9 * p.m_crawler * p.mean_motion * p.length**2
        # the energy it changes is P . (u + u') / 2 (P the crawler's momentum change): the drive's work
        P = m[N] * (post[M + N] - pre[M + N])
        dke = inv.kinetic_energy(post, m, p.mean_motion, p.orbit_radius) - inv.kinetic_energy(
            pre, m, p.mean_motion, p.orbit_radius)
        assert dke == pytest.approx(np.dot(P, 0.5 * (u0 + u1)), rel=1e-6)
        assert abs(dke) > 1e-4
        assert residual(Z, new, sys) < 1e-12


def test_free_crawler_keeps_the_rigid_solve():
    # drive "none" builds the system the free crawler always had: no drive slots, no clock, so
    # every kernel takes the unchanged rigid path (bit-identical results)
    sys = build_system(MAST)
    assert sys.drive == 0 and sys.lam.shape == (101,) and sys.ws.shape[0] == 5 and sys.n_acc == 0
    driven = build_system(MAST.with_(drive_speed=0.1), S0=10.5)
    assert driven.lam.shape == (103,) and driven.ws.shape[0] == 7 and driven.n_acc == 2


@pytest.mark.parametrize("fields, fragment", [
    ({"drive_speed": 0.5, "drive_force": 0.1}, "two drives at once"),
    ({"drive": "speed", "drive_force": 0.1}, "drive_force=0.1 is an option of the force drive"),
    ({"drive_force": 0.1, "drive_speed": None, "drive_ramp": 10.0}, "drive_ramp=10.0 is an option of the speed"),
    ({"drive_speed": 0.5, "stop_at": 1200.0}, "stop_at=1200.0 m is outside the tether"),
    ({"drive_speed": 0.5, "stop_at": -1.0}, "stop_at=-1.0 m is outside the tether"),
    ({"friction": 0.2}, "friction=0.2 is an option of the force drive"),
    ({"drive_speed": 0.5, "friction_viscous": 1.0}, "friction_viscous=1.0 is an option of the force"),
    ({"drive_speed": 0.0, "stop_at": 500.0}, "never reaches a stop position"),
    ({"drive": "speed"}, "drive='speed' needs drive_speed"),
    ({"drive": "jet", "drive_force": 1.0}, "drive='jet' is not allowed"),
    ({"drive_speed": math.nan}, "drive_speed=nan is outside the allowed range"),
    ({"drive_force": 2e6}, "drive_force=2000000.0 is outside the allowed range"),
    ({"drive_force": 0.1, "friction": -0.1}, "friction=-0.1 is outside the allowed range"),
    ({"drive_speed": 0.5, "drive_ramp": -5.0}, "drive_ramp=-5.0 is outside"),
    ({"drive_speed": 0.5, "crossing": "plastic"}, "crossing='plastic' with the speed drive"),
])
def test_bad_drive_fields(fields, fragment):
    with pytest.raises(ValueError, match=None) as err:
        MAST.with_(**fields)
    assert fragment in str(err.value) and "\n" not in str(err.value)


@pytest.mark.parametrize("fields, S0, fragment", [
    ({"drive_speed": 0.5}, None, "a drive needs a crawler"),
    ({"drive_force": 0.5}, None, "a drive needs a crawler"),
    ({"drive_speed": 0.5}, 1000.0, "drives the crawler off the tether"),
    ({"drive_speed": -0.5}, 0.0, "drives the crawler off the tether"),
    ({"drive_speed": 0.5, "stop_at": 300.0}, 500.0, "stop_at=300.0 m is not ahead of S0=500.0 m"),
    ({"drive_speed": 0.5, "stop_at": 500.0}, 500.0, "is not ahead"),
    ({"drive_speed": 0.5, "drive_ramp": 1000.0, "stop_at": 800.0}, 500.0, "the two ramps need"),
    ({"drive_speed": 0.0}, 500.0, "on particle 50 (a joint or an end body)"),
])
def test_bad_drive_runs_fail_before_running(fields, S0, fragment):
    with pytest.raises(ValueError) as err:
        simulate(MAST.with_(**fields), S0, t_end=1e9, dt_out=1e8)
    assert fragment in str(err.value)


def test_initial_state_must_move_at_the_drive_speed():
    p = MAST.with_(n_particles=11, drive_speed=0.3)
    r = simulate(p.with_(drive_ramp=100.0), 205.0, t_end=50.0)  # mid-ramp: sliding at < 0.3 m/s
    with pytest.raises(ValueError, match="prescribes 0.3 m/s at t = 0"):
        simulate(p, None, t_end=10.0, initial=(r.Y[-1], int(r.k[-1])))
