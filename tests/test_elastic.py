"""The elastic, tension-only tether: right-hand side vs a dense oracle, tension-only strings,
energy balance, statics, the rigid limit, the crossing map, the integrators, bad input."""
import json
import math

import numpy as np
import pytest

import tetherlib as tl
from tetherlib.analysis import elastic as study
from tetherlib.core.crossing import CROSSED, cross_joint
from tetherlib.core.dynamics import rhs
from tetherlib.model import invariants as inv
from tetherlib.model.simulate import with_accumulators
from tetherlib.reference.dense import elastic_accelerations
from helpers import random_consistent_state

E6 = tl.MAST_6.with_(tether="elastic")


@pytest.mark.parametrize("N", [3, 4, 9, 21])
@pytest.mark.parametrize("zeta", [0.0, 0.3])
def test_rhs_matches_dense_oracle(N, zeta):
    rng = np.random.default_rng(100 * N + int(10 * zeta))
    p = tl.MAST.with_(n_particles=N, tether="elastic", axial_stiffness=2e4, damping_ratio=zeta)
    sys = tl.build_system(p)
    M = N + 1
    for trial in range(4):
        Y, k = random_consistent_state(rng, N, p.string_length, with_crawler=trial < 3)
        # stretch some strings and slacken others (positions scaled about the mother), and give
        # the strings a rate of stretch (the helper's motion is a rigid rotation of each string)
        Y[1:N] = Y[0] + (Y[1:N] - Y[0]) * (1.0 + rng.normal(0.0, 2e-6, (N - 1, 1)))
        Y[M + 1:M + N] += rng.normal(0.0, 1e-6, (N - 1, 2))
        if k:  # keep the crawler on its chord (velocity constraint) after the change
            e = (Y[k] - Y[k - 1]) / np.linalg.norm(Y[k] - Y[k - 1])
            u = np.dot(Y[N] - Y[k - 1], e) / np.linalg.norm(Y[k] - Y[k - 1])
            Y[M + N] = (1 - u) * Y[M + k - 1] + u * Y[M + k] + 0.01 * e
        Yf = with_accumulators(Y, sys)
        F = np.zeros_like(Yf)
        rhs(0.0, Yf, F, k, sys)
        a, T = elastic_accelerations(Y[:M], Y[M:], k, sys, p.EA, p.zeta)
        assert np.linalg.norm(F[M:2 * M] - a) <= 1e-9 * np.linalg.norm(a)
        assert np.any(T == 0.0) or N < 4 or trial == 3  # some slack strings are exercised
        # dissipated power: sum over taut strings of (T - EA strain) dl/dt, >= 0
        d = Y[1:N] - Y[:N - 1]
        ell = np.hypot(d[:, 0], d[:, 1])
        rate = np.sum(d * (Y[M + 1:M + N] - Y[M:M + N - 1]), axis=1) / ell
        taut = ell > p.string_length
        expect = np.sum((T - p.EA / p.string_length * (ell - p.string_length))[taut] * rate[taut])
        assert F[2 * M, 0] == pytest.approx(expect, rel=1e-9, abs=1e-30) and F[2 * M, 0] >= 0.0
        assert (F[2 * M, 0] > 0.0) == (zeta > 0.0 and taut.any())


@pytest.fixture(scope="module")
def six_600():
    return tl.simulate(E6, 600.0)


def test_strings_never_push_and_slack_strings_carry_nothing(six_600):
    r = six_600
    assert r.end == "mother"
    assert np.all(r.tension >= 0.0)
    slack = r.slack_flags
    assert slack.any() and not slack.all()  # the run goes through slack phases
    assert np.all(r.tension[slack] == 0.0)
    assert np.all(r.tension[~slack] > 0.0) or np.all(r.string_lengths[~slack] > r.params.string_length)
    # the first slack instant lies between the last taut sample and the first slack one
    i = np.argmax(slack.any(axis=1))
    assert r.t[i - 1] < r.slack()["first_time"] <= r.t[i]


@pytest.mark.parametrize("zeta", [0.0, 0.02])
# 600 m: ~3-4 s a run (slow); 650 m: ~2 s
@pytest.mark.parametrize("S0", [pytest.param(600.0, marks=pytest.mark.slow), 650.0])
def test_energy_balance_over_whole_runs(zeta, S0):
    # with the error-controlled integrator the balance closes to the tolerance over whole runs
    r = tl.simulate(E6.with_(damping_ratio=zeta), S0, method="dop853", rtol=1e-10, atol=1e-8)
    assert r.end in ("mother", "subsatellite") and r.slack_flags.any()
    assert r.energy_drift < 1e-6
    if zeta == 0.0:
        assert np.all(r.dissipated == 0.0)
        E = r.energy
        assert np.max(np.abs(E - E[0])) < 1e-6 * r.energy_scale  # the energy itself
    else:
        assert r.dissipated[-1] > 1e-6 * r.energy_scale and np.all(np.diff(r.dissipated) >= -1e-15)


@pytest.mark.slow  # ~4 s
def test_verlet_agrees_with_dop853_while_taut():
    p = tl.MAST.with_(n_particles=21, tether="elastic")
    v = tl.simulate(p, 650.0, t_end=400.0, dt_out=20.0, method="verlet")
    d = tl.simulate(p, 650.0, t_end=400.0, dt_out=20.0, method="dop853", rtol=1e-10, atol=1e-8)
    assert not v.slack_flags.any()
    assert np.array_equal(v.t, d.t)
    assert np.max(np.abs(v.s - d.s)) < 1e-6
    assert np.max(np.abs(v.positions - d.positions)) < 1e-6
    assert v.energy_drift < 1e-8 and d.energy_drift < 1e-8


def test_statics_stretch_is_tension_over_EA():
    p = tl.MAST.with_(n_particles=11, gravity="linear", tether="elastic", axial_stiffness=3e4)
    st = study.statics(p)
    # l_j - Lc = Lc T_j / EA, T_j = 3 n^2 sum m_i z_i; ~5e-6 m stretches measured from positions of
    # hundreds of metres carry ~1e-13 m of round-off (the exact-gravity tensions differ by 2e-3)
    assert st["max_rel_difference"] < 1e-6
    assert np.all(st["stretch"] > 0.0)
    assert st["drift"] < 1e-10  # it is an equilibrium: the strings keep their lengths for an orbit


@pytest.mark.slow  # ~55 s: EA = 1e7 N resolves the axial mode
def test_rigid_limit_before_the_first_crossing():
    p = tl.MAST.with_(n_particles=11, tether="elastic", damping_ratio=0.0)
    tab = study.rigid_limit(p, 650.0, [1e4, 1e5, 1e6, 1e7], t_end=1000.0)
    assert np.all(np.isfinite(tab["t_first_crossing"])) and tab["t_first_crossing"][0] < 1000.0
    err = tab["ds_before"]
    assert err[1] < 1e-3  # EA = 1e5 N
    # it converges like 1 / EA, down to the integrators' floor (a few 1e-9 m) by EA = 1e7 N
    assert np.all(err[1:3] < 0.3 * err[:2]) and err[0] > 1e-7
    assert err[3] < 1e-8


def test_elastic_tether_crossing_map():
    rng = np.random.default_rng(8)
    for N, J, forward in ((6, 2, True), (21, 9, False), (51, 30, True)):
        p = tl.MAST.with_(n_particles=N, tether="elastic")
        sys = tl.build_system(p)
        m, M = sys.m, N + 1
        k = J if forward else J + 1
        Y, _ = random_consistent_state(rng, N, p.string_length, k=k, spread=0.4)
        Y[N] = Y[J]
        e_old = (Y[k] - Y[k - 1]) / np.linalg.norm(Y[k] - Y[k - 1])
        Y[M + N] = Y[M + J] + (0.3 if forward else -0.3) * e_old + rng.normal(0, 1e-3, 2)
        before = Y.copy()
        new, sdot, status = cross_joint(0.0, Y, J, forward, sys)
        assert status == CROSSED and new == (J + 1 if forward else J)
        n, R0 = sys.n, sys.R0
        assert abs(inv.kinetic_energy(Y, m, n, R0) - inv.kinetic_energy(before, m, n, R0)) < 1e-9
        assert np.max(np.abs(inv.linear_momentum(Y, m, n) - inv.linear_momentum(before, m, n))) < 1e-12
        assert abs(inv.angular_momentum(Y, m, n, R0) - inv.angular_momentum(before, m, n, R0)) < 1e-6
        # springs carry no impulse: only the crawler and the joint's particle change velocity
        changed = np.nonzero(np.any(Y[M:] != before[M:], axis=1))[0]
        assert set(changed) <= {J, N}
        u0 = before[M + N] - before[M + J]
        u1 = Y[M + N] - Y[M + J]
        e_new = (Y[new] - Y[new - 1]) / np.linalg.norm(Y[new] - Y[new - 1])
        assert np.linalg.norm(u1 - np.dot(u1, e_new) * e_new) < 1e-12  # along the new chord
        assert math.isclose(np.linalg.norm(u1), np.linalg.norm(u0), rel_tol=1e-12)  # speed kept
        assert np.sign(np.dot(u1, e_new)) == (1 if forward else -1)


def test_stiff_limit_of_the_crossing_differs_from_the_rigid_map():
    tab = study.stiff_limit_crossings(tl.MAST.with_(n_particles=21, tether="elastic"), 650.0, n=3)
    assert tab.size == 3
    # the elastic tether keeps the crawler's relative speed; the rigid map does not, in general
    assert np.all(tab["vibration_share"] >= 0.0) and np.all(tab["e_vibration"] >= -1e-15)
    assert np.any(np.abs(tab["sdot_elastic"] / tab["sdot_rigid"] - 1.0) > 1e-6)


@pytest.mark.parametrize("kwargs,fragment", [
    ({"tether": "elastic", "axial_stiffness": 0.0}, "axial_stiffness=0.0"),
    ({"tether": "elastic", "axial_stiffness": -5.0}, "axial_stiffness"),
    ({"tether": "elastic", "damping_ratio": -0.1}, "damping_ratio=-0.1"),
    ({"tether": "elastic", "axial_stiffness": float("nan")}, "not finite"),
    ({"axial_stiffness": 5e4}, "with tether='rigid'"),
    ({"damping_ratio": 0.1}, "with tether='rigid'"),
    ({"tether": "elastic", "crossing": "paper"}, "crossing='paper'"),
    ({"tether": "springy"}, "tether='springy'"),
])
def test_bad_elastic_parameters(kwargs, fragment):
    with pytest.raises(ValueError) as err:
        tl.MAST.with_(**kwargs)
    assert fragment in str(err.value)


def test_bad_method():
    with pytest.raises(ValueError, match="method='verlet'"):
        tl.simulate(tl.MAST_6, 600.0, t_end=10.0, method="verlet")
    with pytest.raises(ValueError, match="method='rk4'"):
        tl.simulate(E6, 600.0, t_end=10.0, method="rk4")


def test_cli_elastic_same_keys(capsys):
    from tetherlib.apps.cli import main

    assert main(["simulate", "--particles", "6", "--s0", "650", "--t-end", "1700", "--json"]) == 0
    rigid = json.loads(capsys.readouterr().out)
    assert main(["simulate", "--particles", "6", "--s0", "650", "--t-end", "1700", "--json",
                 "--tether", "elastic", "--axial-stiffness", "4e4", "--damping-ratio", "0.05"]) == 0
    el = json.loads(capsys.readouterr().out)
    assert set(el) == set(rigid)
    assert el["params"]["tether"] == "elastic" and el["params"]["axial_stiffness"] == 4e4
    assert el["min_tension"] >= 0.0 and el["end"] == "subsatellite"


def test_a_crawler_the_map_cannot_pass_is_captured_not_stuck():
    # the plastic map leaves the crawler moving back at a folded joint near the subsatellite:
    # it is captured there (and let go when the tether's motion allows), not stuck
    r = tl.simulate(tl.MAST.with_(crossing="plastic"), 650.0)
    assert r.end == "subsatellite" and "stuck" not in r.stats
    first = r.captures[0]
    assert first["joint"] == 97 and "no speed past" in first["reason"]
    assert first["t"] == pytest.approx(1605.346, abs=1e-3) and first["energy_lost"] > 0.0
    # booked: the balance closes with the captures' losses in it (and the plastic map's own
    # losses at its crossings, which it does not book: they are in the crossing log)
    assert r.impact_loss[-1] == pytest.approx(r.captures["energy_lost"].sum(), rel=1e-12)
    q = r.energy_balance
    assert abs(q[-1] - q[0] - r.crossings["d_kinetic_energy"].sum()) < 1e-8 * r.energy_scale
