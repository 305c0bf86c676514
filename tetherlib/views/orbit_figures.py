"""Figures of the orbit as it is (notebook 16): libration forced by eccentricity, the tether's
tilt and shape under drag, the crawler with and without drag, the orbit's decay, and the
explorer's view of one run.

The family of :mod:`tetherlib.views.climber_figures`: made by :func:`~.style.new_figure`,
finished by :func:`~.style.finish`, runs in the run colours; simulations are solid lines or
markers, closed forms dashed. Every function takes ``ax`` (or ``axes``) = None and returns the
Figure; none changes rcParams.
"""
from __future__ import annotations

import math
from collections.abc import Mapping, Sequence

import numpy as np
from matplotlib.figure import Figure

from ..analysis import climber as cl
from ..analysis import orbit_study as ost
from ..model.result import SimulationResult
from .style import FONT, finish, new_figure, run_color, run_style

_OUTSIDE = {"loc": "upper left", "bbox_to_anchor": (1.02, 1.0), "borderaxespad": 0.0}


def plot_eccentric_libration(librations: Sequence[ost.Libration], axes=None) -> Figure:
    """The rigid dumbbell's pitch on eccentric orbits: pitch / e against true anomaly (top:
    simulated lines, the classical equation as open circles, the small-e linear solution
    sin nu - sin(sqrt(3) nu) / sqrt(3) as a broad grey band beneath) and |simulated - classical|
    (bottom, rad, log).

    Parameters
    ----------
    librations : sequence of ``orbit_study.Libration``
    axes : two matplotlib Axes or None
    """
    fig, axes = new_figure(axes, nrows=2, figsize=(9.0, 6.5), sharex=True, height_ratios=(2.0, 1.0))
    nu_max = max(float(lib.nu[-1]) for lib in librations)
    nu = np.linspace(0.0, nu_max, 2000)
    axes[0].plot(nu / (2 * math.pi), np.sin(nu) - np.sin(ost.SQRT3 * nu) / ost.SQRT3, "-", color="0.8", lw=6.0,
                 solid_capstyle="butt", label="linear, small e:\nsin ν − sin(√3 ν)/√3")
    floor = np.inf
    for i, lib in enumerate(librations):
        c = run_color(i)
        x = lib.nu / (2 * math.pi)
        every = max(1, x.size // 45)
        axes[0].plot(x, lib.simulated / lib.e, color=c, lw=1.2, label=f"e = {lib.e:g}, simulated")
        axes[0].plot(x[i::every], lib.classical[i::every] / lib.e, "o", color=c, ms=4, mfc="none", mew=1.0,
                     label=f"e = {lib.e:g}, classical equation")
        diff = np.abs(lib.simulated - lib.classical)[1:]
        axes[1].semilogy(x[1:], np.maximum(diff, 1e-16), color=c, lw=1.0, label=f"e = {lib.e:g}")
        floor = min(floor, float(np.percentile(diff[diff > 0], 1)) if np.any(diff > 0) else 1e-16)
    axes[0].axhline(0.0, color="0.6", lw=0.8)
    axes[0].set(ylabel="pitch θ / e", title="Rigid dumbbell on an eccentric orbit, started at rest at perigee")
    axes[1].set(xlabel="true anomaly ν (orbits)", ylabel="|simulated − classical| (rad)")
    axes[1].set_ylim(bottom=max(0.3 * floor, 1e-16))
    axes[0].legend(**_OUTSIDE)
    axes[1].legend(**_OUTSIDE)
    return finish(fig)


def plot_tilt_vs_altitude(altitudes: np.ndarray, closed: Mapping[str, np.ndarray], table: np.ndarray,
                          axes=None) -> Figure:
    """The tether's tilt under drag against altitude: |tilt| (top, deg, log) of the straight rigid
    closed form (lines) and of the flexible tether (markers: the end-to-end chord and the
    principal axis), and the flexible tether's tilt over the closed form (bottom).

    Parameters
    ----------
    altitudes : array
        Altitudes of the closed-form curves, m.
    closed : mapping label -> tilt (rad) at ``altitudes``, one curve per solar flux; the label
        must contain the flux as ``F10.7 = <value>`` for the markers of the same flux to take its
        colour.
    table : ``orbit_study.tilt_table``'s table
    axes : two matplotlib Axes or None
    """
    fig, axes = new_figure(axes, nrows=2, figsize=(9.0, 7.0), sharex=True, height_ratios=(2.0, 1.2))
    fluxes = sorted(set(float(f) for f in table["f107"]))
    colour = {}
    for i, (label, th) in enumerate(closed.items()):
        c = run_color(i)
        for f in fluxes:
            if f"F10.7 = {f:g}" in label:
                colour[f] = c
        axes[0].semilogy(np.asarray(altitudes) / 1e3, np.degrees(np.abs(th)), "-", color=c, lw=1.2,
                         label=f"{label}: straight rigid closed form")
    for j, f in enumerate(fluxes):
        rows = table[table["f107"] == f]
        c = colour.get(f, run_color(len(closed) + j))
        h = rows["altitude"] / 1e3
        axes[0].semilogy(h, np.degrees(np.abs(rows["simulated"])), "o", color=c, ms=6, mfc="none", mew=1.5,
                         label=f"F10.7 = {f:g}: flexible, end-to-end chord")
        axes[0].semilogy(h, np.degrees(np.abs(rows["principal"])), "s", color=c, ms=4,
                         label=f"F10.7 = {f:g}: flexible, principal axis")
        axes[1].plot(h, rows["simulated"] / rows["closed_form"], "o-", color=c, ms=6, mfc="none", mew=1.5, lw=0.8,
                     label=f"F10.7 = {f:g}: chord")
        axes[1].plot(h, rows["principal"] / rows["closed_form"], "s-", color=c, ms=4, lw=0.8,
                     label=f"F10.7 = {f:g}: principal axis")
        axes[1].plot(h, rows["local"] / rows["closed_form"], ":", color=c, lw=1.2,
                     label=f"F10.7 = {f:g}: closed form with local air")
    axes[1].axhline(1.0, color="0.6", lw=0.8)
    axes[0].set(ylabel="|tilt| (deg; the mother trails)",
                title="Tilt of the MAST tether under drag (NRLMSIS 2.1, ap = 4)")
    axes[1].set(xlabel="altitude of the centre of mass (km)", ylabel="flexible / closed form")
    axes[0].legend(**_OUTSIDE)
    axes[1].legend(**_OUTSIDE)
    return finish(fig)


def plot_tether_shapes(runs: Mapping[str, tuple[SimulationResult, float]], ax=None) -> Figure:
    """The flexible tether's time-mean shape under drag, each scaled by its closed-form tilt:
    along-track offset from the centre of mass's local vertical over |tan theta_cf| (m) against
    height above the centre of mass (m). A straight tether at the closed form's tilt is the
    dashed line for every case.

    Parameters
    ----------
    runs : mapping label -> (the run of ``orbit_study.tilt_run``, theta_cf (rad))
    ax : matplotlib Axes or None
    """
    fig, ax = new_figure(ax, figsize=(8.0, 6.0))
    lo, hi = 0.0, 0.0
    for i, (label, (r, th)) in enumerate(runs.items()):
        rel, _ = ost.local_frame(r)
        N = r.params.n_particles
        shape = np.trapezoid(rel[:, :N], r.t, axis=0) / (r.t[-1] - r.t[0])
        ax.plot(shape[:, 1] / abs(math.tan(th)), shape[:, 0], linestyle=run_style(i), color=run_color(i), lw=1.6,
                label=label)
        lo, hi = min(lo, float(shape[:, 0].min())), max(hi, float(shape[:, 0].max()))
    x = np.array([lo, hi])
    ax.plot(-x, x, "--", color="0.4", lw=1.0, label="straight, at the closed form's tilt")
    ax.axvline(0.0, color="0.8", lw=0.8)
    ax.axhline(0.0, color="0.8", lw=0.8)
    ax.set(xlabel="along-track offset / |tan θ_cf| (m; > 0: ahead)", ylabel="height above the centre of mass (m)",
           title="Mean shape of the flexible tether under drag (mother on top)")
    ax.legend(**_OUTSIDE)
    return finish(fig)


def plot_crawler_drag(runs: Mapping[tuple[float, bool], SimulationResult], within: float = 100.0,
                      axes=None) -> Figure:
    """The crawler with and without drag: arc length (top; the first approach within ``within``
    m of the end body as a dot) and the power lost to drag (bottom, W) against time; one colour per
    start, drag solid, no air dashed.

    Parameters
    ----------
    runs : mapping (S0 (m), drag (bool)) -> SimulationResult, as from ``orbit_study.crawler_table``
    within : float
        Distance of the first approach, m.
    axes : two matplotlib Axes or None
    """
    fig, axes = new_figure(axes, nrows=2, figsize=(9.0, 6.5), sharex=True, height_ratios=(2.0, 1.0))
    starts = sorted({float(S0) for S0, _ in runs})
    for (S0, drag), r in runs.items():
        c = run_color(starts.index(float(S0)))
        style = "-" if drag else "--"
        label = f"S0 = {S0:g} m, {'drag' if drag else 'no air'}"
        axes[0].plot(r.t, r.s, style, color=c, lw=1.2, label=label)
        tw = r.time_within(within)
        if tw is not None:
            axes[0].plot([tw], [np.interp(tw, r.t, r.s)], "o", color=c, ms=5)
        if drag and r.drag_work.size:
            keep = np.r_[True, np.diff(r.t) > 0.0]
            t, w = r.t[keep], r.drag_work[keep]
            axes[1].plot(t, -np.gradient(w, t), style, color=c, lw=1.0, label=label)
    axes[0].invert_yaxis()
    axes[0].set(ylabel="s (m from the mother)",
                title=f"The paper's runs with and without drag (dots: first within {within:g} m of the end body)")
    axes[1].set(xlabel="t (s)", ylabel="power lost to drag (W)")
    axes[0].legend(**_OUTSIDE)
    if axes[1].lines:
        axes[1].legend(**_OUTSIDE)
    return finish(fig)


def plot_decay(decays: Mapping[str, ost.Decay], fit_until: Mapping[str, float] | None = None, ax=None) -> Figure:
    """Osculating semi-major axis of the centre of mass, a - a(0) (m), against time (s), with
    the textbook rate as a dashed line from a(0) and the end of the fitted window as a dotted
    vertical line.

    Parameters
    ----------
    decays : mapping label -> ``orbit_study.Decay``
    fit_until : mapping label -> time (s) up to which that decay's rate was fitted
    ax : matplotlib Axes or None
    """
    fig, ax = new_figure(ax)
    for i, (label, d) in enumerate(decays.items()):
        c = run_color(i)
        ax.plot(d.t, d.a - d.a[0], color=c, lw=1.2, label=f"{label}: simulated")
        if d.textbook != 0.0:
            ax.plot(d.t, d.textbook * d.t, "--", color=c, lw=1.0,
                    label=f"{label}: textbook −ρ (C_d A/M) √(μa) = {1e3 * d.textbook:.0f} mm/s")
        if fit_until and label in fit_until:
            ax.axvline(fit_until[label], color=c, lw=0.8, ls=":", label=f"{label}: end of the fitted window")
    ax.set(xlabel="t (s)", ylabel="a − a(0) (m)", title="Decay of the orbit of the centre of mass")
    ax.legend(loc="lower left")
    return finish(fig)


def plot_orbit_run(result: SimulationResult, classical: tuple[np.ndarray, np.ndarray] | None = None,
                   tilt: float | None = None, axes=None) -> Figure:
    """One run on an eccentric orbit and/or in air: the end-to-end pitch (top, deg, from the
    local vertical of the centre of mass) with the drag-free classical libration equation of
    the rigid dumbbell (dashed) and the straight rigid tether's tilt under drag on a circular
    orbit (dotted), and the altitude of the reference orbit (bottom, km) with the power lost to drag
    (W, right axis): the explorer's figure.

    Parameters
    ----------
    result : SimulationResult
    classical : (t (s), theta (rad)) or None
    tilt : float or None
        rad.
    axes : two matplotlib Axes or None
    """
    fig, axes = new_figure(axes, nrows=2, figsize=(9.0, 6.5), sharex=True)
    p = result.params
    th = ost.local_pitch(result) if result.params.gravity != "linear" else np.unwrap(cl.pitch(result)[0])
    axes[0].plot(result.t, np.degrees(th), color=run_color(0), lw=1.2, label=f"simulated, N = {p.n_particles}")
    if classical is not None:
        axes[0].plot(classical[0], np.degrees(classical[1]), "--", color=run_color(1), lw=1.0,
                     label="rigid dumbbell, no air (classical equation)")
    if tilt is not None:
        axes[0].axhline(math.degrees(tilt), color=run_color(2), ls=":", lw=1.2,
                        label="straight rigid tilt under drag (circular orbit)")
    axes[0].axhline(0.0, color="0.8", lw=0.8)
    axes[0].legend(loc="best", fontsize=FONT["legend"])
    ref = result.reference_orbit()
    axes[1].plot(result.t, (ref[:, 0] - p.r_earth) / 1e3, color="0.3", lw=1.2)
    axes[0].set(ylabel="pitch θ (deg)",
                title=f"e = {p.eccentricity:g}, perigee {p.altitude / 1e3:g} km, air: {p.atmosphere}")
    axes[1].set(xlabel="t (s)", ylabel="reference orbit's altitude (km)")
    if result.drag_work.size and np.any(result.drag_work != 0.0):
        keep = np.r_[True, np.diff(result.t) > 0.0]
        t, w = result.t[keep], result.drag_work[keep]
        twin = axes[1].twinx()
        twin.plot(t, -np.gradient(w, t), color=run_color(3), lw=1.0)
        twin.set_ylabel("power lost to drag (W)", color=run_color(3))
    return finish(fig)
