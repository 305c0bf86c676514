"""Whole runs: invariants, closed forms, events, determinism, persistence, failure handling."""
import math

import numpy as np
import pytest

import tetherlib as tl
from tetherlib import MAST, MAST_6, SimulationError, SimulationResult, simulate
from tetherlib.model.initial import straight_state

SQ3 = math.sqrt(3.0)


@pytest.fixture(scope="module")
def run6():
    return simulate(MAST_6, 600.0, t_end=20000.0, dt_out=10.0)


def test_invariants_whole_n6_run(run6):
    r = run6
    assert r.end == "mother" and r.n_crossings >= 2
    assert r.energy_drift < 1e-7
    assert r.angular_momentum_drift < 1e-7
    assert r.max_residual < 1e-6 and np.max(r.residual) < 1e-6
    # the crossings themselves are elastic: energy and momenta kept to round-off
    assert np.all(np.abs(r.crossings["d_kinetic_energy"]) < 1e-8 * r.energy_scale)
    assert np.all(np.abs(r.crossings["d_momentum"]) < 1e-9)


def test_jacobi_integral_with_linear_gravity():
    r = simulate(MAST_6.with_(gravity="linear"), 650.0, t_end=20000.0)
    assert r.end == "subsatellite"
    assert r.energy_drift < 1e-7  # Jacobi integral for gravity="linear"
    # the Hill field is not central: angular momentum about the Earth is not an invariant there
    assert r.angular_momentum_drift > 1e-6


def test_rigid_tether_escape_is_cosh():
    # N = 2: one rigid string, crawler on it; linear theory: s - s_n = d0 cosh(sqrt(3) n t)
    p = MAST.with_(n_particles=2, gravity="linear")
    assert p.neutral_point == 625.0
    d0 = 0.01
    r = simulate(p, p.neutral_point + d0, t_end=2500.0, dt_out=100.0)
    pred = d0 * np.cosh(SQ3 * p.mean_motion * r.t)
    assert np.max(np.abs(r.s - p.neutral_point - pred) / pred) < 1e-5


def test_flexible_tether_early_escape_is_cosh():
    # N = 101: linear theory holds early on (the deviation grows like t^4: flexibility)
    p = MAST.with_(gravity="linear")
    d0 = 1.0
    r = simulate(p, p.neutral_point + d0, t_end=300.0, dt_out=50.0)
    pred = d0 * np.cosh(SQ3 * p.mean_motion * r.t)
    rel = np.abs(r.s - p.neutral_point - pred) / pred
    assert rel[r.t <= 150.0].max() < 1e-3 and rel.max() < 1e-2


def test_neutral_point_stays_put_with_linear_gravity():
    p = MAST.with_(gravity="linear")
    r = simulate(p, p.neutral_point, t_end=3000.0, dt_out=100.0)
    assert r.end == "t_end"
    assert np.max(np.abs(r.s - p.neutral_point)) < 1e-6


def _dumbbell_tilted(p, theta):
    m0, m1, L = p.m_mother, p.m_sub, p.length
    u = np.array([math.cos(theta), math.sin(theta)])
    Y = np.zeros((6, 2))
    Y[0] = m1 * L / (m0 + m1) * u
    Y[1] = -m0 * L / (m0 + m1) * u
    return Y


@pytest.mark.parametrize("gravity,tol", [("linear", 1e-4), ("exact", 1e-3)])
def test_dumbbell_libration_frequency(gravity, tol):
    p = MAST.with_(n_particles=2, line_density=0.0, gravity=gravity)
    r = simulate(p, None, t_end=4 * 2 * math.pi / (SQ3 * p.mean_motion), dt_out=5.0,
                 initial=(_dumbbell_tilted(p, 0.01), 0))
    d = r.positions[:, 0] - r.positions[:, 1]
    ang = np.arctan2(d[:, 1], d[:, 0])
    # upward zero crossings, linearly interpolated
    i = np.nonzero((ang[:-1] < 0) & (ang[1:] >= 0))[0]
    tz = r.t[i] - ang[i] * (r.t[i + 1] - r.t[i]) / (ang[i + 1] - ang[i])
    omega = 2 * math.pi / np.mean(np.diff(tz))
    assert len(tz) >= 3
    assert abs(omega / (SQ3 * p.mean_motion) - 1.0) < tol


@pytest.mark.parametrize("with_crawler", [False, True])
def test_equilibrium_tensions_closed_form(with_crawler):
    # T_k = 3 n^2 * sum over particles beyond string k of m_j * (depth below the CoM)
    p = MAST.with_(n_particles=11, gravity="linear")
    S0 = p.neutral_point if with_crawler else None  # at the neutral point the crawler feels no force
    r = simulate(p, S0, t_end=10.0, dt_out=10.0)
    X = r.positions[0, :p.n_particles, 0]
    m = p.tether_masses
    depth = -np.cumsum((m * X)[::-1])[::-1]  # sum_{j >= k} m_j (-X_j)
    T = 3 * p.mean_motion**2 * depth[1:]
    assert np.allclose(r.tension[0], T, rtol=1e-9, atol=0)
    assert np.all(T > 0)
    # exact gravity: the same to O(L / R0)
    r2 = simulate(p.with_(gravity="exact"), S0, t_end=10.0, dt_out=10.0)
    assert np.allclose(r2.tension[0], T, rtol=2e-3)


@pytest.mark.parametrize("N,S0,k0,toward", [(6, 600.0, 3, "mother"), (6, 800.0, 5, "subsatellite"),
                                            (101, 600.0, 60, "mother"), (101, 650.0, 66, "subsatellite")])
def test_start_on_joint_picks_string_of_acceleration(N, S0, k0, toward):
    p = MAST.with_(n_particles=N)
    r = simulate(p, S0, t_end=200.0, dt_out=20.0)
    assert r.k[0] == k0
    assert math.isclose(r.s[0], S0, abs_tol=1e-9)
    sdir = np.sign(r.s[-1] - S0)
    assert sdir == (-1 if toward == "mother" else 1)
    assert np.all((r.sigma >= -1e-9) & (r.sigma <= p.string_length + 1e-9))


def test_arrival_at_each_end(run6):
    assert run6.end == "mother" and run6.arrival_time == run6.t_final
    assert run6.s[-1] == pytest.approx(0.0, abs=1e-9) and run6.is_event[-1]
    r = simulate(MAST_6, 650.0)
    assert r.end == "subsatellite" and r.s[-1] == pytest.approx(1000.0, abs=1e-9)
    assert r.arrival_time < 20000.0 and r.t[-1] == r.t_final


@pytest.mark.parametrize("S0,end", [(0.5, "mother"), (999.5, "subsatellite"), (0.0, "mother"), (1000.0, "subsatellite")])
def test_s0_next_to_and_at_an_end(S0, end):
    r = simulate(MAST, S0, t_end=5000.0)
    assert r.end == end
    if S0 in (0.0, 1000.0):
        assert r.t_final == 0.0 and r.n_crossings == 0
    else:
        assert 0.0 < r.t_final < 5000.0


def test_several_joints_per_step_are_crossed_in_order():
    # short strings and a loose tolerance: steps span several joints; each is handled in time order
    p = MAST.with_(n_particles=401)
    r = simulate(p, 900.0, rtol=1e-6, atol=1e-4, dt_out=1000.0)
    c = r.crossings
    assert r.end == "subsatellite"
    assert np.all(np.diff(c["t"]) > 0)
    # joints visited form a walk: each crossing continues from the string the last one left on,
    # unless the crawler was captured at a joint in between (it is let go onto either string)
    string_after = np.where(c["direction"] > 0, c["joint"] + 1, c["joint"])
    string_before = np.where(c["direction"] > 0, c["joint"], c["joint"] + 1)
    assert string_before[0] == r.k[0]
    held = np.array([np.any((r.captures["t"] >= a) & (r.captures["t"] <= b)) for a, b in zip(c["t"][:-1], c["t"][1:])],
                    dtype=bool)
    assert np.all((string_before[1:] == string_after[:-1]) | held)
    assert r.n_crossings >= 400 - 360
    # none skipped or misordered: the first crossings agree with a tight-tolerance run
    ref = simulate(p, 900.0, t_end=float(c["t"][20]) + 1.0, dt_out=1000.0)
    n = 20
    assert np.array_equal(ref.crossings["joint"][:n], c["joint"][:n])
    assert np.array_equal(ref.crossings["direction"][:n], c["direction"][:n])
    assert np.max(np.abs(ref.crossings["t"][:n] - c["t"][:n])) < 0.05


def test_determinism(run6):
    r = simulate(MAST_6, 600.0, t_end=20000.0, dt_out=10.0)
    for name in ("t", "Y", "k", "tension", "energy"):
        assert np.array_equal(getattr(r, name), getattr(run6, name))
    assert np.array_equal(r.crossings, run6.crossings)


def test_npz_round_trip(tmp_path, run6):
    path = run6.save(tmp_path / "run.npz")
    back = SimulationResult.load(path)
    assert back.params == run6.params and back.end == run6.end and back.t_final == run6.t_final
    for name in SimulationResult._ARRAYS:
        a, b = getattr(back, name), getattr(run6, name)
        if a.dtype.names:  # a table: field by field (NaN is a value there: a mark not reached)
            assert a.dtype == b.dtype, name
            assert all(np.array_equal(a[f], b[f], equal_nan=a[f].dtype.kind == "f") for f in a.dtype.names), name
        else:
            assert np.array_equal(a, b), name
    assert back.stats == run6.stats and back.S0 == run6.S0


def test_failure_keeps_partial_result():
    with pytest.raises(SimulationError) as err:
        simulate(MAST, 650.0, max_steps=50)
    msg = str(err.value)
    assert "step budget" in msg and "t =" in msg
    part = err.value.result
    assert part.end == "failed" and part.t_final > 0.0 and part.t[-1] == part.t_final
    assert part.Y.shape[0] == part.t.size >= 2


@pytest.mark.parametrize("kwargs,fragment", [
    ({"S0": -1.0}, "S0=-1.0"), ({"S0": 1000.1}, "S0=1000.1"), ({"S0": float("nan")}, "S0=nan"),
    ({"S0": "x"}, "S0='x'"), ({"t_end": 0.0}, "t_end=0.0"), ({"t_end": -5.0}, "t_end"),
    ({"t_end": float("inf")}, "t_end=inf"), ({"dt_out": 0.0}, "dt_out"), ({"rtol": 1e-16}, "rtol"),
    ({"max_steps": 0}, "max_steps"), ({"max_step": -1.0}, "max_step"), ({"atol": 0.0}, "atol"),
])
def test_bad_simulate_arguments(kwargs, fragment):
    args = {"params": MAST_6, "S0": 600.0} | kwargs
    with pytest.raises(ValueError) as err:
        simulate(**args)
    assert fragment in str(err.value)


def test_bad_initial_state():
    p = MAST_6
    Y = straight_state(p, 600.0)
    with pytest.raises(ValueError, match="violates the constraints"):
        Z = Y.copy()
        Z[2, 0] += 1.0
        simulate(p, None, initial=(Z, 3))
    with pytest.raises(ValueError, match="k0"):
        simulate(p, None, initial=(Y, 9))
    with pytest.raises(ValueError, match="shape"):
        simulate(p, None, initial=(Y[:4], 3))
    with pytest.raises(ValueError, match="give one of them"):
        simulate(p, 600.0, initial=(Y, 3))


def test_orbiting_frame_origin_and_axes(run6):
    orb = run6.orbiting
    m = run6.masses
    cm = np.einsum("nic,i->nc", orb, m) / m.sum()
    assert np.max(np.abs(cm)) < 1e-9
    # mother on top (negative z: away from the Earth), subsatellite below
    assert orb[0, 0, 1] < 0 < orb[0, 5, 1]
    assert np.allclose(orb[0, :, 0], 0.0, atol=1e-12)


def test_time_to_reach_and_slack(run6):
    r = simulate(MAST_6, 600.0, t_end=20000.0, dt_out=10.0, marks=(300.0,))
    t300 = r.time_to_reach(300.0)
    assert 0.0 < t300 < r.t_final
    i = np.searchsorted(r.t, t300)
    assert r.s[i - 1] > 300.0 >= r.s[i]
    assert r.time_to_reach(0.0) == pytest.approx(r.t_final, abs=1e-6)
    assert r.time_to_reach(800.0) is None  # a joint (N = 6: every 200 m) it never reached
    sl = r.slack()
    assert (sl["first_time"] is None) == (r.min_tension >= 0.0)
    r101 = simulate(MAST, 650.0, t_end=2000.0, dt_out=10.0)
    sl = r101.slack()
    # located between output samples: every sample before it has every string pulling
    assert sl["first_time"] is not None and r101.tension[r101.t < sl["first_time"]].min() > 0
