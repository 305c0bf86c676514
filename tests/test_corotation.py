"""The air turning with the Earth (issue 18, ``docs/model.md`` 16.7) against independent closed forms.

The oracles: Gauss's equations of a point mass on a circular orbit under the drag of air that turns
with the Earth, averaged over the orbit (``analysis.orbit_closed_forms.corotating_rates``: the
head wind lowers the decay, the cross-track wind turns the orbit's plane toward the equator); the
energy balance with the drag's inertial work booked; a planar equatorial run that stays planar.
The kernel's forces themselves are checked against their definition in ``test_drag_oracle.py``.
"""
import math

import numpy as np
import pytest

import tetherlib as tl
from tetherlib.analysis import orbit_closed_forms as ocf
from tetherlib.analysis.dumbbell3d import dumbbell_start
from tetherlib.model.declare import OMEGA_EARTH

RHO = 1e-11  # kg/m^3: a dense test air, so that a few orbits show the rates to many digits
# equal ballistic coefficients: the centre of mass then moves as a point mass of that coefficient
DUMBBELL = tl.MAST.with_(n_particles=2, line_density=0.0, gravity="exact", atmosphere="constant",
                         air_density=RHO, area_mother=0.012, area_sub=0.02, area_crawler=0.0)


def _com_elements(r):
    pos, vel = r.inertial()
    m = r.masses[:2]
    cm_r = np.einsum("nic,i->nc", pos[:, :2], m) / m.sum()
    cm_v = np.einsum("nic,i->nc", vel[:, :2], m) / m.sum()
    return ocf.osculating_semi_major_axis(cm_r, cm_v, r.params.mu), ocf.osculating_inclination(cm_r, cm_v)


def _run(p, orbits=4.0):
    T = 2.0 * math.pi / p.mean_motion
    Y = dumbbell_start(p.m_mother, p.m_sub, p.length, 0.0, 0.0)
    return tl.simulate(p, None, initial=(Y, 0), t_end=orbits * T, dt_out=T / 64.0)


@pytest.mark.parametrize("inclination", [0.0, 51.6, 97.0])
def test_decay_and_plane_change_follow_gauss_equations(inclination):
    p = DUMBBELL.with_(inclination=inclination, corotation=True)
    r = _run(p)
    a, inc = _com_elements(r)
    B = p.drag["drag_coefficient"] * 0.02 / p.m_sub
    da, di = ocf.corotating_rates(p, RHO, B)
    # over whole orbits the elements' periodic parts (cos 2u: the wind across the plane) cancel; a
    # least-squares slope would keep a bias of ~0.5 % from them. What is left is second order in
    # the drag (the orbit decays by 7e-5 of its radius over the run): measured 1e-5 - 2e-5
    slope_a = (a[-1] - a[0]) / r.t[-1]
    slope_i = (inc[-1] - inc[0]) / r.t[-1]
    assert slope_a == pytest.approx(da, rel=1e-4), (slope_a, da)
    # the head wind OMEGA r cos i lowers the decay by ~(1 - OMEGA r cos i / v)^2: measured, not assumed
    still = ocf.decay_rate(p, RHO, B)
    if inclination < 90.0:
        assert abs(slope_a) < abs(still) * (1.0 - 0.5 * OMEGA_EARTH * math.cos(math.radians(inclination)) / p.mean_motion)
    if inclination == 0.0:
        assert np.max(np.abs(r.Y[:, :, 2])) == 0.0  # the equatorial wind stays in the plane
        assert abs(slope_i) < 1e-15
    else:
        assert slope_i < 0.0  # the plane turns toward the equator (away from the pole's wind)
        assert slope_i == pytest.approx(di, rel=1e-4), (slope_i, di)
    assert r.energy_drift < 1e-9  # the inertial energy with the drag's inertial work booked
    assert np.all(np.diff(r.drag_work) <= 0.0)  # the air's motion is slow: drag never adds energy


def test_air_at_rest_ignores_the_inclination():
    """Without the rotation the Keplerian orbit's inclination changes nothing in the frame."""
    p = DUMBBELL.with_(n_particles=2)
    r0 = _run(p, 1.0)
    r1 = _run(p.with_(inclination=51.6), 1.0)
    assert np.array_equal(r0.Y, r1.Y)
    rot = _run(p.with_(inclination=51.6, corotation=True), 1.0)
    assert np.max(np.abs(rot.Y[:, :, 2])) > 0.0  # and with it the cross-track wind moves the tether


@pytest.mark.slow  # ~4 s
def test_equatorial_corotation_planar_state_is_the_3d_run():
    p = tl.MAST.with_(n_particles=11, atmosphere="exponential", corotation=True)
    r2 = tl.simulate(p, 600.0, t_end=800.0, dt_out=10.0)
    from tetherlib.model.initial import starting_string, straight_state
    Y = straight_state(p, 600.0)
    k, _ = starting_string(p, 600.0, Y)
    r3 = tl.simulate(p, None, initial=(np.column_stack([Y, np.zeros(Y.shape[0])]), k), t_end=800.0, dt_out=10.0)
    assert np.array_equal(r3.Y[:, :, :2], r2.Y)
    assert np.max(np.abs(r3.Y[:, :, 2])) == 0.0
    still = tl.simulate(p.with_(corotation=False), 600.0, t_end=800.0, dt_out=10.0)
    assert abs(r2.drag_work[-1]) < abs(still.drag_work[-1])  # the head wind is weaker


def test_crawler_on_inclined_orbit_with_j2_and_rotating_air_closes_the_balance():
    """The 101-mass tether with its crawler, J2, MSIS air turning with the Earth at 51.6 deg: the
    drag with J2 (refused before this issue), the energy with the J2 potential and the drag's
    inertial work."""
    p = tl.MAST.with_(gravity="exact", inclination=51.6, j2=True, atmosphere="msis", corotation=True)
    r = tl.simulate(p, 650.0, t_end=1200.0, dt_out=10.0)
    assert r.drag_work[-1] < 0.0
    assert r.energy_drift < 1e-8
    assert r.max_residual < 1e-6
    assert np.max(np.abs(r.Y[:, :, 2])) > 1e-3  # J2 and the cross-track wind move it out of the plane


@pytest.mark.parametrize("changes, words", [
    (dict(corotation=True), "corotation=True is an option of the drag"),
    (dict(atmosphere="constant", air_density=1e-12, corotation=2), "corotation=2 must be True or False"),
])
def test_bad_corotation_is_refused(changes, words):
    with pytest.raises(ValueError, match=words):
        tl.MAST.with_(**changes)


def test_corotation_across_an_inclined_plane_needs_three_columns():
    p = tl.MAST.with_(atmosphere="constant", air_density=1e-12, corotation=True, inclination=51.6)
    with pytest.raises(ValueError, match=r"corotation=True with inclination=51.6 deg needs a 3D state"):
        tl.simulate(p, 600.0, t_end=10.0)
