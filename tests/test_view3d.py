"""The 3D view (``tetherlib.views.view3d``): its traces hold the run's coordinates, the time
slider moves them in the same figure, an invalid setting is named in the widget, and its J2
checkbox and inclination (from the declaration) run the model's J2 run, the inclination alone
changing nothing, as the explorer says."""
from __future__ import annotations

import dataclasses
import html
import math

import numpy as np
import pytest

import tetherlib as tl
from tetherlib.model import declare
from tetherlib.model.initial import turned_state
from tetherlib.model.j2_orbit import secular_node_rate
from tetherlib.views import view3d
from tetherlib.views.explorer import HINT
from tetherlib.views.widgets import param_checkbox

P21 = tl.MAST.with_(n_particles=21)


@pytest.fixture(scope="module")
def run3d():
    return tl.simulate(P21, None, initial=turned_state(P21, 612.0, 0.1, math.radians(10.0)),
                       t_end=1500.0, dt_out=50.0)


def _xyz(trace) -> np.ndarray:
    return np.column_stack([trace.x, trace.y, trace.z])


def test_traces_hold_the_runs_coordinates_and_show_frame_moves_them(run3d):
    P = run3d.positions
    assert P.shape[2] == 3 and np.ptp(P[..., 2]) > 1.0  # really out of the plane
    fig = view3d.tether_figure_3d(run3d, frame=3)
    tether, ends, crawler = (fig.data[view3d.TRACES.index(n)] for n in ("tether", "end bodies", "crawler"))
    np.testing.assert_array_equal(_xyz(tether), P[3, :21])
    np.testing.assert_array_equal(_xyz(ends), P[3, [0, 20]])
    np.testing.assert_array_equal(_xyz(crawler), P[3, 21:22])
    np.testing.assert_array_equal(_xyz(fig.data[view3d.TRACES.index("subsatellite path")]), P[:, 20])
    spans = [fig.layout.scene[a].range[1] - fig.layout.scene[a].range[0] for a in ("xaxis", "yaxis", "zaxis")]
    ratio = fig.layout.scene.aspectratio
    np.testing.assert_allclose([ratio.x, ratio.y, ratio.z], np.array(spans) / max(spans))  # one scale
    assert "radial" in fig.layout.scene.xaxis.title.text and "(m" in fig.layout.scene.xaxis.title.text
    assert "orbit normal" in fig.layout.scene.zaxis.title.text
    for axis, k in zip(("xaxis", "yaxis", "zaxis"), range(3)):  # every body at every time is inside
        lo, hi = fig.layout.scene[axis].range
        assert lo <= P[..., k].min() and P[..., k].max() <= hi
    same = fig.data[0]
    view3d.show_frame(fig, run3d, 10)
    assert fig.data[0] is same
    np.testing.assert_array_equal(_xyz(fig.data[0]), P[10, :21])
    assert not np.array_equal(P[10, :21], P[3, :21])
    assert f"t = {run3d.t[10]:.0f} s" in fig.layout.title.text


def test_explorer_runs_the_turned_start_and_its_slider_moves_the_view():
    e = view3d.out_of_plane_explorer(S0=612.0, N=21, pitch_deg=5.0, roll_deg=10.0, t_end=1500.0, dt_out=50.0)
    r = e.result
    Y0, _ = turned_state(P21, 612.0, math.radians(5.0), math.radians(10.0))
    np.testing.assert_allclose(r.Y[0], Y0, atol=1e-9)
    assert e.time.max == r.t.size - 1 and e.time.value == 0
    fig = e.figure
    np.testing.assert_array_equal(_xyz(fig.data[0]), r.positions[0, :21])
    e.time.value = 20
    assert e.figure is fig
    np.testing.assert_array_equal(_xyz(fig.data[0]), r.positions[20, :21])
    assert e.time_label.value == f"t = {r.t[20]:.0f} s"
    e.controls["N"].value, e.controls["roll"].value = 11, -20.0
    e.run()
    assert e.figure is fig and len(fig.data[0].x) == 11 and e.result.params.n_particles == 11
    assert e.result.positions[0, 0, 2] < 0  # roll toward -Z: the mother below the orbit plane
    assert e.time.value == 0


def test_a_start_on_a_joint_starts_where_the_planar_start_does():
    import tetherlib as tl
    e = view3d.out_of_plane_explorer(S0=600.0, N=21, roll_deg=0.0, t_end=200.0, dt_out=50.0)
    planar = tl.simulate(tl.MAST.with_(n_particles=21), 600.0, t_end=200.0, dt_out=50.0)
    assert e.result is not None and e.result.s[0] == 600.0
    assert e.result.k[0] == planar.k[0]
    assert abs(e.result.s[-1] - planar.s[-1]) < 1e-9


@pytest.mark.parametrize("field, value, words", [
    ("roll", 95.0, ["roll", "95.0", "-80 <= roll <= 80 deg"]),
    ("pitch", math.nan, ["pitch", "nan", "<= pitch <="]),
    ("S0", 1200.0, ["S0", "1200.0", "0 < S0 < L = 1000 m"]),
    ("N", 1, ["N", "1", "2 <= N <= 1001"]),
])
def test_bad_input_is_named_in_the_widget_and_nothing_runs(field, value, words):
    e = view3d.out_of_plane_explorer(t_end=200.0, dt_out=50.0, run=False)
    if field == "N":
        e.controls["N"].options = (1, 21)
    e.controls[field].value = value
    e.run()
    assert e.result is None and e.figure is None
    assert "invalid setting" in e.status.value and "Traceback" not in e.status.value
    text = html.unescape(e.status.value)
    for w in words:
        assert w in text, (w, text)


def test_the_displayed_bundle_is_the_hint():
    e = view3d.out_of_plane_explorer(run=False)
    assert e._repr_mimebundle_()["text/plain"] == HINT


J2_RUN = dict(S0=612.0, N=6, pitch_deg=5.0, roll_deg=10.0, t_end=600.0, dt_out=20.0)


def test_the_j2_checkbox_and_the_inclination_field_come_from_the_declaration(monkeypatch):
    declared = {p.name: p for p in declare.PARAMS}
    box = param_checkbox("j2")
    assert box.value is declared["j2"].default and box.description == declared["j2"].control_label
    assert declared["j2"].help in box.tooltip
    inc = view3d.out_of_plane_explorer(run=False).controls["inclination"]
    assert inc.description == declared["inclination"].control_label == "inclination (deg)"
    assert declared["inclination"].help in inc.tooltip and "[0, 180] deg" in inc.tooltip
    # a new help or label in the declaration reaches the explorer's checkbox: nothing restated
    changed = dataclasses.replace(declared["j2"], help="a new help for J2", label="J2 oblateness")
    monkeypatch.setitem(declare.PARAM, "j2", changed)
    e = view3d.out_of_plane_explorer(run=False, j2=True)
    assert e.controls["j2"].description == "J2 oblateness" and "a new help for J2" in e.controls["j2"].tooltip
    assert e.controls["j2"].value is True


@pytest.mark.parametrize("name, words", [("inclination", ["inclination", "'real'", "j2"]),
                                         ("gravity", ["gravity", "'choice'"]),
                                         ("no_such_field", ["no_such_field", "not a TetherParams field"])])
def test_a_checkbox_for_a_parameter_that_is_not_a_bool_is_refused(name, words):
    with pytest.raises(ValueError) as err:
        param_checkbox(name)
    assert all(w in str(err.value) for w in words), str(err.value)


@pytest.mark.parametrize("value, words", [
    (200.0, ["inclination", "200.0", "0 <= inclination <= 180 deg"]),
    (-0.5, ["inclination", "-0.5", "0 <= inclination <= 180 deg"]),
    (math.inf, ["inclination", "inf", "<= inclination <="]),
])
def test_a_bad_inclination_is_named_in_the_widget_and_nothing_runs(value, words):
    e = view3d.out_of_plane_explorer(t_end=200.0, dt_out=50.0, run=False, j2=True)
    e.controls["inclination"].value = value
    e.run()
    assert e.result is None and e.figure is None and "invalid setting" in e.status.value
    text = html.unescape(e.status.value)
    assert all(w in text for w in words), text
    with pytest.raises(ValueError, match="j2 = 'yes'.*True or False"):
        view3d.check_start(tl.MAST, 600.0, 6, 0.0, 0.0, 51.6, "yes")


def test_a_j2_run_of_the_explorer_is_the_models_j2_run_and_says_so():
    e = view3d.out_of_plane_explorer(**J2_RUN, inclination_deg=51.6, j2=True)
    r = e.result
    assert r.params.j2 and r.params.inclination == 51.6 and r.params.gravity == "exact"
    p = tl.MAST.with_(n_particles=6, inclination=51.6, j2=True)
    direct = tl.simulate(p, None, initial=turned_state(p, 612.0, math.radians(5.0), math.radians(10.0)),
                         t_end=600.0, dt_out=20.0)
    np.testing.assert_array_equal(r.Y, direct.Y)
    rate = math.degrees(secular_node_rate(p.mu, p.semi_major_axis, p.eccentricity, math.radians(51.6),
                                          p.r_earth)) * 86400.0
    text = html.unescape(e.status.value)
    assert "J2 on, inclination 51.6 deg" in text and f"{rate:+.2f} deg/day" in text, text
    assert not e.controls["inclination"].disabled and "J2 on" in html.unescape(e.orbit_note.value)
    # unticked: the same inclination on a Kepler orbit, another out-of-plane motion (J2 moved the
    # bodies' Z by ~0.1 m in these 600 s; the integration's own error is below a micrometre)
    e.controls["j2"].value = False
    assert e.controls["inclination"].disabled and "J2 only" in e.orbit_note.value
    e.run()
    kepler = e.result
    assert not kepler.params.j2 and kepler.params.inclination == 51.6 and "J2" not in e.status.value
    assert np.max(np.abs(kepler.positions[..., 2] - r.positions[..., 2])) > 1e-3


def test_without_j2_the_inclination_gives_the_equatorial_numbers_as_the_ui_says():
    inclined = view3d.out_of_plane_explorer(**J2_RUN, inclination_deg=51.6).result
    equatorial = view3d.out_of_plane_explorer(**J2_RUN).result
    assert inclined.params.inclination == 51.6 and equatorial.params.inclination == 0.0
    assert np.array_equal(inclined.Y, equatorial.Y) and np.array_equal(inclined.t, equatorial.t)
    assert np.array_equal(inclined.tension, equatorial.tension)


def test_j2_brings_the_exact_gravity_and_the_status_says_it_replaced_the_systems():
    e = view3d.out_of_plane_explorer(params=tl.MAST.with_(gravity="linear"), **(J2_RUN | {"t_end": 100.0}),
                                     inclination_deg=97.0, j2=True)
    assert e.result.params.gravity == "exact" and e.result.params.j2
    assert "the system's 'linear' replaced" in html.unescape(e.status.value)
    e.controls["j2"].value = False
    e.run()
    assert e.result.params.gravity == "linear"  # the system's own gravity without J2
