"""Small interactive explorers for the study notebooks (06-11), built on ``study_plots``.

Each builder returns an ``ipywidgets.interactive`` whose controls do not update continuously
(a run is computed when a control is released).
"""
from __future__ import annotations

VIEWS = ("trajectories", "tension", "crossings", "escape")


def study_explorer(view: str = "trajectories", n_particles: int = 6, S0: float = 600.0,
                   t_end: float = 20000.0):
    """Explorer of one run: choose N, S0, crossing map, lumping and gravity; see ``view``.

    Parameters
    ----------
    view : {"trajectories", "tension", "crossings", "escape"}
        What to draw: body tracks, the tension map, the crossing log, or |s - s_n| against
        the cosh law.
    n_particles : int
        Initial N (6, 11, 21, 51 or 101).
    S0 : float
        Initial crawler position, m from the mother.
    t_end : float
        Longest simulated time, s.
    """
    if view not in VIEWS:
        raise ValueError(f"view={view!r}: choose one of {', '.join(map(repr, VIEWS))}")
    import ipywidgets as w
    import matplotlib.pyplot as plt

    from . import study_plots as sp
    from ..model.params import MAST
    from ..model.result import SimulationError
    from ..model.simulate import simulate
    from ..analysis.closed_forms import escape_law

    def show(N, S0, crossing, lumping, gravity):
        p = MAST.with_(n_particles=N, crossing=crossing, lumping=lumping, gravity=gravity)
        try:
            r = simulate(p, S0, t_end=t_end, dt_out=20.0)
            note = ""
        except SimulationError as err:
            r, note = err.result, f" (failed: {err})"[:120]
        label = f"N={N} S0={S0:g}"
        if view == "trajectories":
            fig = sp.plot_trajectories({label: r})
        elif view == "tension":
            fig = sp.plot_tension_map(r)
        elif view == "crossings":
            fig = sp.plot_crossing_maps({label: r})
        else:
            fig = sp.plot_escape({label: r}, {"cosh law": (r.t, escape_law(p, S0, r.t) - p.neutral_point)})
        fig.suptitle(f"{label}: {r.end} at {r.t_final:.0f} s{note}", fontsize=8)
        plt.show()

    style = {"description_width": "initial"}
    return w.interactive(
        show,
        N=w.Dropdown(options=[6, 11, 21, 51, 101], value=n_particles, description="N"),
        S0=w.FloatSlider(value=S0, min=400.0, max=800.0, step=0.5, continuous_update=False,
                         description="S0 [m]", style=style),
        crossing=w.Dropdown(options=["elastic", "plastic", "paper"], value="elastic"),
        lumping=w.Dropdown(options=["paper", "conserve"], value="paper"),
        gravity=w.Dropdown(options=["exact", "linear"], value="exact"))
