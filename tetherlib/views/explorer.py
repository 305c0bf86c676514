"""The one explorer framework: controls -> a cached run -> a figure, and what a stored cell shows.

An explorer is an :class:`Explorer` box: a row of controls, a status line and an Output widget
holding the figure. A change of a control re-simulates (through the one run cache
:data:`RUNS`, so that going back to a setting is instant) and redraws.

Why the figure is put into the Output widget by setting ``Output.outputs`` (never ``with out:``,
never ``ipywidgets.interactive`` + ``plt.show()``): capturing with ``with out:`` sets the
widget's ``msg_id``, and a headless client (nbclient under papermill, nbval or ``reproduce
--inplace``) then plays the front end: for every output captured it sends a comm message back to
the kernel on the *shell* channel, while the same client is awaiting the cell's ``execute_reply``
on that channel. jupyter_client sends through a blocking shadow of the asyncio socket, so the
send bypasses pyzmq's asyncio poller; when the reply has just reached the socket, the send
consumes the socket's edge-triggered wake-up and the poller never hears of the reply. The client
then sits, the kernel idle, until the cell timeout (900 s in ``make reproduce``) runs out. Setting
``outputs`` sends one state update from the kernel and nothing from the client, so there is no
race. ``tests/test_views_kernel.py`` builds every explorer in a real kernel and fails if any
output is captured or any reply is picked up late.
"""
from __future__ import annotations

import base64
import html
import io
import re
from collections.abc import Callable, Mapping, Sequence

import ipywidgets as W
import matplotlib.pyplot as plt
from matplotlib.figure import Figure

from ..analysis import describe
from ..model.outputs import plain_message
from ..model.params import TetherParams
from ..model.result import SimulationError, SimulationResult
from ..model.simulate import simulate
from .style import DPI

#: what an Explore cell shows where no live kernel runs it (a stored notebook, the report)
HINT = "Interactive explorer: run this cell (or Run All) in JupyterLab to use the controls."
WIDGET_MIME = "application/vnd.jupyter.widget-view+json"


class RunCache:
    """Simulations by their settings, each as ``(result, error message)``; the oldest dropped first.

    A run that fails (``SimulationError``) is kept with its partial result and the message.
    """

    def __init__(self, size: int = 32):
        self.size = int(size)
        self._runs: dict = {}

    def get(self, params: TetherParams, S0: float | None, t_end: float, dt_out: float):
        """``(SimulationResult, None)`` or ``(partial result or None, message)`` for these settings."""
        key = (params, S0, float(t_end), float(dt_out))
        if key not in self._runs:
            try:
                self._runs[key] = (simulate(params, S0, t_end=t_end, dt_out=dt_out), None)
            except SimulationError as err:
                self._runs[key] = (err.result, str(err))
            while len(self._runs) > self.size:
                self._runs.pop(next(iter(self._runs)))
        return self._runs[key]

    def __len__(self) -> int:
        return len(self._runs)


#: the run cache every explorer shares
RUNS = RunCache()


def figure_output(fig: Figure) -> dict:
    """``fig`` as a display_data output (PNG at :data:`~.style.DPI`) for ``Output.outputs``."""
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=DPI)
    w, h = fig.get_size_inches() * DPI
    return {"output_type": "display_data", "metadata": {},
            "data": {"image/png": base64.b64encode(buf.getvalue()).decode("ascii"),
                     "text/plain": f"<Figure size {w:.0f}x{h:.0f}>"}}


def status_html(result, error: str | None) -> str:
    """The status line in a reader's words (``tetherlib.analysis.describe``): how the run ended
    (a stuck crawler: the joint and why) and its joint crossings, or what went wrong, with no
    pointer to the API. ``result``: a SimulationResult, or an object with ``status_text(error)``."""
    if error and result is None:
        return f"<b>not run</b>: {html.escape(plain_message(error))}"
    if result is None:
        return ""
    text = result.status_text(error) if hasattr(result, "status_text") else describe.status_text(result, error)
    return f"<b>failed</b>: {html.escape(text)}" if error else html.escape(text)


class HintRepr:
    """Mixin for an explorer widget: its stored output is :data:`HINT` (text and HTML) beside the
    widget's view, so that a notebook saved headless says how to use it (nbval compares that text)."""

    def _repr_mimebundle_(self, **kwargs):
        bundle = super()._repr_mimebundle_(**kwargs)
        bundle["text/plain"] = HINT
        bundle["text/html"] = f"<p><i>{html.escape(HINT)}</i></p>"
        return bundle


class Explorer(HintRepr, W.VBox):
    """Controls over a figure of one run; ``redraw`` is called on every change of a control.

    Parameters
    ----------
    controls : mapping str -> ipywidgets value widget
        Their values are passed to ``compute`` by name.
    compute : callable
        ``compute(**values) -> (SimulationResult or None, error message or None)``; a
        ``ValueError`` (an invalid combination of settings) is shown in the status line.
    plot : callable
        ``plot(result) -> matplotlib Figure``.
    buttons : sequence of (label, callback)
        More buttons; ``callback(explorer)`` runs on a click.
    field_labels : mapping str -> str or None
        Model field names as the reader knows them (the controls' labels), for the messages of
        invalid settings (``{"drive_ramp": "ramps (s)"}``).
    run : bool
        Draw once at construction (False: wait for the first change or a ``redraw()``).

    Attributes
    ----------
    controls : dict of widgets; output : ipywidgets.Output (the figure); status : ipywidgets.HTML
    """

    def __init__(self, controls: Mapping, compute: Callable, plot: Callable,
                 buttons: Sequence = (), run: bool = True, field_labels: Mapping | None = None, **kwargs):
        self.controls = dict(controls)
        self.field_labels = dict(field_labels or {})
        self.output = W.Output()
        self.status = W.HTML()
        self._compute, self._plot, self._result = compute, plot, None
        row = list(self.controls.values())
        for label, callback in buttons:
            button = W.Button(description=label)
            button.on_click(lambda _b, cb=callback: cb(self))
            row.append(button)
        super().__init__([W.HBox(row, layout=W.Layout(flex_flow="row wrap")), self.status, self.output],
                         **kwargs)
        for w in self.controls.values():
            w.observe(self.redraw, names="value")
        if run:
            self.redraw()

    def in_words(self, err) -> str:
        """An invalid setting's message with the model's field names replaced by the labels of
        the controls that set them (``drive_ramp=2000.0`` -> ``ramps (s) = 2000.0``)."""
        text = plain_message(err)
        for field, label in self.field_labels.items():
            text = re.sub(rf"\b{field}=", f"{label} = ", text)
            if "_" in field:  # a field name never meant for a reader (a plain word may be one)
                text = re.sub(rf"\b{field}\b", label, text)
        return text

    def result(self) -> SimulationResult | None:
        """The run currently drawn (None before the first draw or after an invalid setting)."""
        return self._result

    def values(self) -> dict:
        """The controls' current values by name."""
        return {name: w.value for name, w in self.controls.items()}

    def redraw(self, _change=None) -> None:
        """Simulate (or take from the cache) the current setting and show its figure."""
        self.status.value = "<i>simulating...</i>"
        try:
            result, error = self._compute(**self.values())
        except ValueError as err:
            result, error = None, f"invalid setting: {self.in_words(err)}"
        self._result = result
        outputs = ()
        if result is not None:
            fig = self._plot(result)
            outputs = (figure_output(fig),)
            plt.close(fig)
        self.output.outputs = outputs  # set, never captured: see the module docstring
        self.status.value = status_html(result, error)



def hint_only(nb) -> int:
    """Replace every widget view in a notebook's outputs by the explorer hint (in place).

    A stored notebook has no widget state (it is never saved), so a widget view there can only
    show "Error displaying widget: model not found"; the hint says what to do instead. Also
    drops ``metadata.widgets``.

    Parameters
    ----------
    nb : nbformat.NotebookNode

    Returns
    -------
    int
        Number of outputs changed.
    """
    changed = 0
    for cell in nb.cells:
        for out in cell.get("outputs", []):
            data = out.get("data", {})
            if WIDGET_MIME in data:
                out["data"] = {"text/plain": HINT, "text/html": f"<p><i>{html.escape(HINT)}</i></p>"}
                changed += 1
    nb.metadata.pop("widgets", None)
    return changed
