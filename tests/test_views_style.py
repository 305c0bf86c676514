"""Every figure kind is legible at notebook size and speaks one colour language.

Each kind is drawn on real (short) runs with the user's default font size set to 6 pt, so that
only sizes the figure sets itself count: no text below 9 pt, no two texts overlapping, at most
10 in wide at 100 dpi (shown unscaled in a notebook), the bodies in the same three colours in
every kind, rcParams untouched. Every public figure function of ``tetherlib.views`` is drawn,
and every artist it draws lies inside the canvas (the saved PNG) and inside the figure's tight
bounding box (what a notebook's inline image is cropped to, ``bbox_inches="tight"``).
"""
import inspect
import itertools
import math

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402
from matplotlib.axis import Axis, Tick  # noqa: E402
from matplotlib.colors import to_hex  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402
from matplotlib.text import Text  # noqa: E402
from matplotlib.transforms import Bbox  # noqa: E402

import tetherlib as tl  # noqa: E402
import tetherlib.views as tv  # noqa: E402
from tetherlib.analysis import checks as rc  # noqa: E402
from tetherlib.analysis import climber as cl  # noqa: E402
from tetherlib.analysis import climber_study as cs  # noqa: E402
from tetherlib.analysis import elastic as el  # noqa: E402
from tetherlib.analysis import closed_forms as st  # noqa: E402
from tetherlib.analysis.sweeps import sweep  # noqa: E402
from tetherlib.views import climber_figures as cf  # noqa: E402
from tetherlib.analysis import ensemble as ens  # noqa: E402
from tetherlib.analysis import orbit_closed_forms as ocf  # noqa: E402
from tetherlib.analysis import orbit_study as ost  # noqa: E402
from tetherlib.analysis.ensemble_summary import summarise  # noqa: E402
from tetherlib.analysis import out_of_plane as oop  # noqa: E402
from tetherlib.views import elastic_figures, late_phase_figures, orbit_figures, paper_figures, study_figures  # noqa: E402
from tetherlib.views import libration_figures, projection_figures  # noqa: E402

#: ~45 s: every figure kind drawn on real runs (make test-slow)
pytestmark = pytest.mark.slow

#: the modules of the public figure functions (each returns a Figure)
FIGURE_MODULES = (paper_figures, study_figures, elastic_figures, cf, late_phase_figures, orbit_figures,
                  projection_figures, libration_figures)


@pytest.fixture(scope="module")
def runs():
    """Runs whose figures are crowded enough to matter: many crossings, a failed map, three Ns."""
    r21 = tl.simulate(tl.MAST.with_(n_particles=21), 600.0)
    r6 = tl.simulate(tl.MAST_6, 650.0)
    plastic, _ = rc.simulate_or_partial(tl.MAST.with_(n_particles=21, crossing="plastic"), 600.0)
    paper, _ = rc.simulate_or_partial(tl.MAST_6.with_(crossing="paper"), 600.0, max_steps=200000)
    return {"N = 21": r21, "N = 6": r6, "plastic": plastic, "paper": paper}


@pytest.fixture(scope="module")
def kinds(runs):
    """Every figure kind of tetherlib.views, as name -> callable drawing it."""
    r21, r6 = runs["N = 21"], runs["N = 6"]
    table = sweep([{"n_particles": n, "S0": s, "lumping": lump} for n in (6, 11) for s in (590.0, 610.0)
                   for lump in ("paper", "conserve")], out=None, executor="serial", progress=False)
    tol = rc.tolerance_study(tl.MAST_6, 600.0, (1e-8, 1e-10))
    t, ang = st.libration_run(tl.MAST_6.with_(gravity="linear"), 0.02, 6000.0)
    s = np.linspace(560.0, 640.0, 50)
    curves = {"rigid radial, N = 6": (s, st.escape_arrival_time(tl.MAST_6, s))}
    e6 = tl.simulate(tl.MAST_6.with_(tether="elastic"), 600.0)
    limit = el.rigid_limit(tl.MAST_6.with_(tether="elastic"), 650.0, [1e3, 1e4, 1e5, 1e6], t_end=300.0)
    vs_ea = {"N = 6, S0 = 650 m": np.array([(1e4, 1440.1), (1e5, 1440.2)],
                                           dtype=[("EA", "f8"), ("t_within_100m", "f8")])}
    twins = {"rigid": el.twin_divergence(tl.MAST_6, 650.0, t_end=300.0)}
    climb, climbs = cs.transit_table(tl.MAST.with_(n_particles=2), [0.5], directions=(True,))
    transit = climbs[(True, 0.5)]
    legs, start = cs.transit_legs(tl.MAST.with_(n_particles=2), 0.5)
    t_c, th_c, _ = cl.legs_closed_form(legs, start)
    members = {f"slack, S0 = {s0:g} m": ens.ensemble(tl.MAST_6.with_(tether="slack"), s0, 3, 1.0, t_end=4000.0,
                                                     executor="serial", progress=False) for s0 in (600.0, 650.0)}
    by_e = [(e, summarise(ens.ensemble(tl.MAST_6.with_(tether="slack", restitution=e), 650.0, 2, 1.0, t_end=4000.0,
                                       executor="serial", progress=False))) for e in (0.5, 1.0)]
    # the orbit as it is (notebook 16), on the cheapest real runs: dumbbells over a quarter orbit,
    # N = 6 tethers in NRLMSIS air over one libration period (tilt) or a few hundred seconds
    librations = [ost.eccentric_libration(e, orbits=0.25) for e in (0.01, 0.1)]
    h_curve = np.linspace(300e3, 600e3, 4)
    closed = {f"F10.7 = {f:g}": ost.closed_form_curve(tl.MAST_6, h_curve, f) for f in (70.0, 250.0)}
    tilts, tilt_runs = ost.tilt_table(tl.MAST_6, [400e3, 500e3], [250.0], periods=1)
    shapes = {f"{h / 1e3:.0f} km, F10.7 = {f:g}": (r, tilts[tilts["altitude"] == h]["closed_form"][0])
              for (h, f), r in tilt_runs.items()}
    air = ost.msis(tl.MAST_6, tl.MAST_6.altitude, 150.0)
    _, crawler_runs = ost.crawler_table([(S0, p) for S0 in (600.0, 650.0) for p in (tl.MAST_6, air)], t_end=300.0)
    decays = {"S0 = 650 m, drag": ost.decay(crawler_runs[(650.0, True)], t_max=200.0,
                                            tilt=ost.drag_tilt_line(air).theta),
              "S0 = 650 m, no drag": ost.decay(crawler_runs[(650.0, False)])}
    eccentric = air.with_(eccentricity=0.01)  # the orbit explorer's run (N = 6, 400 km, F10.7 = 150)
    orbit_run = tl.simulate(eccentric, None, t_end=600.0, dt_out=10.0)
    orbit_classical = (orbit_run.t, ocf.eccentric_pitch(orbit_run.reference_orbit()[:, 4], eccentric.eccentricity))
    orbit_tilt = ost.drag_tilt_line(eccentric.with_(eccentricity=0.0)).theta
    # out of the plane (notebook 17): N = 6 runs rolled 0 and 20 deg, dumbbells over a quarter orbit
    rolled = {f"roll {d:g}°": tl.simulate(tl.MAST_6, None, initial=oop.rolled_start(tl.MAST_6, 650.0, math.radians(d)),
                                          t_end=600.0) for d in (0.0, 20.0)}
    dumbbells = {"roll 20°": oop.dumbbell_check(tl.MAST, 0.0, math.radians(20.0), orbits=0.25),
                 "pitch 0.2, roll 0.3 rad": oop.dumbbell_check(tl.MAST, 0.2, 0.3, orbits=0.25)}
    return {
        "projections": lambda: projection_figures.plot_projections(rolled),
        "dumbbell_angles": lambda: projection_figures.plot_dumbbell_angles(dumbbells),
        "roll_transit": lambda: projection_figures.plot_roll_transit(rolled),
        "chord_angles": lambda: libration_figures.plot_chord_angles(
            {"roll 0°": rolled["roll 0°"], "roll 20°, twice": [rolled["roll 20°"], rolled["roll 20°"]]},
            marks={"docked": 600.0}),
        "eccentric_libration": lambda: orbit_figures.plot_eccentric_libration(librations),
        "tilt_vs_altitude": lambda: orbit_figures.plot_tilt_vs_altitude(h_curve, closed, tilts),
        "tether_shapes": lambda: orbit_figures.plot_tether_shapes(shapes),
        "crawler_drag": lambda: orbit_figures.plot_crawler_drag(crawler_runs),
        "decay": lambda: orbit_figures.plot_decay(decays, fit_until={"S0 = 650 m, drag": 200.0}),
        "orbit_run": lambda: orbit_figures.plot_orbit_run(orbit_run, orbit_classical, orbit_tilt),
        "arrival_cdfs": lambda: tv.plot_arrival_cdfs(members),
        "quantiles_vs": lambda: tv.plot_quantiles_vs({"N = 6": by_e}, "restitution e"),
        "pitch_histories": lambda: cf.plot_pitch_histories({"V = 0.5 m/s": transit["runs"]},
                                                           {"V = 0.5 m/s": (t_c, th_c)}),
        "libration_vs_speed": lambda: cf.plot_libration_vs_speed(
            {"rigid closed form": (np.array([0.4, 0.5]), np.array([0.2, 0.27]))},
            {"N = 2": (climb["speed"], climb["amplitude"])}, 3206.0, 1000.0, 1000.0),
        "pause": lambda: cf.plot_pause(transit["runs"], transit["runs"], {"plain": (t_c, th_c)},
                                       {"plain": transit["free"]}),
        "climb": lambda: cf.plot_climb(transit["runs"], (t_c, th_c)),
        "slack_map": lambda: tv.plot_slack_map(e6),
        "energy_budget": lambda: tv.plot_energy_budget(e6),
        "rigid_limit": lambda: tv.plot_rigid_limit(limit),
        "times_vs_EA": lambda: tv.plot_times_vs_EA(vs_ea, rigid={"N = 6, S0 = 650 m": 1439.9}),
        "divergence": lambda: tv.plot_divergence(twins),
        "stroboscopic": lambda: tv.stroboscopic(r21),
        "trajectories": lambda: tv.trajectories(r21),
        "compare_trajectories": lambda: tv.compare_trajectories({"N = 21": r21, "N = 6": r6}),
        "arc_length": lambda: tv.arc_length(runs),
        "overview": lambda: tv.overview(r21),
        "invariant_drifts": lambda: tv.plot_invariant_drifts(runs),
        "libration": lambda: tv.plot_libration(t, ang, 1.959e-3, 1.959e-3),
        "tolerance": lambda: tv.plot_tolerance(tol),
        "crossing_maps": lambda: tv.plot_crossing_maps(runs, title="N = 21, S0 = 600 m"),
        "study_trajectories": lambda: tv.plot_trajectories(runs),
        "convergence": lambda: tv.plot_convergence(rc.convergence_table(table, "t_within_100m"), "t_within_100m"),
        "transit_sweep": lambda: tv.plot_transit_sweep(table, curves, curves, paper_time=4816.0,
                                                       neutral={6: tl.MAST_6.neutral_point}),
        "tension_map": lambda: tv.plot_tension_map(r21),
        "escape": lambda: tv.PLOTS["escape"](r21),
        "explorer_crossings": lambda: tv.PLOTS["crossings"](runs["paper"]),
    }


@pytest.fixture(scope="module")
def drawn(kinds):
    """Each kind drawn once under a 6 pt default font (the figure must set its own sizes)."""
    before = dict(matplotlib.rcParams)
    figs = {}
    with matplotlib.rc_context({"font.size": 6.0, "figure.max_open_warning": 0}):  # all kept open
        for name, draw in kinds.items():
            fig = draw()
            fig.canvas.draw()
            figs[name] = fig
    yield figs, before
    plt.close("all")


def _texts(fig):
    """The texts a reader sees: tick labels only of ticks inside the view (others are not drawn)."""
    def shown(t):
        return t.get_visible() and t.get_text().strip()

    ticks, texts = set(), []
    for ax in fig.axes:
        for axis in (ax.xaxis, ax.yaxis):
            scale = axis.get_transform()  # compare in the scale's coordinates (log: decades)
            lo, hi = sorted(scale.transform(np.asarray(axis.get_view_interval(), float)))
            eps = 1e-9 * (hi - lo)
            for tick in axis.get_major_ticks() + axis.get_minor_ticks():
                ticks.update((id(tick.label1), id(tick.label2)))
                with np.errstate(divide="ignore", invalid="ignore"):
                    loc = scale.transform(np.array([tick.get_loc()], float))[0]
                texts += [t for t in (tick.label1, tick.label2) if shown(t) and lo - eps <= loc <= hi + eps]
    return texts + [t for t in fig.findobj(Text) if id(t) not in ticks and shown(t)]


def test_every_kind_is_drawn_and_rcparams_are_untouched(drawn, kinds):
    figs, before = drawn
    assert set(figs) == set(kinds)
    assert dict(matplotlib.rcParams) == before


def test_no_text_below_9_pt(drawn):
    small = {name: sorted({(round(t.get_fontsize(), 1), t.get_text()[:30]) for t in _texts(fig)
                           if t.get_fontsize() < tv.style.MIN_FONT})
             for name, fig in drawn[0].items()}
    assert not any(small.values()), {k: v for k, v in small.items() if v}
    assert all(len(_texts(fig)) > 10 for fig in drawn[0].values())  # tick labels, labels, titles were found


def test_no_two_texts_overlap(drawn):
    overlaps = {}
    for name, fig in drawn[0].items():
        renderer = fig.canvas.get_renderer()
        with np.errstate(invalid="ignore"):  # a colour bar's end ticks can have a NaN extent: skipped
            boxes = [(t.get_text()[:25], t.get_window_extent(renderer).expanded(0.98, 0.9)) for t in _texts(fig)]
        boxes = [(text, box) for text, box in boxes if np.all(np.isfinite(box.get_points()))]
        hits = [(a, b) for (a, ba), (b, bb) in itertools.combinations(boxes, 2) if ba.overlaps(bb)]
        if hits:
            overlaps[name] = hits[:5]
    assert not overlaps, overlaps


def test_no_text_is_cut_by_the_figure_edge(drawn):
    cut = {}
    for name, fig in drawn[0].items():
        renderer = fig.canvas.get_renderer()
        w, h = fig.canvas.get_width_height()
        with np.errstate(invalid="ignore"):
            boxes = [(t.get_text()[:25], t.get_window_extent(renderer)) for t in _texts(fig)]
        out = [text for text, b in boxes if np.all(np.isfinite(b.get_points()))
               and (b.x0 < -0.5 or b.y0 < -0.5 or b.x1 > w + 0.5 or b.y1 > h + 0.5)]
        if out:
            cut[name] = out[:5]
    assert not cut, cut


def test_sizes_show_unscaled_and_large_enough(drawn):
    for name, fig in drawn[0].items():
        w, h = fig.get_size_inches()
        assert fig.dpi == tv.style.DPI, name
        assert w <= 10.0 + 1e-9, (name, w)  # a notebook shows up to ~1000 px without scaling
        assert w * fig.dpi >= 640 and h * fig.dpi >= 450, (name, w, h)  # not the old 512 x 320 px


def test_one_colour_per_body_in_every_kind(drawn):
    seen = {b: set() for b in tv.BODIES}
    kinds_with = {b: set() for b in tv.BODIES}
    for name, fig in drawn[0].items():
        for ax in fig.axes:
            for line in ax.lines:
                gid = line.get_gid() or ""
                for b in tv.BODIES:
                    if gid.startswith((f"track-{b}", f"marks-{b}", f"{b}-")):
                        seen[b].add(to_hex(line.get_color()))
                        kinds_with[b].add(name)
    for b in tv.BODIES:
        assert seen[b] == {to_hex(tv.BODY_COLORS[b])}, (b, seen[b])
    # the body colours are checked in the picture, trajectory and study kinds alike
    assert {"stroboscopic", "trajectories", "overview", "study_trajectories"} <= kinds_with["mother"]
    assert "tension_map" in kinds_with["crawler"]
    # and no run colour can be mistaken for a body
    assert not {to_hex(c) for c in tv.RUN_COLORS} & {to_hex(c) for c in tv.BODY_COLORS.values()}


def test_plot_functions_draw_into_given_axes(runs):
    r = runs["N = 6"]
    for draw in (lambda ax: tv.trajectories(r, ax=ax), lambda ax: tv.arc_length(r, ax=ax),
                 lambda ax: tv.plot_tension_map(r, ax=ax), lambda ax: tv.plot_trajectories({"a": r}, ax=ax)):
        # the module's figures stay open for the other checks: no open-figure warning for them
        with matplotlib.rc_context({"figure.max_open_warning": 0}):
            fig, ax = plt.subplots()
        assert draw(ax) is fig
        plt.close(fig)


# -- every artist inside the picture ----------------------------------------------------------------
def _public_figure_functions() -> dict:
    return {f"{m.__name__.rsplit('.', 1)[1]}.{name}": f for m in FIGURE_MODULES
            for name, f in vars(m).items()
            if inspect.isfunction(f) and f.__module__ == m.__name__ and not name.startswith("_")}


def test_every_public_figure_function_is_drawn_here(drawn, kinds):
    """Each public figure function is called by some kind (found by wrapping it while drawing)."""
    called = set()
    functions = _public_figure_functions()
    assert len(functions) >= 23
    patches = []
    for qual, f in functions.items():
        module = next(m for m in FIGURE_MODULES if m.__name__.endswith(qual.split(".")[0]))

        def wrapper(*a, _f=f, _q=qual, **kw):
            called.add(_q)
            return _f(*a, **kw)
        patches.append((module, f.__name__, f))
        setattr(module, f.__name__, wrapper)
        if getattr(tv, f.__name__, None) is f:
            patches.append((tv, f.__name__, f))
            setattr(tv, f.__name__, wrapper)
    try:
        with matplotlib.rc_context({"figure.max_open_warning": 0}):
            for draw in kinds.values():
                fig = draw()
                assert isinstance(fig, Figure)
                plt.close(fig)
    finally:
        for module, name, f in patches:
            setattr(module, name, f)
    assert called == set(functions), sorted(set(functions) - called)


def _drawn_artists(artist):
    """The visible artists of a figure as they are drawn: ticks and grid lines only within the
    view (an axis' extent counts the ticks it draws), nothing inside an invisible container."""
    for child in artist.get_children():
        if not child.get_visible() or isinstance(child, Tick):
            continue
        if isinstance(child, Axis):
            yield child  # its tight bbox: the ticks and tick labels drawn, and its label
            continue
        yield child
        yield from _drawn_artists(child)


def _extent(artist, renderer):
    """Pixel extent of what ``artist`` paints (clipped to its clip box), or None if nothing."""
    if isinstance(artist, Axis):
        box = artist.get_tightbbox(renderer)
    elif isinstance(artist, Text) and not artist.get_text().strip():
        return None
    else:
        try:
            box = artist.get_window_extent(renderer)
        except (TypeError, AttributeError, NotImplementedError):
            return None
    if box is None or not np.all(np.isfinite(box.get_points())) or (box.width <= 0 and box.height <= 0):
        return None
    clip = artist.get_clip_box() if artist.get_clip_on() else None
    if clip is not None:
        box = Bbox.intersection(box, clip)
    return box


def _outside(box, frame, tol=1.0) -> bool:
    return box.x0 < frame.x0 - tol or box.y0 < frame.y0 - tol or box.x1 > frame.x1 + tol or box.y1 > frame.y1 + tol


def test_every_artist_is_inside_the_canvas_and_the_inline_crop(drawn):
    cut, cropped, counted = {}, {}, {}
    for name, fig in drawn[0].items():
        fig.canvas.draw()
        renderer = fig.canvas.get_renderer()
        w, h = fig.canvas.get_width_height()
        canvas = Bbox.from_bounds(0, 0, w, h)
        tight = fig.get_tightbbox(renderer).transformed(fig.dpi_scale_trans)  # inches -> pixels
        boxes = [(a, b) for a in _drawn_artists(fig) if a is not fig.patch
                 and (b := _extent(a, renderer)) is not None]
        counted[name] = len(boxes)
        out = [f"{type(a).__name__} {b.bounds}" for a, b in boxes if _outside(b, canvas)]
        lost = [f"{type(a).__name__} {b.bounds}" for a, b in boxes if _outside(b, tight)]
        if out:
            cut[name] = out[:4]
        if lost:
            cropped[name] = lost[:4]
    assert min(counted.values()) > 10, counted  # the walk found the lines, texts and legends
    assert not cut, cut  # the saved PNG (the whole canvas) holds every artist
    assert not cropped, cropped  # so does the inline image, cropped to the tight bounding box
