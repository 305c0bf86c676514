"""The Verlet step at the kink of the tension-only law: steps cut at every slack/taut switch,
the smaller step once a string is slack, the damping's work booked kick by kick.

Oracles: the root of the step's own (quadratic) drift path, found in closed form; the energy
balance of whole runs (|E + dissipated - E0| / (M n^2 L^2) < 1e-6, the issue's bound), with and
without damping, on the default integrator."""
import math

import numpy as np
import pytest

import tetherlib as tl
from tetherlib.core import verlet

P2 = tl.MAST.with_(n_particles=2, tether="elastic")  # two end bodies and one string: no joint


def _two_bodies(l0, v_rel, a_rel):
    """States (M = 3 rows: mother, subsatellite, crawler) of a string along x of length l0 (m)
    stretching at v_rel (m/s) with relative acceleration a_rel (m/s^2)."""
    Q = np.zeros((3, 2))
    V = np.zeros((3, 2))
    A = np.zeros((3, 2))
    Q[1, 0], V[1, 0], A[1, 0] = l0, v_rel, a_rel
    return Q, V, A


def test_switch_located_at_the_root_of_the_steps_path():
    sys = tl.build_system(P2)
    Lc = P2.string_length
    h = 1e-3
    for l0, v, a in [(Lc - 1e-4, 0.3, 0.0), (Lc + 2e-4, -0.4, 5.0), (Lc - 3e-4, 0.2, 400.0)]:
        Q, V, A = _two_bodies(l0, v, a)
        x = verlet._switch_fraction(h, Q, V, A, sys)
        # l(tau) = l0 + v tau + a tau^2 / 2 = Lc: the root in (0, h)
        if a == 0.0:
            tau = (Lc - l0) / v
        else:
            tau = (-v + math.copysign(1.0, v) * math.sqrt(v * v + 2 * a * (Lc - l0))) / a
        assert 0.0 < tau < h
        # to the round-off of l^2 at l = 1 km (1e-16 Lc / (|v| h) ~ 3e-10 of the step)
        assert x == pytest.approx(tau / h, abs=2e-9)
        l_cut = l0 + v * x * h + 0.5 * a * (x * h) ** 2
        assert abs(l_cut - Lc) < 1e-12 * Lc


def test_switch_never_fires_without_a_crossing_of_Lc():
    sys = tl.build_system(P2)
    Lc = P2.string_length
    for l0, v in [(Lc - 1e-2, 0.3), (Lc + 1e-2, -0.3), (Lc + 1e-2, 0.3), (Lc - 1e-2, -0.3)]:
        Q, V, A = _two_bodies(l0, v, 0.0)
        assert verlet._switch_fraction(1e-3, Q, V, A, sys) == 1.0


def test_switch_at_the_steps_start_is_not_a_new_one():
    # degenerate: the string is on its switch (a cut ended there); it leaves it in this step,
    # which must not be cut to zero length (that would never advance)
    sys = tl.build_system(P2)
    Lc = P2.string_length
    for v in (0.3, -0.3):
        Q, V, A = _two_bodies(Lc, v, 0.0)
        assert verlet._switch_fraction(1e-3, Q, V, A, sys) == 1.0


def test_earliest_of_several_switches():
    sys = tl.build_system(tl.MAST.with_(n_particles=3, tether="elastic"))
    Lc = 500.0
    Q = np.zeros((4, 2))
    V = np.zeros((4, 2))
    A = np.zeros((4, 2))
    Q[1, 0], Q[2, 0] = Lc + 1e-4, 2 * Lc + 1e-4 - 3e-4  # string 1 taut, string 2 slack
    V[1, 0] = -0.2  # string 1 slackens at 5e-4 s; string 2 tightens at 3e-4 / 0.2 = 1.5e-3 s
    V[2, 0] = 0.0
    assert verlet._switch_fraction(1e-3, Q, V, A, sys) == pytest.approx(0.5, abs=1e-9)


@pytest.mark.parametrize("zeta", [0.0, 0.02])
def test_default_verlet_closes_the_energy_balance_over_whole_runs(zeta):
    # through the slack phases and the snap loads near the end body (this failed, 3e-7 to 2e-5,
    # before the switches were cut and the damping booked kick by kick)
    r = tl.simulate(tl.MAST_6.with_(tether="elastic", damping_ratio=zeta), 650.0)
    assert r.end == "subsatellite" and r.slack_flags.any() and r.n_crossings > 0
    assert r.energy_drift < 1e-6
    if zeta == 0.0:
        assert np.max(np.abs(r.energy - r.energy[0])) < 1e-6 * r.energy_scale
    else:
        assert r.dissipated[-1] > 1e-6 * r.energy_scale


@pytest.mark.parametrize("zeta, hold", [(0.02, None), (0.0, 20.0), (0.02, 20.0)])
def test_small_step_while_slack_and_for_the_hold_after(zeta, hold, monkeypatch):
    # the step policy's own accounting: each step is h or h_slack long unless a switch or a joint
    # cut it shorter, so the nominal lengths add up to at least the run. By default, and for an
    # undamped tether whatever the hold (nothing takes the snaps' ringing out), the small step
    # from the first slack string on; with a finite hold a damped tether returns to h once every
    # string has been taut for the hold
    if hold is not None:
        monkeypatch.setattr(verlet, "SLACK_HOLD_DAMPING_TIMES", hold)
    p = tl.MAST_6.with_(tether="elastic", damping_ratio=zeta)
    r = tl.simulate(p, 650.0)
    sys = tl.build_system(p)
    w = verlet.omega_max(sys)
    h, h_slack = verlet.STEP_FRACTION / w, verlet.SLACK_STEP_FRACTION / w
    st = r.stats
    t_slack, t_end = r.slack()["first_time"], r.t_final
    assert t_slack is not None and 0.0 < t_slack < t_end
    assert st["releases"] > 0 and st["snaps"] > 0
    big, small = st["steps"] - st["small_steps"], st["small_steps"]
    assert t_end <= big * h + small * h_slack < 1.2 * t_end
    t_hold = verlet.new_clock(zeta, w)[verlet.CLOCK_HOLD]
    if zeta == 0.0 or hold is None:
        assert t_hold == np.inf
        assert big * h == pytest.approx(t_slack, rel=1e-3)  # every step after the first slack is small
    else:
        assert t_hold == pytest.approx(hold / (zeta * w))
        assert big * h > t_slack + t_hold  # back to h after the first slack
        # the small steps cover the output samples that have a slack string
        assert small * h_slack >= 0.9 * np.mean(r.slack_flags.any(axis=1)) * t_end
        assert r.energy_drift < 1e-6


def test_damping_work_booked_to_second_order():
    # a taut, strongly damped string vibration (N = 3, soft EA so that the vibration's energy
    # stands far above the round-off of the orbital energy): the booked dissipation closes the
    # balance to second order in h (a quadrature of the half-step power was first order)
    p = tl.MAST.with_(n_particles=3, tether="elastic", damping_ratio=0.3, axial_stiffness=100.0)
    Y = tl.simulate(p, None, t_end=1.0, dt_out=1.0).Y[0].copy()
    Y[1, 0] += 3e-3  # the middle particle along the tether (x here): both strings stay taut
    errors = []
    for h in (0.1, 0.025):
        r = tl.simulate(p, None, t_end=30.0, dt_out=0.01, initial=(Y, 0), max_step=h)
        assert not r.slack_flags.any()
        assert r.dissipated[-1] > 0.5 * (r.strain_energy[0] - r.strain_energy[-1]) > 0.0  # it decays
        errors.append(np.max(np.abs(r.energy + r.dissipated - r.energy[0])) / r.dissipated[-1])
    assert errors[1] < 1e-3
    assert errors[0] / errors[1] > 10.0  # 16 for second order; the trapezoidal booking gave 4.4
