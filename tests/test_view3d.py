"""The 3D view (``tetherlib.views.view3d``): its traces hold the run's coordinates, the time
slider moves them in the same figure, and an invalid setting is named in the widget."""
from __future__ import annotations

import html
import math

import numpy as np
import pytest

import tetherlib as tl
from tetherlib.model.initial import turned_state
from tetherlib.views import view3d
from tetherlib.views.explorer import HINT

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
