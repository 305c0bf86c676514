"""The driven crawler on the elastic tether: the drive's rows beside the crawler's chord constraint."""
import numpy as np
import pytest

import tetherlib as tl
from tetherlib.model import options as opt


def test_speed_drive_follows_its_profile_and_closes_the_balance():
    # one string (it stays taut): the drive's work is the only source of energy
    for zeta in (0.0, 0.05):
        p = tl.MAST.with_(n_particles=2, line_density=0.0, tether="elastic", damping_ratio=zeta,
                          drive_speed=0.1)
        r = tl.simulate(p, 300.0, rtol=1e-11, atol=1e-9, dt_out=50.0, t_end=2000.0)
        assert r.end == "t_end" and np.max(np.abs(r.s - (300.0 + 0.1 * r.t))) < 1e-9
        assert r.energy_drift < 1e-9
        assert r.drive_work[-1] > 1e3 * r.energy_drift * r.energy_scale  # the drive did work
        assert (r.dissipated[-1] == 0.0) == (zeta == 0.0)


@pytest.mark.slow  # ~6 s
def test_climber_arrives_at_length_over_speed():
    p = tl.MAST_6.with_(tether="elastic", drive_speed=-0.5)
    r = tl.simulate(p, 1000.0, rtol=1e-10, atol=1e-8)
    assert r.end == "mother" and r.t_final == pytest.approx(2000.0, abs=1e-9)
    grid = ~r.is_event
    assert np.max(np.abs(r.s[grid] - (1000.0 - 0.5 * r.t[grid]))) < 1e-8
    assert np.all(r.tension >= 0.0)



# from the subsatellite ~6 s (slow), from the mother ~4 s
@pytest.mark.parametrize("S0, V", [pytest.param(1000.0, -0.3, marks=pytest.mark.slow), (0.0, 0.3)])
def test_a_climber_started_at_rest_on_an_end_body_leaves_it(S0, V):
    # a ramp from rest: the crawler's material coordinate sits on the end to round-off (it read
    # Lc - 1e-14 on the subsatellite's side) and must not count as having arrived there at once
    p = tl.MAST.with_(n_particles=11, tether="elastic", drive_speed=V, drive_ramp=1000.0)
    r = tl.simulate(p, S0, t_end=200.0, dt_out=20.0)
    assert r.end == "t_end"
    moved = abs(r.s[-1] - S0)
    assert moved == pytest.approx(abs(V) * (200.0 - 1000.0 / np.pi * np.sin(np.pi * 200.0 / 1000.0)) / 2, rel=1e-6)

def test_force_drive_with_friction_on_the_elastic_tether():
    p = tl.MAST_6.with_(tether="elastic", drive_force=0.01, friction=0.1, friction_viscous=0.01)
    r = tl.simulate(p, 500.0, t_end=3000.0, rtol=1e-10, atol=1e-8)
    assert r.end == "subsatellite"
    assert r.friction_loss[-1] > 0.0 and r.drive_work[-1] > r.friction_loss[-1]
    assert r.energy_drift < 1e-6


def test_driven_elastic_runs_on_dop853():
    p = tl.MAST_6.with_(tether="elastic", drive_speed=0.2)
    assert opt.check_method(p, None) == "dop853"
    assert opt.check_method(p.with_(drive=None, drive_speed=None), None) == "verlet"
    with pytest.raises(ValueError, match="method='verlet' integrates the free crawler only"):
        tl.simulate(p, 600.0, t_end=10.0, method="verlet")


@pytest.mark.slow  # ~7 s
def test_crossing_keeps_the_material_speed_and_the_balance():
    # the profile prescribes the material coordinate: past joint J the crawler slides along the
    # new string at sdot_p l_new / Lc relative to particle J (l_new its stretched or slack length)
    p = tl.MAST_6.with_(tether="elastic", drive_speed=-0.5)
    r = tl.simulate(p, 1000.0, rtol=1e-11, atol=1e-9, dt_out=50.0)
    assert r.end == "mother" and len(r.crossings) == 4
    N, Lc = p.n_particles, p.string_length
    pos, vel = r.Y[:, :N + 1], r.Y[:, N + 1:2 * N + 2]
    ratios = []
    for c in r.crossings:
        i = np.flatnonzero(r.t == c["t"])[-1]  # the sample after the crossing
        J = c["joint"]
        d = pos[i, J] - pos[i, J - 1]  # descending: the new string ends at J
        ell = np.linalg.norm(d)
        rel = vel[i, N] - vel[i, J]
        assert np.allclose(rel, -0.5 * d / Lc, rtol=0.0, atol=1e-12)
        ratios.append(ell / Lc)
    assert max(abs(x - 1.0) for x in ratios) > 1e-6  # the strings' lengths differ from Lc
    # crossing with the rigid string's speed instead left ~3e-5 of the energy scale unbooked
    assert r.energy_drift < 1e-7


def test_a_runs_own_start_is_a_valid_initial_state():
    # on a stretched string the prescribed material rate V is a slip of V l / Lc along the
    # chord: the start the package builds and the check of a given start agree on it
    p = tl.MAST_6.with_(tether="elastic", drive_speed=0.3)
    r = tl.simulate(p, 300.0, t_end=20.0, dt_out=10.0)
    k = int(r.k[0])
    stretch = r.string_lengths[0, k - 1] / p.string_length
    assert stretch > 1.0 + 1e-9  # stretched, so V l / Lc differs from V beyond the check's 1e-9
    q = tl.simulate(p, None, t_end=20.0, dt_out=10.0, initial=(r.Y[0], k))
    assert np.max(np.abs(q.s - r.s)) < 1e-9
