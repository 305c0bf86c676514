"""The interactive 3D view of a run and the out-of-plane explorer (notebook 17, issue 18).

Why plotly's ``FigureWidget``: it is an ipywidget (built on anywidget) whose JavaScript,
plotly.js with its WebGL ``scatter3d``, ships inside the plotly wheel and reaches the page
through the widget's comm and the installed lab extension, so it draws with no network at all
(``tests/browser/test_view3d_lab.py`` checks that in JupyterLab in Chromium; the Voila app,
``python -m tetherlib app``, shows it in its tab "out of the plane (3D)", loading the same
``anywidget`` lab extension, checked in ``tests/browser/test_app.py``). plotly is
widely used and actively released; its traces can be changed in place, so the time slider
moves the tether without rebuilding the figure, and its 3D scene has labelled axes with units.

The axes are the Hill frame of the reference orbit (with J2, of the J2 reference orbit): X
radially outward, Y the flight direction, Z = X x Y the orbit normal (cross-track), all in m and
drawn to one scale.
"""
from __future__ import annotations

import html
import math

import ipywidgets as W
import numpy as np
import plotly.graph_objects as go
from matplotlib.colors import to_hex

from ..model.declare import PARAM
from ..model.initial import turned_state
from ..model.j2_orbit import secular_node_rate
from ..model.outputs import plain_message
from ..model.params import MAST, TetherParams
from ..model.result import SimulationError, SimulationResult
from ..model.simulate import simulate
from .explorer import HintRepr, status_html
from .style import BODY_COLORS
from .widgets import N_OPTIONS, param_checkbox, param_text

#: largest |pitch| and |roll| the explorer starts from, degrees (|roll| < 90 for the turned start)
MAX_ANGLE_DEG = 80.0
#: the traces of :func:`tether_figure_3d`, in order
TRACES = ("tether", "end bodies", "crawler", "subsatellite path", "crawler path")
_STYLE = {"description_width": "initial"}
#: s in a day: the node's secular rate is shown in deg/day
DAY = 86400.0


def _axes_ranges(P: np.ndarray, L: float) -> list[list[float]]:
    """Per axis [lo, hi] over every body and time (m), each at least 10% of L wide (readable ticks)."""
    lo, hi = P.min(axis=(0, 1)), P.max(axis=(0, 1))
    mid, half = (lo + hi) / 2, np.maximum((hi - lo) / 2, 0.05 * L) * 1.05
    return [[float(m - h), float(m + h)] for m, h in zip(mid, half)]


def _positions(result: SimulationResult) -> np.ndarray:
    """Hill positions (n, M, 3), m; Z = 0 for a planar run."""
    P = result.positions
    return P if P.shape[2] == 3 else np.concatenate([P, np.zeros(P.shape[:2] + (1,))], axis=2)


def fill_figure(fig: go.FigureWidget, result: SimulationResult, frame: int = -1) -> None:
    """Put ``result`` into a figure of :func:`tether_figure_3d` (its paths and axes ranges), at
    output index ``frame``; the widget stays the same (no new view in the page)."""
    P = _positions(result)
    N = result.params.n_particles
    ranges = _axes_ranges(P, result.params.length)
    with fig.batch_update():
        for name, idx in (("subsatellite path", N - 1), ("crawler path", N)):
            tr = fig.data[TRACES.index(name)]
            tr.x, tr.y, tr.z = P[:, idx, 0], P[:, idx, 1], P[:, idx, 2]
            tr.visible = name != "crawler path" or result.S0 is not None
        for axis, r in zip(("xaxis", "yaxis", "zaxis"), ranges):
            fig.layout.scene[axis].range = r
        # one scale on all three axes, the longest 1 (plotly's "data" mode scales them to a
        # geometric mean of 1, which puts a long thin tether's ends behind the camera)
        spans = [r[1] - r[0] for r in ranges]
        fig.layout.scene.aspectratio = {a: s / max(spans) for a, s in zip("xyz", spans)}
        show_frame(fig, result, frame)


def show_frame(fig: go.FigureWidget, result: SimulationResult, frame: int) -> None:
    """Move the tether, its end bodies and the crawler of ``fig`` to output index ``frame`` of
    ``result`` (negative: from the end), and put that time (s) into the title."""
    P = _positions(result)
    i = int(frame) % P.shape[0]
    N = result.params.n_particles
    crawler = P[i, N:N + 1] if result.S0 is not None else np.zeros((0, 3))
    with fig.batch_update():
        for trace, pts in zip(fig.data[:3], (P[i, :N], P[i, [0, N - 1]], crawler)):
            trace.x, trace.y, trace.z = pts[:, 0], pts[:, 1], pts[:, 2]
        fig.layout.title.text = (f"t = {result.t[i]:.0f} s, N = {N}" +
                                 (f", crawler at s = {result.s[i]:.1f} m" if result.S0 is not None else ""))


def tether_figure_3d(result: SimulationResult, frame: int = -1) -> go.FigureWidget:
    """The tether of ``result`` in 3D at output index ``frame``: its particles as a line with
    markers, the mother and subsatellite, the crawler, and the paths of the subsatellite and the
    crawler over the run, in the Hill frame to one scale (the aspect ratios those of the axes'
    ranges, which hold every body at every output time).

    Parameters
    ----------
    result : SimulationResult
        A 3D run (a planar one is drawn at Z = 0).
    frame : int
        Output index to draw (negative: from the end); :func:`show_frame` moves it later.

    Returns
    -------
    plotly.graph_objects.FigureWidget
        Traces in the order of :data:`TRACES`; axes X radial (m), Y along-track (m), Z
        cross-track (m, the orbit normal).
    """
    c = {body: to_hex(color) for body, color in BODY_COLORS.items()}
    marker = {"size": 3, "color": "#555555"}
    fig = go.FigureWidget(data=[
        go.Scatter3d(name="tether", mode="lines+markers", line={"color": "#555555", "width": 4}, marker=marker),
        go.Scatter3d(name="mother, subsatellite", mode="markers", text=["mother", "subsatellite"],
                     marker={"size": 7, "color": [c["mother"], c["subsatellite"]]}),
        go.Scatter3d(name="crawler", mode="markers", marker={"size": 6, "color": c["crawler"], "symbol": "diamond"}),
        go.Scatter3d(name="subsatellite path", mode="lines", line={"color": c["subsatellite"], "width": 1}),
        go.Scatter3d(name="crawler path", mode="lines", line={"color": c["crawler"], "width": 1}),
    ], layout=go.Layout(
        template="plotly_white", height=640, width=760, margin={"l": 0, "r": 0, "t": 40, "b": 0},
        legend={"x": 0.0, "y": 0.95}, uirevision="keep the camera",
        scene={"aspectmode": "manual",  # radially outward up the page (the mother on top), as in the paper
               "camera": {"up": {"x": 1, "y": 0, "z": 0}, "eye": {"x": 0.2, "y": 1.3, "z": 0.9}},
               "xaxis": {"title": {"text": "X radial (m)"}},
               "yaxis": {"title": {"text": "Y along-track (m)"}},
               "zaxis": {"title": {"text": "Z cross-track (m, orbit normal)"}}}))
    fill_figure(fig, result, frame)
    return fig


def check_start(params: TetherParams, S0: float, N: int, pitch_deg: float, roll_deg: float,
                inclination_deg: float = 0.0, j2: bool = False) -> TetherParams:
    """``params`` with the explorer's settings, after checking them; ValueError naming the
    setting, its value and the allowed range.

    Parameters
    ----------
    params : TetherParams
        The system (rigid, no drive, no atmosphere).
    S0 : float
        The crawler's start, m from the mother (0 < S0 < L).
    N : int
        Number of particles (2 ... 1001).
    pitch_deg, roll_deg : float
        Initial tilts, degrees (within +-:data:`MAX_ANGLE_DEG`).
    inclination_deg : float
        The reference orbit's inclination, degrees, in the declared range (0 ... 180).
    j2 : bool
        The Earth's oblateness J2 on every body; with it gravity is set to ``"exact"`` (J2 is
        built on the exact gravity only: ``TetherParams``).

    Returns
    -------
    TetherParams
        ``params`` with ``n_particles=N``, ``inclination``, ``j2`` (and ``gravity="exact"`` with J2).
    """
    lo, hi = int(PARAM["n_particles"].low), 1001
    if not (isinstance(N, (int, np.integer)) and lo <= N <= hi):
        raise ValueError(f"N = {N!r} is outside the allowed range {lo} <= N <= {hi} (the explorer's largest)")
    for name, v in (("pitch", pitch_deg), ("roll", roll_deg)):
        if not (isinstance(v, (int, float)) and math.isfinite(v) and abs(v) <= MAX_ANGLE_DEG):
            raise ValueError(f"{name} = {v!r} deg is outside the allowed range "
                             f"-{MAX_ANGLE_DEG:g} <= {name} <= {MAX_ANGLE_DEG:g} deg")
    inc = PARAM["inclination"]
    if not (isinstance(inclination_deg, (int, float)) and not isinstance(inclination_deg, bool)
            and math.isfinite(inclination_deg) and inc.low <= inclination_deg <= inc.high):
        raise ValueError(f"inclination = {inclination_deg!r} deg is outside the allowed range {inc.span()}")
    if not isinstance(j2, (bool, np.bool_)):
        raise ValueError(f"j2 = {j2!r} is not allowed: it must be True or False (ticked or not)")
    # j2=True is built on gravity="exact" only (its frame takes gravity exactly, the central part
    # as a difference), so the checkbox brings it along rather than refusing a system given with
    # gravity="linear"; the status line says so
    p = params.with_(n_particles=int(N), inclination=float(inclination_deg), j2=bool(j2),
                     **({"gravity": "exact"} if j2 else {}))
    if not (isinstance(S0, (int, float)) and 0.0 < S0 < p.length):
        raise ValueError(f"S0 = {S0!r} m is outside the allowed range 0 < S0 < L = {p.length:g} m")
    return p


class OutOfPlaneExplorer(HintRepr, W.VBox):
    """S0, N, pitch and roll, the orbit's inclination and J2, a Run button, the 3D view and a
    time slider (:func:`out_of_plane_explorer`).

    Attributes
    ----------
    controls : dict of widgets (``S0``, ``N``, ``pitch``, ``roll``, ``inclination``, ``j2``);
    run_button : ipywidgets.Button; status : ipywidgets.HTML; orbit_note : ipywidgets.HTML (what the
    inclination and J2 do with the current setting); figure : FigureWidget or None (until a first
    run); time : ipywidgets.IntSlider (output index, its readout the time in s beside it);
    result : SimulationResult or None
    """

    def __init__(self, params: TetherParams, S0: float, N: int, pitch_deg: float, roll_deg: float,
                 t_end: float, dt_out: float, run: bool = True, inclination_deg: float = 0.0, j2: bool = False):
        self.params, self.t_end, self.dt_out = params, float(t_end), float(dt_out)
        self.result: SimulationResult | None = None
        self.figure: go.FigureWidget | None = None
        self.controls = {
            "S0": W.FloatText(value=S0, description="S0 (m)", style=_STYLE, layout=W.Layout(width="150px")),
            "N": W.Dropdown(options=sorted(set(N_OPTIONS) | {N}), value=N, description="N", style=_STYLE,
                            layout=W.Layout(width="110px")),
            "pitch": W.FloatText(value=pitch_deg, description="pitch (deg)", style=_STYLE, layout=W.Layout(width="150px")),
            "roll": W.FloatText(value=roll_deg, description="roll (deg)", style=_STYLE, layout=W.Layout(width="150px")),
            "inclination": param_text("inclination", inclination_deg, layout=W.Layout(width="190px")),
            "j2": param_checkbox("j2", j2, layout=W.Layout(width="60px")),
        }
        # without J2 the orbit is Kepler's, whose dynamics do not depend on the inclination: the
        # field is greyed out and the note beside it says so, rather than it silently doing nothing
        self.orbit_note = W.HTML(layout=W.Layout(margin="0 0 0 8px"))
        for name in ("inclination", "j2"):
            self.controls[name].observe(lambda _change: self._orbit_changed(), names="value")
        self._orbit_changed()
        self.run_button = W.Button(description="Run", button_style="primary")
        self.run_button.on_click(lambda _b: self.run())
        self.status = W.HTML()
        self.time = W.IntSlider(value=0, min=0, max=0, description="output", style=_STYLE,
                                continuous_update=True, readout=False, layout=W.Layout(width="500px"))
        self.time_label = W.Label()
        self.time.observe(self._moved, names="value")
        self.view = W.Box()
        start = [self.controls[k] for k in ("S0", "N", "pitch", "roll")] + [self.run_button]
        orbit = [self.controls["j2"], self.controls["inclination"], self.orbit_note]
        super().__init__([W.HBox(start, layout=W.Layout(flex_flow="row wrap")),
                          W.HBox(orbit, layout=W.Layout(flex_flow="row wrap", align_items="center")),
                          self.status, self.view, W.HBox([self.time, self.time_label])])
        if run:
            self.run()

    def _orbit_changed(self) -> None:
        """Grey out the inclination without J2 and say what the two do now."""
        j2, inc = self.controls["j2"].value, self.controls["inclination"].value
        self.controls["inclination"].disabled = not j2
        if not j2:
            self.orbit_note.value = ("<i>the inclination matters with J2 only: without it the orbit is Kepler's, "
                                     "whose dynamics do not depend on it</i>")
            return
        rate = node_rate_text(self.params, inc)
        self.orbit_note.value = html.escape(f"J2 on, with gravity 'exact'{f': {rate}' if rate else ''}")

    def _moved(self, change) -> None:
        if self.result is not None and self.figure is not None:
            show_frame(self.figure, self.result, change["new"])
            self.time_label.value = f"t = {self.result.t[change['new']]:.0f} s"

    def run(self) -> None:
        """Simulate the controls' setting and show it (an invalid setting: its message only)."""
        v = {k: w.value for k, w in self.controls.items()}
        self.status.value = "<i>simulating...</i>"
        try:
            p = check_start(self.params, v["S0"], v["N"], v["pitch"], v["roll"], v["inclination"], v["j2"])
            # on a joint the crawler starts on the string its acceleration points into
            initial = turned_state(p, float(v["S0"]), math.radians(v["pitch"]), math.radians(v["roll"]))
        except ValueError as err:
            self.status.value = f"<b>not run</b>: invalid setting: {html.escape(plain_message(err))}"
            return
        try:
            result, error = simulate(p, None, initial=initial, t_end=self.t_end, dt_out=self.dt_out), None
        except SimulationError as err:
            result, error = err.result, str(err)
        if result is None:
            self.status.value = status_html(None, error)
            return
        self.result = result
        if self.figure is None:
            self.figure = tether_figure_3d(result, 0)
            self.view.children = (self.figure,)
        else:
            fill_figure(self.figure, result, 0)
        with self.time.hold_trait_notifications():
            self.time.max, self.time.value = result.t.size - 1, 0
        self.time_label.value = f"t = {result.t[0]:.0f} s"
        self.status.value = status_html(result, error) + (html.escape(self._j2_text(p)) if p.j2 else "")

    def _j2_text(self, p: TetherParams) -> str:
        """What the status line adds for a J2 run: the inclination, the gravity (and that it was
        replaced, for a system given with another), the node's secular rate."""
        gravity = (f"gravity 'exact' (J2 needs it; the system's {self.params.gravity!r} replaced)"
                   if self.params.gravity != p.gravity else "gravity 'exact'")
        return f". J2 on, inclination {p.inclination:g} deg, {gravity}: {node_rate_text(p, p.inclination)}"



def node_rate_text(params: TetherParams, inclination_deg: float) -> str:
    """The J2 secular rate of the ascending node of ``params``' reference orbit at
    ``inclination_deg`` (degrees), in words, deg/day (:func:`tetherlib.model.j2_orbit.secular_node_rate`);
    "" for an inclination outside the declared range (the explorer refuses it)."""
    inc = PARAM["inclination"]
    if not (isinstance(inclination_deg, (int, float)) and inc.low <= inclination_deg <= inc.high):
        return ""
    rate = secular_node_rate(params.mu, params.semi_major_axis, params.eccentricity,
                             math.radians(inclination_deg), params.r_earth)
    return f"the orbit's node moves {math.degrees(rate) * DAY:+.2f} deg/day (J2's secular rate)"


def out_of_plane_explorer(params: TetherParams = MAST, S0: float = 600.0, N: int = 21, pitch_deg: float = 0.0,
                          roll_deg: float = 5.0, t_end: float = 8000.0, dt_out: float = 20.0,
                          run: bool = True, inclination_deg: float = 0.0, j2: bool = False) -> OutOfPlaneExplorer:
    """The rigid tether with a free crawler started straight, turned by pitch and roll and
    turning with the orbit (:func:`tetherlib.model.initial.turned_state`), in 3D: fields for S0,
    N, the pitch and the roll, a J2 checkbox and the orbit's inclination, a Run button, the view
    of :func:`tether_figure_3d` and a time slider over the run's outputs. An invalid setting
    shows its message (the setting, its value, the allowed range) and runs nothing. Without J2
    the inclination field is greyed out (a Kepler orbit's dynamics do not depend on it; a run
    gives the equatorial numbers exactly); with J2 the status line says so, with the node's
    secular rate in deg/day.

    Parameters
    ----------
    params : TetherParams
        The system (rigid, no drive, no atmosphere); N, the inclination and J2 are replaced by
        the controls' (with J2, gravity by ``"exact"``, the only gravity J2 is built on).
    S0 : float
        The crawler's start, m from the mother (on a joint: on the string its acceleration points
        into, as the planar start).
    N : int
        Number of particles (one of ``N_OPTIONS``, added if missing).
    pitch_deg, roll_deg : float
        Initial in-plane (toward the flight direction) and out-of-plane (toward +Z) tilt, degrees.
    t_end : float
        Longest run, s (it ends earlier when the crawler reaches an end body).
    dt_out : float
        Output spacing, s.
    run : bool
        Simulate and draw at construction.
    inclination_deg : float
        The reference orbit's inclination to the equator, degrees (0 ... 180, the declared range
        of ``TetherParams.inclination``); it matters with ``j2`` only.
    j2 : bool
        The Earth's oblateness J2 on every body, in the frame of the J2 reference orbit
        (``TetherParams.j2``).

    Returns
    -------
    OutOfPlaneExplorer
    """
    return OutOfPlaneExplorer(params, S0, N, pitch_deg, roll_deg, t_end, dt_out, run=run,
                              inclination_deg=inclination_deg, j2=j2)
