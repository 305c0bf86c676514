"""The paper's orbiting frame on paper: x stretch, axis labels and orientation, sample times.

Figures of positions are drawn in ``SimulationResult.orbiting``: x in the flight direction, z
toward the Earth, origin at the system's centre of mass, z increasing downward (nadir down,
mother on top) as in the paper. The tether barely leaves the local vertical (x spans ~100 m
against ~1000 m in z), so x is drawn stretched: tick values stay true metres and the stretch
factor is stated on the x label.
"""
from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np
from matplotlib.axes import Axes

from ..model.result import SimulationResult

_NICE = np.array([1.0, 2.0, 5.0])


def nice_floor(v: float) -> float:
    """Largest number of the form {1, 2, 5} x 10^k not above ``v`` (``v`` >= 1)."""
    e = np.floor(np.log10(v))
    m = _NICE[_NICE * 10**e <= v * (1 + 1e-12)]
    return float(m[-1] * 10**e)


def x_stretch(results: SimulationResult | Mapping[str, SimulationResult], target: float = 1.0,
              bodies: Sequence[str] | None = None) -> float:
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
    pts = np.concatenate([r.orbiting[..., :2].reshape(-1, 2) if bodies is None else  # x, z (3D: not the normal)
                          np.concatenate([r.body(b)[:, :2] for b in bodies]) for r in runs])
    width = max(float(np.ptp(pts[:, 0])), 1e-9)
    return min(nice_floor(max(target * float(np.ptp(pts[:, 1])) / width, 1.0)), 1e4)


def x_label(stretch: float) -> str:
    """x axis label naming the stretch factor, e.g. ``x (m), flight direction, drawn ×5 vs z``."""
    return f"x (m), flight direction, drawn ×{stretch:g} vs z"


def frame_axes(ax: Axes, stretch: float = 1.0) -> None:
    """Label ``ax`` as the orbiting frame, z downward, x drawn ``stretch`` times wider than z."""
    ax.set_aspect(1.0 / stretch, adjustable="box")
    if not ax.yaxis_inverted():
        ax.invert_yaxis()  # z toward the Earth drawn downward: mother on top
    ax.set(xlabel=x_label(stretch) if stretch != 1.0 else "x (m), flight direction",
           ylabel="z (m), toward Earth")
    ax.grid(True, lw=0.3, alpha=0.5)


def snapshot_indices(result: SimulationResult, n_frames: int) -> np.ndarray:
    """Indices of the samples nearest ``n_frames`` evenly spaced times from 0 to the final time."""
    if not isinstance(n_frames, (int, np.integer)) or n_frames < 2:
        raise ValueError(f"n_frames={n_frames!r} must be an integer >= 2")
    targets = np.linspace(result.t[0], result.t_final, n_frames)
    idx = np.clip(np.searchsorted(result.t, targets), 0, result.t.size - 1)
    idx[-1] = result.t.size - 1  # the final (arrival) sample itself
    return idx


def time_marks(t_final: float, n: int = 5) -> np.ndarray:
    """Round times (s), about ``n`` of them from 0 to ``t_final``, for marks on the tracks."""
    step = nice_floor(max(t_final / n, 1.0))
    return np.arange(0.0, t_final + 1e-9, step)


def spread_labels(points: np.ndarray, ax: Axes, min_dx: float = 0.16, min_dy: float = 0.05) -> list[int]:
    """Which of ``points`` (data coordinates, in order) can carry a label without crowding.

    A point is kept when it is at least ``min_dx`` of the axes width or ``min_dy`` of its
    height away from every point kept before it. Distances are measured in fractions of the
    data limits, which the layout does not change, so the choice holds at any figure size
    close to the one the defaults are made for (a 9 pt label is ~0.04 of a 5 in axes).

    Returns
    -------
    list of int
        Indices into ``points``.
    """
    ax.autoscale_view()
    (x0, x1), (y0, y1) = ax.get_xlim(), ax.get_ylim()
    frac = (np.asarray(points, float) - [min(x0, x1), min(y0, y1)]) / [abs(x1 - x0) or 1.0, abs(y1 - y0) or 1.0]
    kept: list[int] = []
    for i, p in enumerate(frac):
        if all(abs(p[0] - frac[j][0]) >= min_dx or abs(p[1] - frac[j][1]) >= min_dy for j in kept):
            kept.append(i)
    return kept
