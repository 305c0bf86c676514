"""Plotting functions for the paper's Figs. 2-6, s(t), the explorer's overview and an animation.

Every figure is drawn in the paper's orbiting frame (``SimulationResult.orbiting``): x in the
flight direction, z toward the Earth, origin at the system's centre of mass. z is drawn
increasing downward (nadir down, mother on top) as in the paper. The tether barely leaves the
local vertical (x spans ~100 m against ~1000 m in z), so x is drawn stretched: tick values stay
true metres and the stretch factor is stated on the x label. Functions take ``ax=None`` (a new
figure is made), return the Figure and never change global rcParams.
"""
from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.cm import ScalarMappable
from matplotlib.colors import Normalize
from matplotlib.figure import Figure

from ..model.result import SimulationResult

BODIES = ("mother", "subsatellite", "crawler")
COLORS = {"mother": "tab:blue", "subsatellite": "tab:green", "crawler": "tab:red"}
_NICE = np.array([1.0, 2.0, 5.0])


def _nice_floor(v: float) -> float:
    """Largest number of the form {1, 2, 5} x 10^k not above v (v >= 1)."""
    e = np.floor(np.log10(v))
    m = _NICE[_NICE * 10**e <= v * (1 + 1e-12)]
    return float(m[-1] * 10**e)


def x_stretch(results: SimulationResult | Mapping[str, SimulationResult], target: float = 1.0,
              bodies=None) -> float:
    """A round stretch factor for x so that the drawn x extent is about ``target`` times the z extent.

    Parameters
    ----------
    results : SimulationResult or mapping of them
        Runs to be drawn with one common factor.
    target : float
        Wanted ratio of drawn width to drawn height (> 0).
    bodies : sequence of str or None
        Measure only these bodies' tracks (None: every particle and the crawler).

    Returns
    -------
    float
        A factor 1, 2, 5, 10, 20, ... (at least 1, at most 1e4).
    """
    if not target > 0:
        raise ValueError(f"target={target!r} must be > 0")
    runs = list(results.values()) if isinstance(results, Mapping) else [results]
    pts = np.concatenate([r.orbiting.reshape(-1, 2) if bodies is None else
                          np.concatenate([r.body(b) for b in bodies]) for r in runs])
    width = max(float(np.ptp(pts[:, 0])), 1e-9)
    return min(_nice_floor(max(target * float(np.ptp(pts[:, 1])) / width, 1.0)), 1e4)


def x_label(stretch: float) -> str:
    """x axis label naming the stretch factor, e.g. ``x (m), flight direction, drawn ×5 vs z``."""
    return f"x (m), flight direction, drawn ×{stretch:g} vs z"


def _frame_axes(ax, stretch: float) -> None:
    ax.set_aspect(1.0 / stretch, adjustable="box")
    if not ax.yaxis_inverted():
        ax.invert_yaxis()  # z toward the Earth drawn downward: mother on top
    ax.set(xlabel=x_label(stretch), ylabel="z (m), toward Earth")
    ax.grid(True, lw=0.3, alpha=0.5)


def _new_axes(ax, figsize=(6.4, 5.6)):
    return (plt.subplots(figsize=figsize, layout="constrained") if ax is None else (ax.figure, ax))


def snapshot_indices(result: SimulationResult, n_frames: int) -> np.ndarray:
    """Indices of the samples nearest ``n_frames`` evenly spaced times from 0 to the final time."""
    if not isinstance(n_frames, (int, np.integer)) or n_frames < 2:
        raise ValueError(f"n_frames={n_frames!r} must be an integer >= 2")
    targets = np.linspace(result.t[0], result.t_final, n_frames)
    idx = np.clip(np.searchsorted(result.t, targets), 0, result.t.size - 1)
    idx[-1] = result.t.size - 1  # the final (arrival) sample itself
    return idx


def time_marks(t_final: float, n: int = 5) -> np.ndarray:
    """Round times (s) about ``n`` of them from 0 to ``t_final``, for marks on the tracks."""
    step = _nice_floor(max(t_final / n, 1.0))
    return np.arange(0.0, t_final + 1e-9, step)


def stroboscopic(result: SimulationResult, n_frames: int = 9, stretch: float | None = None,
                 ax=None, cmap: str = "viridis") -> Figure:
    """Stroboscopic picture (Figs. 2, 4): the whole tether at evenly spaced times, 0 to arrival.

    Parameters
    ----------
    result : SimulationResult
    n_frames : int
        Number of snapshots (>= 2), the first at t = 0, the last at the final time.
    stretch : float or None
        Factor by which x is drawn stretched against z (None: :func:`x_stretch`).
    ax : matplotlib Axes or None
    cmap : str
        Colour map for time.

    Returns
    -------
    Figure (tether lines have gid ``tether-<sample index>``, crawler markers ``crawler-<index>``)
    """
    fig, ax = _new_axes(ax)
    stretch = x_stretch(result) if stretch is None else float(stretch)
    N, orb = result.params.n_particles, result.orbiting
    norm, cm = Normalize(0.0, max(result.t_final, 1e-9)), plt.get_cmap(cmap)
    for i in snapshot_indices(result, n_frames):
        c = cm(norm(result.t[i]))
        ax.plot(orb[i, :N, 0], orb[i, :N, 1], "-", color=c, lw=1.0, gid=f"tether-{i}")
        ax.plot(orb[i, [0, N - 1], 0], orb[i, [0, N - 1], 1], "s", color=c, ms=4)
        if result.S0 is not None:
            ax.plot(orb[i, N, 0], orb[i, N, 1], "o", color=c, mec="k", ms=6, gid=f"crawler-{i}")
    fig.colorbar(ScalarMappable(norm, cm), ax=ax, label="t (s)")
    _frame_axes(ax, stretch)
    ax.set_title(f"Tether every {result.t_final / (n_frames - 1):.0f} s, 0 to {result.t_final:.0f} s "
                 f"(N = {N}, S0 = {result.S0} m)\nsquares: end bodies, circles: crawler", fontsize=9)
    return fig


def trajectories(result: SimulationResult, stretch: float | None = None, marks=None, ax=None,
                 bodies=BODIES) -> Figure:
    """Tracks of the mother, the subsatellite and the crawler (Figs. 3, 5, 6).

    Parameters
    ----------
    result : SimulationResult
    stretch : float or None
        Factor by which x is drawn stretched against z (None: :func:`x_stretch`).
    marks : array of float or None
        Times (s) marked by dots on every track and labelled on the crawler's (None: :func:`time_marks`).
    ax : matplotlib Axes or None
    bodies : sequence of str
        Bodies to draw.

    Returns
    -------
    Figure (track lines have gid ``track-<body>``, time-mark dots ``marks-<body>``)
    """
    fig, ax = _new_axes(ax)
    stretch = x_stretch(result, bodies=bodies) if stretch is None else float(stretch)
    marks = time_marks(result.t_final) if marks is None else np.asarray(marks, float)
    marks = marks[marks <= result.t_final]
    im = np.clip(np.searchsorted(result.t, marks), 0, result.t.size - 1)
    for b in bodies:
        xz = result.body(b)
        ax.plot(xz[:, 0], xz[:, 1], "-", color=COLORS[b], lw=1.2, label=b, gid=f"track-{b}")
        ax.plot(xz[im, 0], xz[im, 1], ".", color=COLORS[b], ms=7, gid=f"marks-{b}")
        ax.plot(xz[-1, 0], xz[-1, 1], "x", color=COLORS[b], ms=8, mew=2)
        if b == "crawler":
            last = None
            for i, tm in zip(im, marks):
                # label a mark only when the crawler has moved visibly since the last label
                if last is None or abs(xz[i, 1] - xz[last, 1]) > 0.03 * np.ptp(xz[:, 1]) + 1e-9:
                    ax.annotate(f"{tm:.0f} s", xz[i], xytext=(4, -2), textcoords="offset points", fontsize=7)
                    last = i
    _frame_axes(ax, stretch)
    step = marks[1] - marks[0] if marks.size > 1 else 0.0
    ax.legend(fontsize=8, title=f"dots every {step:.0f} s, x: end", title_fontsize=7)
    ax.set_title(f"Trajectories, N = {result.params.n_particles}, S0 = {result.S0} m, "
                 f"0 to {result.t_final:.0f} s ({result.end})", fontsize=9)
    return fig


def compare_trajectories(results: Mapping[str, SimulationResult], stretch: float | None = None,
                         marks=None, axes=None) -> Figure:
    """The trajectories of several runs side by side on the same axes and time marks (Fig. 6 vs 3).

    Parameters
    ----------
    results : mapping label -> SimulationResult
    stretch : float or None
        Common x stretch (None: :func:`x_stretch` over all runs).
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
        axes = plt.subplots(1, len(results), figsize=(5.2 * len(results), 5.6), sharex=True, sharey=True,
                            layout="constrained", squeeze=False)[1][0]
    stretch = x_stretch(results, bodies=BODIES) if stretch is None else float(stretch)
    if marks is None:
        marks = time_marks(max(r.t_final for r in results.values()))
    for ax, (label, r) in zip(axes, results.items()):
        trajectories(r, stretch=stretch, marks=marks, ax=ax)
        ax.set_title(f"{label}: {r.end} at {r.t_final:.0f} s", fontsize=9)
    return axes[0].figure


def arc_length(results: SimulationResult | Mapping[str, SimulationResult], ax=None) -> Figure:
    """Crawler arc length from the mother s(t), m, with each run's neutral point dashed.

    Parameters
    ----------
    results : SimulationResult or mapping label -> SimulationResult
    ax : matplotlib Axes or None

    Returns
    -------
    Figure (curves have gid ``s-<label>``)
    """
    fig, ax = _new_axes(ax, figsize=(6.4, 3.6))
    runs = results if isinstance(results, Mapping) else {f"N = {results.params.n_particles}": results}
    for j, (label, r) in enumerate(runs.items()):
        (line,) = ax.plot(r.t, r.s, lw=1.2, label=f"{label} ({r.end} at {r.t_final:.0f} s)",
                          gid=f"s-{label}", color=f"C{j}")
        ax.axhline(r.neutral_point, ls="--", lw=0.8, color=line.get_color())
    L = next(iter(runs.values())).params.length
    ax.set_ylim(L * 1.02, -L * 0.02)  # mother (s = 0) on top, like the pictures
    ax.set(xlabel="t (s)", ylabel="s (m) from the mother")
    ax.legend(fontsize=8, title="dashed: neutral point", title_fontsize=7)
    ax.grid(True, lw=0.3, alpha=0.5)
    return fig


def overview(result: SimulationResult, n_frames: int = 9, stretch: float | None = None) -> Figure:
    """Stroboscopic picture, trajectories and s(t) of one run in one figure (the explorer's view)."""
    fig, axes = plt.subplots(1, 3, figsize=(15, 5), layout="constrained", width_ratios=[1.1, 1, 1.1])
    stroboscopic(result, n_frames=n_frames, stretch=stretch, ax=axes[0])
    trajectories(result, stretch=stretch, ax=axes[1])
    arc_length(result, ax=axes[2])
    return fig


#: figure kinds by name, for the widgets
PLOTTERS = {f.__name__: f for f in (stroboscopic, trajectories, arc_length, overview)}


def save_figure(fig: Figure, path, dpi: int = 100) -> Path:
    """Write ``fig`` as PNG (parent folders created); modest dpi keeps the files small."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=dpi)
    return path


def write_animation(result: SimulationResult, path, n_frames: int = 60, fps: int = 10,
                    stretch: float | None = None, dpi: int = 70) -> Path:
    """Animate the tether (GIF via Pillow) to ``path``; nothing is shown or stored in a notebook.

    Parameters
    ----------
    result : SimulationResult
    path : str or Path
        Output ``.gif`` file.
    n_frames, fps, dpi : int
        Frames (>= 2, evenly spaced from 0 to the final time), frames per second, resolution.
    stretch : float or None
        x stretch factor (None: :func:`x_stretch`).

    Returns
    -------
    Path
    """
    from matplotlib.animation import FuncAnimation, PillowWriter

    path = Path(path)
    if path.suffix.lower() != ".gif":
        raise ValueError(f"path={str(path)!r}: only .gif animations are written")
    path.parent.mkdir(parents=True, exist_ok=True)
    stretch = x_stretch(result) if stretch is None else float(stretch)
    N = result.params.n_particles
    orb = result.orbiting
    idx = snapshot_indices(result, n_frames)
    fig = Figure(figsize=(4.5, 5.5), layout="constrained")  # not pyplot: never displayed
    ax = fig.add_subplot()
    ax.set_xlim(orb[..., 0].min() - 1.0, orb[..., 0].max() + 1.0)
    ax.set_ylim(orb[..., 1].min() - 20.0, orb[..., 1].max() + 20.0)
    _frame_axes(ax, stretch)
    (tether,) = ax.plot([], [], "-k", lw=1)
    (crawler,) = ax.plot([], [], "o", color=COLORS["crawler"], mec="k")
    label = ax.set_title("")

    def draw(j):
        i = idx[j]
        tether.set_data(orb[i, :N, 0], orb[i, :N, 1])
        if result.S0 is not None:
            crawler.set_data([orb[i, N, 0]], [orb[i, N, 1]])
        label.set_text(f"t = {result.t[i]:.0f} s")
        return tether, crawler, label

    FuncAnimation(fig, draw, frames=len(idx), blit=False).save(path, writer=PillowWriter(fps=fps), dpi=dpi)
    return path
