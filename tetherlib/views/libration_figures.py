"""The tether's pitch and roll against time: the in-plane and the out-of-plane libration of runs in 3D.

Angles of the chord from the subsatellite to the mother (``tetherlib.analysis.climber3d.chord_angles``):
the pitch in the orbit plane from the local vertical, the roll out of it. A run given as a sequence
of results (a climber's transit, then the docked tether running free) is drawn as one curve.
"""
from __future__ import annotations

import math
from collections.abc import Mapping, Sequence

import numpy as np
from matplotlib.figure import Figure

from ..analysis.climber3d import chord_angles
from ..model.result import SimulationResult
from .style import FONT, finish, new_figure, run_color


def _angles(runs: SimulationResult | Sequence[SimulationResult]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Time (s), pitch and roll (deg) of one run or of consecutive runs joined end to start."""
    runs = [runs] if isinstance(runs, SimulationResult) else list(runs)
    t, th, ph, t0 = [], [], [], 0.0
    for r in runs:
        grid = ~r.is_event
        a, b = chord_angles(r)
        t.append(t0 + r.t[grid])
        th.append(np.degrees(a[grid]))
        ph.append(np.degrees(b[grid]))
        t0 += float(r.t_final)
    return np.concatenate(t), np.concatenate(th), np.concatenate(ph)


def plot_chord_angles(runs: Mapping[str, SimulationResult | Sequence[SimulationResult]], axes=None,
                      marks: Mapping[str, float] | None = None) -> Figure:
    """Pitch (top) and roll (bottom) of the chord against time in orbits, one curve per run.

    Parameters
    ----------
    runs : mapping of label to a SimulationResult (3D) or a sequence of them
        A sequence is drawn as one curve, each result starting where the previous one ended.
    axes : pair of Axes, optional
        Where to draw (default: a new figure with two stacked axes).
    marks : mapping of label to time (s), optional
        Vertical dotted lines (e.g. where a climber docks).

    Returns
    -------
    matplotlib.figure.Figure
    """
    if not runs:
        raise ValueError("runs is empty: give at least one labelled run")
    fig, axes = new_figure(axes, nrows=2, figsize=(8.0, 5.6), sharex=True)
    first = next(iter(runs.values()))
    first = first if isinstance(first, SimulationResult) else first[0]
    period = 2.0 * math.pi / first.params.mean_motion
    for i, (label, run) in enumerate(runs.items()):
        color = run_color(i)
        t, th, ph = _angles(run)
        axes[0].plot(t / period, th, color=color, lw=1.0, label=label)
        axes[1].plot(t / period, ph, color=color, lw=1.0, label=label)
    for label, t_mark in (marks or {}).items():
        for ax in axes:
            ax.axvline(t_mark / period, color="0.5", lw=0.8, ls=":")
        axes[1].annotate(label, (t_mark / period, 0.02), xycoords=("data", "axes fraction"), xytext=(3, 0),
                         textcoords="offset points", fontsize=FONT["legend"], ha="left", va="bottom", color="0.4")
    axes[0].set_ylabel("pitch (deg, in the orbit plane)")
    axes[1].set_ylabel("roll (deg, out of the plane)")
    axes[1].set_xlabel("time (orbits)")
    axes[0].legend(loc="best")
    for ax in axes:
        ax.grid(True, lw=0.3, alpha=0.5)
    return finish(fig)
