"""The dense reference formulation in three components: the oracles of issue 18.

- the planar state through the 3D path gives today's planar accelerations (a frozen copy of the
  planar formulation as it was before the 3D extension, below) to round-off;
- the rigid dumbbell (N = 2, no line density, no crawler, linear gravity) integrated in
  Cartesian coordinates by the dense formulation against the independently derived pitch/roll
  equations (``tetherlib.analysis.dumbbell3d``), and its small roll at exactly 2n;
- the Jacobi integral and the constraints of a 3D N = 6 run with the crawler;
- a planar start stays planar and follows the planar run;
- the crawler's drive in 3D: the speed drive's arc length, Coulomb friction on the 3D normal force.
"""
import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

from tetherlib import MAST, build_system
from tetherlib.analysis import dumbbell3d as db
from tetherlib.core.system import GRAV_EXACT
from tetherlib.reference import dense
from helpers import random_consistent_state

ORBIT = 2.0 * math.pi / MAST.mean_motion  # s


# -- today's planar formulation, frozen ------------------------------------------------------
# A copy of the planar functions of reference/dense.py as they were before they became the 3D
# path (main at 68153a1), kept here as the "today's numbers" the 3D path must reproduce.

def _constraints_2d(q, N, k, Lc):
    p = q.reshape(N + 1, 2)
    d = p[1:N] - p[0:N - 1]
    phi = 0.5 * (np.sum(d * d, axis=1) - Lc * Lc)
    if k == 0:
        return phi
    dk = p[k] - p[k - 1]
    w = p[N] - p[k - 1]
    return np.append(phi, dk[0] * w[1] - dk[1] * w[0])


def _accelerations_2d(pos, vel, k, sys):
    M = pos.shape[0]
    N = M - 1
    Lc = float(np.hypot(*(pos[1] - pos[0])))
    m = 1.0 / sys.minv
    n, mu, R0 = sys.n, sys.mu, sys.R0
    if sys.gravity == GRAV_EXACT:
        X, Y, R = pos[:, 0].astype(np.longdouble), pos[:, 1].astype(np.longdouble), np.longdouble(R0)
        r3 = np.hypot(R + X, Y) ** 3
        gx = -np.longdouble(mu) * ((R + X) / r3 - 1.0 / (R * R))
        gy = -np.longdouble(mu) * Y / r3
        a = np.stack([gx + n * n * X, gy + n * n * Y], axis=1).astype(float)
    else:
        a = np.stack([3.0 * n * n * pos[:, 0], np.zeros(M)], axis=1)
    a[:, 0] += 2.0 * n * vel[:, 1]
    a[:, 1] -= 2.0 * n * vel[:, 0]
    Q = m[:, None] * a
    if k == 0:
        Q[N] = 0.0
    q, qd = pos.ravel(), vel.ravel()
    cols = []
    for i in range(q.size):
        e = np.zeros_like(q)
        e[i] = Lc
        cols.append((_constraints_2d(q + e, N, k, Lc) - _constraints_2d(q - e, N, k, Lc)) / (2.0 * Lc))
    Pq = np.array(cols).T
    eps = Lc / np.max(np.abs(qd))
    g = -(_constraints_2d(q + eps * qd, N, k, Lc) - 2.0 * _constraints_2d(q, N, k, Lc)
          + _constraints_2d(q - eps * qd, N, k, Lc)) / (eps * eps)
    nq, nc = q.size, Pq.shape[0]
    kkt = np.zeros((nq + nc, nq + nc))
    kkt[:nq, :nq] = np.diag(np.repeat(m, 2))
    kkt[:nq, nq:] = -Pq.T
    kkt[nq:, :nq] = Pq
    sol = np.linalg.solve(kkt, np.concatenate([Q.ravel(), g]))
    acc, lam = sol[:nq].reshape(M, 2), sol[nq:]
    if k == 0:
        acc[N] = 0.0
        lam = np.append(lam, 0.0)
    return acc, lam


def _lift(Y):
    return np.hstack([Y, np.zeros((Y.shape[0], 1))])


def _rel(a, b):
    return np.linalg.norm(a - b) / np.linalg.norm(b)


# -- 1. planar through the 3D path -------------------------------------------------------------

@pytest.mark.parametrize("N", [2, 3, 6, 11, 21])
@pytest.mark.parametrize("gravity", ["exact", "linear"])
def test_planar_state_through_3d_path_gives_todays_accelerations(N, gravity):
    rng = np.random.default_rng(31 * N + len(gravity))
    p = MAST.with_(n_particles=N, gravity=gravity)
    for trial in range(4):
        crawler = N > 2 and trial > 0
        Y, k = random_consistent_state(rng, N, p.string_length, k=[None, 1, N - 1, None][trial] if crawler else None,
                                       with_crawler=crawler)
        sys = build_system(p, with_crawler=crawler)
        M = N + 1
        a2, l2 = _accelerations_2d(Y[:M], Y[M:], k, sys)
        a3, l3 = dense.accelerations(_lift(Y[:M]), _lift(Y[M:]), k, sys)  # the full 3D solve
        ap, lp = dense.accelerations(Y[:M], Y[M:], k, sys)  # planar input: Z dropped
        assert a3.shape == (M, 3) and l3.shape == (N + 1,) and lp.shape == (N,)
        assert np.all(a3[:, 2] == 0.0)  # nothing pushes out of the plane
        assert abs(l3[-1]) <= 1e-13 * np.linalg.norm(l2)  # the out-of-plane crawler row is idle
        assert _rel(a3[:, :2], a2) < 1e-13
        assert _rel(l3[:N], l2) < 1e-13
        assert _rel(ap, a2) < 1e-13 and _rel(lp, l2) < 1e-13


def test_planar_elastic_and_driven_through_3d_path():
    rng = np.random.default_rng(5)
    N = 6
    pe = MAST.with_(n_particles=N, tether="elastic", axial_stiffness=2e4, damping_ratio=0.3)
    Y, k = random_consistent_state(rng, N, pe.string_length)
    Y[:N + 1] *= 1.0 + 1e-4  # stretch the strings about the origin so that they pull (crawler kept on its line)
    M = N + 1
    sys = build_system(pe)
    a2, T2 = dense.elastic_accelerations(Y[:M], Y[M:], k, sys, pe.EA, pe.zeta)
    a3, T3 = dense.elastic_accelerations(_lift(Y[:M]), _lift(Y[M:]), k, sys, pe.EA, pe.zeta)
    assert np.all(T2 > 0.0) and _rel(T3, T2) < 1e-13
    assert _rel(a3[:, :2], a2) < 1e-13 and np.all(a3[:, 2] == 0.0)
    for drive in ({"drive_speed": 0.4, "drive_ramp": 200.0},
                  {"drive_force": -0.01, "friction": 0.5, "friction_viscous": 0.01}):
        pd = MAST.with_(n_particles=N, **drive)
        Y, k = random_consistent_state(rng, N, pd.string_length, speed=0.3)
        sys = build_system(pd, S0=(k - 1) * pd.string_length + 3.0)
        a2, l2 = dense.driven_accelerations(Y[:M], Y[M:], k, sys, 57.0)
        a3, l3 = dense.driven_accelerations(_lift(Y[:M]), _lift(Y[M:]), k, sys, 57.0)
        assert l2.shape == (N + 2,) and l3.shape == (N + 3,)
        assert _rel(a3[:, :2], a2) < 1e-12 and np.all(a3[:, 2] == 0.0)
        assert _rel(np.delete(l3, N), l2) < 1e-12  # the 3D layout has the out-of-plane row at N


# -- 2. the 3D constraint rows ---------------------------------------------------------------

def random_3d_state(rng, N, Lc, k, spread=0.3, speed=0.05):
    """A 3D chain built from random string directions and rigid-rotation rates, crawler on string k.

    Analytic (no projection): each string d_j = Lc e_j, its rate w_j x d_j, the crawler at sigma
    on string k with speed sigma'; every constraint and velocity constraint holds exactly."""
    M = N + 1
    e = np.array([-1.0, 0.0, 0.0]) + rng.normal(0.0, spread, (N - 1, 3))
    e /= np.linalg.norm(e, axis=1)[:, None]
    d = Lc * e
    dd = np.cross(rng.normal(0.0, speed / Lc, (N - 1, 3)), d)
    Y = np.zeros((2 * M, 3))
    Y[0] = [rng.uniform(300, 700), rng.uniform(-50, 50), rng.uniform(-50, 50)]
    Y[M] = rng.normal(0.0, speed, 3)
    for j in range(1, N):
        Y[j] = Y[j - 1] + d[j - 1]
        Y[M + j] = Y[M + j - 1] + dd[j - 1]
    sig, sigdot = rng.uniform(0.0, Lc), rng.normal(0.0, speed)
    Y[N] = Y[k - 1] + sig * e[k - 1]
    Y[M + N] = Y[M + k - 1] + sigdot * e[k - 1] + (sig / Lc) * dd[k - 1]
    return Y


@pytest.mark.parametrize("gravity", ["exact", "linear"])
def test_3d_accelerations_keep_the_constraints_and_do_not_depend_on_the_crawler_axes(gravity):
    rng = np.random.default_rng(11)
    N = 7
    p = MAST.with_(n_particles=N, gravity=gravity)
    sys = build_system(p)
    M, Lc = N + 1, p.string_length
    for k in (1, 4, N - 1):
        Y = random_3d_state(rng, N, Lc, k)
        q, qd = Y[:M].ravel(), Y[M:].ravel()
        assert np.max(np.abs(dense.constraints(q, N, k, Lc))) < 1e-9 * Lc * Lc
        assert np.max(np.abs(dense.constraint_jacobian(q, N, k, Lc) @ qd)) < 1e-12 * Lc
        a, lam = dense.accelerations(Y[:M], Y[M:], k, sys)
        G = dense.constraint_jacobian(q, N, k, Lc)
        g = dense.gamma(q, qd, N, k, Lc)
        assert np.max(np.abs(G @ a.ravel() - g)) < 1e-12 * (Lc * np.abs(a).max() + np.abs(g).max())
        # any two directions spanning the plane normal to the string give the same motion
        ax = dense.crawler_axes(Y[k] - Y[k - 1])
        c, s = math.cos(0.7), math.sin(0.7)
        a_rot, _ = dense.accelerations(Y[:M], Y[M:], k, sys, axes=np.array([c * ax[0] + s * ax[1],
                                                                             -s * ax[0] + 2.0 * c * ax[1]]))
        assert _rel(a_rot, a) < 1e-11
        # turning a 3D state about X is no symmetry of the Hill frame, but of the force-free
        # chain it is: the constraint rows have no preferred direction
        free = sys._replace(n=0.0, gravity=1)  # linear field with n = 0: no force at all
        R = np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])
        a0, _ = dense.accelerations(Y[:M], Y[M:], k, free)
        a0r, _ = dense.accelerations(Y[:M] @ R.T, Y[M:] @ R.T, k, free)
        assert _rel(a0r, a0 @ R.T) < 1e-11


# -- 3. the rigid dumbbell against the pitch/roll equations ----------------------------------

DUMBBELL = MAST.with_(n_particles=2, line_density=0.0, gravity="linear")


def _dumbbell_run(pitch, roll, pitch_rate, roll_rate, t_end, t_eval=None):
    sys = build_system(DUMBBELL, with_crawler=False)
    Y0 = db.dumbbell_start(DUMBBELL.m_mother, DUMBBELL.m_sub, DUMBBELL.length, pitch, roll, pitch_rate, roll_rate)
    sol = solve_ivp(dense.dense_rhs(sys, 0), (0.0, t_end), Y0.ravel(), method="DOP853", rtol=1e-12,
                    atol=1e-13, t_eval=t_eval, dense_output=True)
    assert sol.status == 0
    return sol


@pytest.mark.parametrize("start", [(0.2, 0.3, 0.1, -0.05), (0.3, 0.1, 0.0, 0.0), (-0.1, 0.25, -0.2, 0.1)])
def test_dumbbell_pitch_and_roll_follow_the_angle_equations(start):
    n = DUMBBELL.mean_motion
    th0, ph0, thd0, phd0 = start[0], start[1], start[2] * n, start[3] * n
    t = np.linspace(0.0, 3.0 * ORBIT, 301)
    sol = _dumbbell_run(th0, ph0, thd0, phd0, t[-1], t)
    Y = sol.y.T.reshape(-1, 6, 3)
    pitch, roll = db.angles_from_positions(Y[:, 0], Y[:, 1])
    ang = db.integrate_angles(th0, ph0, thd0, phd0, n, t[-1], t_eval=t)
    err_pitch = np.max(np.abs(pitch - ang.pitch))
    err_roll = np.max(np.abs(roll - ang.roll))
    assert err_pitch < 1e-7 and err_roll < 1e-7
    # the tolerance resolves the coupling: the planar pitch law (roll ignored) misses by far more
    planar = solve_ivp(lambda _, y: [y[1], -1.5 * n * n * math.sin(2.0 * y[0])], (0.0, t[-1]), [th0, thd0],
                       method="DOP853", t_eval=t, rtol=1e-12, atol=1e-15)
    assert np.max(np.abs(pitch - planar.y[0])) > 1e3 * 1e-7
    # the angle equations keep their own Jacobi integral
    h = db.jacobi_angles(ang.pitch, ang.roll, ang.pitch_rate, ang.roll_rate, n)
    assert np.ptp(h) < 1e-10 * n * n


def _roll_frequency(roll0, orbits=2.0):
    """Angular frequency of the roll from its upward zero crossings on the dense output, rad/s."""
    t_end = orbits * ORBIT
    sol = _dumbbell_run(0.0, roll0, 0.0, 0.0, t_end)

    def roll(t):
        y = sol.sol(t).reshape(6, 3)
        return float(db.angles_from_positions(y[0], y[1])[1])

    tg = np.linspace(0.0, t_end, 401)
    r = np.array([roll(t) for t in tg])
    i = np.nonzero((r[:-1] < 0.0) & (r[1:] >= 0.0))[0]
    tz = np.array([brentq(roll, tg[j], tg[j + 1], xtol=1e-12, rtol=1e-15) for j in i])
    assert tz.size >= 3
    return 2.0 * math.pi / np.mean(np.diff(tz))


def test_small_roll_librates_at_exactly_2n():
    n = DUMBBELL.mean_motion
    tol = 1e-7
    w = _roll_frequency(1e-4)  # amplitude correction -roll0^2/4 = -2.5e-9
    assert abs(w / (2.0 * n) - 1.0) < tol
    # the measurement resolves what the tolerance claims: the finite-amplitude roll of 0.05 rad
    # (about -phi0^2/4 = -6e-4 slower) and the in-plane rate sqrt(3) n are both far outside it
    assert abs(_roll_frequency(0.05) / (2.0 * n) - 1.0) > 1e3 * tol
    assert abs(math.sqrt(3.0) / 2.0 - 1.0) > 1e5 * tol


# -- 4. 3D with the crawler: Jacobi integral and constraints ---------------------------------

def _chain_run(params, S0, k, pitch, roll, pitch_rate, roll_rate, t_end, components=3):
    sys = build_system(params)
    N, Lc = params.n_particles, params.string_length
    s = np.append(np.arange(N) * Lc, S0)
    m = 1.0 / sys.minv
    pos, vel = db.straight_start(s, m, pitch, roll, pitch_rate, roll_rate)
    Y0 = np.vstack([pos, vel])[:, :components]
    t = np.linspace(0.0, t_end, 41)
    sol = solve_ivp(dense.dense_rhs(sys, k), (0.0, t_end), Y0.ravel(), method="DOP853", rtol=1e-11,
                    atol=1e-10, t_eval=t)
    assert sol.status == 0
    return sys, m, sol.y.T.reshape(t.size, -1, components)


def _residual(Y, N, k, Lc):
    """Largest | |d_j| - Lc | and the crawler's distance from its string's line, m."""
    p = dense.as_3d(Y[:N + 1])
    ell = np.linalg.norm(p[1:N] - p[:N - 1], axis=1)
    d, w = p[k] - p[k - 1], p[N] - p[k - 1]
    off = np.linalg.norm(np.cross(d, w))
    return max(np.max(np.abs(ell - Lc)), off / np.linalg.norm(d))


@pytest.mark.parametrize("gravity", ["linear", "exact"])
def test_3d_crawler_run_keeps_jacobi_integral_and_constraints(gravity):
    p = MAST.with_(n_particles=6, gravity=gravity)
    N, Lc, k, S0 = 6, p.string_length, 4, 650.0  # the crawler on string 4 (600 ... 800 m)
    n = p.mean_motion
    sys, m, Y = _chain_run(p, S0, k, 0.1, 0.2, 0.3 * n, -0.2 * n, 800.0)
    M = N + 1
    CJ = np.array([dense.jacobi_integral(y[:M], y[M:], m, sys) for y in Y])
    scale = m.sum() * n * n * p.length ** 2
    assert np.max(np.abs(CJ - CJ[0])) < 1e-11 * scale
    assert max(_residual(y, N, k, Lc) for y in Y) < 1e-8
    sigma = np.array([np.dot(y[N] - y[k - 1], y[k] - y[k - 1]) / Lc for y in Y])
    assert np.all((sigma > 0.0) & (sigma < Lc)) and np.ptp(sigma) > 10.0  # it moved, on one string
    assert np.max(np.abs(Y[:, :M, 2])) > 50.0  # and the motion is out of the plane
    # the check sees a wrong out-of-plane field: without the potential's Z part C_J drifts
    flat = [dense.jacobi_integral(np.column_stack([y[:M, :2], np.zeros(M)]), y[M:], m, sys) for y in Y]
    assert np.ptp(flat) > 1e6 * 1e-11 * scale


def _rk4(f, y, dt, steps):
    """Classical RK4 with fixed steps: the same steps for a planar and a 3D state, so that the
    two runs differ by what the right-hand sides do, not by step-size control."""
    out = [y]
    for _ in range(steps):
        k1 = f(0.0, y)
        k2 = f(0.0, y + 0.5 * dt * k1)
        k3 = f(0.0, y + 0.5 * dt * k2)
        k4 = f(0.0, y + dt * k3)
        y = y + dt / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        out.append(y)
    return np.array(out)


def test_planar_start_stays_planar_and_follows_the_planar_run():
    p = MAST.with_(n_particles=6)
    N, k, S0 = 6, 4, 650.0
    M = N + 1
    n = p.mean_motion
    _, _, Y3 = _chain_run(p, S0, k, 0.15, 0.0, 0.2 * n, 0.0, 600.0, components=3)
    assert np.max(np.abs(Y3[:, :, 2])) == 0.0  # Z and its rate stay exactly zero under DOP853
    assert np.max(np.abs(Y3[:, N, :2] - Y3[0, N, :2])) > 1.0  # the crawler moved
    sys = build_system(p)
    s = np.append(np.arange(N) * p.string_length, S0)
    pos, vel = db.straight_start(s, 1.0 / sys.minv, 0.15, 0.0, 0.2 * n, 0.0)
    Y0 = np.vstack([pos, vel])
    f = dense.dense_rhs(sys, k)
    y3 = _rk4(f, Y0.ravel(), 10.0, 40).reshape(41, 2 * M, 3)
    y2 = _rk4(f, Y0[:, :2].ravel(), 10.0, 40).reshape(41, 2 * M, 2)
    assert np.all(y3[:, :, 2] == 0.0)
    assert np.max(np.abs(y3[:, :M, :2] - y2[:, :M])) < 1e-10  # m, over 400 s
    assert np.max(np.abs(y3[:, M:, :2] - y2[:, M:])) < 1e-12  # m/s


def test_straight_start_is_on_the_constraints_and_turns_rigidly():
    p = MAST.with_(n_particles=11)
    N, Lc, k = 11, p.string_length, 7
    sys = build_system(p)
    s = np.append(np.arange(N) * Lc, 637.0)
    pos, vel = db.straight_start(s, 1.0 / sys.minv, 0.2, -0.3, 1e-4, 2e-4)
    q, qd = pos.ravel(), vel.ravel()
    assert np.max(np.abs(dense.constraints(q, N, k, Lc))) < 1e-9
    assert np.max(np.abs(dense.constraint_jacobian(q, N, k, Lc) @ qd)) < 1e-12
    assert np.allclose(np.sum((1.0 / sys.minv)[:, None] * pos, axis=0), 0.0, atol=1e-10)
    th, ph = db.angles_from_positions(pos[0], pos[N - 1])
    assert abs(th - 0.2) < 1e-14 and abs(ph + 0.3) < 1e-14


# -- 5. the crawler's drive in 3D ------------------------------------------------------------

def test_speed_drive_holds_the_prescribed_arc_length_in_3d():
    from tetherlib.reference.dense import driven_accelerations, prescribed

    p = MAST.with_(n_particles=6, drive_speed=0.4, drive_ramp=100.0)
    N, Lc, k, S0 = 6, p.string_length, 4, 650.0
    M, n = N + 1, p.mean_motion
    sys = build_system(p, S0=S0)
    pos, vel = db.straight_start(np.append(np.arange(N) * Lc, S0), 1.0 / sys.minv, 0.1, 0.2, 0.3 * n, -0.2 * n)

    def f(t, y):
        Y = y.reshape(2 * M, 3)
        a, _ = driven_accelerations(Y[:M], Y[M:], k, sys, t)
        return np.concatenate([Y[M:].ravel(), a.ravel()])

    t = np.linspace(0.0, 200.0, 21)
    sol = solve_ivp(f, (0.0, t[-1]), np.vstack([pos, vel]).ravel(), method="DOP853", rtol=1e-12, atol=1e-11, t_eval=t)
    Y = sol.y.T.reshape(t.size, 2 * M, 3)
    s = np.array([(k - 1) * Lc + np.dot(y[N] - y[k - 1], y[k] - y[k - 1]) / np.linalg.norm(y[k] - y[k - 1]) for y in Y])
    s_p = np.array([prescribed(tt, sys.drive_par)[0] for tt in t])
    # without projection the drive row drifts with the integration error: 6e-9 m at rtol 1e-12
    assert np.max(np.abs(s - s_p)) < 1e-7 and s[-1] - s[0] > 50.0
    assert np.max(np.abs(Y[:, :M, 2])) > 50.0


def test_coulomb_friction_presses_with_the_whole_3d_normal_force():
    from tetherlib.core import drive as cdp

    p = MAST.with_(n_particles=6, drive_force=-0.01, friction=0.5, friction_viscous=0.01)
    N, Lc, k = 6, p.string_length, 4
    M = N + 1
    sys = build_system(p, S0=650.0)
    par, m = sys.drive_par, 1.0 / sys.minv
    rng = np.random.default_rng(3)
    for _ in range(3):
        Y = random_3d_state(rng, N, Lc, k, speed=0.3)
        a, lam = dense.driven_accelerations(Y[:M], Y[M:], k, sys, 10.0)
        assert np.all(np.abs(lam[N - 1:N + 1]) > 1e-7)  # both crawler rows carry load
        d = Y[k] - Y[k - 1]
        e = d / np.linalg.norm(d)
        # the crawler's constraint force from Newton's law, independent of the multipliers' layout
        normal = m[N] * a[N] - dense.applied_forces(Y[:M], Y[M:], m, sys)[N] - (lam[-2] + lam[-1]) * e
        assert abs(np.dot(normal, e)) < 1e-12 * np.linalg.norm(normal)
        u = np.dot(Y[N] - Y[k - 1], d) / np.dot(d, d)
        sdot = np.dot(Y[M + N] - (1 - u) * Y[M + k - 1] - u * Y[M + k], e)
        coulomb = lam[-1] + par[cdp.PAR_VISCOUS] * sdot
        expect = -par[cdp.PAR_MU] * np.linalg.norm(normal) * np.tanh(sdot / par[cdp.PAR_CREEP])
        assert coulomb == pytest.approx(expect, rel=1e-10)
