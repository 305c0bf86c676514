"""The climber explorer (notebook 13): speed, direction, ramps and a pause -> one transit drawn.

Built on :class:`tetherlib.views.explorer.Explorer` like every explorer of the package: it
re-simulates only when a control is released and keeps the transits it has run.
"""
from __future__ import annotations

from functools import lru_cache

import ipywidgets as W

from ..analysis import climber as cl
from ..model.params import MAST, TetherParams
from ..model.result import SimulationError
from .climber_figures import plot_climb
from .explorer import Explorer

_STYLE = {"description_width": "initial"}
#: discretisations the explorer offers (2: the rigid tether of the closed form)
N_OPTIONS = (2, 11, 21, 51, 101)


class Transit:
    """The legs of one transit (``runs``), the rigid closed form beside them (``closed``: t, theta)."""

    def __init__(self, runs, closed):
        self.runs, self.closed = runs, closed

    def summary(self) -> str:
        r = self.runs[-1]
        t = sum(x.t_final for x in self.runs)
        return f"{len(self.runs)} leg(s)\ntransit ends at the {r.end} after {t:.0f} s"


@lru_cache(maxsize=16)
def _transit(params: TetherParams, speed: float, upward: bool, ramp: float, s_pause: float, pause: float):
    if pause > 0.0:
        legs, S0 = cl.pause_legs(params, speed, ramp, s_pause, pause, upward)
    else:
        p, S0 = cl.climb(params, speed, upward=upward, ramp=ramp, soft=True)
        legs = [(p, cl.transit_time(p, S0))]
    t, theta, _ = cl.legs_closed_form(legs, S0)
    try:
        return Transit(cl.simulate_legs(legs, S0), (t, theta)), None
    except SimulationError as err:
        return (Transit([err.result], (t, theta)) if err.result is not None else None), str(err)


def climber_explorer(params: TetherParams = MAST, speed: float = 0.2, N: int = 21, ramp: float = 1000.0,
                     run: bool = True) -> Explorer:
    """Sliders for the climber's speed (m/s), ramps (s) and an optional pause (place m, length s),
    the direction and N; draws the transit's arc length, pitch (with the rigid closed form) and
    drive force."""
    controls = {
        "speed": W.FloatSlider(value=speed, min=0.05, max=1.0, step=0.05, description="speed (m/s)",
                               style=_STYLE, continuous_update=False),
        "upward": W.ToggleButtons(options=[("up: subsatellite to mother", True), ("down", False)], value=True,
                                  description="direction", style=_STYLE),
        "ramp": W.FloatSlider(value=ramp, min=0.0, max=2000.0, step=100.0, description="ramps (s)",
                              style=_STYLE, continuous_update=False),
        "s_pause": W.FloatSlider(value=505.0, min=5.0, max=995.0, step=10.0, description="pause at (m)",
                                 style=_STYLE, continuous_update=False),
        "pause": W.FloatSlider(value=0.0, min=0.0, max=6000.0, step=100.0, description="pause (s, 0: none)",
                               style=_STYLE, continuous_update=False),
        "N": W.Dropdown(options=sorted(set(N_OPTIONS) | {int(N)}), value=int(N), description="N", style=_STYLE,
                        layout=W.Layout(width="120px")),
    }

    def compute(speed, upward, ramp, s_pause, pause, N):
        return _transit(params.with_(n_particles=int(N)), float(speed), bool(upward), float(ramp),
                        float(s_pause), float(pause))

    return Explorer(controls, compute, lambda tr: plot_climb(tr.runs, tr.closed), run=run)
