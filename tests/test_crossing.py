"""Crossing maps: the elastic map conserves energy and momenta, plastic equals projection, paper map."""
import numpy as np
import pytest

from tetherlib import MAST, build_system
from tetherlib.core.crossing import CROSSED, cross_joint
from tetherlib.core.rigid import jacobian_times, project_velocities
from tetherlib.model import invariants as inv
from helpers import random_consistent_state


def _at_joint(rng, N, J, forward, p):
    """A consistent state with the crawler arriving at joint J (end of its string), moving on."""
    k = J if forward else J + 1
    Y, k = random_consistent_state(rng, N, p.string_length, k=k, spread=0.2)
    M = N + 1
    e = (Y[k] - Y[k - 1]) / p.string_length
    end = 1.0 if forward else 0.0
    Y[N] = Y[k - 1] + end * p.string_length * e
    sdot = (0.3 if forward else -0.3)
    Y[M + N] = Y[M + k - 1] + sdot * e + end * (Y[M + k] - Y[M + k - 1])
    return Y, k


def _invariants(Y, m, p):
    n, R0 = p.mean_motion, p.orbit_radius
    return (inv.kinetic_energy(Y, m, n, R0), inv.linear_momentum(Y, m, n), inv.angular_momentum(Y, m, n, R0))


def _constraints_ok(Y, k, M, tol):
    J = np.zeros(M - 2)
    jc = jacobian_times(Y[:M], k, Y[M:], J)
    return np.max(np.abs(J)) < tol and abs(jc) < tol


@pytest.mark.parametrize("N,J,forward", [(6, 2, True), (6, 3, False), (21, 10, True), (21, 1, False),
                                         (21, 19, True), (101, 50, False)])
def test_elastic_conserves_energy_and_momenta(N, J, forward):
    rng = np.random.default_rng(N * 100 + J)
    p = MAST.with_(n_particles=N)
    sys = build_system(p)
    m = sys.m
    Y, k = _at_joint(rng, N, J, forward, p)
    M = N + 1
    before = _invariants(Y, m, p)
    new, sdot, status = cross_joint(0.0, Y, J, forward, sys)
    after = _invariants(Y, m, p)
    assert status == CROSSED and new == (J + 1 if forward else J)
    scale_e = m.sum() * 0.3**2
    assert abs(after[0] - before[0]) < 1e-12 * scale_e + 1e-9  # J, the KE offset is ~1e4 J
    assert np.max(np.abs(after[1] - before[1])) < 1e-11
    assert abs(after[2] - before[2]) < 1e-6  # kg m^2/s, round-off of R0 * momentum (R0 ~ 7e6 m)
    assert _constraints_ok(Y, new, M, 1e-12)
    # the crawler now moves along the new string, in the same sense
    e = (Y[new] - Y[new - 1]) / p.string_length
    u = Y[M + N] - Y[M + J]
    assert np.linalg.norm(u - np.dot(u, e) * e) < 1e-12
    assert np.sign(np.dot(u, e)) == (1 if forward else -1)
    assert np.allclose(Y[N], Y[J])


@pytest.mark.parametrize("N,J,forward", [(6, 2, True), (21, 7, False), (51, 30, True)])
def test_plastic_never_gains_energy_and_equals_projection(N, J, forward):
    rng = np.random.default_rng(J)
    p = MAST.with_(n_particles=N, crossing="plastic")
    sys = build_system(p)
    m = sys.m
    Y, k = _at_joint(rng, N, J, forward, p)
    M = N + 1
    new = J + 1 if forward else J
    Yp = Y.copy()
    cross_joint(0.0, Yp, J, forward, sys)
    # the mass-weighted projection onto the new constraints is the perfectly plastic impulse
    Yq = Y.copy()
    Yq[N] = Yq[J]
    project_velocities(Yq[:M], Yq[M:], new, sys)
    assert np.max(np.abs(Yp[M:] - Yq[M:])) < 1e-12
    ke0 = inv.kinetic_energy(Y, m, p.mean_motion, p.orbit_radius)
    ke1 = inv.kinetic_energy(Yp, m, p.mean_motion, p.orbit_radius)
    assert ke1 <= ke0 + 1e-9
    assert _constraints_ok(Yp, new, M, 1e-12)


def test_elastic_on_straight_tether_keeps_speed():
    # no bend: the elastic and plastic maps leave the motion unchanged
    p = MAST.with_(n_particles=6)
    N, M = 6, 7
    Y = np.zeros((2 * M, 2))
    Y[:N, 0] = -200.0 * np.arange(N)
    Y[N, 0] = -400.0
    Y[M + N, 0] = -0.2
    for mode in ("elastic", "plastic"):
        Z = Y.copy()
        cross_joint(0.0, Z, 2, True, build_system(p.with_(crossing=mode)))
        assert np.max(np.abs(Z[M:] - Y[M:])) < 1e-15


def test_paper_map_keeps_constraints_and_reports_changes():
    rng = np.random.default_rng(5)
    N = 6
    p = MAST.with_(n_particles=N, crossing="paper")
    sys = build_system(p)
    m = sys.m
    Y, k = _at_joint(rng, N, 2, True, p)
    M = N + 1
    before = _invariants(Y, m, p)
    new, sdot, status = cross_joint(0.0, Y, 2, True, sys)
    after = _invariants(Y, m, p)
    assert new == 3 and status == CROSSED
    assert _constraints_ok(Y, new, M, 1e-12)
    assert np.max(np.abs(after[1] - before[1])) < 1e-11  # momentum is held by construction
    assert after[0] != before[0]  # energy is not conserved by Eqs. 14-15 + projection
