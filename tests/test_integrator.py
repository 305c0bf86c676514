"""The compiled DOP853 (tetherlib.core.integrator) against scipy's solve_ivp DOP853 on the same problem."""
import numpy as np
import pytest
from scipy.integrate import DOP853, solve_ivp

import tetherlib as tl
from tetherlib import build_system
from tetherlib.core import integrator as ig
from tetherlib.core.monitor import mode_columns, new_monitor
from tetherlib.model.initial import starting_string, straight_state
from tetherlib.reference.scipy_driver import atol_vector, joint_events, scipy_rhs

RTOL, ATOL = 1e-11, 1e-9
NO_PROJECTION = 1e300  # scipy does not project; neither must the compiled run being compared


def _setup(params, S0):
    Y = straight_state(params, S0)
    k, _ = starting_string(params, S0, Y)
    return Y, k


def _compiled(params, Y, k, t_stop, t_out=(), *, t0=0.0, h0=1.0, proj_tol=NO_PROJECTION,
              max_steps=1_000_000, rtol=RTOL):
    sys = build_system(params)
    t_out = np.asarray(t_out, dtype=float)
    out_Y = np.zeros((t_out.size,) + Y.shape)
    ctl = ig.Control(rtol, ATOL, ATOL * sys.n, ATOL, t_stop - t0, proj_tol)
    ret = ig.integrate_segment(t0, Y.copy(), t_stop, h0, k, sys, ctl, max_steps, t_out, out_Y, 0, new_monitor(()),
                               np.zeros((t_out.size, mode_columns(sys))))
    return ret, out_Y


def _scipy(params, Y, k, t_stop, t_eval=None, events=None):
    return solve_ivp(scipy_rhs(params, k), (0.0, t_stop), Y.ravel(), method="DOP853", rtol=RTOL,
                     atol=atol_vector(params, ATOL), first_step=1.0, t_eval=t_eval, events=events)


def _scale(Y):
    return ATOL + RTOL * np.abs(Y)


@pytest.mark.parametrize("N,S0", [(6, 650.0), (11, 300.0), (21, 650.0)])
def test_same_states_at_common_times(N, S0):
    p = tl.MAST.with_(n_particles=N)
    Y, k = _setup(p, S0)
    t_stop = 400.0
    grid = np.arange(25.0, t_stop + 1.0, 25.0)
    (status, t, Yend, _, i_out, n_steps, n_rhs, _, _), out_Y = _compiled(p, Y, k, t_stop, grid)
    assert status == ig.REACHED_T_STOP and t == t_stop and i_out == grid.size
    sol = _scipy(p, Y, k, t_stop, t_eval=grid)
    assert sol.status == 0
    ys = sol.y.T.reshape(out_Y.shape)
    # The same method with the same step control differs from scipy by round-off only: far
    # less than either differs from the exact solution (a run 100x tighter stands in for it).
    # (A compiled run at 3x the tolerance fails this.)
    ref = solve_ivp(scipy_rhs(p, k), (0.0, t_stop), Y.ravel(), method="DOP853", rtol=RTOL / 100,
                    atol=atol_vector(p, ATOL / 1000), t_eval=grid).y.T.reshape(out_Y.shape)
    assert np.linalg.norm(out_Y - ys) <= 0.1 * np.linalg.norm(ys - ref)
    assert np.all(np.abs(out_Y - ys) <= _scale(ys))
    # and the very same number of accepted steps (same initial step, control and error norm)
    solver = DOP853(scipy_rhs(p, k), 0.0, Y.ravel(), t_stop, rtol=RTOL,
                    atol=atol_vector(p, ATOL), first_step=1.0)
    n_scipy = 0
    while solver.status == "running":
        solver.step()
        n_scipy += 1
    assert solver.status == "finished" and n_steps == n_scipy


@pytest.mark.parametrize("S0,forward", [(650.0, True), (550.0, False)])
def test_same_event_time(S0, forward):
    p = tl.MAST_6
    Y, k = _setup(p, S0)
    (status, t_ev, Y_ev, *_), _ = _compiled(p, Y, k, 3000.0)
    assert status == (ig.EVENT_FORWARD if forward else ig.EVENT_BACKWARD)
    sol = _scipy(p, Y, k, 3000.0, events=joint_events(p, k))
    which = 0 if forward else 1
    assert sol.t_events[which].size == 1
    assert t_ev == pytest.approx(sol.t_events[which][0], abs=1e-9)
    ys = sol.y_events[which][0].reshape(Y.shape)
    assert np.all(np.abs(Y_ev - ys) <= 10.0 * _scale(ys))


def test_stops_exactly_at_t_stop():
    p = tl.MAST_6
    Y, k = _setup(p, 650.0)
    (status, t, Yend, _, i_out, n_steps, *_), out_Y = _compiled(p, Y, k, 123.456, [100.0, 123.456])
    assert status == ig.REACHED_T_STOP and t == 123.456 and i_out == 2
    # the dense output at the end of the last step is that step's end state
    assert np.allclose(out_Y[1], Yend, rtol=1e-13, atol=1e-13)
    # a zero-length request does nothing
    (status, t, Y2, _, i_out, n_steps, *_), _ = _compiled(p, Yend, k, 123.456, t0=123.456)
    assert status == ig.REACHED_T_STOP and t == 123.456 and n_steps == 0
    assert np.array_equal(Y2, Yend)


def test_step_budget():
    p = tl.MAST_6
    Y, k = _setup(p, 650.0)
    (status, t, Yend, _, _, n_steps, *_), _ = _compiled(p, Y, k, 1000.0, max_steps=3)
    assert status == ig.FAIL_MAX_STEPS and n_steps == 3 and 0.0 < t < 1000.0
    assert np.all(np.isfinite(Yend))


def test_non_finite_state():
    p = tl.MAST_6
    Y, k = _setup(p, 650.0)
    Y[-1, 0] = np.nan
    (status, t, *_), _ = _compiled(p, Y, k, 100.0)
    assert status == ig.FAIL_NOT_FINITE and t == 0.0


def test_step_below_round_off():
    # at t ~ 1e20 s the spacing of doubles (16384 s) exceeds any step the problem allows
    p = tl.MAST_6
    Y, k = _setup(p, 650.0)
    (status, t, *_), _ = _compiled(p, Y, k, 1e20 + 1e6, t0=1e20, h0=1.0)
    assert status == ig.FAIL_STEP_TOO_SMALL and t == 1e20


def test_projection_failure():
    # a tolerance no double-precision state can meet: the projection must report failure
    p = tl.MAST_6
    Y, k = _setup(p, 650.0)
    (status, *_), _ = _compiled(p, Y, k, 100.0, proj_tol=1e-30)
    assert status == ig.FAIL_PROJECTION
    assert all(code in ig.STATUS_TEXT for code in (ig.FAIL_STEP_TOO_SMALL, ig.FAIL_NOT_FINITE,
                                                   ig.FAIL_MAX_STEPS, ig.FAIL_PROJECTION,
                                                   ig.FAIL_ZENO))


def test_crawler_on_the_far_end_of_its_string():
    # On string 3 with sigma = Lc exactly (straight tether: exact floats) and sliding on past
    # the joint: the crawler has already left the string. scipy reports the event at t = 0
    # (tests/test_events.py); the compiled integrator must not integrate on, and says so.
    p = tl.MAST_6
    N, M = p.n_particles, p.n_particles + 1
    Y = straight_state(p, 600.0)
    Y[N] = Y[3]
    Y[M + N] = Y[M + 3] + 0.01 * (Y[4] - Y[3]) / p.string_length
    (status, t, *_), _ = _compiled(p, Y, 3, 50.0)
    assert status == ig.FAIL_ZENO and t == 0.0


def test_leaving_a_joint_is_not_an_event():
    # just after a crossing: sigma = 0 on string 4, sliding toward the subsatellite
    p = tl.MAST_6
    N, M = p.n_particles, p.n_particles + 1
    Y = straight_state(p, 600.0)
    Y[N] = Y[3]
    Y[M + N] = Y[M + 3] + 0.01 * (Y[4] - Y[3]) / p.string_length
    (status, t, Yend, *_), _ = _compiled(p, Y, 4, 50.0)
    assert status == ig.REACHED_T_STOP and t == 50.0
    sigma = np.dot(Yend[N] - Yend[3], Yend[4] - Yend[3]) / p.string_length
    assert 0.0 < sigma < p.string_length


def test_vendored_coefficients_are_scipys():
    # the DOP853 table is vendored from the published method; scipy ships the same numbers
    from scipy.integrate._ivp import dop853_coefficients as sc

    from tetherlib.core import dop853

    for name in ("C", "A", "B", "E3", "E5", "D"):
        ours, theirs = getattr(dop853, name), getattr(sc, name)
        assert ours.shape == theirs.shape and np.array_equal(ours, theirs), name
    assert (dop853.N_STAGES, dop853.N_STAGES_EXTENDED, dop853.INTERPOLATOR_POWER) == (
        sc.N_STAGES, sc.N_STAGES_EXTENDED, sc.INTERPOLATOR_POWER)
