"""The one look of every tetherlib figure: body colours, run colours, font sizes, size, saving.

Every plotting function of ``tetherlib.views`` makes its figure with :func:`new_figure` (or draws
into the axes it is given) and ends with :func:`finish`, which sets the font size of every axis
label, tick label, offset text, title and legend explicitly, so that a figure reads the same
whatever the user's rcParams. Nothing here changes rcParams.

Colours carry meaning: blue, green and red are the mother, the subsatellite and the crawler in
every figure; several runs (or series) in one figure take :data:`RUN_COLORS`, which avoid
those three.
"""
from __future__ import annotations

from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.legend import Legend

BODIES = ("mother", "subsatellite", "crawler")
#: one colour per body, in every figure
BODY_COLORS = {"mother": "tab:blue", "subsatellite": "tab:green", "crawler": "tab:red"}
#: colours of several runs or series in one figure (none of them a body colour)
RUN_COLORS = ("black", "tab:purple", "tab:orange", "tab:brown", "tab:pink", "tab:olive", "tab:cyan",
              "tab:gray")
#: line styles that tell runs apart where the colour is the body's
RUN_STYLES = ("-", "--", ":", "-.", (0, (5, 1, 1, 1, 1, 1)), (0, (1, 3)))
#: font sizes, pt; nothing in a figure is smaller than MIN_FONT
FONT = {"tick": 9.0, "label": 10.0, "legend": 9.0, "title": 10.0, "annotation": 9.0}
MIN_FONT = 9.0
#: dots per inch on screen and in the saved PNGs: 1 pt of text is 1.39 px
DPI = 100
#: figure sizes, inches (at DPI: 800 x 500 px for one panel); no figure is wider than 10 in,
#: so that a notebook shows it unscaled
SIZES = {"panel": (8.0, 5.0), "frame": (6.4, 6.4), "wide_frame": (8.8, 6.4)}


def run_color(i: int) -> str:
    """The colour of the ``i``-th run or series of a figure (cycles through :data:`RUN_COLORS`)."""
    return RUN_COLORS[i % len(RUN_COLORS)]


def run_style(i: int):
    """The line style of the ``i``-th run where its colour is a body's (cycles)."""
    return RUN_STYLES[i % len(RUN_STYLES)]


def new_figure(ax=None, nrows: int = 1, ncols: int = 1, figsize=SIZES["panel"], **kwargs):
    """A new figure and its axes, or the figure of the given axes.

    Parameters
    ----------
    ax : Axes, array of Axes or None
        Draw into these (their figure is returned); None makes a new figure.
    nrows, ncols : int
        Grid of a new figure.
    figsize : (float, float)
        Size of a new figure, inches (drawn at :data:`DPI`).
    **kwargs
        Passed to ``plt.subplots`` for a new figure (``sharex``, ``height_ratios``, ...).

    Returns
    -------
    (Figure, Axes or array of Axes)
    """
    if ax is None:
        fig, ax = plt.subplots(nrows, ncols, figsize=figsize, dpi=DPI, layout="constrained", **kwargs)
        if nrows > 1:  # room for the tick labels at the ends of stacked panels (each overhangs by half its height)
            fig.get_layout_engine().set(hspace=0.07)
        return fig, ax
    first = np.ravel(ax)[0] if isinstance(ax, (list, tuple, np.ndarray)) else ax
    return first.figure, ax


def finish(fig: Figure) -> Figure:
    """Set the font sizes (:data:`FONT`) of every axes of ``fig``: labels, ticks, titles, legends.

    A figure title (``suptitle``) or a text placed by hand gives its size itself (``FONT``).

    Returns
    -------
    Figure
        ``fig`` itself.
    """
    for ax in fig.axes:
        _finish_axes(ax)
    return fig


def _finish_axes(ax: Axes) -> None:
    for extra in ax.artists:
        if isinstance(extra, Legend):
            # a second legend kept with ``ax.add_artist`` is clipped to the axes patch by it, and
            # matplotlib then leaves it out of the figure's tight bounding box: constrained layout
            # reserves no room for it and the inline image (bbox_inches="tight") cuts it off
            extra.set_clip_on(False)
    ax.tick_params(which="both", labelsize=FONT["tick"])
    for axis in (ax.xaxis, ax.yaxis):
        axis.label.set_fontsize(FONT["label"])
        axis.get_offset_text().set_fontsize(FONT["tick"])
    ax.title.set_fontsize(FONT["title"])
    for legend in [ax.get_legend()] + [a for a in ax.artists if isinstance(a, Legend)]:
        if legend is not None:
            for text in legend.get_texts():
                text.set_fontsize(FONT["legend"])
            legend.get_title().set_fontsize(FONT["legend"])


def save_figure(fig: Figure, path, dpi: int = DPI) -> Path:
    """Write ``fig`` as a PNG at ``dpi`` (parent folders created).

    Returns
    -------
    Path
        The file written (end the notebook line with ``;`` so that it is not echoed).
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=dpi)
    return path
