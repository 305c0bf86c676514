"""Figures of the late phase (notebook 14): arrival distributions of ensembles and their quantiles
against a parameter (restitution e, N).

Every plot function takes ``ax=None`` (a new figure is made), returns the Figure and never changes
rcParams; colours and sizes are those of :mod:`tetherlib.views.style`.
"""
from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np
from matplotlib.figure import Figure

from ..analysis.ensemble_summary import END_BODIES, member_end
from .style import finish, new_figure, run_color


def _arrivals(table: np.ndarray) -> np.ndarray:
    ok = np.array([member_end(e, err) in END_BODIES for e, err in zip(table["end"], table["error"])], bool)
    return np.sort(table["arrival_time"][ok])


def plot_arrival_cdfs(tables: Mapping[str, np.ndarray], paper: float | None = 4816.0, ax=None) -> Figure:
    """Fraction of each ensemble's members that have reached an end body against time (s).

    Parameters
    ----------
    tables : mapping label -> ensemble table (``tetherlib.analysis.ensemble.ensemble``)
        One step curve each; members that never arrive keep it below 1.
    paper : float or None
        A time to mark (the paper's 4816 s for Fig. 2), s.
    ax : Axes or None
    """
    fig, ax = new_figure(ax)
    for i, (label, tab) in enumerate(tables.items()):
        t = _arrivals(tab)
        n = len(tab)
        if t.size:
            ax.step(np.r_[t[0], t], np.r_[0.0, np.arange(1, t.size + 1) / n], where="post", color=run_color(i),
                    label=f"{label} ({t.size}/{n} arrive)")
        else:
            ax.plot([], [], color=run_color(i), label=f"{label} (0/{n} arrive)")
    if paper is not None:
        ax.axvline(paper, color="0.4", ls=":", label=f"the paper's {paper:g} s")
    ax.set(xlabel="t (s)", ylabel="fraction of members arrived", ylim=(0.0, 1.05),
           title="Arrival at an end body: empirical distribution over twin runs")
    ax.legend(loc="lower right", fontsize="small")
    return finish(fig)


def plot_quantiles_vs(rows: Mapping[str, Sequence[tuple[float, dict]]], xlabel: str, log_x: bool = False,
                      ax=None) -> Figure:
    """Median arrival time (s) with its 5-95 % and 25-75 % ranges against a parameter.

    Parameters
    ----------
    rows : mapping label -> sequence of (x, summary)
        ``summary`` as from ``tetherlib.analysis.ensemble.summarise``; an x without arrivals is left out.
    xlabel : str
        The parameter's name and unit.
    log_x : bool
        Logarithmic x axis (e.g. for N).
    ax : Axes or None
    """
    fig, ax = new_figure(ax)
    for i, (label, pts) in enumerate(rows.items()):
        pts = [(x, s["arrival"]) for x, s in pts if s["arrival"] is not None]
        if not pts:
            continue
        x = np.array([p[0] for p in pts], float) * (1.0 + 0.01 * (i - (len(rows) - 1) / 2))  # side by side
        q = {k: np.array([p[1][k] for p in pts]) for k in (5, 25, 50, 75, 95)}
        c = run_color(i)
        ax.vlines(x, q[5], q[95], color=c, lw=1.0)
        ax.vlines(x, q[25], q[75], color=c, lw=4.0, alpha=0.6)
        ax.plot(x, q[50], "o-", color=c, label=label)
    if log_x:
        ax.set_xscale("log")
    ax.set(xlabel=xlabel, ylabel="arrival time (s)",
           title="Arrival: median (dots), 25-75 % (thick) and 5-95 % (thin) of the members")
    ax.legend(fontsize="small")
    return finish(fig)
