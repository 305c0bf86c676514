"""Figures of the verification and investigation notebooks (06-11).

The same family as :mod:`tetherlib.views.paper_figures`: made by :func:`~.style.new_figure`,
finished by :func:`~.style.finish`, bodies in their colours, several runs in the run colours.
Every function takes ``ax`` (or ``axes``) = None and returns the Figure; none changes rcParams.
"""
from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np
from matplotlib import patheffects
from matplotlib.colors import TwoSlopeNorm
from matplotlib.figure import Figure
from matplotlib.lines import Line2D

from ..model.result import SimulationResult
from .frames import frame_axes, x_stretch
from .style import BODIES, BODY_COLORS, FONT, SIZES, finish, new_figure, run_color, run_style

_OUTSIDE = {"loc": "upper left", "bbox_to_anchor": (1.02, 1.0), "borderaxespad": 0.0}


def plot_invariant_drifts(results: Mapping[str, SimulationResult], ax=None) -> Figure:
    """Relative drift of the conserved quantity (energy; Jacobi for linear gravity) against time.

    Parameters
    ----------
    results : mapping label -> SimulationResult
    ax : matplotlib Axes or None
    """
    fig, ax = new_figure(ax, figsize=(9.0, 5.0))
    for i, (label, r) in enumerate(results.items()):
        q = r.jacobi if r.params.gravity == "linear" else r.energy
        d = np.abs(q - q[0]) / r.energy_scale
        ax.semilogy(r.t, np.maximum(d, 1e-17), label=label, lw=1, color=run_color(i))
    ax.set(xlabel="t (s)", ylabel="|E - E0| / (M n² L²)", title="Drift of the conserved quantity")
    ax.legend(title="E (exact gravity),\nJacobi (linear)", **_OUTSIDE)
    return finish(fig)


def plot_libration(t: np.ndarray, angle: np.ndarray, omega_fit: float, omega_theory: float,
                   ax=None) -> Figure:
    """Libration angle (deg) against time (s) with the fitted and theoretical frequency (rad/s)."""
    fig, ax = new_figure(ax)
    ax.plot(t, np.degrees(angle), lw=1.2, color=run_color(0), label=f"simulated, ω = {omega_fit:.6e} rad/s")
    ax.plot(t, np.degrees(angle[0]) * np.cos(omega_theory * t), "--", lw=1.2, color=run_color(2),
            label=f"√3 n (1 - θ0²/4) = {omega_theory:.6e} rad/s")
    ax.set(xlabel="t (s)", ylabel="chord angle from vertical (deg)", title="Libration of the straight tether")
    ax.legend(loc="lower left")
    return finish(fig)


def plot_tolerance(table: np.ndarray, ax=None) -> Figure:
    """Arrival-time change (s, vs the tightest rtol), energy drift and residual against rtol."""
    fig, ax = new_figure(ax)
    ref = table["arrival_time"][np.argmin(table["rtol"])]
    ax.loglog(table["rtol"], np.maximum(np.abs(table["arrival_time"] - ref), 1e-9), "o-", color=run_color(0),
              label="|arrival - arrival(tightest)| (s)")
    ax.loglog(table["rtol"], table["energy_drift"], "s-", color=run_color(1), label="energy drift / (M n² L²)")
    ax.loglog(table["rtol"], table["max_residual"], "^-", color=run_color(2), label="max constraint residual (m)")
    ax.set(xlabel="integrator rtol", title="Results against the integrator tolerance")
    ax.invert_xaxis()
    ax.legend(loc="best")
    return finish(fig)


def plot_crossing_maps(results: Mapping[str, SimulationResult], axes=None, title: str | None = None) -> Figure:
    """Three panels over time: |cumulative kinetic-energy change| at crossings, bend angles, s(t).

    Parameters
    ----------
    results : mapping label -> SimulationResult
        Typically one run per crossing map.
    axes : three Axes or None
        Stacked, sharing t.
    title : str or None
        Figure title.
    """
    fig, axes = new_figure(axes, 3, 1, figsize=(8.0, 8.6), sharex=True)
    for i, (label, r) in enumerate(results.items()):
        c, color = r.crossings, run_color(i)
        if c.size:
            cum = np.cumsum(c["d_kinetic_energy"]) / r.energy_scale
            axes[0].semilogy(c["t"], np.maximum(np.abs(cum), 1e-17), "-", lw=0.8, color=color)
            for sign, marker in ((1, "^"), (-1, "v")):
                pick = np.sign(cum) == sign
                axes[0].semilogy(c["t"][pick], np.abs(cum[pick]), marker, ms=4, color=color)
            axes[1].plot(c["t"], np.degrees(np.abs(c["bend_angle"])), ".", ms=4, color=color)
        axes[2].plot(r.t, r.s, lw=1.2, color=color, label=f"{label}: {r.end} at {r.t_final:.0f} s")
    axes[0].set_ylabel("|cumulative ΔE| at joints\n/ (M n² L²); ▲ gain, ▼ loss")
    axes[1].set_ylabel("|bend angle| at\nthe joint (deg)")
    axes[2].set(ylabel="crawler s (m)\nfrom the mother", xlabel="t (s)")
    axes[2].invert_yaxis()  # mother (s = 0) on top, as in every s(t) figure
    axes[2].legend(loc="best")
    for a in axes:
        a.grid(True, lw=0.3, alpha=0.5)
    if title is not None:
        fig.suptitle(title, fontsize=FONT["title"])
    return finish(fig)


def plot_trajectories(results: Mapping[str, SimulationResult], ax=None,
                      bodies: Sequence[str] = ("crawler", "mother", "subsatellite")) -> Figure:
    """Tracks of the bodies of several runs in the orbiting frame: colour = body, line style = run.

    Parameters
    ----------
    results : mapping label -> SimulationResult
    ax : matplotlib Axes or None
    bodies : sequence of str
        Bodies to draw.
    """
    fig, ax = new_figure(ax, figsize=SIZES["wide_frame"])
    for i, (label, r) in enumerate(results.items()):
        for b in bodies:
            xz = r.body(b)
            ax.plot(xz[:, 0], xz[:, 1], linestyle=run_style(i), color=BODY_COLORS[b], lw=1.2,
                    gid=f"track-{b}-{i}")
            ax.plot(xz[-1, 0], xz[-1, 1], "x", color=BODY_COLORS[b], ms=8, mew=2)
    frame_axes(ax, x_stretch(results, bodies=list(bodies)))
    ax.set_anchor("W")  # the frame's aspect leaves room: keep it beside the legends, not centred
    runs = [Line2D([], [], color="k", linestyle=run_style(i), label=f"{label} ({r.end} at {r.t_final:.0f} s)")
            for i, (label, r) in enumerate(results.items())]
    sizes = {"fontsize": FONT["legend"], "title_fontsize": FONT["legend"]}
    ax.add_artist(ax.legend(handles=runs, title="run (x: end)", **_OUTSIDE, **sizes))
    ax.legend(handles=[Line2D([], [], color=BODY_COLORS[b], lw=2, label=b) for b in BODIES if b in bodies],
              title="body", loc="lower left", bbox_to_anchor=(1.02, 0.0), borderaxespad=0.0, **sizes)
    ax.set_title("Trajectories in the orbiting frame")
    return finish(fig)


def plot_convergence(table: np.ndarray, value: str = "arrival_time", ax=None) -> Figure:
    """``value`` against N for each lumping (table from ``analysis.checks.convergence_table``)."""
    fig, ax = new_figure(ax)
    for i, lump in enumerate(np.unique(table["lumping"])):
        sub = table[table["lumping"] == lump]
        ax.semilogx(sub["n_particles"], sub[value], "o-", color=run_color(i), label=f"lumping = {lump}")
    names = {"arrival_time": "arrival at the end body (s)", "t_within_100m": "first within 100 m (s)"}
    ax.set(xlabel="particles N", ylabel=names.get(value, value.replace("_", " ")),
           title="Convergence in the number of particles")
    ax.legend(loc="best")
    ax.grid(True, lw=0.3, alpha=0.5)
    return finish(fig)


def plot_transit_sweep(table: np.ndarray, closed_form: dict | None = None,
                       closed_form_near: dict | None = None, paper_time: float | None = None,
                       neutral: dict | None = None, axes=None) -> Figure:
    """Two stacked panels against S0: arrival at an end body, and first time within 100 m of it.

    Parameters
    ----------
    table : structured array from ``tetherlib.sweep`` (with ``t_within_100m``)
    closed_form, closed_form_near : dict label -> (S0 array, t array), optional
        Closed-form curves (s) for the upper (arrival) and lower (within 100 m) panels.
    paper_time : float, optional
        A reference time to mark on both panels (the paper's 4816 s).
    neutral : dict label -> neutral point (m), optional
    axes : two Axes or None
    """
    fig, axes = new_figure(axes, 2, 1, figsize=(8.0, 8.0), sharex=True)
    Ns = np.unique(table["n_particles"])
    for ax, col, curves, title in ((axes[0], "arrival_time", closed_form, "arrival at the end body"),
                                   (axes[1], "t_within_100m", closed_form_near, "first within 100 m of it")):
        for i, N in enumerate(Ns):
            sub = np.sort(table[table["n_particles"] == N], order="S0")
            ax.plot(sub["S0"], sub[col], "o", ms=4, color=run_color(i + 1), label=f"N = {N}")
        for j, (label, (s, t)) in enumerate((curves or {}).items()):
            ax.plot(s, t, color="k", lw=1, linestyle=run_style(j), label=label)
        for sn in (neutral or {}).values():
            ax.axvline(sn, color="grey", lw=0.6, ls=":")
        if paper_time is not None:
            ax.axhline(paper_time, color="tab:gray", lw=1.2, ls="-.", label=f"paper {paper_time:.0f} s")
        ax.set(ylabel="time (s)", title=title)
        ax.legend(**_OUTSIDE)
        ax.grid(True, lw=0.3, alpha=0.5)
    axes[1].set_xlabel("S0 (m) from the mother; dotted: neutral points")
    return finish(fig)


def plot_tension_map(result: SimulationResult, ax=None) -> Figure:
    """String tension (N) over time and arc length; black contour where it crosses zero."""
    fig, ax = new_figure(ax, figsize=(9.0, 5.0))
    T = result.tension
    s = (np.arange(T.shape[1]) + 0.5) * result.params.string_length
    # colour range from the 99.5th percentile: a few spikes at crossings would wash out the rest
    lim = float(np.percentile(np.abs(T), 99.5)) or 1.0
    keep = ~result.is_event
    mesh = ax.pcolormesh(result.t[keep], s, np.clip(T[keep].T, -lim, lim), cmap="PuOr",
                         norm=TwoSlopeNorm(0.0, -lim, lim), shading="nearest", rasterized=True)
    if T.min() < 0.0:
        ax.contour(result.t[keep], s, T[keep].T, levels=[0.0], colors="k", linewidths=0.6)
    ax.plot(result.t, result.s, color=BODY_COLORS["crawler"], lw=1.4, label="crawler", gid="track-crawler",
            path_effects=[patheffects.withStroke(linewidth=3, foreground="w")])
    ax.invert_yaxis()
    ax.set(xlabel="t (s)", ylabel="s (m) from the mother",
           title=f"String tension, N = {result.params.n_particles}, S0 = {result.S0} m ({result.end})")
    ax.legend(loc="lower left")
    fig.colorbar(mesh, ax=ax, label="tension (N), clipped\n(orange: the string pushes)")
    return finish(fig)


def plot_escape(results: Mapping[str, SimulationResult], law: dict, ax=None) -> Figure:
    """|s - s_n| (m) against time (s), simulated (solid) and the cosh law (dashed, label -> (t, s - s_n))."""
    fig, ax = new_figure(ax)
    for i, (label, r) in enumerate(results.items()):
        ax.semilogy(r.t, np.abs(r.s - r.neutral_point), color=run_color(i), lw=1.2, label=label)
    for i, (label, (t, s)) in enumerate(law.items()):
        ax.semilogy(t, np.abs(s), "--", color=run_color(i), lw=1.2, label=label)
    ax.set(xlabel="t (s)", ylabel="|s - s_n| (m)", title="Escape from the neutral point")
    ax.legend(loc="best")
    ax.grid(True, lw=0.3, alpha=0.5)
    return finish(fig)
