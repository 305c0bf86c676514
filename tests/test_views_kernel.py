"""Every explorer built many times headless in a real kernel, as papermill and nbval run them.

``make reproduce`` once sat for the 900 s cell timeout, kernel idle, at an Explore cell built on
``ipywidgets.interactive`` + ``plt.show()``: the output capture (``with out:``) made nbclient,
playing the front end, send comm messages on the shell channel while it awaited the cell's
reply there, and such a send can swallow the reply's wake-up (``tetherlib.views.explorer``).
The race is rare, so this test checks its precondition, which is deterministic: in every
explorer cell no Output widget starts a capture and the client sends nothing to the kernel;
and every reply is picked up at once. A control cell with ``interactive`` shows that the checks
see a capture when there is one.
"""
import collections
import datetime
import time

import nbformat
import pytest
from nbclient import NotebookClient
from nbclient.output_widget import OutputWidget

from tetherlib.apps.reproduce import kernel_sockets
from tetherlib.views import HINT

#: ~45 s: a real kernel runs every explorer many times (make test-slow)
pytestmark = pytest.mark.slow

REPEATS = 10  #: builds of each explorer function: every figure kind (at most 6) and two redraws each
TIMEOUT = 60  #: s per explorer cell; a missed reply would show as a lag of this size

SETUP = """\
import tetherlib as tl
import tetherlib.views as tv
from tetherlib.views import view3d
S0 = [600.0, 605.0, 610.0]
tv.s0_n_explorer("arc_length", params=tl.MAST_6, t_end=200.0)  # loads or compiles the kernels
"""
#: explorer function -> the source of its i-th build (cycling through its figure kinds)
BUILDS = {
    "s0_n_explorer": "tv.s0_n_explorer({kind!r}, params=tl.MAST_6, S0=S0[{i} % 3], t_end=200.0)",
    "full_explorer": "tv.full_explorer(params=tl.MAST_6, S0=S0[{i} % 3], t_end=200.0, plot={kind!r})",
    "study_explorer": "tv.study_explorer({kind!r}, S0=S0[{i} % 3], t_end=200.0)",
    "elastic_explorer": "tv.elastic_explorer(S0=S0[{i} % 3], N=6, t_end=200.0)",
    "out_of_plane_explorer": "view3d.out_of_plane_explorer(S0=S0[{i} % 3], t_end=200.0)",
}
KINDS = {"s0_n_explorer": ["stroboscopic", "trajectories", "arc_length", "tension", "crossings", "escape"],
         "full_explorer": ["overview", "arc_length", "trajectories"],
         "study_explorer": ["trajectories", "tension", "crossings", "escape"],
         "elastic_explorer": ["overview"], "out_of_plane_explorer": ["3d"]}
#: explorer function -> a control change that redraws (every fifth build makes it)
CHANGES = {"out_of_plane_explorer": "box.time.value = 3"}  # the time slider moves the 3D view
CHANGE = "box.controls['S0'].value = 595.0"
#: the old path, for the control: the checks must see its capture
CONTROL = "import ipywidgets\nipywidgets.interactive(lambda x: print(x), x=1)"


class Recorder(NotebookClient):
    """A NotebookClient that counts, per cell, Output captures started by the kernel."""

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        self.captures = collections.Counter()
        self.picked_up = {}

    def handle_comm_msg(self, outs, msg, cell_index):
        if msg["content"].get("data", {}).get("state", {}).get("msg_id"):
            self.captures[cell_index] += 1  # an Output widget's capture (``with out:``) began
        super().handle_comm_msg(outs, msg, cell_index)


def _notebook():
    nb = nbformat.v4.new_notebook()
    nb.metadata["kernelspec"] = {"name": "python3", "display_name": "Python 3", "language": "python"}
    nb.cells = [nbformat.v4.new_code_cell(SETUP)]
    names = [None]
    for name, template in BUILDS.items():
        for i in range(REPEATS):
            kind = KINDS[name][i % len(KINDS[name])]
            src = template.format(kind=kind, i=i)
            if i % 5 == 4:  # every fifth build also changes a control: a redraw
                src = f"box = {src}\n{CHANGES.get(name, CHANGE)}\nbox"
            nb.cells.append(nbformat.v4.new_code_cell(src))
            names.append(name)
    nb.cells.append(nbformat.v4.new_code_cell(CONTROL))
    names.append("control")
    return nb, names


@pytest.fixture(scope="module")
def executed(monkeypatch_module):
    sends = collections.Counter()
    original = OutputWidget.send

    def counting_send(self, *args, **kwargs):
        sends[self.executor.current_cell_index] += 1
        return original(self, *args, **kwargs)

    monkeypatch_module.setattr(OutputWidget, "send", counting_send)
    nb, names = _notebook()
    # Unix sockets, not TCP ports that a kernel of the other test worker can be handed too
    with kernel_sockets() as sockets:
        client = Recorder(nb, kernel_name="python3", record_timing=True, config=sockets,
                          timeout_func=lambda cell: 600 if cell is nb.cells[0] else TIMEOUT)

        def executing(cell, cell_index):
            client.current_cell_index = cell_index

        def executed(cell, cell_index, execute_reply):
            client.picked_up[cell_index] = time.time()

        client.on_cell_execute, client.on_cell_executed = executing, executed
        t0 = time.perf_counter()
        client.execute()
    return nb, names, client, sends, time.perf_counter() - t0


@pytest.fixture(scope="module")
def monkeypatch_module():
    mp = pytest.MonkeyPatch()
    yield mp
    mp.undo()


def test_no_explorer_captures_output_or_makes_the_client_send(executed):
    nb, names, client, sends, seconds = executed
    explorer_cells = [i for i, n in enumerate(names) if n in BUILDS]
    assert len(explorer_cells) == REPEATS * len(BUILDS)
    assert not {i: client.captures[i] for i in explorer_cells if client.captures[i]}
    assert not {i: sends[i] for i in explorer_cells if sends[i]}
    # the checks do see the old path: interactive captures, and the client answers on the shell channel
    control = names.index("control")
    assert client.captures[control] >= 1 and sends[control] >= 1


def test_every_reply_is_picked_up_at_once(executed):
    nb, names, client, sends, seconds = executed
    lags = {}
    for i, cell in enumerate(nb.cells[:-1]):  # not the control: its capture may itself lose a reply
        replied = datetime.datetime.fromisoformat(cell.metadata["execution"]["shell.execute_reply"])
        lags[i] = client.picked_up[i] - replied.timestamp()
    assert max(lags.values()) < 5.0, {i: round(v, 2) for i, v in lags.items() if v >= 5.0}


def test_explore_cells_show_the_hint_and_no_error(executed):
    nb, names, client, sends, seconds = executed
    for i, name in enumerate(names):
        if name not in BUILDS:
            continue
        outs = nb.cells[i].outputs
        assert [o.output_type for o in outs] == ["execute_result"], (i, outs)
        data = outs[0]["data"]
        assert data["text/plain"] == HINT and HINT in data["text/html"], i
        assert "application/vnd.jupyter.widget-view+json" in data  # the live widget is still sent
