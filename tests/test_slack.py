"""The slack tether: its impact law against a brute-force oracle, the rigid model while taut, whole runs.

The impact on a chain of unilateral strings is a linear complementarity problem. The oracle here
enumerates every subset of the closed strings as the active set, solves each equality-constrained
impulse problem densely (KKT system with the mass matrix), and keeps the one that satisfies the
sign conditions: independent of the kernels' O(N) solve and their pivoting.
"""
import itertools

import numpy as np
import pytest

import tetherlib as tl
from tetherlib.core import slack
from tetherlib.model.system import build_system


def chain(angles, Lc, rates, crawler=None):
    """Positions and velocities (M, 2) of a chain from string angles (rad) and string rotation
    rates (rad/s, rigid strings), the crawler (sigma, sigmadot) on string 2 or absent."""
    N = len(angles) + 1
    M = N + 1
    pos, vel = np.zeros((M, 2)), np.zeros((M, 2))
    pos[0] = [400.0, 10.0]
    vel[0] = [0.01, -0.02]
    for j, (a, w) in enumerate(zip(angles, rates), start=1):
        d = Lc * np.array([np.cos(a), np.sin(a)])
        pos[j] = pos[j - 1] + d
        vel[j] = vel[j - 1] + w * np.array([-d[1], d[0]])
    if crawler is not None:
        sig, sd = crawler
        e = (pos[2] - pos[1]) / Lc
        pos[N] = pos[1] + sig * e
        vel[N] = vel[1] + sd * e + sig / Lc * (vel[2] - vel[1])
    return pos, vel


def rows(pos, closed, k):
    """Dense Jacobian rows: string rates phi_j' = d_j . (v_j - v_{j-1}) and the crawler's chord
    psi = d_k x w (w = c - p_{k-1}); each row over the flattened velocities (M * 2)."""
    M = pos.shape[0]
    N = M - 1
    out = []
    for j in range(1, N):
        if not closed[j - 1]:
            continue
        d = pos[j] - pos[j - 1]
        r = np.zeros((M, 2))
        r[j], r[j - 1] = d, -d
        out.append(r.ravel())
    chord = None
    if k > 0:
        d, w = pos[k] - pos[k - 1], pos[N] - pos[k - 1]
        r = np.zeros((M, 2))
        r[N] = [-d[1], d[0]]
        r[k] = [w[1], -w[0]]
        r[k - 1] = -(r[N] + r[k])
        chord = r.ravel()
    return out, chord


def oracle(pos, vel, minv, closed, pre, e, k):
    """The impact's velocities after, by enumeration of active sets."""
    idx = [j for j in range(len(closed)) if closed[j]]
    all_rows, chord = rows(pos, closed, k)
    Minv = np.repeat(minv, 2)
    v0 = vel.ravel()
    found = []
    for n in range(len(idx) + 1):
        for act in itertools.combinations(range(len(idx)), n):
            J = [all_rows[a] for a in act] + ([chord] if chord is not None else [])
            target = [-e[idx[a]] * pre[idx[a]] for a in act] + ([0.0] if chord is not None else [])
            if J:
                J = np.array(J)
                A = J @ (Minv[:, None] * J.T)
                lam = np.linalg.solve(A, np.array(target) - J @ v0)
                v1 = v0 + Minv * (J.T @ lam)
            else:
                lam, v1 = np.zeros(0), v0.copy()
            ok = all(lam[i] <= 1e-12 * (1 + abs(lam).max()) for i in range(len(act)))  # pulls only
            for a in range(len(idx)):
                if a not in act:
                    rate = all_rows[a] @ v1
                    ok &= rate <= -e[idx[a]] * pre[idx[a]] + 1e-10
            if ok:
                found.append(v1.reshape(vel.shape))
    return found


def run_impact(pos, vel, params, k, closed, pre, e):
    sys = build_system(params, with_crawler=k > 0)
    v = vel.copy()
    piv = slack.impact(0.0, pos, v, k, sys, np.array(closed, float), np.array(pre), np.array(e))
    return piv, v, sys


@pytest.mark.parametrize("bend_deg", [30.0, 120.0, 160.0])
@pytest.mark.parametrize("k", [0, 2])
def test_impact_is_the_unique_complementarity_solution(bend_deg, k):
    # four strings; joint 2 bent by bend_deg (beyond 90 deg the M-matrix property is lost);
    # string 3 snaps (separating), the others taut
    p = tl.TetherParams(n_particles=5, tether="slack", line_density=0.0004 * 250)
    Lc = p.string_length
    b = np.radians(bend_deg)
    angles = [np.pi, np.pi + b, np.pi + b - 0.4, np.pi + b - 0.1]
    rng = np.random.default_rng(int(bend_deg) + k)
    pos, vel = chain(angles, Lc, rng.normal(0, 1e-3, 4), crawler=(0.3 * Lc, 0.05) if k else None)
    # string 3 separating: its far end moves away along it
    d3 = pos[3] - pos[2]
    vel[3:5] += 0.2 * d3 / Lc
    if k:
        vel[5] = vel[1] + 0.05 * (pos[2] - pos[1]) / Lc + 0.3 * (vel[2] - vel[1])
    pre = [float(np.dot(pos[j] - pos[j - 1], vel[j] - vel[j - 1])) for j in range(1, 5)]
    assert pre[2] > 0
    e = [0.0, 0.0, 0.7, 0.0]
    closed = [1, 1, 1, 1]
    minv = np.array([1.0 / m for m in list(p.tether_masses) + [p.m_crawler]])
    found = oracle(pos, vel, minv, closed, pre, e, k)
    assert len(found) == 1  # a P-matrix LCP: exactly one solution
    piv, v, _ = run_impact(pos, vel, p, k, closed, pre, e)
    assert piv >= 0
    assert np.abs(v - found[0]).max() < 1e-10 * (1 + np.abs(vel).max())
    # Newton's law on the snapping string, whatever the others did
    d = pos[3] - pos[2]
    assert abs(np.dot(d, v[3] - v[2]) + 0.7 * pre[2]) < 1e-9 * abs(pre[2])


def test_beyond_ninety_degrees_a_pull_can_open_a_neighbour():
    # the point of the pivoting: at a sharp bend the first solve asks a taut string to push
    p = tl.TetherParams(n_particles=5, tether="slack", line_density=0.1)
    Lc = p.string_length
    opened = 0
    for bend in np.radians(np.linspace(100.0, 175.0, 16)):
        angles = [np.pi, np.pi + bend, np.pi + bend, np.pi + bend]
        pos, vel = chain(angles, Lc, np.zeros(4))
        vel[1:] += 0.2 * (pos[1] - pos[0]) / Lc * 0  # string 1 at rest
        vel[2:] += 0.2 * (pos[2] - pos[1]) / Lc  # string 2 snaps
        pre = [float(np.dot(pos[j] - pos[j - 1], vel[j] - vel[j - 1])) for j in range(1, 5)]
        e = [0.0, 1.0, 0.0, 0.0]
        piv, v, sys = run_impact(pos, vel, p, 0, [1, 1, 1, 1], pre, e)
        minv = np.array([1.0 / m for m in list(p.tether_masses) + [p.m_crawler]])
        ref = oracle(pos, vel, minv, [1, 1, 1, 1], pre, e, 0)
        assert len(ref) == 1 and np.abs(v - ref[0]).max() < 1e-10
        opened += int((sys.taut[[0, 2, 3]] == 0.0).any())
    assert opened > 0


def test_an_elastic_impact_keeps_the_kinetic_energy():
    p = tl.TetherParams(n_particles=5, tether="slack", line_density=0.1)
    Lc = p.string_length
    rng = np.random.default_rng(3)
    minv = np.array([1.0 / m for m in list(p.tether_masses) + [p.m_crawler]])
    m = 1.0 / minv
    for bend in (20.0, 110.0, 150.0):
        angles = [np.pi, np.pi + np.radians(bend), np.pi + np.radians(bend) - 0.3, np.pi]
        pos, vel = chain(angles, Lc, rng.normal(0, 1e-3, 4))
        vel[3:5] += 0.1 * (pos[3] - pos[2]) / Lc
        pre = [float(np.dot(pos[j] - pos[j - 1], vel[j] - vel[j - 1])) for j in range(1, 5)]
        piv, v, _ = run_impact(pos, vel, p, 0, [1, 1, 1, 1], pre, [0.0, 0.0, 1.0, 0.0])
        ke0 = 0.5 * np.sum(m[:, None] * vel**2)
        ke1 = 0.5 * np.sum(m[:, None] * v**2)
        assert piv >= 0 and abs(ke1 - ke0) < 1e-12 * ke0


@pytest.fixture(scope="module")
def pair650():
    kw = dict(S0=650.0, t_end=1560.0, dt_out=10.0)
    return tl.simulate(tl.TetherParams(), **kw), tl.simulate(tl.TetherParams(tether="slack"), **kw)


def test_slack_equals_rigid_while_taut(pair650):
    rigid, slk = pair650
    assert rigid.t.size == slk.t.size and np.array_equal(rigid.t, slk.t)
    assert np.array_equal(rigid.Y, slk.Y)  # number for number: nothing masked while taut
    assert slk.taut.all() and slk.impact_loss[-1] == 0.0


def test_the_first_release_is_the_rigid_first_negative_tension():
    kw = dict(S0=650.0, t_end=1700.0, dt_out=10.0)
    rigid = tl.simulate(tl.TetherParams(), **kw)
    slk = tl.simulate(tl.TetherParams(tether="slack"), **kw)
    r, s = rigid.slack(), slk.slack()
    assert r["first_time"] is not None and s["first_time"] is not None
    assert abs(r["first_time"] - s["first_time"]) < 1e-6 and r["first_string"] == s["first_string"]
    # the rigid chain is in compression from there on; the slack one never is
    assert rigid.min_tension < 0.0 and slk.min_tension >= 0.0


@pytest.mark.parametrize("N, S0", [(6, 600.0), (6, 650.0), (101, 650.0), (101, 600.0)])
def test_whole_slack_runs_reach_an_end_body_with_the_balance_closed(N, S0):
    p = tl.TetherParams(n_particles=N, tether="slack")
    r = tl.simulate(p, S0=S0, t_end=20000.0, dt_out=10.0, progress=False)
    assert r.end in ("mother", "subsatellite"), r.summary()
    assert r.min_tension >= 0.0
    assert r.energy_drift <= 1e-6  # impact losses and captures booked
    assert r.max_residual < 1e-6
    if N == 101:
        assert not r.taut.all(axis=1).all()  # it did go slack on the way


def test_a_string_left_on_lc_by_an_impact_does_not_snap_again_at_once():
    # a twin of the S0 = 650 m run (a start 0.78 um lower): at 1638.63 s string 96 snaps while the
    # crawler is held at joint 97; a string left on Lc with a round-off positive rate was snapped
    # again at the same instant, 58000 times, until the step budget ran out
    p = tl.TetherParams(tether="slack")
    r = tl.simulate(p, 650.0 + 7.794775825562685e-07, t_end=20000.0, dt_out=10.0, max_steps=60000, progress=False)
    assert r.end in ("mother", "subsatellite") and r.t_final > 1640.0
    assert r.stats["snaps"] < 20000 and r.energy_drift < 1e-6


def test_samples_after_events_show_settled_tensions(monkeypatch):
    # the S0 = 600 m run moved by a relative 1e-12 crosses a joint at 5254.2 s with string 8 taut;
    # the crossing's jump loads it into compression, and the sample kept right after the crossing
    # showed -1.8e-5 N before the next segment settled it slack
    monkeypatch.setenv("TETHERLIB_ROUNDOFF", "1e-12")
    r = tl.simulate(tl.TetherParams(tether="slack"), 600.0, max_steps=100000, progress=False)
    assert r.end == "mother" and r.min_tension >= 0.0
    assert np.all(r.tension[~r.taut] == 0.0)


@pytest.mark.parametrize("e, shown", [(None, "slack e=0.94"), (0.5, "slack e=0.5")])
def test_summary_and_repr_name_the_restitution_in_use(e, shown):
    # the default restitution is None in the params (resolved to 0.94): the text must show the value used
    r = tl.simulate(tl.MAST_6.with_(tether="slack", restitution=e), 600.0, t_end=20.0, progress=False)
    assert shown in r.summary() and shown in repr(r)
