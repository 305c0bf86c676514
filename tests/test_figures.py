"""Figures draw exactly the data of the result, state their x stretch, and are written to disk.

The notebooks' images are not compared by nbval, so the drawn data is checked here against the
result arrays, on short runs. Legibility and colours: tests/test_views_style.py.
"""
import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402

import tetherlib as tl  # noqa: E402
import tetherlib.views as tv  # noqa: E402
from tetherlib.analysis import paper as cmp  # noqa: E402


@pytest.fixture(scope="module")
def short():
    """11 particles, crawler below the neutral point, 400 s: the tether starts to bend."""
    return tl.simulate(tl.MAST.with_(n_particles=11), S0=700.0, t_end=400.0, dt_out=20.0)


@pytest.fixture(scope="module")
def six():
    """The six-mass model at S0 = 650 m, to the crawler's arrival (cheap: one crossing)."""
    return tl.simulate(tl.MAST_6, S0=650.0, t_end=20000.0, dt_out=10.0)


def _by_gid(fig, gid):
    found = [a for ax in fig.axes for a in ax.lines if a.get_gid() == gid]
    assert len(found) == 1, gid
    return found[0]


def test_stroboscopic_draws_every_particle_at_evenly_spaced_times(short):
    n_frames = 5
    fig = tv.stroboscopic(short, n_frames=n_frames, stretch=50.0)
    idx = tv.snapshot_indices(short, n_frames)
    targets = np.linspace(0.0, short.t_final, n_frames)
    assert np.all(np.abs(short.t[idx] - targets) <= 20.0 + 1e-9)
    assert idx[-1] == short.t.size - 1
    N = short.params.n_particles
    for i in idx:
        line = _by_gid(fig, f"tether-{i}")
        np.testing.assert_array_equal(line.get_xdata(), short.orbiting[i, :N, 0])
        np.testing.assert_array_equal(line.get_ydata(), short.orbiting[i, :N, 1])
        np.testing.assert_array_equal(np.ravel(_by_gid(fig, f"crawler-{i}").get_xydata()), short.orbiting[i, N])
        np.testing.assert_array_equal(np.ravel(_by_gid(fig, f"mother-{i}").get_xydata()), short.orbiting[i, 0])
        np.testing.assert_array_equal(np.ravel(_by_gid(fig, f"subsatellite-{i}").get_xydata()),
                                      short.orbiting[i, N - 1])
    ax = fig.axes[0]
    assert "×50" in ax.get_xlabel()
    assert ax.yaxis_inverted()  # z toward the Earth drawn downward: mother on top
    assert ax.get_aspect() == pytest.approx(1.0 / 50.0)
    plt.close(fig)


def test_trajectories_draw_the_three_bodies_tracks(six):
    fig = tv.trajectories(six)
    stretch = tv.x_stretch(six, bodies=tv.BODIES)
    for b in tv.BODIES:
        np.testing.assert_array_equal(_by_gid(fig, f"track-{b}").get_xydata(), six.body(b))
    marks = tv.time_marks(six.t_final)
    dots = _by_gid(fig, "marks-crawler").get_xydata()
    np.testing.assert_array_equal(dots, six.body("crawler")[np.searchsorted(six.t, marks)])
    assert f"×{stretch:g}" in fig.axes[0].get_xlabel()
    # the time labels name marks that exist, the first one (0 s) always
    labels = [t.get_text() for t in fig.axes[0].texts]
    assert labels[0] == "0 s" and set(labels) <= {f"{m:.0f} s" for m in marks}
    plt.close(fig)


def test_compare_uses_common_axes_stretch_and_marks(six, short):
    fig = tv.compare_trajectories({"a": six, "b": short})
    a, b = fig.axes[:2]
    assert a.get_xlim() == b.get_xlim() and a.get_ylim() == b.get_ylim()
    assert a.get_xlabel() == b.get_xlabel()
    for ax, run in ((a, six), (b, short)):
        (track,) = [ln for ln in ax.lines if ln.get_gid() == "track-crawler"]
        np.testing.assert_array_equal(track.get_xydata(), run.body("crawler"))
    with pytest.raises(ValueError, match="results"):
        tv.compare_trajectories({})
    plt.close(fig)


def test_arc_length_curve_is_the_result_s(six, short):
    fig = tv.arc_length({"six": six, "short": short})
    np.testing.assert_array_equal(_by_gid(fig, "s-six").get_ydata(), six.s)
    np.testing.assert_array_equal(_by_gid(fig, "s-short").get_xdata(), short.t)
    plt.close(fig)


def test_study_trajectories_and_tension_map_draw_the_result(six, short):
    fig = tv.plot_trajectories({"six": six, "short": short})
    for i, run in enumerate((six, short)):
        for b in tv.BODIES:
            np.testing.assert_array_equal(_by_gid(fig, f"track-{b}-{i}").get_xydata(), run.body(b))
    fig2 = tv.plot_tension_map(six)
    np.testing.assert_array_equal(_by_gid(fig2, "track-crawler").get_ydata(), six.s)
    mesh = fig2.axes[0].collections[0]
    lim = float(np.percentile(np.abs(six.tension), 99.5))
    keep = ~six.is_event  # event samples sit at joint crossings, off the uniform grid
    np.testing.assert_array_equal(np.ravel(mesh.get_array()), np.clip(six.tension[keep].T, -lim, lim).ravel())
    plt.close("all")


def test_x_stretch_is_round_and_validated(six):
    f = tv.x_stretch(six)
    mant = f / 10 ** np.floor(np.log10(f))
    assert mant in (1.0, 2.0, 5.0)
    xs, zs = six.orbiting[..., 0], six.orbiting[..., 1]
    # the drawn width (stretched x extent) does not exceed the z extent, and is within a factor 2.5 of it
    assert f * np.ptp(xs) <= np.ptp(zs) * (1 + 1e-12)
    assert f * np.ptp(xs) > np.ptp(zs) / 2.5
    with pytest.raises(ValueError, match="target"):
        tv.x_stretch(six, target=0.0)
    with pytest.raises(ValueError, match="n_frames"):
        tv.snapshot_indices(six, 1)


def test_figures_are_written(tmp_path, short):
    path = tv.save_figure(tv.overview(short), tmp_path / "sub" / "overview.png")
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    gif = tv.write_animation(short, tmp_path / "a.gif", n_frames=3)
    assert gif.read_bytes()[:6] in (b"GIF89a", b"GIF87a")
    with pytest.raises(ValueError, match="gif"):
        tv.write_animation(short, tmp_path / "a.mp4")
    assert not (tmp_path / "a.mp4").exists()
    plt.close("all")


def test_motion_summary_coriolis_and_approach(six):
    m = cmp.motion_summary(six)
    # S0 = 650 m is below the neutral point: the crawler sinks, and Coriolis (Y'' = -2n X') sends it to +x
    assert m["crawler_moves"] == "down" and m["x_early"]["crawler"] > 0 and m["coriolis_ok"]
    t = six.time_within(100.0)
    i = np.searchsorted(six.t, t)
    # located on the dense output between the two samples that bracket s = L - 100 m
    assert six.s[i - 1] < 900.0 <= six.s[i]
    assert six.t[i - 1] <= t <= six.t[i]
    assert six.time_to_reach(1000.0) == six.t_final  # the arrival
    table = cmp.figure_table(six, "fig4")
    assert "subsatellite" in table and "604.2 m" in table
    stable = cmp.figure_table(six, "fig4", stable=True)
    assert "sensitivity" in stable
    with pytest.raises(ValueError, match="figure"):
        cmp.figure_table(six, "fig9")
