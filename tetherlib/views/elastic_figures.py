"""Figures of the elastic tether (notebook 12): slack maps, the rigid limit, times against EA,
twin-run divergence and the energy budget.

Every function takes ``ax=None`` (a new figure is made), returns the Figure and never changes
rcParams; colours and font sizes are those of :mod:`tetherlib.views.style`.
"""
from __future__ import annotations

from collections.abc import Mapping

import numpy as np
from matplotlib.colors import ListedColormap
from matplotlib.figure import Figure

from ..model.result import SimulationResult
from .style import BODY_COLORS, finish, new_figure, run_color, run_style


def plot_slack_map(result: SimulationResult, ax=None) -> Figure:
    """String tension (N) over time and arc length, slack strings grey, with the crawler's track.

    Parameters
    ----------
    result : SimulationResult
        A run of either tether model (rigid: grey marks where a string would have to push).
    ax : Axes or None
    """
    fig, ax = new_figure(ax)
    keep = ~result.is_event
    t = result.t[keep]
    s = (np.arange(result.tension.shape[1]) + 0.5) * result.params.string_length
    T = result.tension[keep].T
    slack = result.slack_flags[keep].T
    top = float(np.percentile(T[~slack], 99.0)) if np.any(~slack) else 1.0
    mesh = ax.pcolormesh(t, s, np.ma.masked_where(slack, np.clip(T, 0.0, top)) * 1e3, cmap="viridis",
                         shading="nearest", rasterized=True, vmin=0.0, vmax=top * 1e3)
    ax.pcolormesh(t, s, np.ma.masked_where(~slack, np.ones_like(T)), cmap=ListedColormap(["0.75"]),
                  shading="nearest", rasterized=True)
    ax.plot(result.t, result.s, color=BODY_COLORS["crawler"], lw=1.2, label="crawler")
    ax.set_ylim(result.params.length, 0.0)
    ax.set(xlabel="t (s)", ylabel="arc length from the mother (m)",
           title=f"{result.params.tether} tether, N = {result.params.n_particles}, S0 = {result.S0:g} m: "
                 f"grey = slack{' (pushing)' if result.params.tether == 'rigid' else ''}")
    fig.colorbar(mesh, ax=ax, label="tension (mN), clipped at the 99th percentile")
    ax.legend(loc="lower left")
    return finish(fig)


def plot_rigid_limit(table: np.ndarray, ax=None) -> Figure:
    """Largest |s_elastic - s_rigid| before the first crossing (m) against EA (N), log-log.

    ``table`` from ``tetherlib.analysis.elastic.rigid_limit``; a 1/EA line through the first point.
    """
    fig, ax = new_figure(ax)
    EA, err = table["EA"], table["ds_before"]
    ax.loglog(EA, err, "o-", color=run_color(0), label="simulated, before the first crossing")
    ax.loglog(EA, err[0] * EA[0] / EA, "--", color=run_color(1), label="∝ 1 / EA")
    ax.loglog(EA, table["ds_all"], "s:", color=run_color(2), label="whole run (crossings included)")
    ax.set(xlabel="axial stiffness EA (N)", ylabel="max |s_elastic − s_rigid| (m)",
           title="the elastic tether tends to the rigid one as EA grows")
    ax.legend()
    ax.grid(True, which="both", lw=0.3, alpha=0.5)
    return finish(fig)


def plot_times_vs_EA(rows: Mapping[str, np.ndarray], rigid: Mapping[str, float] | None = None,
                     ax=None) -> Figure:
    """First time within 100 m of the end body (s) against EA (N), one curve per case.

    Parameters
    ----------
    rows : mapping label -> structured array with fields EA, t_within_100m
    rigid : mapping label -> the rigid tether's time (s), drawn as a horizontal line per case
    ax : Axes or None
    """
    fig, ax = new_figure(ax)
    for i, (label, tab) in enumerate(rows.items()):
        ax.semilogx(tab["EA"], tab["t_within_100m"], "o-", color=run_color(i), label=f"{label}, elastic")
        if rigid and label in rigid:
            ax.axhline(rigid[label], color=run_color(i), ls="--", lw=1.0, label=f"{label}, rigid")
    ax.set(xlabel="axial stiffness EA (N)", ylabel="first time within 100 m of the end body (s)")
    ax.legend()
    ax.grid(True, which="both", lw=0.3, alpha=0.5)
    return finish(fig)


def plot_divergence(twins: Mapping[str, dict], ax=None) -> Figure:
    """Distance between twin runs (m) against time, semilog: the growth of a 1e-9 m perturbation.

    ``twins``: label -> the dict of ``tetherlib.analysis.elastic.twin_divergence``.
    """
    fig, ax = new_figure(ax)
    for i, (label, tw) in enumerate(twins.items()):
        lam = tw["lyapunov"]
        extra = "" if not np.isfinite(lam) else f", λ = {lam:.2g} 1/s"
        ax.semilogy(tw["t"], np.maximum(tw["d"], 1e-12), color=run_color(i), ls=run_style(i), label=label + extra)
    ax.axhline(1.0, color="0.5", lw=0.8, ls=":")
    ax.set(xlabel="t (s)", ylabel="largest distance between twin runs (m)",
           title="twins start 1e-9 m apart; above 1 m (dotted) a run is a sample, not a prediction")
    ax.legend()
    ax.grid(True, which="both", lw=0.3, alpha=0.5)
    return finish(fig)


def plot_energy_budget(result: SimulationResult, ax=None) -> Figure:
    """Strain energy, dissipated energy and the balance's error against time, J / (M n^2 L^2)."""
    fig, ax = new_figure(ax)
    scale = result.energy_scale
    bal = result.energy_balance
    series = {"strain energy": result.strain_energy, "dissipated since t = 0": result.dissipated,
              "|balance − balance(0)|": np.abs(bal - bal[0])}
    for i, (label, y) in enumerate(series.items()):
        ax.semilogy(result.t, np.maximum(y / scale, 1e-16), color=run_color(i), label=label)
    ax.set(xlabel="t (s)", ylabel="energy / (M n² L²)",
           title=f"energy budget, {result.params.tether} tether, N = {result.params.n_particles}, "
                 f"S0 = {result.S0:g} m")
    ax.legend()
    ax.grid(True, which="both", lw=0.3, alpha=0.5)
    return finish(fig)
