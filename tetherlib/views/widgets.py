"""ipywidgets explorers: controls that re-simulate and redraw, so notebooks stay one line long.

Every explorer re-simulates only when a control is released (``continuous_update=False``) and
keeps a small cache of runs, so going back to a setting is instant. The drawing is any callable
``plot(result) -> Figure`` or the name of a figure kind of ``tetherlib.figures.PLOTTERS``.
"""
from __future__ import annotations

from collections.abc import Callable, Mapping

from ..model.params import MAST, TetherParams
from ..model.result import SimulationError, SimulationResult
from ..model.simulate import simulate

#: discretisations offered by default (N = 6 is the paper's six-mass model, 101 its main one)
N_OPTIONS = (6, 11, 21, 51, 101)


def _plotter(plot) -> Callable:
    from .figures import PLOTTERS

    if callable(plot):
        return plot
    if plot in PLOTTERS:
        return PLOTTERS[plot]
    raise ValueError(f"plot={plot!r}: give a callable plot(result) -> Figure or one of "
                     f"{', '.join(map(repr, PLOTTERS))}")


class _Runs:
    """Simulations by their settings, the failures kept with their partial result."""

    def __init__(self, size: int = 16):
        self.size = size
        self.cache: dict = {}

    def get(self, params: TetherParams, S0: float, t_end: float, dt_out: float):
        key = (params, S0, t_end, dt_out)
        if key not in self.cache:
            try:
                self.cache[key] = (simulate(params, S0, t_end=t_end, dt_out=dt_out), None)
            except SimulationError as err:
                self.cache[key] = (err.result, str(err))
            if len(self.cache) > self.size:
                self.cache.pop(next(iter(self.cache)))
        return self.cache[key]


def explorer(controls: Mapping, compute: Callable, plot: Callable, run: bool = True,
             extra_buttons=()):
    """A generic explorer: ``controls`` (name -> widget) feed ``compute(**values) -> (result, error)``,
    whose result ``plot(result)`` draws into an output area.

    Parameters
    ----------
    controls : mapping str -> ipywidgets.ValueWidget
    compute : callable
        Returns ``(SimulationResult or None, error message or None)``.
    plot : callable
        ``plot(result) -> matplotlib Figure``.
    run : bool
        Draw once at construction (False: wait for the first change).
    extra_buttons : sequence of (label, callback(result, output))
        More buttons; each callback gets the current result and the output widget.

    Returns
    -------
    ipywidgets.VBox
        With attributes ``.output`` (the Output widget), ``.controls`` and ``.result()``
        (the run currently drawn) for programmatic use.
    """
    import ipywidgets as W
    import matplotlib.pyplot as plt

    out = W.Output()
    status = W.HTML()
    state = {"result": None}

    def redraw(_change=None):
        values = {name: w.value for name, w in controls.items()}
        status.value = "<i>simulating...</i>"
        result, error = compute(**values)
        state["result"] = result
        status.value = (f"<b>failed</b>: {error} (partial result drawn)" if error else
                        (result.summary().splitlines()[1] if result is not None else ""))
        # set the Output widget's outputs directly rather than capturing with ``with out:``:
        # capture routes messages through the front end (or nbclient), and headless runs
        # (papermill, nbval) can then hang on a widget model that is not registered yet
        out.outputs = ()
        if result is not None:
            fig = plot(result)
            out.append_display_data(fig)
            plt.close(fig)

    for w in controls.values():
        w.observe(redraw, names="value")
    buttons = []
    for label, callback in extra_buttons:
        b = W.Button(description=label)
        b.on_click(lambda _b, cb=callback: cb(state["result"], out))
        buttons.append(b)
    box = W.VBox([W.HBox(list(controls.values()) + buttons, layout=W.Layout(flex_flow="row wrap")),
                  status, out])
    box.output, box.controls, box.result = out, dict(controls), lambda: state["result"]
    if run:
        redraw()
    return box


def _s0_n_controls(params: TetherParams, S0: float, N: int, s0_range, n_options) -> dict:
    """The S0 slider and the N selector shared by the explorers (validated)."""
    import ipywidgets as W

    lo, hi, step = (float(v) for v in s0_range)
    if not (0.0 <= lo < hi <= params.length and step > 0):
        raise ValueError(f"s0_range={s0_range!r}: need 0 <= min < max <= L = {params.length} m, step > 0")
    if not lo <= S0 <= hi:
        raise ValueError(f"S0={S0!r} is outside s0_range {lo}..{hi} m")
    return {
        "S0": W.FloatSlider(value=S0, min=lo, max=hi, step=step, description="S0 (m)",
                            continuous_update=False, readout_format=".1f"),
        "N": W.Dropdown(options=sorted(set(int(n) for n in n_options) | {N}), value=N, description="N"),
    }


def s0_n_explorer(plot="stroboscopic", params: TetherParams = MAST, S0: float = 600.0,
                  N: int | None = None, s0_range=(400.0, 800.0, 5.0), n_options=N_OPTIONS,
                  t_end: float = 20000.0, dt_out: float = 10.0, run: bool = True):
    """Sliders for the crawler's start S0 (m) and the discretisation N; redraws ``plot``.

    Parameters
    ----------
    plot : str or callable
        A kind of ``tetherlib.figures.PLOTTERS`` or ``plot(result) -> Figure``.
    params : TetherParams
        System; N is replaced by the selector's value.
    S0 : float
        Initial crawler arc length from the mother, m.
    N : int or None
        Initial number of particles (None: ``params.n_particles``); added to the options if missing.
    s0_range : (min, max, step)
        Slider range, m.
    n_options : sequence of int
    t_end, dt_out : float
        Simulation end and output spacing, s.
    run : bool
        Simulate and draw at construction.

    Returns
    -------
    ipywidgets.VBox (see :func:`explorer`)
    """
    draw = _plotter(plot)
    N = params.n_particles if N is None else int(N)
    runs = _Runs()
    controls = _s0_n_controls(params, S0, N, s0_range, n_options)
    return explorer(controls, lambda S0, N: runs.get(params.with_(n_particles=N), S0, t_end, dt_out),
                    draw, run=run)


def full_explorer(params: TetherParams = MAST, S0: float = 600.0, N: int | None = None,
                  s0_range=(400.0, 800.0, 5.0), n_options=N_OPTIONS, t_end: float = 20000.0,
                  dt_out: float = 10.0, plot="overview", animation_path="../results/explorer.gif",
                  run: bool = True):
    """S0, N, crossing map, lumping and gravity model; redraws the overview (stroboscopic picture,
    trajectories, s(t)); a button writes an animation of the current run to ``animation_path``.

    Parameters are those of :func:`s0_n_explorer`, plus ``animation_path`` (a ``.gif`` file).

    Returns
    -------
    ipywidgets.VBox (see :func:`explorer`)
    """
    import ipywidgets as W

    from ..model.options import choices

    draw = _plotter(plot)
    N = params.n_particles if N is None else int(N)
    runs = _Runs()
    controls = _s0_n_controls(params, S0, N, s0_range, n_options) | {
        "crossing": W.Dropdown(options=choices("crossing"), value=params.crossing, description="crossing"),
        "lumping": W.Dropdown(options=choices("lumping"), value=params.lumping, description="lumping"),
        "gravity": W.Dropdown(options=choices("gravity"), value=params.gravity, description="gravity"),
    }

    def compute(S0, N, crossing, lumping, gravity):
        p = params.with_(n_particles=N, crossing=crossing, lumping=lumping, gravity=gravity)
        return runs.get(p, S0, t_end, dt_out)

    def animate(result: SimulationResult | None, out) -> None:
        from .figures import write_animation

        if result is not None:
            out.append_stdout(f"animation written to {write_animation(result, animation_path)}\n")

    return explorer(controls, compute, draw, run=run, extra_buttons=[("write animation", animate)])
