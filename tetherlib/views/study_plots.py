"""Figures of the verification and investigation notebooks (06-11).

Every function takes ``ax`` (or ``axes``) = None, draws into it or into a new figure, and
returns the Figure; none changes global matplotlib settings.
"""
from __future__ import annotations

import numpy as np


def _axes(ax, ncols: int = 1, figsize=(6.4, 4.0)):
    import matplotlib.pyplot as plt

    if ax is None:
        # dpi on the figure (not rcParams) keeps the PNGs stored in notebooks small
        fig, ax = plt.subplots(1, ncols, figsize=figsize, layout="constrained", dpi=80)
        return fig, ax
    first = ax[0] if isinstance(ax, (list, tuple, np.ndarray)) else ax
    return first.figure, ax


def plot_invariant_drifts(results: dict, ax=None):
    """Relative drift of the conserved quantity (energy; Jacobi for linear gravity) against time.

    Parameters
    ----------
    results : dict of str -> SimulationResult
    ax : matplotlib Axes, optional
    """
    fig, ax = _axes(ax)
    for label, r in results.items():
        q = r.jacobi if r.params.gravity == "linear" else r.energy
        d = np.abs(q - q[0]) / r.energy_scale
        ax.semilogy(r.t, np.maximum(d, 1e-17), label=label, lw=1)
    ax.set_xlabel("t [s]")
    ax.set_ylabel("|E - E0| / (M n² L²)")
    ax.set_title("conserved-quantity drift")
    ax.legend(fontsize=7)
    return fig


def plot_libration(t: np.ndarray, angle: np.ndarray, omega_fit: float, omega_theory: float, ax=None):
    """Libration angle (deg) against time with the fitted and theoretical frequency (rad/s)."""
    fig, ax = _axes(ax)
    ax.plot(t, np.degrees(angle), lw=1, label=f"simulated, ω = {omega_fit:.6e} rad/s")
    a0 = np.degrees(angle[0])
    ax.plot(t, a0 * np.cos(omega_theory * t), "--", lw=1, label=f"√3 n = {omega_theory:.6e} rad/s")
    ax.set_xlabel("t [s]")
    ax.set_ylabel("chord angle from vertical [deg]")
    ax.legend(fontsize=7)
    return fig


def plot_tolerance(table: np.ndarray, ax=None):
    """Arrival-time change (s, vs the tightest rtol) and energy drift against integrator rtol."""
    fig, ax = _axes(ax)
    ref = table["arrival_time"][np.argmin(table["rtol"])]
    ax.loglog(table["rtol"], np.maximum(np.abs(table["arrival_time"] - ref), 1e-9), "o-",
              label="|arrival - arrival(tightest)| [s]")
    ax.loglog(table["rtol"], table["energy_drift"], "s-", label="energy drift / (M n² L²)")
    ax.loglog(table["rtol"], table["max_residual"], "^-", label="max constraint residual [m]")
    ax.set_xlabel("rtol")
    ax.invert_xaxis()
    ax.legend(fontsize=7)
    return fig


def plot_crossing_maps(results: dict, axes=None):
    """Three panels: cumulative kinetic-energy change at crossings, bend angles, s(t)."""
    fig, axes = _axes(axes, 3, figsize=(12, 3.6))
    for label, r in results.items():
        c = r.crossings
        if c.size:
            axes[0].plot(c["t"], np.cumsum(c["d_kinetic_energy"]) / r.energy_scale, ".-", lw=1, label=label)
            axes[1].plot(c["t"], np.degrees(np.abs(c["bend_angle"])), ".", ms=3, label=label)
        axes[2].plot(r.t, r.s, lw=1, label=f"{label}: {r.end} {r.t_final:.0f} s")
    # symlog: round-off (elastic, ~1e-12) and blow-up (paper map) on one axis
    axes[0].set_yscale("symlog", linthresh=1e-10)
    axes[0].set_ylabel("cumulative ΔE at joints / (M n² L²)")
    axes[1].set_ylabel("|bend angle| at the joint [deg]")
    axes[2].set_ylabel("crawler arc length s [m]")
    for a in axes:
        a.set_xlabel("t [s]")
        a.legend(fontsize=6)
    return fig


def plot_trajectories(results: dict, ax=None, bodies=("crawler", "mother", "subsatellite")):
    """Tracks of the bodies in the paper's orbiting frame (x flight, z toward the Earth), m."""
    fig, ax = _axes(ax)
    styles = {"crawler": "-", "mother": "--", "subsatellite": ":"}
    for i, (label, r) in enumerate(results.items()):
        for b in bodies:
            xz = r.body(b)
            ax.plot(xz[:, 0], xz[:, 1], styles.get(b, "-"), color=f"C{i}", lw=1,
                    label=f"{label} {b}" if b == "crawler" or i == 0 else None)
    ax.invert_yaxis()  # z toward the Earth: down on the page
    ax.set_xlabel("x (flight direction) [m]")
    ax.set_ylabel("z (toward the Earth) [m]")
    ax.legend(fontsize=6)
    return fig


def plot_convergence(table: np.ndarray, value: str = "arrival_time", ax=None):
    """``value`` against N for each lumping (table from ``run_checks.convergence_table``)."""
    fig, ax = _axes(ax)
    for lump in np.unique(table["lumping"]):
        sub = table[table["lumping"] == lump]
        ax.semilogx(sub["n_particles"], sub[value], "o-", label=f"lumping = {lump}")
    ax.set_xlabel("particles N")
    ax.set_ylabel(value.replace("_", " ") + (" [s]" if "time" in value else ""))
    ax.legend(fontsize=7)
    return fig


def plot_transit_sweep(table: np.ndarray, closed_form: dict | None = None,
                       closed_form_near: dict | None = None, paper_time=None,
                       neutral: dict | None = None, axes=None):
    """Two panels against S0: arrival at an end body, and first time within 100 m of it.

    Parameters
    ----------
    table : structured array from ``tetherlib.sweep`` (``tetherlib.sweeps.sweep``) (with ``t_within_100m``)
    closed_form, closed_form_near : dict label -> (S0 array, t array), optional
        Closed-form curves (s) for the left (arrival) and right (within 100 m) panels.
    paper_time : float, optional
        A reference time to mark on both panels (the paper's 4816 s).
    neutral : dict label -> neutral point (m), optional
    axes : two matplotlib Axes, optional
    """
    fig, axes = _axes(axes, 2, figsize=(11, 4.0))
    Ns = np.unique(table["n_particles"])
    for ax, col, curves, title in ((axes[0], "arrival_time", closed_form, "arrival at the end body"),
                                   (axes[1], "t_within_100m", closed_form_near, "first within 100 m of it")):
        for i, N in enumerate(Ns):
            sub = np.sort(table[table["n_particles"] == N], order="S0")
            ax.plot(sub["S0"], sub[col], "o", ms=2.5, color=f"C{i}", label=f"N = {N}")
        curves = curves or {}
        for j, (label, (s, t)) in enumerate(curves.items()):
            shade = 0.3 + 0.6 * j / max(1, len(curves) - 1)
            ax.plot(s, t, "-", color="k", lw=1, alpha=shade, label=label)
        for label, sn in (neutral or {}).items():
            ax.axvline(sn, color="grey", lw=0.6, ls=":")
        if paper_time is not None:
            ax.axhline(paper_time, color="r", lw=0.8, ls="--", label=f"paper {paper_time:.0f} s")
        ax.set_xlabel("S0 [m from the mother]")
        ax.set_ylabel("time [s]")
        ax.set_title(title, fontsize=9)
        ax.legend(fontsize=6, ncol=2)
    return fig


def plot_tension_map(result, ax=None):
    """String tension (N) over time and arc length; white contour where it crosses zero."""
    from matplotlib.colors import TwoSlopeNorm

    fig, ax = _axes(ax)
    T = result.tension
    s = (np.arange(T.shape[1]) + 0.5) * result.params.string_length
    # colour range from the 99.5th percentile: a few spikes at crossings would wash out the rest
    lim = float(np.percentile(np.abs(T), 99.5)) or 1.0
    norm = TwoSlopeNorm(0.0, -lim, lim)
    keep = ~result.is_event
    mesh = ax.pcolormesh(result.t[keep], s, np.clip(T[keep].T, -lim, lim), cmap="RdBu_r", norm=norm,
                         shading="nearest", rasterized=True)
    if T.min() < 0.0:
        ax.contour(result.t[keep], s, T[keep].T, levels=[0.0], colors="k", linewidths=0.6)
    ax.plot(result.t, result.s, color="y", lw=0.8, label="crawler")
    ax.invert_yaxis()
    ax.set_xlabel("t [s]")
    ax.set_ylabel("arc length from the mother [m]")
    ax.legend(fontsize=7, loc="lower left")
    fig.colorbar(mesh, ax=ax, label="tension [N], clipped (blue: pushing)")
    return fig


def plot_escape(results: dict, law: dict, ax=None):
    """|s - s_n| (m) against time, simulated and the cosh law (dict label -> (t, s))."""
    fig, ax = _axes(ax)
    for i, (label, r) in enumerate(results.items()):
        ax.semilogy(r.t, np.abs(r.s - r.neutral_point), color=f"C{i}", lw=1, label=label)
    for i, (label, (t, s)) in enumerate(law.items()):
        ax.semilogy(t, np.abs(s), "--", color=f"C{i}", lw=1, label=label)
    ax.set_xlabel("t [s]")
    ax.set_ylabel("|s - s_n| [m]")
    ax.legend(fontsize=6)
    return fig
