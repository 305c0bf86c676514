"""The scan of one DOP853 step's dense output for the crawler reaching an end of its string
(``tetherlib.core.integrator._find_event``): on synthetic dense outputs whose crawler motion is a
chosen polynomial, so that the true crossing time is known in closed form.

A step can be seconds long while the tether is slack; the crawler's dip past a joint and back
between two of the scan's 16 points was missed, and the crossing found later, with the crawler
6e-5 m beyond the joint (a force-driven crawler in a fold, N = 21 on the slack tether: an energy
balance of 3e-3 instead of 3e-6). These tests fail on that scan."""
import math

import numpy as np
import pytest

import tetherlib as tl
from tetherlib.core import integrator as ci
from tetherlib.model.system import build_system

SYS = build_system(tl.MAST.with_(n_particles=3))
LC = float(SYS.Lc)
N = 3  # particles 0, 1, 2 and the crawler (row 3); string 1 from particle 0 to particle 1
M = N + 1


def dense(s0: float, lin: float, quad: float):
    """A state and dense-output coefficients with particles 0 and 1 at rest, string 1 along X,
    and the crawler at sigma(x) = s0 + lin x + quad x^2 (m; x the fraction of the step), its
    velocity rows carrying d sigma / dx (the rate's sign is what the scan reads)."""
    Y = np.zeros((2 * M, 2))
    Y[1, 0] = LC
    Y[2, 0] = 2.0 * LC
    Y[N, 0] = s0
    Y[M + N, 0] = lin  # d sigma/dx at x = 0
    Fd = np.zeros((7, 2 * M, 2))
    # the basis of _dense_at: F0 x + F1 x (1 - x) + ...; x^2 = x - x (1 - x)
    Fd[0, N, 0] = lin + quad
    Fd[1, N, 0] = -quad
    Fd[0, M + N, 0] = 2.0 * quad
    return Fd, Y


def first_root(s0, lin, quad, target):
    """Smallest x in (0, 1] where s0 + lin x + quad x^2 = target."""
    c = s0 - target
    disc = lin * lin - 4.0 * quad * c
    roots = sorted(r for r in ((-lin - math.sqrt(disc)) / (2 * quad), (-lin + math.sqrt(disc)) / (2 * quad))
                   if 0.0 < r <= 1.0)
    return roots[0]


def scan(Fd, Y, s0):
    return ci._find_event(Fd, Y, 1, N, LC, s0, np.zeros((3, 2)), SYS)


def test_the_synthetic_output_is_what_it_says():
    Fd, Y = dense(0.0005, -0.06, 1.0)
    out = np.zeros_like(Y)
    for x in (0.0, 0.03, 0.0625, 0.7, 1.0):
        ci._dense_eval(Fd, Y, x, out)
        assert out[N, 0] == pytest.approx(0.0005 - 0.06 * x + x * x, abs=1e-15)
        assert out[M + N, 0] == pytest.approx(-0.06 + 2.0 * x, abs=1e-15)


def test_a_dip_past_the_joint_between_two_scan_points_fires():
    # minimum at x = 0.03, -0.4 mm past the joint; inside again (0.65 mm) at the first scan point
    s0, lin, quad = 0.0005, -0.06, 1.0
    Fd, Y = dense(s0, lin, quad)
    status, x = scan(Fd, Y, s0)
    assert status == ci.EVENT_BACKWARD
    assert x == pytest.approx(first_root(s0, lin, quad, 0.0), abs=1e-12)


def test_an_excursion_past_the_far_end_fires_forward():
    s0, lin, quad = LC - 0.0005, 0.06, -1.0
    Fd, Y = dense(s0, lin, quad)
    status, x = scan(Fd, Y, s0)
    assert status == ci.EVENT_FORWARD
    assert x == pytest.approx(first_root(s0, lin, quad, LC), abs=1e-12)


def test_a_dip_that_stays_on_the_string_never_fires():
    s0, lin, quad = 0.0015, -0.06, 1.0  # minimum 0.6 mm short of the joint
    Fd, Y = dense(s0, lin, quad)
    assert scan(Fd, Y, s0)[0] == ci.REACHED_T_STOP


def test_a_step_that_begins_on_the_joint_and_leaves_it_never_fires():
    # degenerate: on the end at x = 0 (just crossed), its rate turning from toward it to away
    Fd, Y = dense(0.0, -1e-12, 1.0)
    assert scan(Fd, Y, 0.0)[0] == ci.REACHED_T_STOP


def test_a_crossing_before_a_mode_switch_comes_first():
    # sigma falls through 0 at x = 0.3; a snap located at x = 0.5 would leave the crawler past
    # the joint: the crossing at 0.3 is the event
    s0, lin = 0.003, -0.01
    Fd, Y = dense(s0, lin, 0.0)
    status, x = ci._past_end_before(Fd, Y, 1, N, LC, s0, 0.5, np.zeros((3, 2)), SYS)
    assert status == ci.EVENT_BACKWARD and x == pytest.approx(0.3, abs=1e-12)
    assert ci._past_end_before(Fd, Y, 1, N, LC, s0, 0.2, np.zeros((3, 2)), SYS)[0] == ci.REACHED_T_STOP
