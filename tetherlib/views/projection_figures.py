"""Figures out of the orbit plane (notebook 17): the tether in two projections, in the orbit plane
and across it, and the rigid dumbbell's pitch and roll against the angle equations.

The family of :mod:`tetherlib.views.orbit_figures`: made by :func:`~.style.new_figure`, finished by
:func:`~.style.finish`, runs in the run colours, the bodies in theirs; simulations are lines,
independent equations open circles. Every function takes ``axes`` = None and returns the Figure;
none changes rcParams. Positions are drawn in the paper's orbiting frame
(:mod:`tetherlib.views.frames`): z toward the Earth downward, mother on top, the horizontal axis
stretched by a round factor that its label states.
"""
from __future__ import annotations

import math
from collections.abc import Mapping

import numpy as np
from matplotlib.figure import Figure
from matplotlib.lines import Line2D

from ..analysis import out_of_plane as oop
from ..model.result import SimulationResult
from .frames import frame_axes, nice_floor, snapshot_indices, x_stretch
from .style import BODY_COLORS, FONT, finish, new_figure, run_color


def cross_stretch(results: Mapping[str, SimulationResult], target: float = 1.0) -> float:
    """A round stretch factor (1, 2, 5, 10, ..., at most 1e4) for the cross-track offset against z,
    so that its drawn extent is about ``target`` times the z extent (as :func:`~.frames.x_stretch`)."""
    orb = [r.orbiting for r in results.values()]
    width = max(max(float(np.ptp(o[..., 2])) if o.shape[-1] == 3 else 0.0 for o in orb), 1e-9)
    height = max(float(np.ptp(o[..., 1])) for o in orb)
    return min(nice_floor(max(target * height / width, 1.0)), 1e4)


def plot_projections(results: SimulationResult | Mapping[str, SimulationResult], n_frames: int = 5,
                     stretch: float | None = None, normal_stretch: float | None = None,
                     axes=None) -> Figure:
    """The tether in two projections beside each other: in the orbit plane (left: x in the flight
    direction against z toward the Earth, the frames of the paper's Figs. 2-5) and across it
    (right: the cross-track offset along the orbit normal against the same z), at ``n_frames``
    common times from 0 to the end of the shortest run.

    Each run is drawn in its run colour, later snapshots darker; the crawler is a red dot and the
    end bodies squares in their colours (outlined in the run's colour). A planar run (two
    components) lies on the right panel's zero line.

    Parameters
    ----------
    results : SimulationResult or mapping label -> SimulationResult
    n_frames : int
        Snapshots (>= 2), the first at t = 0, the last at the shortest run's final time.
    stretch : float or None
        Factor by which x is drawn stretched against z (None: :func:`~.frames.x_stretch` over
        all runs).
    normal_stretch : float or None
        The same for the cross-track offset (None: :func:`cross_stretch`).
    axes : two matplotlib Axes or None

    Returns
    -------
    Figure
        Tether lines have gid ``tether-<run>-<sample index>`` (in-plane) and
        ``normal-<run>-<sample index>`` (cross-track).
    """
    runs = {"run": results} if isinstance(results, SimulationResult) else dict(results)
    if not runs:
        raise ValueError("results={} is empty; give at least one labelled SimulationResult")
    fig, axes = new_figure(axes, ncols=2, figsize=(9.6, 6.6))
    ax_in, ax_n = axes[0], axes[1]
    stretch = x_stretch(runs) if stretch is None else float(stretch)
    normal_stretch = cross_stretch(runs) if normal_stretch is None else float(normal_stretch)
    shortest = min(runs.values(), key=lambda r: r.t_final)
    times = shortest.t[snapshot_indices(shortest, n_frames)]
    handles = []
    for i, (label, r) in enumerate(runs.items()):
        c = run_color(i)
        N, orb = r.params.n_particles, r.orbiting
        normal = orb[..., 2] if orb.shape[-1] == 3 else np.zeros(orb.shape[:2])
        idx = np.clip(np.searchsorted(r.t, times - 1e-9), 0, r.t.size - 1)
        for f, j in enumerate(idx):
            alpha = 0.35 + 0.65 * f / max(len(idx) - 1, 1)
            for ax, h, gid in ((ax_in, orb[j, :, 0], "tether"), (ax_n, normal[j], "normal")):
                ax.plot(h[:N], orb[j, :N, 1], "-", color=c, lw=1.1, alpha=alpha, gid=f"{gid}-{i}-{j}")
                for body, b, marker in (("mother", 0, "s"), ("subsatellite", N - 1, "s"), ("crawler", N, "o")):
                    if body != "crawler" or r.S0 is not None:
                        ax.plot(h[b], orb[j, b, 1], marker, color=BODY_COLORS[body], mec=c, mew=0.8,
                                ms=6 if body == "crawler" else 4.5, alpha=alpha, zorder=3)
        handles.append(Line2D([], [], color=c, lw=2.0, label=label))
    frame_axes(ax_in, stretch)
    frame_axes(ax_n, normal_stretch)
    ax_n.set_xlabel("cross-track (m), orbit normal" + (f", drawn ×{normal_stretch:g} vs z"
                                                        if normal_stretch != 1.0 else ""))
    lo = min(ax_in.get_ylim()[1], ax_n.get_ylim()[1])
    hi = max(ax_in.get_ylim()[0], ax_n.get_ylim()[0])
    for ax in (ax_in, ax_n):
        ax.set_ylim(hi, lo)  # the same z range, downward
    ax_in.set_title("in the orbit plane")
    ax_n.set_title("across it (along the orbit normal)")
    handles += [Line2D([], [], ls="", marker="o" if b == "crawler" else "s", color=BODY_COLORS[b], mec="k",
                       mew=0.6, ms=7, label=b) for b in ("mother", "subsatellite", "crawler")]
    step = (times[-1] - times[0]) / max(len(times) - 1, 1)
    fig.legend(handles=handles, loc="outside lower center", ncols=min(len(handles), 4), fontsize=FONT["legend"],
               title=f"snapshots every {step:.0f} s from 0 to {times[-1]:.0f} s (later: darker)",
               title_fontsize=FONT["legend"])
    return finish(fig)


def plot_dumbbell_angles(checks: Mapping[str, object], axes=None) -> Figure:
    """The rigid dumbbell's pitch and roll (top two panels, deg, against orbits): the compiled
    Cartesian run (lines) and the angle equations integrated independently (open circles); and
    |simulated - equations| of both angles (bottom, rad, log).

    Parameters
    ----------
    checks : mapping label -> ``analysis.out_of_plane.DumbbellCheck``
    axes : three matplotlib Axes or None
    """
    fig, axes = new_figure(axes, nrows=3, figsize=(9.0, 7.6), sharex=True, height_ratios=(1.3, 1.3, 1.0))
    floor = np.inf
    for i, (label, chk) in enumerate(checks.items()):
        c = run_color(i)
        r = chk.result
        orbit = 2.0 * math.pi / r.params.mean_motion
        x = r.t / orbit
        every = max(1, x.size // 40)
        for ax, sim, eq in ((axes[0], chk.pitch, chk.angles.pitch), (axes[1], chk.roll, chk.angles.roll)):
            ax.plot(x, np.degrees(sim), color=c, lw=1.2, label=f"{label}: simulated")
            ax.plot(x[i::every], np.degrees(eq[i::every]), "o", color=c, ms=4, mfc="none", mew=1.0,
                    label=f"{label}: angle equations")
        err = np.maximum(np.abs(chk.pitch - chk.angles.pitch), np.abs(chk.roll - chk.angles.roll))[1:]
        axes[2].semilogy(x[1:], np.maximum(err, 1e-17), color=c, lw=1.0, label=label)
        if np.any(err > 0):
            floor = min(floor, float(np.percentile(err[err > 0], 1)))
    for ax in axes[:2]:
        ax.axhline(0.0, color="0.6", lw=0.8)
    axes[0].set(ylabel="pitch θ (deg)", title="Rigid dumbbell out of the plane: pitch (in it) and roll (across it)")
    axes[1].set(ylabel="roll φ (deg)")
    axes[2].set(xlabel="t (orbits)", ylabel="larger |simulated −\nequations| (rad)")
    axes[2].set_ylim(bottom=max(0.3 * floor, 1e-17) if np.isfinite(floor) else 1e-17)
    axes[0].legend(loc="upper left", bbox_to_anchor=(1.02, 1.0), borderaxespad=0.0)
    axes[2].legend(loc="upper left", bbox_to_anchor=(1.02, 1.0), borderaxespad=0.0)
    return finish(fig)


def plot_roll_transit(results: Mapping[str, SimulationResult], reference: str | None = None,
                      axes=None) -> Figure:
    """The crawler's arc length from the mother (top, m) and its difference from the ``reference``
    run (bottom, m: the first run by default), against time, for runs started with different
    out-of-plane librations.

    Parameters
    ----------
    results : mapping label -> SimulationResult
    reference : str or None
        Label of the run the others are compared with (None: the first).
    axes : two matplotlib Axes or None
    """
    if not results:
        raise ValueError("results={} is empty; give at least one labelled SimulationResult")
    ref = results[reference if reference is not None else next(iter(results))]
    fig, axes = new_figure(axes, nrows=2, figsize=(9.0, 6.4), sharex=True, height_ratios=(1.6, 1.0))
    for i, (label, r) in enumerate(results.items()):
        c = run_color(i)
        axes[0].plot(r.t, r.s, color=c, lw=1.2, label=label)
        t, ds = oop.arc_difference(r, ref)
        axes[1].plot(t, ds, color=c, lw=1.2, label=label)
    axes[0].set(ylabel="crawler's arc length s (m)\nfrom the mother",
                title="The crawler's transit with an out-of-plane libration")
    axes[1].set(xlabel="t (s)", ylabel="s − s of the first run (m)")
    axes[1].axhline(0.0, color="0.6", lw=0.8)
    axes[0].legend(loc="upper left", bbox_to_anchor=(1.02, 1.0), borderaxespad=0.0)
    return finish(fig)


__all__ = ["cross_stretch", "plot_projections", "plot_dumbbell_angles", "plot_roll_transit"]
