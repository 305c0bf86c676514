"""The O(N) kernels in three components (issue 18, ``docs/model.md`` 15.9), against the dense 3D
oracle (``tetherlib.reference.dense``), the rigid-dumbbell pitch/roll equations
(``tetherlib.analysis.dumbbell3d``), the invariants, and the planar kernels' own numbers."""
import math

import numpy as np
import pytest

from tetherlib import MAST, build_system, simulate
from tetherlib.analysis import dumbbell3d as db
from tetherlib.core.crossing import CROSSED, cross_joint
from tetherlib.core.dynamics import residual, rhs
from tetherlib.core.rigid import project_velocities, rows_times, strings_times
from tetherlib.core.geometry import crawler_axes
from tetherlib.model import invariants as inv
from tetherlib.reference import dense
from helpers import random_consistent_state
from test_reference_3d import random_3d_state

ORBIT = 2.0 * math.pi / MAST.mean_motion  # s


def _rel(a, b):
    return float(np.linalg.norm(a - b) / np.linalg.norm(b))


# -- the O(N) solve against the dense 3D oracle -------------------------------------------------

@pytest.mark.parametrize("N", [2, 3, 4, 6, 11, 21])
@pytest.mark.parametrize("gravity", ["exact", "linear"])
def test_3d_accelerations_and_multipliers_match_the_dense_oracle(N, gravity):
    p = MAST.with_(n_particles=N, gravity=gravity)
    rng = np.random.default_rng(31 * N + len(gravity))
    M = N + 1
    for k in sorted({1, N - 1, max(1, N // 2)}):
        for spread in (0.3, 1.2):  # 1.2: strings far from the vertical, some near the orbit normal
            Y = random_3d_state(rng, N, p.string_length, k, spread=spread)
            sys = build_system(p, dims=3)
            assert residual(Y, k, sys) < 1e-9
            F = np.zeros_like(Y)
            rhs(0.0, Y, F, k, sys)
            ad, ld = dense.accelerations(Y[:M], Y[M:], k, sys)
            assert _rel(F[M:], ad) <= 1e-10
            assert sys.lam.shape == (N + 1,) and _rel(sys.lam, ld) <= 1e-10
            assert np.all(F[:M] == Y[M:])


def test_3d_crawler_at_string_ends_and_without_crawler_match_the_dense_oracle():
    rng = np.random.default_rng(5)
    N = 7
    p = MAST.with_(n_particles=N)
    M = N + 1
    for k, end in ((1, 0.0), (3, 1.0), (6, 1.0)):
        Y = random_3d_state(rng, N, p.string_length, k)
        Y[N] = Y[k - 1] + end * (Y[k] - Y[k - 1])  # w = 0 or w = d: the degenerate geometries
        Y[M + N] = Y[M + k - 1] + end * (Y[M + k] - Y[M + k - 1]) + 0.02 * (Y[k] - Y[k - 1]) / p.string_length
        sys = build_system(p, dims=3)
        F = np.zeros_like(Y)
        rhs(0.0, Y, F, k, sys)
        ad, ld = dense.accelerations(Y[:M], Y[M:], k, sys)
        assert _rel(F[M:], ad) <= 1e-10 and _rel(sys.lam, ld) <= 1e-10
    Y = random_3d_state(rng, N, p.string_length, 2)
    Y[N] = Y[M + N] = 0.0
    sys = build_system(p, with_crawler=False, dims=3)
    F = np.zeros_like(Y)
    rhs(0.0, Y, F, 0, sys)
    ad, _ = dense.accelerations(Y[:M], Y[M:], 0, sys)
    assert _rel(F[M:], ad) <= 1e-10 and np.all(F[-1] == 0.0)


@pytest.mark.parametrize("gravity", ["exact", "linear"])
def test_planar_state_in_three_columns_gives_the_planar_kernels_numbers(gravity):
    # the plane inside the 3D path (15.4): a zero Z column changes no in-plane number, Z'' = 0
    # and the out-of-plane row carries nothing
    rng = np.random.default_rng(11)
    for N in (3, 11, 101):
        p = MAST.with_(n_particles=N, gravity=gravity)
        Y2, k = random_consistent_state(rng, N, p.string_length)
        Y3 = np.column_stack([Y2, np.zeros(Y2.shape[0])])
        s2, s3 = build_system(p), build_system(p, dims=3)
        F2, F3 = np.zeros_like(Y2), np.zeros_like(Y3)
        rhs(0.0, Y2, F2, k, s2)
        rhs(0.0, Y3, F3, k, s3)
        assert np.max(np.abs(F3[:, :2] - F2)) <= 1e-13 * np.max(np.abs(F2))
        assert np.all(F3[:, 2] == 0.0)
        assert np.max(np.abs(s3.lam[:N] - s2.lam)) <= 1e-13 * np.max(np.abs(s2.lam)) and s3.lam[N] == 0.0


def test_3d_projections_restore_the_constraints_and_keep_the_momenta():
    rng = np.random.default_rng(8)
    N = 21
    p = MAST.with_(n_particles=N)
    M = N + 1
    k = 9
    Y = random_3d_state(rng, N, p.string_length, k)
    sys = build_system(p, dims=3)
    Y[:M] += rng.normal(0.0, 1e-4, (M, 3))  # off the constraints by ~1e-4 m
    Y[M:] += rng.normal(0.0, 1e-3, (M, 3))
    m = sys.m
    P0 = inv.linear_momentum(Y, m, p.mean_motion)
    from tetherlib.core.dynamics import restore
    r = restore(Y, k, sys, 1e-12)
    assert r <= 1e-12 and residual(Y, k, sys) <= 1e-12
    # the velocity projection is an internal impulse (the position one moves positions only)
    Pv = inv.linear_momentum(Y, m, p.mean_motion)
    jv = np.zeros(N - 1)
    strings_times(Y[:M], Y[M:], jv)
    r1, r2 = rows_times(Y[:M], k, crawler_axes(Y[:M], k), Y[M:])
    assert np.max(np.abs(jv)) < 1e-12 and abs(r1) < 1e-12 and abs(r2) < 1e-12
    # (positions moved: the n Y term of the momentum moved with them; the velocity part is kept)
    Y2 = Y.copy()
    Y2[M:] += rng.normal(0.0, 1e-3, (M, 3))
    L0 = inv.angular_momentum_vector(Y2, m, p.mean_motion, p.orbit_radius)
    p0 = inv.linear_momentum(Y2, m, p.mean_motion)
    project_velocities(Y2[:M], Y2[M:], k, sys)
    assert np.max(np.abs(inv.linear_momentum(Y2, m, p.mean_motion) - p0)) < 1e-11
    assert np.max(np.abs(inv.angular_momentum_vector(Y2, m, p.mean_motion, p.orbit_radius) - L0)) < 1e-6
    assert np.all(np.isfinite(P0)) and np.all(np.isfinite(Pv))


# -- the compiled dumbbell against the pitch/roll equations -------------------------------------

DUMBBELL = MAST.with_(n_particles=2, line_density=0.0, gravity="linear")


@pytest.mark.parametrize("start", [(0.2, 0.3, 0.1, -0.05), (-0.1, 0.25, -0.2, 0.1)])
def test_compiled_dumbbell_follows_the_pitch_and_roll_equations(start):
    n = DUMBBELL.mean_motion
    th0, ph0, thd0, phd0 = start[0], start[1], start[2] * n, start[3] * n
    Y0 = db.dumbbell_start(DUMBBELL.m_mother, DUMBBELL.m_sub, DUMBBELL.length, th0, ph0, thd0, phd0)
    r = simulate(DUMBBELL, None, t_end=3.0 * ORBIT, dt_out=ORBIT / 100.0, initial=(Y0, 0), rtol=1e-12,
                 atol=1e-10)
    assert r.Y.shape[2] == 3 and r.end == "t_end"
    pitch, roll = db.angles_from_positions(r.Y[:, 0], r.Y[:, 1])
    ang = db.integrate_angles(th0, ph0, thd0, phd0, n, float(r.t[-1]), t_eval=r.t)
    assert np.max(np.abs(roll)) > 0.2  # out of the plane by tenths of a radian
    assert np.max(np.abs(pitch - ang.pitch)) < 1e-7 and np.max(np.abs(roll - ang.roll)) < 1e-7
    # the Hill-frame Jacobi integral of the result (3D, with its n^2 Z^2 / 2) is kept
    assert r.energy_drift < 1e-9
    # and is the oracle's
    sys = build_system(DUMBBELL, with_crawler=False, dims=3)
    cj = [dense.jacobi_integral(y[:3], y[3:], sys.m, sys) for y in r.Y[::50]]
    assert np.max(np.abs(np.array(cj) - r.jacobi[::50])) < 1e-12 * r.energy_scale


# -- a 3D N = 101 run with the crawler -----------------------------------------------------------

def _start_101(params, S0, pitch, roll, pitch_rate, roll_rate):
    N, Lc = params.n_particles, params.string_length
    sys = build_system(params, dims=3)
    s = np.append(np.arange(N) * Lc, S0)
    pos, vel = db.straight_start(s, 1.0 / sys.minv, pitch, roll, pitch_rate, roll_rate)
    return np.vstack([pos, vel]), int(S0 // Lc) + 1


@pytest.fixture(scope="module")
def run101_3d():
    p = MAST.with_(gravity="linear")
    n = p.mean_motion
    Y0, k0 = _start_101(p, 655.0, 0.1, 0.2, 0.3 * n, -0.2 * n)
    return p, simulate(p, None, t_end=1500.0, dt_out=10.0, initial=(Y0, k0))


def test_3d_n101_run_keeps_the_jacobi_integral_and_the_constraints(run101_3d):
    p, r = run101_3d
    M = p.n_particles + 1
    assert r.Y.shape[2] == 3 and np.max(np.abs(r.Y[:, :M, 2])) > 50.0  # out of the plane
    assert r.n_crossings >= 2  # it crosses joints in 3D
    # as the planar whole-run checks (test_simulate.py): Jacobi integral and residual
    assert r.energy_drift < 1e-7
    assert r.max_residual < 1e-6 and np.max(r.residual) < 1e-6
    sys = build_system(p, dims=3)
    cj = np.array([dense.jacobi_integral(y[:M], y[M:], sys.m, sys) for y in r.Y[::10]])
    assert np.max(np.abs(cj - cj[0])) < 1e-7 * r.energy_scale
    # the crossings are elastic in 3D: energy and momentum kept to round-off
    assert np.all(np.abs(r.crossings["d_kinetic_energy"]) < 1e-8 * r.energy_scale)
    assert np.all(np.abs(r.crossings["d_momentum"]) < 1e-9)


def test_3d_n101_exact_gravity_keeps_energy_and_the_angular_momentum_vector():
    p = MAST
    n = p.mean_motion
    Y0, k0 = _start_101(p, 655.0, 0.1, 0.2, 0.3 * n, -0.2 * n)
    r = simulate(p, None, t_end=800.0, dt_out=20.0, initial=(Y0, k0))
    assert r.n_crossings >= 1
    assert r.energy_drift < 1e-7 and r.angular_momentum_drift < 1e-7
    L = inv.angular_momentum_vector(r.Y, r.masses, n, p.orbit_radius, t=r.t)
    assert np.max(np.abs(L - L[0])) < 1e-7 * r.angular_momentum_scale
    assert np.max(np.abs(L[:, :2])) > 1e3 * 1e-7 * r.angular_momentum_scale  # the new components are not zero
    # (in the rotating axes they turn at -n: the check sees the frame)
    Lr = inv.angular_momentum_vector(r.Y, r.masses, n, p.orbit_radius)
    assert np.max(np.abs(Lr[:, :2] - Lr[0, :2])) > 1e3 * 1e-7 * r.angular_momentum_scale


def test_planar_start_in_three_columns_runs_the_planar_run():
    p = MAST.with_(n_particles=21)
    planar = simulate(p, 650.0, t_end=3000.0, dt_out=100.0)
    Y0 = planar.Y[0]
    Y3 = np.column_stack([Y0, np.zeros(Y0.shape[0])])
    r3 = simulate(p, None, t_end=3000.0, dt_out=100.0, initial=(Y3, int(planar.k[0])))
    assert np.all(r3.Y[:, :, 2] == 0.0)  # a planar start stays planar
    assert r3.n_crossings == planar.n_crossings >= 1
    # the same steps (the error norm is the planar one), the same solves (the out-of-plane row and
    # Z decouple exactly, docs/model.md 15.4) and crossings: the planar numbers bit for bit
    assert np.array_equal(r3.Y[:, :, :2], planar.Y) and np.array_equal(r3.t, planar.t)
    assert np.array_equal(r3.tension, planar.tension)


# -- joint crossing in 3D ------------------------------------------------------------------------

def _at_joint_3d(rng, N, J, forward, p):
    k = J if forward else J + 1
    Y = random_3d_state(rng, N, p.string_length, k, spread=0.4)
    M = N + 1
    e = (Y[k] - Y[k - 1]) / p.string_length
    end = 1.0 if forward else 0.0
    Y[N] = Y[k - 1] + end * p.string_length * e
    sdot = 0.3 if forward else -0.3
    Y[M + N] = Y[M + k - 1] + sdot * e + end * (Y[M + k] - Y[M + k - 1])
    return Y, k


@pytest.mark.parametrize("N,J,forward", [(6, 2, True), (6, 3, False), (21, 10, True), (21, 1, False),
                                         (21, 19, True), (101, 50, False)])
def test_3d_elastic_crossing_conserves_energy_and_all_momenta(N, J, forward):
    rng = np.random.default_rng(N * 100 + J)
    p = MAST.with_(n_particles=N)
    sys = build_system(p, dims=3)
    m, n, R0 = sys.m, p.mean_motion, p.orbit_radius
    Y, k = _at_joint_3d(rng, N, J, forward, p)
    M = N + 1
    ke0, P0, L0 = inv.kinetic_energy(Y, m, n, R0), inv.linear_momentum(Y, m, n), inv.angular_momentum_vector(Y, m, n, R0)
    new, sdot, status = cross_joint(0.0, Y, J, forward, sys)
    assert status == CROSSED and new == (J + 1 if forward else J)
    assert abs(inv.kinetic_energy(Y, m, n, R0) - ke0) < 1e-12 * m.sum() * 0.09 + 1e-9
    assert np.max(np.abs(inv.linear_momentum(Y, m, n) - P0)) < 1e-11
    assert np.max(np.abs(inv.angular_momentum_vector(Y, m, n, R0) - L0)) < 1e-6  # R0 * round-off
    # every velocity constraint of the new configuration holds, both crawler rows included
    jv = np.zeros(N - 1)
    strings_times(Y[:M], Y[M:], jv)
    r1, r2 = rows_times(Y[:M], new, crawler_axes(Y[:M], new), Y[M:])
    assert np.max(np.abs(jv)) < 1e-12 and abs(r1) < 1e-12 and abs(r2) < 1e-12
    e = (Y[new] - Y[new - 1]) / p.string_length
    u = Y[M + N] - Y[M + J]
    assert np.linalg.norm(u - np.dot(u, e) * e) < 1e-12 and np.sign(np.dot(u, e)) == (1 if forward else -1)
    assert np.all(Y[N] == Y[J])
    # the bend is out of the plane: the map did something a planar one could not
    d_old, d_new = Y[J] - Y[J - 1], Y[J + 1] - Y[J]
    assert abs(np.cross(d_old, d_new)[:2]).max() > 1e-2 * p.string_length ** 2


@pytest.mark.parametrize("N,J,forward", [(6, 2, True), (21, 7, False)])
def test_3d_plastic_crossing_is_the_projection_and_loses_energy(N, J, forward):
    rng = np.random.default_rng(J)
    p = MAST.with_(n_particles=N, crossing="plastic")
    sys = build_system(p, dims=3)
    Y, k = _at_joint_3d(rng, N, J, forward, p)
    M = N + 1
    new = J + 1 if forward else J
    Yp = Y.copy()
    cross_joint(0.0, Yp, J, forward, sys)
    Yq = Y.copy()
    Yq[N] = Yq[J]
    project_velocities(Yq[:M], Yq[M:], new, sys)
    assert np.max(np.abs(Yp[M:] - Yq[M:])) < 1e-12
    ke = [inv.kinetic_energy(y, sys.m, p.mean_motion, p.orbit_radius) for y in (Y, Yp)]
    assert ke[1] <= ke[0] + 1e-9


def test_turned_state_is_the_oracles_straight_start_and_on_the_constraints():
    from tetherlib.model.initial import turned_state
    p = MAST.with_(n_particles=11)
    n = p.mean_motion
    Y, k = turned_state(p, 655.0, 0.1, 0.2, 0.3 * n, -0.2 * n)
    assert k == 7 and Y.shape == (24, 3)
    Y_db, k_db = _start_101(p, 655.0, 0.1, 0.2, 0.3 * n, -0.2 * n)
    assert k_db == k and np.max(np.abs(Y - Y_db)) < 1e-12
    assert residual(Y, k, build_system(p, dims=3)) < 1e-10
    # on a joint: the string the crawler's acceleration points into, as the planar start
    import tetherlib as tl
    Yj, kj = turned_state(p, 600.0, 0.0, 0.0)
    planar = tl.simulate(p, 600.0, t_end=50.0, dt_out=10.0)
    turned = tl.simulate(p, None, initial=(Yj, kj), t_end=50.0, dt_out=10.0)
    assert kj in (6, 7) and turned.k[0] == planar.k[0]
    assert np.max(np.abs(turned.Y[:, :, :2] - planar.Y)) < 1e-9 and np.all(turned.Y[:, :, 2] == 0.0)
    Yr, kr = turned_state(p, 600.0, 0.1, 0.2)
    assert residual(Yr, kr, build_system(p, dims=3)) < 1e-10
    with pytest.raises(ValueError, match="rigid or slack"):
        turned_state(p.with_(tether="elastic"), 655.0, 0.1, 0.2)


# -- the elastic tether in 3D (DOP853) ------------------------------------------------------------

@pytest.mark.parametrize("N", [3, 6, 21])
def test_3d_elastic_rhs_matches_the_dense_oracle(N):
    from tetherlib.model.simulate import with_accumulators
    p = MAST.with_(n_particles=N, tether="elastic", axial_stiffness=2e4, damping_ratio=0.1)
    rng = np.random.default_rng(77 + N)
    M = N + 1
    for trial, k in enumerate(sorted({1, N - 1, max(1, N // 2)}) + [0]):
        Y = random_3d_state(rng, N, p.string_length, max(k, 1))
        # stretch or shorten every string a little: some pull, some are slack
        stretch = 1.0 + rng.uniform(-2e-4, 4e-4, N - 1)
        stretch[0], stretch[-1] = 1.0 - 1e-4, 1.0 + 3e-4  # at least one slack, one pulling
        d = (Y[1:N] - Y[:N - 1]) * stretch[:, None]
        Y[1:N] = Y[0] + np.cumsum(d, axis=0)
        kk = k
        if k > 0:
            sig = rng.uniform(0.1, 0.9)
            Y[N] = Y[k - 1] + sig * (Y[k] - Y[k - 1])
            Y[M + N] = Y[M + k - 1] + sig * (Y[M + k] - Y[M + k - 1])
        else:
            Y[N] = Y[M + N] = 0.0
        sys = build_system(p, with_crawler=kk > 0, dims=3)
        Yf = with_accumulators(Y, sys)
        F = np.zeros_like(Yf)
        rhs(0.0, Yf, F, kk, sys)
        a, T = dense.elastic_accelerations(Y[:M], Y[M:], kk, sys, p.EA, p.zeta)
        assert _rel(F[M:2 * M], a) <= 1e-9
        assert np.any(T > 0.0) and np.any(T == 0.0)


def test_3d_elastic_run_closes_its_energy_balance():
    from tetherlib.model.initial import turned_state
    p = MAST.with_(n_particles=21, tether="elastic", axial_stiffness=2e4, damping_ratio=0.05)
    n = p.mean_motion
    Y0, k0 = turned_state(MAST.with_(n_particles=21), 655.0, 0.1, 0.2, 0.3 * n, -0.2 * n)
    r = simulate(p, None, t_end=600.0, dt_out=10.0, initial=(Y0, k0), method="dop853", rtol=1e-10, atol=1e-8)
    M = p.n_particles + 1
    assert r.Y.shape[2] == 3 and np.max(np.abs(r.Y[:, :M, 2])) > 10.0
    assert r.energy_drift < 1e-6  # energy + strain + dissipated, as the planar elastic runs
    assert r.dissipated[-1] > 0.0 and np.max(r.residual) < 1e-6


@pytest.mark.parametrize("suffix", [".npz", ".nc"])
def test_3d_result_round_trips_through_its_files(run101_3d, tmp_path, suffix):
    from tetherlib import SimulationResult
    _, r = run101_3d
    back = SimulationResult.load(r.save(tmp_path / ("r3d" + suffix)))
    assert back.dims == 3 and np.array_equal(back.Y, r.Y) and np.array_equal(back.cross_track, r.cross_track)
    assert np.array_equal(back.tension, r.tension)


def _compiled_roll_frequency(roll0, orbits=2.0):
    """Angular frequency of the compiled dumbbell's roll from its upward zero crossings (a cubic
    spline through the output samples, ORBIT / 1000 apart), rad/s."""
    from scipy.interpolate import CubicSpline
    from scipy.optimize import brentq
    Y0 = db.dumbbell_start(DUMBBELL.m_mother, DUMBBELL.m_sub, DUMBBELL.length, 0.0, roll0)
    r = simulate(DUMBBELL, None, t_end=orbits * ORBIT, dt_out=ORBIT / 1000.0, initial=(Y0, 0), rtol=1e-12,
                 atol=1e-10)
    roll = db.angles_from_positions(r.Y[:, 0], r.Y[:, 1])[1]
    spline = CubicSpline(r.t, roll)
    i = np.nonzero((roll[:-1] < 0.0) & (roll[1:] >= 0.0))[0]
    tz = np.array([brentq(spline, r.t[j], r.t[j + 1], xtol=1e-12, rtol=1e-15) for j in i])
    assert tz.size >= 3
    return 2.0 * math.pi / np.mean(np.diff(tz))


def test_compiled_small_roll_librates_at_exactly_2n():
    n = DUMBBELL.mean_motion
    tol = 1e-7
    assert abs(_compiled_roll_frequency(1e-4) / (2.0 * n) - 1.0) < tol  # amplitude term -2.5e-9
    # what the tolerance resolves: the finite-amplitude roll (0.05 rad: about -6e-4)
    assert abs(_compiled_roll_frequency(0.05) / (2.0 * n) - 1.0) > 1e3 * tol
