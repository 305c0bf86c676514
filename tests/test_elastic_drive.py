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


def test_climber_arrives_at_length_over_speed():
    p = tl.MAST_6.with_(tether="elastic", drive_speed=-0.5)
    r = tl.simulate(p, 1000.0, rtol=1e-10, atol=1e-8)
    assert r.end == "mother" and r.t_final == pytest.approx(2000.0, abs=1e-9)
    grid = ~r.is_event
    assert np.max(np.abs(r.s[grid] - (1000.0 - 0.5 * r.t[grid]))) < 1e-8
    assert np.all(r.tension >= 0.0)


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
