"""The slack tether in three components (issue 18) against an independent solution and the planar runs.

Two bodies on one inextensible string, linear gravity: while the string is slack the vector r
between them follows the Clohessy-Wiltshire closed form, the out-of-plane part decoupled
(z'' = -n^2 z); when |r| reaches L with the ends separating, an impact with e = 1 reverses the
component of the relative velocity along r. The reference is built here from those formulas
(closed form, scalar root finding) and compared with ``simulate(tether="slack")`` on a 3D state.
"""
import math

import numpy as np
from scipy.optimize import brentq

import tetherlib as tl
from tetherlib.model.initial import turned_state

L = 1000.0
P2 = tl.TetherParams(n_particles=2, line_density=0.0, gravity="linear", tether="slack", length=L,
                     restitution=1.0)
N_RATE = P2.mean_motion
M0, M1 = P2.m_mother, P2.m_sub


def cw3(state, t):
    """CW closed form in 3D: state (x, y, z, u, v, w) after t (x radial out, y along-track, z normal)."""
    x0, y0, z0, u0, v0, w0 = state
    n = N_RATE
    s, c = math.sin(n * t), math.cos(n * t)
    x = 4 * x0 - 3 * x0 * c + u0 / n * s + 2 * v0 / n * (1 - c)
    y = y0 + 6 * x0 * (s - n * t) - 2 * u0 / n * (1 - c) + v0 / n * (4 * s - 3 * n * t)
    u = 3 * x0 * n * s + u0 * c + 2 * v0 * s
    v = 6 * x0 * n * (c - 1) - 2 * u0 * s + v0 * (4 * c - 3)
    z = z0 * c + w0 / n * s
    w = -z0 * n * s + w0 * c
    return np.array([x, y, z, u, v, w])


def flights(rel0, t_end):
    """Free flights joined by e = 1 impacts: [(t0, t1, start state)]."""
    out, t, state = [], 0.0, np.array(rel0, float)
    while t < t_end:
        f = lambda tau: float(np.dot(cw3(state, tau)[:3], cw3(state, tau)[:3]) - L * L)
        taus = np.arange(0.5, t_end - t + 1.0, 0.5)
        vals = np.array([f(tau) for tau in taus])
        hit = np.nonzero(vals > 0.0)[0]
        if hit.size == 0:
            out.append((t, t_end, state))
            break
        i = hit[0]
        tau = brentq(f, taus[i - 1] if i > 0 else 1e-9, taus[i], xtol=1e-14, rtol=1e-15)
        out.append((t, t + tau, state))
        s = cw3(state, tau)
        r, v = s[:3], s[3:]
        nh = r / np.linalg.norm(r)
        vn = float(v @ nh)
        assert vn > 1e-3  # a clean bounce, far from the model's plastic limits
        state = np.concatenate([r, v - 2.0 * vn * nh])
        t += tau
    return out


def relative_at(pieces, t):
    for t0, t1, s in pieces:
        if t0 <= t <= t1:
            return cw3(s, t - t0)[:3]
    raise ValueError(t)


def start(rel):
    """A 3D initial state (2(N+1), 3) with the centre of mass at rest at the origin."""
    r, v = np.array(rel[:3]), np.array(rel[3:])
    Y = np.zeros((6, 3))
    Y[0], Y[1] = -M1 / (M0 + M1) * r, M0 / (M0 + M1) * r
    Y[3], Y[4] = -M1 / (M0 + M1) * v, M0 / (M0 + M1) * v
    return Y


REL0 = (300.0, 100.0, 200.0, 0.9, -0.4, 0.5)


def test_two_bodies_on_a_slack_string_in_3d_follow_the_closed_form():
    t_end = 5000.0
    ref = flights(REL0, t_end)
    assert len(ref) >= 3  # several flights joined by impacts
    assert max(abs(cw3(s, 0.0)[2]) for _, _, s in ref[1:]) > 10.0  # out of the plane throughout
    r = tl.simulate(P2, S0=None, initial=(start(REL0), 0), t_end=t_end, dt_out=5.0)
    rel = r.Y[:, 1] - r.Y[:, 0]
    err = max(np.linalg.norm(rel[i] - relative_at(ref, r.t[i])) for i in range(r.t.size))
    assert err < 1e-6, err
    assert r.energy_drift < 1e-9 and abs(r.impact_loss[-1]) < 1e-12 * r.energy_scale


def test_a_planar_start_in_three_columns_is_the_planar_slack_run():
    p = tl.MAST.with_(n_particles=21, tether="slack")
    flat = tl.simulate(p, 650.0, t_end=2500.0, dt_out=10.0)
    r = tl.simulate(p, None, initial=turned_state(p, 650.0, 0.0, 0.0), t_end=2500.0, dt_out=10.0)
    assert r.t.size == flat.t.size and r.end == flat.end
    assert np.max(np.abs(r.Y[:, :, :2] - flat.Y)) < 1e-9 and np.all(r.Y[:, :, 2] == 0.0)
    assert flat.stats["releases"] >= 1  # the check passes through slack phases


def test_a_rolled_slack_tether_keeps_its_balance_and_its_strings_pull():
    p = tl.MAST.with_(n_particles=21, tether="slack")
    r = tl.simulate(p, None, initial=turned_state(p, 650.0, 0.0, math.radians(20.0)), t_end=3000.0, dt_out=10.0)
    assert r.stats["releases"] >= 1 and r.stats["snaps"] >= 1
    assert r.energy_drift < 1e-6  # the impacts' losses booked
    assert r.impact_loss[-1] > 0.0  # e = 0.94 < 1 loses energy at the snaps
    assert np.all(r.tension >= 0.0)
    assert np.abs(r.Y[:, :p.n_particles, 2]).max() > 100.0  # it left the plane
