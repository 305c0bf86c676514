"""The explorers the notebooks and the app call, all built on :mod:`tetherlib.views.explorer`.

Every explorer re-simulates only when a control is released (``continuous_update=False``),
shares the one run cache and draws one of the figure kinds of :data:`PLOTS` (or any callable
``plot(result) -> Figure``). Controls are labelled alike everywhere: ``S0 (m)``, ``N`` and the
option names of ``tetherlib.model.options`` with their choices read from there.
"""
from __future__ import annotations

import base64
import html
import math
from collections.abc import Callable, Sequence

import ipywidgets as W

from ..analysis.closed_forms import escape_law
from ..model.declare import PARAM, PARAMS
from ..model.options import DT_OUT, OPTIONS, T_END
from ..model.param_docs import interval
from ..model.params import MAST, TetherParams
from . import paper_figures as pf
from . import study_figures as sf
from .animation import animation_bytes, write_animation
from .explorer import RUNS, Explorer

#: discretisations offered by default (N = 6 is the paper's six-mass model, 101 its main one)
N_OPTIONS = (6, 11, 21, 51, 101)
#: the model options an explorer offers by default (``tether`` is left out: an elastic tether
#: needs steps of ~1e-3 s, far too slow to follow a slider)
OPTION_FIELDS = ("crossing", "lumping", "gravity")
_STYLE = {"description_width": "initial"}


def _label(r) -> str:
    return f"N = {r.params.n_particles}, S0 = {r.S0:g} m"


def _escape(r):
    law = escape_law(r.params, r.S0, r.t) - r.params.neutral_point
    return sf.plot_escape({_label(r): r}, {"cosh law (rigid radial tether)": (r.t, law)})


#: figure kinds by name: ``plot(result) -> Figure``
PLOTS: dict[str, Callable] = {
    "stroboscopic": pf.stroboscopic,
    "trajectories": pf.trajectories,
    "arc_length": pf.arc_length,
    "overview": pf.overview,
    "tension": sf.plot_tension_map,
    "crossings": lambda r: sf.plot_crossing_maps({r.params.crossing: r}, title=_label(r)),
    "escape": _escape,
}
#: the views of :func:`study_explorer`
VIEWS = ("trajectories", "tension", "crossings", "escape")


def plotter(plot) -> Callable:
    """A figure kind of :data:`PLOTS` by name, or ``plot`` itself if it is callable."""
    if callable(plot):
        return plot
    if plot in PLOTS:
        return PLOTS[plot]
    raise ValueError(f"plot={plot!r}: give a callable plot(result) -> Figure or one of "
                     f"{', '.join(map(repr, PLOTS))}")


def s0_n_controls(params: TetherParams, S0: float, N: int, s0_range=(400.0, 800.0, 5.0),
                  n_options: Sequence[int] = N_OPTIONS) -> dict:
    """The S0 slider (m) and the N selector every explorer starts with (validated)."""
    lo, hi, step = (float(v) for v in s0_range)
    if not (0.0 <= lo < hi <= params.length and step > 0):
        raise ValueError(f"s0_range={s0_range!r}: need 0 <= min < max <= L = {params.length} m, step > 0")
    if not lo <= S0 <= hi:
        raise ValueError(f"S0={S0!r} is outside s0_range {lo}..{hi} m")
    return {
        "S0": W.FloatSlider(value=S0, min=lo, max=hi, step=step, description="S0 (m)", style=_STYLE,
                            continuous_update=False, readout_format=".1f",
                            tooltip="the crawler's start: its distance along the tether from the mother, m"),
        "N": W.Dropdown(options=sorted(set(int(n) for n in n_options) | {int(N)}), value=int(N),
                        description=PARAM["n_particles"].control_label, tooltip=_tooltip(PARAM["n_particles"]),
                        style=_STYLE, layout=W.Layout(width="120px")),
    }


def _tooltip(p) -> str:
    """What a control of parameter ``p`` sets, in one line: its help, unit, range or choices."""
    if p.kind == "choice":
        return f"{p.name}: {p.help}: " + "; ".join(f"{c}: {m}" for c, m in OPTIONS[p.name].items())
    return f"{p.name}: {p.help}, {interval(p)}{f' {p.unit}' if p.unit else ''}"


def param_slider(name: str, value: float, low: float | None = None, high: float | None = None,
                 step: float | None = None, log: bool = False, **kw):
    """A slider for the ``TetherParams`` field ``name``: its label and unit, its tooltip (help,
    range) and its bounds from the declaration (``tetherlib.model.declare``). ``low``/``high``: an
    explorer's narrower span (ValueError beyond the declared range); ``log``: a slider over
    log10 of the value (``step`` in decades); ``kw`` goes to the widget."""
    p = PARAM[name]
    lo = p.low if low is None else low
    hi = p.high if high is None else high
    if p.kind == "choice" or not p.low <= lo < hi <= p.high:
        raise ValueError(f"{name}: the span {lo!r} ... {hi!r} is outside the allowed range {p.span()}")
    args = {"value": value, "description": p.control_label, "tooltip": _tooltip(p), "continuous_update": False,
            "style": _STYLE} | kw
    if log:
        return W.FloatLogSlider(base=10, min=math.log10(lo), max=math.log10(hi), step=step or 0.1, **args)
    return W.FloatSlider(min=lo, max=hi, step=step or (hi - lo) / 100, **args)


def _declared(name: str, kind: str, widget: str):
    """The declaration of ``name``, which must be of ``kind``; ValueError naming it otherwise."""
    p = PARAM.get(name)
    if p is None or p.kind != kind:
        fits = ", ".join(q.name for q in PARAMS if q.kind == kind)
        what = "is not a TetherParams field" if p is None else f"is of kind {p.kind!r}"
        raise ValueError(f"{widget}({name!r}): {name!r} {what}; {widget} takes a parameter of kind "
                         f"{kind!r}: {fits}")
    return p


def param_text(name: str, value: float, **kw) -> W.FloatText:
    """A number field for the real ``TetherParams`` field ``name``: its label and unit, and its
    tooltip (help, range, unit) from the declaration (``tetherlib.model.declare``). A field, not
    a slider: it takes any number, so the explorer checks it and names a bad one (a slider would
    clamp it silently). ``kw`` goes to the widget; ValueError if ``name`` is not a real field."""
    p = _declared(name, "real", "param_text")
    return W.FloatText(**({"value": value, "description": p.control_label, "tooltip": _tooltip(p),
                           "style": _STYLE} | kw))


def param_checkbox(name: str, value: bool | None = None, **kw) -> W.Checkbox:
    """A checkbox for the ``TetherParams`` field ``name`` of kind ``"bool"``: its description the
    field's control label, its tooltip the name and help, from the declaration
    (``tetherlib.model.declare``).

    Parameters
    ----------
    name : str
        A declared parameter of kind ``"bool"`` (``"j2"``).
    value : bool or None
        Ticked or not; None: the declared default.
    **kw
        Passed to ``ipywidgets.Checkbox`` (``layout``, ...).

    Returns
    -------
    ipywidgets.Checkbox

    Raises
    ------
    ValueError
        ``name`` is not declared, or of another kind (a number, a choice): naming it, its kind and
        the parameters of kind ``"bool"``.
    """
    p = _declared(name, "bool", "param_checkbox")
    ticked = p.default if value is None else p.check(value)
    # indent=False: the box beside its label, not pushed right by the descriptions' column
    return W.Checkbox(**({"value": bool(ticked), "description": p.control_label, "tooltip": f"{p.name}: {p.help}",
                          "indent": False, "style": _STYLE} | kw))


def option_controls(params: TetherParams, fields: Sequence[str] = OPTION_FIELDS) -> dict:
    """One dropdown per model option, set to ``params``: its choices and tooltip (the choices'
    meanings) from the declaration (``tetherlib.model.declare``)."""
    return {f: W.Dropdown(options=PARAM[f].choices, value=getattr(params, f), description=f, style=_STYLE,
                          tooltip=_tooltip(PARAM[f]), layout=W.Layout(width="190px")) for f in fields}


def full_explorer(params: TetherParams = MAST, S0: float = 600.0, N: int | None = None,
                  s0_range=(400.0, 800.0, 5.0), n_options: Sequence[int] = N_OPTIONS,
                  t_end: float = T_END, dt_out: float = DT_OUT, plot="overview",
                  options: Sequence[str] = OPTION_FIELDS,
                  animation_path: str | None = "../results/explorer.gif", run: bool = True,
                  download_animation: bool = False) -> Explorer:
    """S0, N and the model options (crossing map, lumping, gravity); redraws ``plot``.

    Parameters
    ----------
    params : TetherParams
        System; N and the options are replaced by the controls' values.
    S0 : float
        Initial crawler arc length from the mother, m.
    N : int or None
        Initial number of particles (None: ``params.n_particles``); added to the options if missing.
    s0_range : (min, max, step)
        Slider range, m.
    n_options : sequence of int
    t_end, dt_out : float
        Simulation end and output spacing, s.
    plot : str or callable
        A kind of :data:`PLOTS` or ``plot(result) -> Figure``.
    options : sequence of str
        Option fields offered as dropdowns (any of ``tetherlib.model.options.OPTIONS``).
    animation_path : str or None
        A "write animation" button writes the current run to this ``.gif`` (None: no button).
    run : bool
        Simulate and draw at construction.
    download_animation : bool
        Instead, an "animation" button shows the current run's GIF below the figure with a link
        to download it (built in memory: no file is written; the web app's choice).

    Returns
    -------
    Explorer
        ``.controls`` (by name), ``.output``, ``.status``, ``.result()``, ``.redraw()``.
    """
    draw = plotter(plot)
    N = params.n_particles if N is None else int(N)
    controls = s0_n_controls(params, S0, N, s0_range, n_options) | option_controls(params, options)

    def compute(S0, N, **opts):
        return RUNS.get(params.with_(n_particles=N, **opts), S0, t_end, dt_out)

    buttons = []
    shown = W.VBox()  # the animation offered for download, under the figure
    if download_animation:
        buttons.append(("animation", lambda box: offer_animation(box, shown)))
    elif animation_path is not None:
        def animate(box: Explorer) -> None:
            if box.result() is not None:
                box.output.append_stdout(f"animation written to {write_animation(box.result(), animation_path)}\n")
        buttons.append(("write animation", animate))
    box = Explorer(controls, compute, draw, buttons=buttons, run=run)
    if download_animation:
        box.children = box.children + (shown,)
        for w in box.controls.values():  # an animation belongs to the run it was made of
            w.observe(lambda _change: setattr(shown, "children", ()), names="value")
    return box


def offer_animation(box, shown) -> None:
    """Show the GIF of ``box``'s current run in ``shown`` with a download link (a data URI)."""
    r = box.result()
    if r is None:
        shown.children = (W.HTML("<i>no run to animate: choose a setting that runs</i>"),)
        return
    shown.children = (W.HTML("<i>making the animation (a few seconds)...</i>"),)
    gif = animation_bytes(r, dpi=90)  # 432 x 504 px: its 9 pt texts legible
    name = f"tether_N{r.params.n_particles}_S0_{r.S0:g}_{r.params.crossing}.gif"
    link = (f'<a download="{html.escape(name)}" href="data:image/gif;base64,{base64.b64encode(gif).decode("ascii")}" '
            f'style="text-decoration: underline">download the animation</a> ({html.escape(name)}, '
            f"{len(gif) / 1024:.0f} kB)")
    width, height = int.from_bytes(gif[6:8], "little"), int.from_bytes(gif[8:10], "little")  # GIF header
    shown.children = (W.HTML(f"Animation of {html.escape(_label(r))}, 0 to {r.t_final:.0f} s: {link}"),
                      W.Image(value=gif, format="gif", width=str(width), height=str(height)))


def s0_n_explorer(plot="stroboscopic", params: TetherParams = MAST, S0: float = 600.0,
                  N: int | None = None, s0_range=(400.0, 800.0, 5.0), n_options: Sequence[int] = N_OPTIONS,
                  t_end: float = T_END, dt_out: float = DT_OUT, run: bool = True) -> Explorer:
    """Only the S0 slider (m) and the N selector over ``plot`` (see :func:`full_explorer`)."""
    return full_explorer(params, S0, N, s0_range, n_options, t_end, dt_out, plot, options=(),
                         animation_path=None, run=run)


def study_explorer(view: str = "trajectories", n_particles: int = 6, S0: float = 600.0,
                   t_end: float = T_END, dt_out: float = 20.0, run: bool = True) -> Explorer:
    """One run of the studies (06-11): N, S0 (0.5 m steps), crossing map, lumping, gravity; see ``view``.

    Parameters
    ----------
    view : {"trajectories", "tension", "crossings", "escape"}
        Body tracks, the tension map, the crossing log, or ``abs(s - s_n)`` against the cosh law.
    n_particles : int
        Initial N.
    S0 : float
        Initial crawler position, m from the mother.
    t_end, dt_out : float
        Longest simulated time and output spacing, s.
    run : bool
        Simulate and draw at construction.
    """
    if view not in VIEWS:
        raise ValueError(f"view={view!r}: choose one of {', '.join(map(repr, VIEWS))}")
    return full_explorer(MAST, S0, n_particles, (400.0, 800.0, 0.5), N_OPTIONS, t_end, dt_out, view,
                         animation_path=None, run=run)
