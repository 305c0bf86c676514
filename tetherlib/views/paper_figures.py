"""The paper's figures (Figs. 2-6), s(t) and the explorer's overview of one run.

Drawn in the paper's orbiting frame (:mod:`tetherlib.views.frames`), in the colours and font
sizes of :mod:`tetherlib.views.style`. Every function takes ``ax`` (or ``axes``) = None, returns
the Figure and never changes rcParams.
"""
from __future__ import annotations

from collections.abc import Mapping, Sequence

import matplotlib.pyplot as plt
import numpy as np
from matplotlib import patheffects
from matplotlib.cm import ScalarMappable
from matplotlib.colors import Normalize
from matplotlib.figure import Figure
from matplotlib.lines import Line2D

from ..model.result import SimulationResult
from .frames import frame_axes, snapshot_indices, spread_labels, time_marks, x_stretch
from .style import BODIES, BODY_COLORS, DPI, FONT, SIZES, finish, new_figure, run_color

#: colour map of time in the stroboscopic picture (dark early, light late; no body colour in it)
TIME_CMAP = "cividis"
#: a white outline that keeps a label legible on top of lines
_HALO = [patheffects.withStroke(linewidth=2.5, foreground="w")]


def _case(result: SimulationResult) -> str:
    return f"N = {result.params.n_particles}, S0 = {result.S0:g} m" if result.S0 is not None else (
        f"N = {result.params.n_particles}, no crawler")


def _mark_step(t_final: float) -> float:
    marks = time_marks(t_final)
    return float(marks[1] - marks[0]) if marks.size > 1 else 0.0


def _body_markers(ax, bodies=BODIES):
    """A legend below ``ax`` of the body markers of the stroboscopic picture."""
    handles = [Line2D([], [], ls="", marker="o" if b == "crawler" else "s", color=BODY_COLORS[b], mec="k",
                      mew=0.6, ms=7, label=b) for b in bodies]
    return ax.legend(handles=handles, fontsize=FONT["legend"], loc="upper center", ncols=len(handles),
                     bbox_to_anchor=(0.5, -0.13), borderaxespad=0.0, handletextpad=0.3)


def stroboscopic(result: SimulationResult, n_frames: int = 9, stretch: float | None = None,
                 ax=None, cmap: str = TIME_CMAP) -> Figure:
    """Stroboscopic picture (Figs. 2, 4): the whole tether at evenly spaced times, 0 to arrival.

    Parameters
    ----------
    result : SimulationResult
    n_frames : int
        Number of snapshots (>= 2), the first at t = 0, the last at the final time.
    stretch : float or None
        Factor by which x is drawn stretched against z (None: :func:`~.frames.x_stretch`).
    ax : matplotlib Axes or None
    cmap : str
        Colour map of time (the tether lines).

    Returns
    -------
    Figure
        Tether lines have gid ``tether-<sample index>``, crawler markers ``crawler-<index>``,
        end-body markers ``mother-<index>`` and ``subsatellite-<index>``, in the body colours.
    """
    fig, ax = new_figure(ax, figsize=SIZES["frame"])
    stretch = x_stretch(result) if stretch is None else float(stretch)
    N, orb = result.params.n_particles, result.orbiting
    norm, cm = Normalize(0.0, max(result.t_final, 1e-9)), plt.get_cmap(cmap)
    for i in snapshot_indices(result, n_frames):
        ax.plot(orb[i, :N, 0], orb[i, :N, 1], "-", color=cm(norm(result.t[i])), lw=1.1, gid=f"tether-{i}")
        for body, j, marker in (("mother", 0, "s"), ("subsatellite", N - 1, "s"), ("crawler", N, "o")):
            if body != "crawler" or result.S0 is not None:
                ax.plot(orb[i, j, 0], orb[i, j, 1], marker, color=BODY_COLORS[body], mec="k", mew=0.6,
                        ms=6 if body == "crawler" else 5, gid=f"{body}-{i}", zorder=3)
    fig.colorbar(ScalarMappable(norm, cm), ax=ax, label="t (s), tether line colour")
    frame_axes(ax, stretch)
    _body_markers(ax, BODIES if result.S0 is not None else BODIES[:2])
    ax.set_title(f"Tether every {result.t_final / (n_frames - 1):.0f} s, 0 to {result.t_final:.0f} s "
                 f"({_case(result)})")
    return finish(fig)


def trajectories(result: SimulationResult, stretch: float | None = None, marks=None, ax=None,
                 bodies: Sequence[str] = BODIES, legend: bool = True) -> Figure:
    """Tracks of the mother, the subsatellite and the crawler (Figs. 3, 5, 6).

    Parameters
    ----------
    result : SimulationResult
    stretch : float or None
        Factor by which x is drawn stretched against z (None: :func:`~.frames.x_stretch`).
    marks : array of float or None
        Times (s) marked by dots on every track and labelled on the crawler's where the labels
        do not crowd (None: :func:`~.frames.time_marks`).
    ax : matplotlib Axes or None
    bodies : sequence of str
        Bodies to draw.
    legend : bool
        Draw the legend (beside the axes).

    Returns
    -------
    Figure
        Track lines have gid ``track-<body>``, time-mark dots ``marks-<body>``.
    """
    fig, ax = new_figure(ax, figsize=(8.0, 6.4))
    stretch = x_stretch(result, bodies=bodies) if stretch is None else float(stretch)
    marks = time_marks(result.t_final) if marks is None else np.asarray(marks, float)
    marks = marks[marks <= result.t_final]
    im = np.clip(np.searchsorted(result.t, marks), 0, result.t.size - 1)
    for b in bodies:
        xz = result.body(b)
        ax.plot(xz[:, 0], xz[:, 1], "-", color=BODY_COLORS[b], lw=1.2, label=b, gid=f"track-{b}")
        ax.plot(xz[im, 0], xz[im, 1], ".", color=BODY_COLORS[b], ms=7, gid=f"marks-{b}")
        ax.plot(xz[-1, 0], xz[-1, 1], "x", color=BODY_COLORS[b], ms=8, mew=2)
    frame_axes(ax, stretch)
    if "crawler" in bodies:
        xz = result.body("crawler")[im]
        for k in spread_labels(xz, ax):
            ax.annotate(f"{marks[k]:.0f} s", xz[k], xytext=(5, -3), textcoords="offset points",
                        fontsize=FONT["annotation"], color=BODY_COLORS["crawler"], path_effects=_HALO)
    if legend:
        ax.set_anchor("W")  # the frame's aspect leaves room: keep it beside the legend, not centred
        step = marks[1] - marks[0] if marks.size > 1 else 0.0
        ax.legend(title=f"dots every {step:.0f} s\nx: end of the run", loc="upper left",
                  bbox_to_anchor=(1.02, 1.0), borderaxespad=0.0)
    ax.set_title(f"Trajectories, {_case(result)}, 0 to {result.t_final:.0f} s ({result.end})")
    return finish(fig)


def compare_trajectories(results: Mapping[str, SimulationResult], stretch: float | None = None,
                         marks=None, axes=None) -> Figure:
    """The trajectories of several runs side by side on the same axes and time marks (Fig. 6 vs 3).

    Parameters
    ----------
    results : mapping label -> SimulationResult
    stretch : float or None
        Common x stretch (None: :func:`~.frames.x_stretch` over all runs).
    marks : array of float or None
        Common time marks, s (None: from the longest run).
    axes : sequence of Axes or None
        One axes per run.

    Returns
    -------
    Figure
    """
    if not results:
        raise ValueError("results={} is empty; give at least one labelled SimulationResult")
    if axes is None:
        axes = new_figure(None, 1, len(results), figsize=(min(10.0, 4.6 * len(results) + 1.4), 6.4),
                          sharex=True, sharey=True, squeeze=False)[1][0]
    stretch = x_stretch(results, bodies=BODIES) if stretch is None else float(stretch)
    if marks is None:
        marks = time_marks(max(r.t_final for r in results.values()))
    for ax, (label, r) in zip(axes, results.items()):
        trajectories(r, stretch=stretch, marks=marks, ax=ax, legend=False)
        ax.set_title(f"{label}:\n{r.end} at {r.t_final:.0f} s")
    fig = axes[0].figure
    step = marks[1] - marks[0] if len(marks) > 1 else 0.0
    fig.legend(handles=[Line2D([], [], color=BODY_COLORS[b], lw=2, label=b) for b in BODIES],
               loc="outside lower center", ncols=3, fontsize=FONT["legend"],
               title=f"dots every {step:.0f} s, x: end of the run", title_fontsize=FONT["legend"])
    return finish(fig)


def arc_length(results: SimulationResult | Mapping[str, SimulationResult], ax=None) -> Figure:
    """Crawler arc length from the mother s(t), m, with each run's neutral point dashed.

    Parameters
    ----------
    results : SimulationResult or mapping label -> SimulationResult
        One run is drawn in the crawler's colour, several in the run colours.
    ax : matplotlib Axes or None

    Returns
    -------
    Figure
        Curves have gid ``s-<label>``.
    """
    fig, ax = new_figure(ax, figsize=(8.0, 4.6))
    runs = results if isinstance(results, Mapping) else {f"N = {results.params.n_particles}": results}
    for j, (label, r) in enumerate(runs.items()):
        color = BODY_COLORS["crawler"] if len(runs) == 1 else run_color(j)
        ax.plot(r.t, r.s, lw=1.3, label=f"{label} ({r.end} at {r.t_final:.0f} s)", gid=f"s-{label}", color=color)
        ax.axhline(r.neutral_point, ls="--", lw=0.8, color=color)
    L = next(iter(runs.values())).params.length
    ax.set_ylim(L * 1.02, -L * 0.02)  # mother (s = 0) on top, like the pictures
    ax.set(xlabel="t (s)", ylabel="s (m) from the mother")
    ax.legend(title="dashed: neutral point", loc="best")
    ax.grid(True, lw=0.3, alpha=0.5)
    return finish(fig)


def overview(result: SimulationResult, n_frames: int = 9, stretch: float | None = None,
             axes=None) -> Figure:
    """Stroboscopic picture, trajectories and s(t) of one run in one figure (the explorer's view).

    Parameters
    ----------
    result : SimulationResult
    n_frames : int
        Snapshots of the stroboscopic picture (>= 2).
    stretch : float or None
        x stretch of both frame panels (None: from the whole tether).
    axes : sequence of three Axes or None
        Stroboscopic, trajectories, s(t).

    Returns
    -------
    Figure
    """
    if axes is None:
        fig = plt.figure(figsize=(10.0, 9.4), dpi=DPI, layout="constrained")
        # room between the colour bar's label and the trajectories' z label beside it
        fig.get_layout_engine().set(wspace=0.08)
        grid = fig.subplot_mosaic([["strob", "traj"], ["s", "s"]], height_ratios=[2.1, 1.0])
        axes = (grid["strob"], grid["traj"], grid["s"])
    stretch = x_stretch(result) if stretch is None else float(stretch)
    stroboscopic(result, n_frames=n_frames, stretch=stretch, ax=axes[0])
    trajectories(result, stretch=stretch, ax=axes[1], legend=False)
    axes[0].set_title(f"Tether every {result.t_final / (n_frames - 1):.0f} s\n({_case(result)})")
    axes[1].set_title(f"Trajectories, to {result.end} at {result.t_final:.0f} s\n"
                      f"(dots every {_mark_step(result.t_final):.0f} s, x: end)")
    arc_length({_case(result): result}, ax=axes[2])
    return finish(axes[0].figure)
