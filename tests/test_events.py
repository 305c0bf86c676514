"""Joint events and the scipy form of the problem (tetherlib.reference.scipy_driver)."""
import numpy as np
import pytest
from scipy.integrate import solve_ivp

import tetherlib as tl
from tetherlib.model.initial import starting_string, straight_state
from tetherlib.reference.scipy_driver import (JointEvent, atol_vector, dense_rhs_factory, joint_events,
                                              scipy_rhs, scipy_simulate)
from helpers import random_consistent_state

P6 = tl.MAST_6


def _on_string(Y, N, k, sigma, sigdot=0.0):
    """Put the crawler at arc length sigma on string k (exactly on the line), sliding at sigdot."""
    M = N + 1
    d = Y[k] - Y[k - 1]
    e = d / np.linalg.norm(d)
    Y[N] = Y[k - 1] + sigma * e
    Y[M + N] = Y[M + k - 1] + sigdot * e + (sigma / np.linalg.norm(d)) * (Y[M + k] - Y[M + k - 1])
    return Y


def _solve(params, Y, k, t_end, events, **kw):
    return solve_ivp(scipy_rhs(params, k), (0.0, t_end), Y.ravel(), method="DOP853", events=events,
                     rtol=1e-11, atol=atol_vector(params, 1e-9), **kw)


def test_event_values_and_attributes():
    rng = np.random.default_rng(5)
    N, Lc = 6, P6.string_length
    Y, k = random_consistent_state(rng, N, Lc, k=2)
    Y = _on_string(Y, N, 2, 0.3 * Lc)
    fwd, bwd = joint_events(P6, 2)
    assert fwd(0.0, Y.ravel()) == pytest.approx(-0.7 * Lc, rel=1e-12)
    assert bwd(0.0, Y.ravel()) == pytest.approx(0.3 * Lc, rel=1e-12)
    assert (fwd.direction, bwd.direction) == (1.0, -1.0)
    assert fwd.terminal and bwd.terminal
    assert not JointEvent(P6, 2, forward=False, terminal=False).terminal


def test_forward_event_fires_with_the_crawler_at_the_joint():
    Y = straight_state(P6, 650.0)
    k, _ = starting_string(P6, 650.0, Y)
    sol = _solve(P6, Y, k, 2000.0, joint_events(P6, k))
    assert sol.status == 1 and sol.t_events[0].size == 1 and sol.t_events[1].size == 0
    y = sol.y_events[0][0].reshape(-1, 2)
    # at the event the crawler sits on particle k (sigma = Lc and on the line)
    assert np.linalg.norm(y[P6.n_particles] - y[k]) < 1e-6
    assert sol.t[-1] == sol.t_events[0][0]


def test_backward_event_fires_below_the_neutral_point():
    Y = straight_state(P6, 550.0)  # below the neutral point (604 m): drifts toward the mother
    k, _ = starting_string(P6, 550.0, Y)
    sol = _solve(P6, Y, k, 3000.0, joint_events(P6, k))
    assert sol.t_events[0].size == 0 and sol.t_events[1].size == 1
    y = sol.y_events[1][0].reshape(-1, 2)
    assert np.linalg.norm(y[P6.n_particles] - y[k - 1]) < 1e-6


def test_event_never_fires_at_the_neutral_point():
    # linear gravity: a straight tether at rest with the crawler at the tether's centre of
    # mass is an exact equilibrium, so neither end of the string is ever reached
    p = P6.with_(gravity="linear")
    S0 = p.neutral_point
    Y = straight_state(p, S0)
    k, _ = starting_string(p, S0, Y)
    sol = _solve(p, Y, k, 5000.0, joint_events(p, k, terminal=False))
    assert sol.status == 0 and sol.t[-1] == 5000.0
    assert sol.t_events[0].size == 0 and sol.t_events[1].size == 0


def test_non_terminal_event_is_recorded_and_the_run_goes_on():
    Y = straight_state(P6, 650.0)
    k, _ = starting_string(P6, 650.0, Y)
    term = _solve(P6, Y, k, 1500.0, [JointEvent(P6, k, True, terminal=True)])
    cont = _solve(P6, Y, k, 1500.0, [JointEvent(P6, k, True, terminal=False)])
    assert term.status == 1 and cont.status == 0 and cont.t[-1] == 1500.0
    assert cont.t_events[0][0] == pytest.approx(term.t_events[0][0], abs=1e-9)


def test_crawler_exactly_on_a_joint():
    # straight vertical tether: string vectors are exact floats, so sigma = Lc exactly
    N, Lc, M = 6, P6.string_length, 7
    Y = straight_state(P6, 600.0)
    Y[N] = Y[3]
    fwd, bwd = joint_events(P6, 3)
    assert fwd(0.0, Y.ravel()) == 0.0
    # just after a forward crossing: sigma = 0 on string 4, sliding on toward the subsatellite
    Y[M + N] = Y[M + 3] + 0.01 * (Y[4] - Y[3]) / Lc
    fwd4, bwd4 = joint_events(P6, 4)
    assert bwd4(0.0, Y.ravel()) == 0.0
    sol = _solve(P6, Y, 4, 50.0, [fwd4, bwd4])
    assert sol.t_events[1].size == 0  # leaving the joint is not arriving at it
    assert sol.status == 0
    # still on string 3 but moving forward: it has already arrived, reported at the start time
    sol = _solve(P6, Y, 3, 50.0, [fwd, bwd])
    assert sol.status == 1 and sol.t_events[0].size == 1 and sol.t_events[0][0] == 0.0


def test_zero_length_string_is_refused():
    Y = straight_state(P6, 650.0)
    Y[4] = Y[3]
    with pytest.raises(ValueError, match="string k=4"):
        JointEvent(P6, 4)(0.0, Y.ravel())


@pytest.mark.parametrize("k", [0, 6, 2.5])
def test_bad_string_index(k):
    with pytest.raises(ValueError, match="k="):
        JointEvent(P6, k)


def test_scipy_rhs_matches_the_dense_reference():
    rng = np.random.default_rng(11)
    for N in (4, 9):
        p = tl.MAST.with_(n_particles=N)
        Y, k = random_consistent_state(rng, N, p.string_length)
        a = scipy_rhs(p, k)(0.0, Y.ravel())
        b = dense_rhs_factory(p, k)(0.0, Y.ravel())
        assert np.linalg.norm(a - b) <= 1e-9 * np.linalg.norm(b)
    with pytest.raises(ValueError, match="k="):
        scipy_rhs(p, N)


@pytest.mark.parametrize("dt_out", [10.0, 1000.0])
def test_scipy_driver_reproduces_simulate(dt_out):
    # dt_out = 1000 s leaves the segment after the crossing (1193 s to 1623 s) with no output
    r = tl.simulate(P6, 650.0, t_end=3000.0)
    s = scipy_simulate(P6, 650.0, 3000.0, dt_out=dt_out)
    assert s.end == r.end == "subsatellite"
    assert list(s.crossings["joint"]) == list(r.crossings["joint"])
    assert np.allclose(s.crossings["t"], r.crossings["t"], rtol=0, atol=1e-6)
    assert s.t_final == pytest.approx(r.t_final, abs=1e-6)
    assert s.energy_drift < 1e-8 and s.max_residual < 1e-8
    # one driver, one result type: the samples are on the same grid, in time order
    assert np.all(np.diff(s.t) >= 0) and s.t[0] == 0.0 and s.t[-1] == s.t_final


def test_scipy_driver_bad_input():
    with pytest.raises(ValueError, match="t_end"):
        scipy_simulate(P6, 650.0, -1.0)
    with pytest.raises(ValueError, match="S0"):
        scipy_simulate(P6, 5000.0, 10.0)
