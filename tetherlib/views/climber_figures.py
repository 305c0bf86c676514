"""Figures of the driven climber (notebook 13): pitch histories, libration left against speed,
the paused transit, and the explorer's view of one transit.

The family of :mod:`tetherlib.views.study_figures`: made by :func:`~.style.new_figure`, finished
by :func:`~.style.finish`, runs in the run colours; flexible results are solid lines, the
rigid-tether closed form dashed. Every function takes ``ax`` (or ``axes``) = None and returns the
Figure; none changes rcParams.
"""
from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np
from matplotlib.figure import Figure

from ..analysis import climber as cl
from ..model.result import SimulationResult
from .style import BODY_COLORS, FONT, finish, new_figure, run_color

_OUTSIDE = {"loc": "upper left", "bbox_to_anchor": (1.02, 1.0), "borderaxespad": 0.0}


def _legs_pitch(runs: Sequence[SimulationResult]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(t, s, theta) of runs that follow one another, on one clock (s, m, rad)."""
    ts, ss, ths, t0 = [], [], [], 0.0
    for r in runs:
        ts.append(t0 + r.t)
        ss.append(r.s)
        ths.append(cl.pitch(r)[0])
        t0 += r.t_final
    return np.concatenate(ts), np.concatenate(ss), np.concatenate(ths)


def plot_pitch_histories(flexible: Mapping[str, Sequence[SimulationResult]],
                         closed: Mapping[str, tuple[np.ndarray, np.ndarray]], axes=None) -> Figure:
    """Crawler arc length (top) and pitch angle (bottom, deg) against time for several transits.

    Parameters
    ----------
    flexible : mapping label -> runs (one transit: its legs in order), drawn solid
    closed : mapping label -> (t (s), theta (rad)) of the rigid closed form, drawn dashed in the
        colour of the same label
    axes : two matplotlib Axes or None
    """
    fig, axes = new_figure(axes, nrows=2, figsize=(9.0, 6.5), sharex=True)
    for i, (label, runs) in enumerate(flexible.items()):
        t, s, th = _legs_pitch(runs)
        axes[0].plot(t, s, color=run_color(i), lw=1.2, label=label)
        axes[1].plot(t, np.degrees(th), color=run_color(i), lw=1.2, label=f"{label}, flexible")
        if label in closed:
            tc, thc = closed[label]
            axes[1].plot(tc, np.degrees(thc), "--", color=run_color(i), lw=1.0, label=f"{label}, rigid closed form")
    axes[0].set(ylabel="s (m from the mother)", title="Climber transits: arc length and tether pitch")
    axes[0].invert_yaxis()
    axes[1].set(xlabel="t (s)", ylabel="pitch θ (deg, toward the flight direction)")
    axes[1].axhline(0.0, color="0.7", lw=0.8)
    axes[1].legend(**_OUTSIDE)
    return finish(fig)


def plot_libration_vs_speed(curves: Mapping[str, tuple[np.ndarray, np.ndarray]],
                            points: Mapping[str, tuple[np.ndarray, np.ndarray]], period: float,
                            length: float, ramp: float, ax=None, title: str = "") -> Figure:
    """Libration amplitude a whole transit leaves (deg) against the climber's speed (m/s).

    Parameters
    ----------
    curves : mapping label -> (speeds, amplitudes rad), lines (closed forms)
    points : mapping label -> (speeds, amplitudes rad), markers (simulations); an amplitude of
        pi/2 or more (the tether tumbles) is drawn at the top of the axes as an x
    period : float
        Libration period (s), for the top axis: transit time in periods.
    length, ramp : float
        Tether length (m) and ramp time (s) of the transits (transit time L / V + ramp).
    ax : matplotlib Axes or None
    """
    fig, ax = new_figure(ax, figsize=(9.0, 5.0))
    top = 0.0
    for i, (label, (v, a)) in enumerate(curves.items()):
        ax.plot(v, np.degrees(a), "-" if i == 0 else "--", color=run_color(i), lw=1.2, label=label)
        top = max(top, float(np.nanmax(np.degrees(a))))
    ceiling = 1.15 * top
    for j, (label, (v, a)) in enumerate(points.items()):
        a = np.degrees(np.asarray(a, dtype=float))
        ok = a < 90.0
        c = run_color(len(curves) + j)
        ax.plot(np.asarray(v)[ok], a[ok], "o", color=c, ms=6, label=label)
        if np.any(~ok):
            ax.plot(np.asarray(v)[~ok], np.full((~ok).sum(), ceiling), "x", color=c, ms=8, mew=2,
                    label=f"{label}: tumbles (≥ 90°, drawn at the top)")
    ax.set(xlabel="climber speed V (m/s)", ylabel="libration amplitude left (deg)", ylim=(0.0, 1.2 * ceiling),
           title=title or "Libration a whole transit leaves")
    v_min = min(float(np.min(v)) for v, _ in list(curves.values()) + list(points.values()))
    lo, hi = ax.get_xlim()
    for k in range(1, 5):  # speeds at which the transit lasts k libration periods
        v = length / (k * period - ramp) if k * period > ramp else np.inf
        if max(lo, v_min) < v < hi:
            ax.axvline(v, color="0.75", lw=0.8, ls=":")
            ax.text(v, 1.17 * ceiling, f"{k}P", ha="center", va="top", fontsize=FONT["annotation"], color="0.4")
    ax.set_xlim(lo, hi)
    ax.legend(title="dotted: transit time = k libration periods P", **_OUTSIDE)
    return finish(fig)


def plot_pause(plain: Sequence[SimulationResult], paused: Sequence[SimulationResult],
               closed: Mapping[str, tuple[np.ndarray, np.ndarray]], free: Mapping[str, SimulationResult],
               axes=None) -> Figure:
    """A transit without and with the pause: arc length (top) and pitch (bottom, deg) against
    time, then the free libration after docking (continued on the same clock).

    Parameters
    ----------
    plain, paused : runs of the two transits (their legs in order)
    closed : mapping "plain"/"paused" -> (t, theta) of the rigid closed form
    free : mapping "plain"/"paused" -> the free run after docking
    axes : two matplotlib Axes or None
    """
    fig, axes = new_figure(axes, nrows=2, figsize=(9.0, 6.5), sharex=True)
    for i, (key, runs) in enumerate((("plain", plain), ("paused", paused))):
        t, s, th = _legs_pitch(runs)
        c = run_color(i)
        axes[0].plot(t, s, color=c, lw=1.2, label=f"{key} transit")
        axes[1].plot(t, np.degrees(th), color=c, lw=1.2, label=f"{key}, flexible")
        if key in free and free[key] is not None:
            f = free[key]
            axes[1].plot(t[-1] + f.t, np.degrees(cl.pitch(f)[0]), color=c, lw=0.8, alpha=0.7,
                         label=f"{key}, free after docking")
            axes[1].axvline(t[-1], color=c, lw=0.6, ls=":")
        if key in closed:
            tc, thc = closed[key]
            axes[1].plot(tc, np.degrees(thc), "--", color=c, lw=1.0, label=f"{key}, rigid closed form")
    axes[0].set(ylabel="s (m from the mother)", title="Removing the libration with a pause")
    axes[0].invert_yaxis()
    axes[1].set(xlabel="t (s)", ylabel="pitch θ (deg)")
    axes[1].axhline(0.0, color="0.7", lw=0.8)
    for ax in axes:
        ax.legend(**_OUTSIDE)
    return finish(fig)


def plot_climb(runs: Sequence[SimulationResult], closed: tuple[np.ndarray, np.ndarray] | None = None,
               axes=None) -> Figure:
    """One transit (its legs): arc length, pitch (deg, with the rigid closed form) and the drive
    force (mN) against time: the explorer's figure."""
    fig, axes = new_figure(axes, nrows=3, figsize=(9.0, 7.0), sharex=True)
    t, s, th = _legs_pitch(runs)
    f = np.concatenate([r.drive_force for r in runs])
    c = BODY_COLORS["crawler"]
    axes[0].plot(t, s, color=c, lw=1.2)
    axes[0].invert_yaxis()
    axes[1].plot(t, np.degrees(th), color=run_color(0), lw=1.2, label=f"flexible, N = {runs[0].params.n_particles}")
    if closed is not None:
        axes[1].plot(closed[0], np.degrees(closed[1]), "--", color=run_color(1), lw=1.0, label="rigid closed form")
    axes[1].legend(loc="best")
    axes[2].plot(t, 1e3 * f, color=c, lw=1.0)
    axes[0].set(ylabel="s (m from the mother)", title="Driven climber")
    axes[1].set(ylabel="pitch θ (deg)")
    axes[2].set(xlabel="t (s)", ylabel="drive force (mN)")
    return finish(fig)
