"""The crawler captured at a joint: what the capture keeps, and that the balance closes over captures."""
import numpy as np
import pytest

import tetherlib as tl
from tetherlib.core import capture as cap
from tetherlib.model import invariants as inv
from tetherlib.model.initial import straight_state
from tetherlib.model.system import build_system


def near_joint_state(params, J, offset, rng):
    """A straight tether with small random velocities; the crawler ``offset`` m from particle J
    along the tether (a Verlet step's resolution), moving relative to it."""
    Y = straight_state(params, 0.5 * params.length)
    M = params.n_particles + 1
    N = params.n_particles
    Y[M:2 * M] += rng.normal(0.0, 1e-2, (M, 2))
    d = Y[J + 1] - Y[J]
    Y[N] = Y[J] + offset * d / np.linalg.norm(d)
    Y[M + N] = Y[M + J] + np.array([0.05, -0.02])
    return Y


@pytest.mark.parametrize("tether", ["elastic", "rigid"])
def test_a_capture_keeps_momenta_and_books_its_loss(tether):
    p = tl.TetherParams(n_particles=6, tether=tether)
    rng = np.random.default_rng(7)
    J = 3
    # the elastic tether meets its crawler at a Verlet step's resolution (microns from the joint);
    # the rigid one at an event's (~1e-12 m)
    Y = near_joint_state(p, J, 5e-6 if tether == "elastic" else 1e-12, rng)
    sys = build_system(p)
    M = sys.m.shape[0]
    m = sys.m
    e0 = inv.energy(Y[:2 * M], m, sys.n, sys.mu, sys.R0)
    h0 = inv.angular_momentum(Y[:2 * M], m, sys.n, sys.R0)
    p0 = inv.linear_momentum(Y[:2 * M], m, sys.n)
    if tether == "rigid":
        from tetherlib.core.rigid import project_velocities
        project_velocities(Y[:M], Y[M:2 * M], 0, sys)  # a consistent start for the rigid chain
        e0 = inv.energy(Y[:2 * M], m, sys.n, sys.mu, sys.R0)
        h0 = inv.angular_momentum(Y[:2 * M], m, sys.n, sys.R0)
        p0 = inv.linear_momentum(Y[:2 * M], m, sys.n)
    loss = cap.merge(Y[:M], Y[M:2 * M], J, sys)
    e1 = inv.energy(Y[:2 * M], m, sys.n, sys.mu, sys.R0)
    h1 = inv.angular_momentum(Y[:2 * M], m, sys.n, sys.R0)
    p1 = inv.linear_momentum(Y[:2 * M], m, sys.n)
    assert sys.capture[0] == J and np.array_equal(Y[M - 1], Y[J]) and np.array_equal(Y[2 * M - 1], Y[M + J])
    assert loss > 0.0
    # about the Earth's centre the angular momentum is ~1e10 kg m^2/s: 1e-12 of it is round-off;
    # moving the crawler alone by 5 um would change it by m_c v_orbit 5e-6 ~ 0.04
    assert abs(h1 - h0) < 1e-6 and np.all(np.abs(p1 - p0) < 1e-9)
    assert abs((e0 - e1) - loss) < 1e-9 * max(loss, 1e-12) + 1e-9


@pytest.mark.slow  # an elastic N = 101 run to 1640 s: 327 s under load (make test-all runs it)
def test_elastic_capture_in_a_fold_holds_and_the_balance_closes():
    # the 101-mass elastic tether folds at the subsatellite from ~1600 s and catches the crawler
    # there; with both strings at the joint slack nothing pulls it away, so it stays with the joint.
    # A let-go test on round-off released and re-caught it dozens of times (>= 20 by 1640 s), and
    # each merge booked a little energy: the whole S0 = 650 m run closed to 3.7e-6 (docs 11.5)
    p = tl.TetherParams(tether="elastic")
    r = tl.simulate(p, S0=650.0, t_end=1640.0, dt_out=1.0, progress=False)
    assert 1 <= len(r.captures) <= 3, r.captures
    assert r.energy_drift < 1e-6, r.energy_drift
    assert r.angular_momentum_drift < 1e-6, r.angular_momentum_drift
    assert np.all(r.captures["energy_lost"] >= 0.0)


def test_elastic_free_measure_is_the_slide_of_the_right_hand_side():
    # the closed form of the let-go measure (the two strings at J; not yet used by the Verlet
    # loop, docs/model.md 11.5); oracle: the relative acceleration along each string from the full constrained right-hand
    # side of the crawler placed free on that string (``slide``), in the Hill frame, and the
    # same closed form on the Verlet step's non-rotating axes (only lengths and rates enter)
    from tetherlib.core import verlet
    p = tl.TetherParams(n_particles=6, tether="elastic")
    sys = build_system(p)
    M = sys.m.shape[0]
    rng = np.random.default_rng(3)
    F = np.zeros((M * 2, 2))
    seen = set()
    for trial in range(40):
        Y = straight_state(p, 0.5 * p.length)
        Y[:M - 1] *= 1.0 + 2e-5 * rng.random()  # strings stretched: they pull (~N)
        Y[:M - 1] += rng.normal(0.0, 5e-2, (M - 1, 2))  # bent, some strings slack
        Y[M:2 * M - 1] = rng.normal(0.0, 1e-2, (M - 1, 2))  # stretching and slackening
        J = 1 + trial % (M - 3)
        Y[M - 1], Y[2 * M - 1] = Y[J], Y[M + J]
        sys.capture[0] = J
        sys.minv[J] = 1.0 / (sys.m[J] + sys.m[M - 1])
        g_rhs = [cap.slide(10.0, Y, sys, fwd, F) for fwd in (True, False)]
        g, way = cap.elastic_free_measure(Y[:M], Y[M:], sys)
        assert np.allclose(g, max(g_rhs), rtol=1e-9, atol=1e-12), (g, g_rhs)
        assert way == (cap.FREE_FORWARD if g_rhs[0] >= g_rhs[1] else cap.FREE_BACKWARD)
        assert (g, way) == pytest.approx(cap.free_measure(10.0, Y, sys, F), rel=1e-9, abs=1e-12)
        Q, V = np.zeros((M, 2)), np.zeros((M, 2))
        verlet._to_inertial(Y, M, 0.7, sys.n, Q, V)
        assert cap.elastic_free_measure(Q, V, sys)[0] == pytest.approx(g, rel=1e-9, abs=1e-12)
        seen.add(way)
        sys.minv[J] = 1.0 / sys.m[J]
        sys.capture[0] = -1
    assert seen == {cap.FREE_FORWARD, cap.FREE_BACKWARD}  # both ways were tested


FORCE_FOLD = tl.MAST.with_(n_particles=21, tether="slack", drive_force=0.002)


def test_a_force_driven_crawler_in_a_fold_is_captured_and_the_balance_closes():
    """A thrust of 2 mN drives the crawler into a fold at joint 19 (it ended `stuck` there before
    the capture took driven crawlers): it is captured, rides the joint for seconds, goes on, and
    the energy balance with the drive's work and the captures' losses closes (measured 2.5e-10)."""
    r = tl.simulate(FORCE_FOLD, t_end=1300.0, dt_out=1.0)  # samples inside the 13 s capture
    assert r.end == "t_end"
    c = r.captures
    assert len(c) >= 1 and np.all(c["joint"] == 19) and np.all(c["energy_lost"] >= 0.0)
    assert c["duration"].max() > 1.0  # held by the fold, not let go at once
    assert r.energy_drift < 1e-8
    # while captured the crawler is on no string: the drive does no work
    t0, dt = c["t"][-1], c["duration"][-1]
    held = (r.captured >= 0) & (r.t > t0) & (r.t < t0 + dt)
    assert held.sum() > 5 and np.ptp(r.drive_work[held]) == 0.0
    assert np.ptp(r.drive_work[(r.t > t0 + dt) & (r.t < t0 + dt + 20.0)]) > 0.0  # and works again after


def test_a_force_driven_crawler_reaches_the_end_body_through_its_folds():
    r = tl.simulate(FORCE_FOLD, t_end=12000.0)
    assert r.end == "subsatellite" and "stuck" not in r.stats and len(r.captures) > 10


def test_only_a_speed_driven_crawler_caught_in_a_fold_says_what_is_not_modelled():
    """A speed-driven crawler is never captured (its speed is prescribed, so a crossing always
    exists); were it caught in a fold, the run would end `stuck` saying why."""
    from tetherlib.model.segments import fold_reason
    free = fold_reason(build_system(tl.MAST.with_(n_particles=6)))
    forced = fold_reason(build_system(tl.MAST.with_(n_particles=6, drive_force=0.002)))
    speed = fold_reason(build_system(tl.MAST.with_(n_particles=6, drive_speed=0.3)))
    assert free == forced == "it re-crosses the joint at once: caught in a fold"
    assert speed.startswith(free) and "speed-driven crawler is not captured" in speed
