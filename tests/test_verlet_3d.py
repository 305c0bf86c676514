"""The elastic tether's Störmer-Verlet/RATTLE step in three components (issue 18).

References independent of the 3D step: the planar Verlet run (whose numbers are today's, bit for
bit: ``docs/model.md`` 15.9), the error-controlled DOP853 run of the same 3D start, and the energy
balance of the 3D invariants (``model.invariants``), which the step does not compute.
"""
import math

import numpy as np
import pytest

import tetherlib as tl
from tetherlib.model.initial import stretched_state, turned_state


def three_columns(Y):
    return np.concatenate([Y, np.zeros((Y.shape[0], 1))], axis=1)


def tilted(Y, pitch, roll):
    """A planar state (2M, 2) turned rigidly about the origin: by pitch about Z, then by roll out of
    the plane toward +Z (the lengths, the chord and the centre of mass at the origin are kept)."""
    c, s = math.cos(pitch), math.sin(pitch)
    cr, sr = math.cos(roll), math.sin(roll)
    R = np.array([[cr, 0.0, -sr], [0.0, 1.0, 0.0], [sr, 0.0, cr]]) @ np.array([[c, -s, 0.0], [s, c, 0.0],
                                                                                [0.0, 0.0, 1.0]])
    return three_columns(Y) @ R.T


@pytest.mark.slow  # ~4 s
def test_a_planar_start_in_three_columns_is_the_planar_verlet_run():
    # N = 6 to the end body: slack phases (snaps), a crossing and the end event on the 3D path
    p = tl.MAST_6.with_(tether="elastic")
    flat = tl.simulate(p, 650.0)
    r = tl.simulate(p, None, initial=(three_columns(stretched_state(p, 650.0)), int(flat.k[0])))
    assert flat.stats["snaps"] > 0 and flat.n_crossings > 0 and flat.end == "subsatellite"
    assert r.Y.shape[2] == 3 and r.t.size == flat.t.size and r.end == flat.end
    assert np.max(np.abs(r.t - flat.t)) < 1e-9
    assert np.max(np.abs(r.Y[:, :, :2] - flat.Y)) < 1e-9 and np.all(r.Y[:, :, 2] == 0.0)
    assert r.stats["snaps"] == flat.stats["snaps"] and r.stats["steps"] == flat.stats["steps"]


@pytest.mark.slow  # ~10 s
def test_3d_verlet_agrees_with_dop853_while_taut():
    # as the planar test_elastic.test_verlet_agrees_with_dop853_while_taut, on a start turned out of
    # the plane (pitch 0.1, roll 0.15 rad: the strings stay stretched), through the crossing of
    # joint 14 at t = 675.26 s (the first slack string comes 0.3 s later); 1e-6 m on s and the
    # positions as there, 1e-5 s on the crossing's time (1e-6 m at the crawler's 0.14 m/s)
    p = tl.MAST.with_(n_particles=21, tether="elastic")
    start = (tilted(stretched_state(p, 655.0), 0.1, 0.15), 14)
    v = tl.simulate(p, None, t_end=675.5, dt_out=20.0, initial=start, method="verlet")
    d = tl.simulate(p, None, t_end=675.5, dt_out=20.0, initial=start, method="dop853", rtol=1e-10, atol=1e-8)
    assert not v.slack_flags.any() and not d.slack_flags.any()
    assert np.abs(v.Y[:, :p.n_particles, 2]).max() > 50.0  # out of the plane
    assert v.n_crossings == d.n_crossings == 1 and v.crossings["joint"][0] == d.crossings["joint"][0] == 14
    assert abs(v.crossings["t"][0] - d.crossings["t"][0]) < 1e-5
    gv, gd = ~v.is_event, ~d.is_event  # the samples on the output grid (not the crossing's)
    assert np.array_equal(v.t[gv], d.t[gd])
    assert np.max(np.abs(v.s[gv] - d.s[gd])) < 1e-6
    assert np.max(np.abs(v.positions[gv] - d.positions[gd])) < 1e-6
    assert v.energy_drift < 1e-8 and d.energy_drift < 1e-8


@pytest.mark.slow  # ~13 s for both
@pytest.mark.parametrize("zeta", [0.0, 0.05])
def test_3d_verlet_closes_the_energy_balance_through_slack_phases(zeta):
    # the turned rigid start has every string at Lc: slack at once, then snaps (an undamped tether
    # rings taut and slack tens of thousands of times); the planar bound of test_verlet_switches
    p = tl.MAST.with_(n_particles=21, tether="elastic", axial_stiffness=2e4, damping_ratio=zeta)
    n = p.mean_motion
    Y0, k0 = turned_state(tl.MAST.with_(n_particles=21), 655.0, 0.1, 0.2, 0.3 * n, -0.2 * n)
    r = tl.simulate(p, None, t_end=600.0, dt_out=10.0, initial=(Y0, k0), method="verlet")
    M = p.n_particles + 1
    assert r.Y.shape[2] == 3 and np.max(np.abs(r.Y[:, :M, 2])) > 100.0
    assert r.slack_flags.any() and r.stats["snaps"] > 0
    assert np.all(r.tension >= 0.0) and np.max(r.residual) < 1e-6
    assert r.energy_drift < 1e-6
    if zeta == 0.0:
        assert np.all(r.dissipated == 0.0)
        assert np.max(np.abs(r.energy - r.energy[0])) < 1e-6 * r.energy_scale
    else:
        assert r.dissipated[-1] > 1e-9 * r.energy_scale
