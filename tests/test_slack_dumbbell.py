"""The slack tether against an independent solution: two bodies on one inextensible string.

With linear gravity (Hill / Clohessy-Wiltshire) two free bodies each follow the CW closed form,
and so does the vector r = p1 - p0 between them. The string (length L) is slack while |r| < L;
it snaps when |r| reaches L with the ends separating: Newton's law turns the relative velocity's
component along r into -e times itself (the centre of mass keeps its velocity). While taut, r
has the length L and only its angle theta from the local vertical moves:
theta'' = -3 n^2 sin(theta) cos(theta), with tension T = mu L ((theta' + n)^2 + n^2 (3 cos^2 theta - 1))
(mu the reduced mass); it goes slack where T reaches zero. This reference is built here from
those formulas alone (the CW closed form, scalar root finding, a scalar ODE) and compared with
``simulate(tether="slack")``.
"""
import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

import tetherlib as tl
from tetherlib.core.slack import T_MERGE, V_REST

L = 1000.0
P2 = tl.TetherParams(n_particles=2, line_density=0.0, gravity="linear", tether="slack", length=L)
N_RATE = P2.mean_motion
M0, M1 = P2.m_mother, P2.m_sub


def cw(state, t):
    """The CW closed form: state (x, y, vx, vy) after time t (x radial out, y along-track)."""
    x0, y0, u0, v0 = state
    n = N_RATE
    s, c = math.sin(n * t), math.cos(n * t)
    x = 4 * x0 - 3 * x0 * c + u0 / n * s + 2 * v0 / n * (1 - c)
    y = y0 + 6 * x0 * (s - n * t) - 2 * u0 / n * (1 - c) + v0 / n * (4 * s - 3 * n * t)
    u = 3 * x0 * n * s + u0 * c + 2 * v0 * s
    v = 6 * x0 * n * (c - 1) - 2 * u0 * s + v0 * (4 * c - 3)
    return np.array([x, y, u, v])


def test_the_cw_closed_form_is_the_hill_equations():
    # the oracle's own check: x'' = 3 n^2 x + 2 n y', y'' = -2 n x'
    n = N_RATE
    s0 = np.array([120.0, -40.0, 0.3, -0.2])
    sol = solve_ivp(lambda t, s: [s[2], s[3], 3 * n * n * s[0] + 2 * n * s[3], -2 * n * s[2]], (0, 4000.0), s0,
                    rtol=1e-12, atol=1e-12, dense_output=True)
    for t in (10.0, 1000.0, 4000.0):
        assert np.allclose(cw(s0, t), sol.sol(t), atol=1e-7)


def reference(rel0, t_end, e):
    """The relative motion (r, r') of the two bodies from rel0 = (x, y, vx, vy) with |r| < L, as a
    list of pieces (t0, t1, kind, data): 'free' pieces carry their start state (CW), 'taut'
    pieces a dense solution of (theta, theta'). Impacts below V_REST, or within T_MERGE of the
    last one, are plastic, as the model's."""
    pieces, t, state, last = [], 0.0, np.array(rel0, float), -np.inf
    while t < t_end:
        f = lambda tau: float(np.dot(cw(state, tau)[:2], cw(state, tau)[:2]) - L * L)
        taus = np.arange(0.0, t_end - t + 1.0, 0.25)
        # bounces of e < 1 shorten geometrically down to T_MERGE: sample the first 0.25 s finely
        taus = np.concatenate([[0.0], np.geomspace(1e-6, 0.25, 80)[:-1], taus[1:]])
        vals = np.array([f(tau) for tau in taus])
        # a flight starts inside the string's reach, or on it and leaving: the snap is the first
        # passage back out after the first sample inside
        inside = np.nonzero(vals[1:] < 0.0)[0]
        hit = np.nonzero(vals[inside[0] + 1:] > 0.0)[0] + inside[0] + 1 if inside.size else np.zeros(0, int)
        if hit.size == 0:
            pieces.append((t, t_end, "free", state))
            break
        tau = brentq(f, taus[hit[0] - 1], taus[hit[0]], xtol=1e-14, rtol=1e-15)
        pieces.append((t, t + tau, "free", state))
        t += tau
        s = cw(state, tau)
        r, v = s[:2], s[2:]
        nh = r / np.linalg.norm(r)
        vn = float(v @ nh)  # > 0: the ends separate
        plastic = e == 0.0 or vn < V_REST or t - last < T_MERGE
        last = t
        v = v - (1.0 + (0.0 if plastic else e)) * vn * nh
        # taut: theta from the local vertical (x), theta' from the tangential velocity
        th = math.atan2(r[1], r[0])
        om = (v[1] * math.cos(th) - v[0] * math.sin(th)) / L
        n = N_RATE
        tension = lambda _t, z: (z[1] + n) ** 2 + n * n * (3 * math.cos(z[0]) ** 2 - 1)
        tension.terminal, tension.direction = True, -1
        if not plastic or tension(t, (th, om)) <= 0.0:
            # the ends part again (e > 0), or a plastic impact where the string could only push
            state = np.concatenate([r, v])
            continue
        sol = solve_ivp(lambda _t, z: [z[1], -3 * n * n * math.sin(z[0]) * math.cos(z[0])], (t, t_end),
                        [th, om], rtol=1e-12, atol=1e-14, dense_output=True, events=tension)
        t1 = float(sol.t[-1])
        pieces.append((t, t1, "taut", sol.sol))
        if sol.status != 1:
            break
        th, om = sol.sol(t1)
        r = L * np.array([math.cos(th), math.sin(th)])
        v = L * om * np.array([-math.sin(th), math.cos(th)])
        state, t = np.concatenate([r, v]), t1
    return pieces


def relative_at(pieces, t):
    for t0, t1, kind, data in pieces:
        if t0 <= t <= t1:
            if kind == "free":
                return cw(data, t - t0)[:2]
            th = data(t)[0]
            return L * np.array([math.cos(th), math.sin(th)])
    raise ValueError(t)


def start(rel):
    """Both bodies (CM at rest at the origin) with relative state rel = (x, y, vx, vy)."""
    mt = M0 + M1
    Y = np.zeros((6, 2))
    r, v = np.array(rel[:2]), np.array(rel[2:])
    Y[0], Y[1] = -M1 / mt * r, M0 / mt * r
    Y[3], Y[4] = -M1 / mt * v, M0 / mt * v
    return Y


#: relative start inside the string's reach, drifting so that it snaps after a few hundred s
REL0 = (300.0, 100.0, 0.9, -0.4)


#: e = 0: taut at the first snap, released where the tension would turn negative, taut again
REL0_PLASTIC = (254.8, 864.7, 1.13, -0.08)


# e = 0.6 ~6 s (slow; e < 1 through the accumulation is test_accumulating_impacts_leave_the_string_taut's), e = 1 and 0 ~2-3 s
@pytest.mark.parametrize("e, rel0, kinds", [(1.0, REL0, {"free"}), (0.0, REL0_PLASTIC, {"free", "taut"}),
                                            pytest.param(0.6, REL0, {"free", "taut"}, marks=pytest.mark.slow)])
def test_two_bodies_on_a_slack_string_follow_the_closed_form(e, rel0, kinds):
    t_end = 6000.0
    ref = reference(rel0, t_end, e)
    impacts = sum(1 for p in ref[1:] if p[0] > 0)
    assert impacts >= 3  # several flights (or flights and taut spells) joined by impacts
    assert {p[2] for p in ref} == kinds
    r = tl.simulate(P2.with_(restitution=e), S0=None, initial=(start(rel0), 0), t_end=t_end, dt_out=5.0)
    rel = r.Y[:, 1] - r.Y[:, 0]
    err = max(np.linalg.norm(rel[i] - relative_at(ref, r.t[i])) for i in range(r.t.size))
    assert err < 1e-6, err
    assert r.energy_drift < 1e-9  # the impacts' losses booked (and none at e = 1)
    if e == 1.0:
        assert abs(r.impact_loss[-1]) < 1e-12 * r.energy_scale
    else:
        assert r.impact_loss[-1] > 0.0


@pytest.mark.slow  # ~11 s
def test_accumulating_impacts_leave_the_string_taut():
    # e < 1: each bounce slower, the next sooner; they must end taut, not stall the run
    e = 0.5
    ref = reference(REL0, 8000.0, e)
    kinds = [p[2] for p in ref]
    assert "taut" in kinds
    r = tl.simulate(P2.with_(restitution=e), S0=None, initial=(start(REL0), 0), t_end=8000.0, dt_out=5.0)
    rel = r.Y[:, 1] - r.Y[:, 0]
    err = max(np.linalg.norm(rel[i] - relative_at(ref, r.t[i])) for i in range(r.t.size))
    assert err < 1e-6, err
    taut0 = next(p[0] for p in ref if p[2] == "taut")
    assert r.taut[r.t > taut0 + 1.0].any() and np.all(r.tension >= 0.0)


def test_the_elastic_tether_tends_to_the_elastic_impact():
    # zeta = 0 and a stiffer and stiffer string: the bounce of e = 1
    ref = reference(REL0, 1500.0, 1.0)
    t_first = ref[0][1]
    errs = []
    for EA in (1e2, 1e3, 1e4):
        p = tl.TetherParams(n_particles=2, line_density=0.0, gravity="linear", tether="elastic", length=L,
                            axial_stiffness=EA, damping_ratio=0.0)
        r = tl.simulate(p, S0=None, initial=(start(REL0), 0), t_end=t_first + 200.0, dt_out=5.0)
        rel = r.Y[:, 1] - r.Y[:, 0]
        errs.append(max(np.linalg.norm(rel[i] - relative_at(ref, r.t[i])) for i in range(r.t.size)))
    assert errs[0] > errs[1] > errs[2]


def test_a_start_must_respect_the_unilateral_constraint():
    bad = start((1200.0, 0.0, 0.0, 0.0))  # longer than the string
    with pytest.raises(ValueError, match="longer than Lc"):
        tl.simulate(P2, S0=None, initial=(bad, 0), t_end=10.0)
    taut_separating = start((L, 0.0, 0.5, 0.0))
    with pytest.raises(ValueError, match="lengthening"):
        tl.simulate(P2, S0=None, initial=(taut_separating, 0), t_end=10.0)
    for bad_e in (-0.1, 1.5, float("nan")):
        with pytest.raises(ValueError, match="restitution"):
            P2.with_(restitution=bad_e)
