"""An animation of the tether: a GIF file, or its bytes (never stored in a notebook)."""
from __future__ import annotations

import tempfile
from pathlib import Path

from matplotlib.animation import FuncAnimation, PillowWriter
from matplotlib.figure import Figure

from ..model.result import SimulationResult
from .frames import frame_axes, snapshot_indices, x_stretch
from .style import BODY_COLORS, FONT, finish


def write_animation(result: SimulationResult, path, n_frames: int = 60, fps: int = 10,
                    stretch: float | None = None, dpi: int = 70) -> Path:
    """Animate the tether (GIF via Pillow) to ``path``; nothing is shown or stored in a notebook.

    Parameters
    ----------
    result : SimulationResult
    path : str or Path
        Output ``.gif`` file (parent folders are created).
    n_frames, fps, dpi : int
        Frames (>= 2, evenly spaced from 0 to the final time), frames per second, resolution.
    stretch : float or None
        x stretch factor (None: :func:`~.frames.x_stretch`).

    Returns
    -------
    Path
    """
    path = Path(path)
    if path.suffix.lower() != ".gif":
        raise ValueError(f"path={str(path)!r}: only .gif animations are written")
    idx = snapshot_indices(result, n_frames)
    path.parent.mkdir(parents=True, exist_ok=True)
    stretch = x_stretch(result) if stretch is None else float(stretch)
    N, orb = result.params.n_particles, result.orbiting
    fig = Figure(figsize=(4.8, 5.6), layout="constrained")  # not pyplot: never displayed
    ax = fig.add_subplot()
    ax.set_xlim(orb[..., 0].min() - 1.0, orb[..., 0].max() + 1.0)
    ax.set_ylim(orb[..., 1].min() - 20.0, orb[..., 1].max() + 20.0)
    frame_axes(ax, stretch)
    (tether,) = ax.plot([], [], "-k", lw=1)
    ends = {b: ax.plot([], [], "s", color=BODY_COLORS[b], mec="k")[0] for b in ("mother", "subsatellite")}
    (crawler,) = ax.plot([], [], "o", color=BODY_COLORS["crawler"], mec="k")
    label = ax.set_title("", fontsize=FONT["title"])
    finish(fig)

    def draw(j):
        i = idx[j]
        tether.set_data(orb[i, :N, 0], orb[i, :N, 1])
        ends["mother"].set_data([orb[i, 0, 0]], [orb[i, 0, 1]])
        ends["subsatellite"].set_data([orb[i, N - 1, 0]], [orb[i, N - 1, 1]])
        if result.S0 is not None:
            crawler.set_data([orb[i, N, 0]], [orb[i, N, 1]])
        label.set_text(f"t = {result.t[i]:.0f} s")
        return tether, crawler, label

    FuncAnimation(fig, draw, frames=len(idx), blit=False).save(path, writer=PillowWriter(fps=fps), dpi=dpi)
    return path


def animation_bytes(result: SimulationResult, **options) -> bytes:
    """The GIF of :func:`write_animation` as bytes, for a download or an inline image.

    Written to a private temporary folder (Pillow writes files) that is removed at once: nothing
    is left in the working directory, which for the web app is the server's.

    Parameters
    ----------
    result : SimulationResult
    **options
        ``n_frames``, ``fps``, ``stretch``, ``dpi`` of :func:`write_animation`.
    """
    with tempfile.TemporaryDirectory(prefix="tetherlib-animation-") as folder:
        return write_animation(result, Path(folder) / "animation.gif", **options).read_bytes()
