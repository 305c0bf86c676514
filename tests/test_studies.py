"""Closed forms and run checks against physics (not against our own outputs)."""
import math

import numpy as np
import pytest

import tetherlib as tl
from tetherlib.analysis import checks as rc
from tetherlib.analysis import closed_forms as st


@pytest.mark.parametrize("N", [2, 6])
def test_libration_is_sqrt3_n(N):
    p = tl.MAST.with_(n_particles=N, gravity="linear")
    t, ang = st.libration_run(p, 0.02, 20000.0)
    assert st.oscillation_frequency(t, ang) == pytest.approx(st.libration_frequency(p, 0.02), rel=1e-6)
    assert st.libration_frequency(p) == pytest.approx(math.sqrt(3.0) * p.mean_motion)


def test_equilibrium_tensions_match_simulation():
    p = tl.MAST_6.with_(gravity="linear")
    r = tl.simulate(p, None, t_end=10.0)
    T = st.equilibrium_tensions(p)
    assert np.allclose(r.tension[0], T, rtol=1e-10)
    # the sum over the bottom body alone: 3 n^2 m_sub z_sub
    z = r.Y[0, :6, 0]
    assert T[-1] == pytest.approx(3 * p.mean_motion**2 * p.m_sub * -z[-1])


def test_escape_law_and_arrival_consistent():
    p = tl.MAST
    t = st.escape_arrival_time(p, 590.0)[0]
    assert st.escape_law(p, 590.0, t) == pytest.approx(0.0, abs=1e-6)  # reaches the mother
    t2 = st.escape_arrival_time(p, 650.0)[0]
    assert st.escape_law(p, 650.0, t2) == pytest.approx(p.length, rel=1e-9)
    # sensitivity = derivative of the arrival time
    h = 1e-4
    fd = (st.escape_arrival_time(p, 590.0 + h)[0] - st.escape_arrival_time(p, 590.0 - h)[0]) / (2 * h)
    assert abs(fd) == pytest.approx(st.escape_sensitivity(p, 590.0)[0], rel=1e-5)


def test_rigid_rod_radial_equals_closed_form():
    p = tl.MAST
    d = st.rigid_rod_transit(p, 590.0, librate=False)
    assert d["end"] == "mother"
    assert d["arrival_time"] == pytest.approx(st.escape_arrival_time(p, 590.0)[0], rel=1e-6)
    lib = st.rigid_rod_transit(p, 590.0)
    assert lib["theta"].min() < 0.0  # a rising crawler makes the rod lag (Coriolis)


def test_early_escape_follows_cosh_law():
    # to leading order in t the flexible tether follows the rigid law (initial acceleration 3 n^2 d0);
    # the flexible correction appears at higher order and is small over the first 200 s
    r = tl.simulate(tl.MAST_6.with_(gravity="linear"), 590.0, t_end=200.0)
    law = st.escape_law(r.params, 590.0, r.t)
    d0 = r.neutral_point - 590.0
    assert np.max(np.abs(r.s - law)) < 2e-3 * d0
    assert np.max(np.abs(r.s - law)) < 0.05 * np.max(np.abs(law - 590.0))


def test_dense_agreement_and_eq12():
    r = tl.simulate(tl.MAST_6, 600.0)
    a = rc.dense_agreement(r, 5)
    assert a["acc"] < 1e-8 and a["lam"] < 1e-8
    e = rc.eq12_check(r)
    assert e["corrected_rel_error"] < 1e-9 and e["literal_rel_error"] > 0.5


def test_crossing_summary_elastic_conserves():
    r = tl.simulate(tl.MAST_6, 600.0)
    c = rc.crossing_summary(r)
    assert c["n"] == r.n_crossings and c["max_abs_dE"] < 1e-9 and c["max_dp"] < 1e-10


def test_slack_summary_taut_start():
    r = tl.simulate(tl.MAST_6, 600.0)
    s = rc.slack_summary(r)
    assert s["first_push_time"] is None and s["min_tension"] > 0.0


def test_bad_inputs():
    with pytest.raises(ValueError, match="theta0"):
        st.libration_run(tl.MAST_6, 2.0)
    with pytest.raises(ValueError, match="t_end"):
        st.rigid_rod_transit(tl.MAST_6, 600.0, t_end=-1.0)
    with pytest.raises(ValueError, match="zero crossings"):
        st.oscillation_frequency(np.arange(3.0), np.ones(3))


def test_study_plots_return_figures_and_keep_rcparams():
    import matplotlib
    import matplotlib.pyplot as plt
    from matplotlib.figure import Figure

    from tetherlib.views import study_figures as sp
    from tetherlib.analysis.sweeps import sweep

    before = dict(matplotlib.rcParams)
    r = tl.simulate(tl.MAST_6, 600.0)
    tab = rc.tolerance_study(tl.MAST_6, 600.0, (1e-8, 1e-10))
    table = sweep([{"n_particles": 6, "S0": 590.0}, {"n_particles": 6, "S0": 610.0, "lumping": "conserve"}],
                  out=None, executor="serial", progress=False)
    t, ang = st.libration_run(tl.MAST_6.with_(gravity="linear"), 0.02, 8000.0)
    figs = [sp.plot_invariant_drifts({"a": r}), sp.plot_libration(t, ang, 1.0, 1.0), sp.plot_tolerance(tab),
            sp.plot_crossing_maps({"a": r}), sp.plot_trajectories({"a": r}),
            sp.plot_convergence(rc.convergence_table(table)),
            sp.plot_transit_sweep(table, {"c": (np.array([590.0]), np.array([1.0]))}, paper_time=4816.0),
            sp.plot_tension_map(r), sp.plot_escape({"a": r}, {"law": (r.t, r.s)})]
    assert all(isinstance(f, Figure) for f in figs)
    fig, ax = plt.subplots()
    assert sp.plot_trajectories({"a": r}, ax=ax) is fig
    assert dict(matplotlib.rcParams) == before
    plt.close("all")
