"""``python -m tetherlib reproduce``: parameters reach the notebooks that have them, figures are
collected, the site is built, failures give a non-zero status. Runs on two tiny notebooks."""
import json
from pathlib import Path

import nbformat
import pytest

from tetherlib.apps import reproduce
from tetherlib.apps.cli import main


def _notebook(path, params_src, body_src):
    nb = nbformat.v4.new_notebook()
    p = nbformat.v4.new_code_cell(params_src)
    p.metadata["tags"] = ["parameters"]
    nb.cells = [nbformat.v4.new_markdown_cell("# A tiny notebook"), p, nbformat.v4.new_code_cell(body_src)]
    nb.metadata["kernelspec"] = {"display_name": "Python 3", "language": "python", "name": "python3"}
    nbformat.write(nb, path)


FIG = """
from pathlib import Path
import matplotlib.figure
fig = matplotlib.figure.Figure(figsize=(1, 1))
fig.add_subplot().plot([0, 1], [0, S0])
{target}
fig.savefig(out, dpi=20)
print("S0 =", S0)
"""


@pytest.fixture()
def folder(tmp_path):
    d = tmp_path / "nbs"
    d.mkdir()
    _notebook(d / "a_with_fig_dir.ipynb", 'S0 = 600.0\nfig_dir = "../results/figures"',
              FIG.format(target='Path(fig_dir).mkdir(parents=True, exist_ok=True)\nout = Path(fig_dir, "a.png")'))
    _notebook(d / "b_png_param.ipynb", 'png_path = "b.png"\nN = 6',
              "S0 = 1.0\n" + FIG.format(target="out = png_path"))
    return d


def test_parse_value():
    assert reproduce.parse_value("620.0") == 620.0
    assert reproduce.parse_value("101") == 101
    assert reproduce.parse_value("'paper'") == "paper"
    assert reproduce.parse_value("paper") == "paper"
    assert reproduce.parse_value("[1, 2]") == [1, 2]


def test_dry_run_passes_parameters_only_where_defined(folder, tmp_path, capsys):
    assert main(["reproduce", "--notebooks", str(folder), "--out", str(tmp_path / "o"), "--dry-run",
                 "-p", "S0", "620.0", "-p", "N", "11"]) == 0
    lines = dict(line.split(": ", 1) for line in capsys.readouterr().out.strip().splitlines())
    a, b = eval(lines["a_with_fig_dir.ipynb"]), eval(lines["b_png_param.ipynb"])
    assert a == {"S0": 620.0, "fig_dir": str((tmp_path / "o" / "figures").resolve())}
    assert b == {"N": 11}


def test_the_real_notebooks_are_all_selected_in_order():
    paths = reproduce.select(reproduce.NOTEBOOKS)
    assert [p.name for p in paths] == sorted(p.name for p in paths)
    assert {"01_model.ipynb", "02_fig2_fig3_S0_600.ipynb", "05_explorer.ipynb"} <= {p.name for p in paths}
    assert "fig_dir" in reproduce.notebook_parameters(paths[0])


@pytest.mark.slow  # ~20 s: two notebooks executed
def test_run_executes_collects_figures_and_reports(folder, tmp_path):
    out = tmp_path / "out"
    assert main(["reproduce", "--notebooks", str(folder), "--out", str(out), "-p", "S0", "620.0"]) == 0
    executed = nbformat.read(out / "notebooks" / "a_with_fig_dir.ipynb", as_version=4)
    printed = "".join(o.get("text", "") for c in executed.cells if c.cell_type == "code" for o in c.outputs)
    assert "S0 = 620.0" in printed  # the -p value reached the notebook
    assert (out / "figures" / "a.png").stat().st_size > 0  # written through fig_dir
    assert (out / "figures" / "b.png").stat().st_size > 0  # copied from the png parameter
    assert (out / "site" / "index.html").exists()  # the site, from the executed notebooks
    html = (out / "site" / "notebooks" / "a_with_fig_dir.html").read_text()
    assert "S0 = 620.0" in html  # the executed copy, not the stored notebook
    assert set(json.loads((out / "timings.json").read_text())) == {"a_with_fig_dir.ipynb", "b_png_param.ipynb"}


def test_a_failing_notebook_gives_status_1(folder, tmp_path):
    _notebook(folder / "c_fails.ipynb", "x = 1.0", "assert x == 2.0")
    status = main(["reproduce", "--notebooks", str(folder), "--only", "c_fails", "--out",
                   str(tmp_path / "o"), "--no-site"])
    assert status == 1


def test_bad_folder_is_reported(tmp_path):
    assert main(["reproduce", "--notebooks", str(tmp_path / "missing"), "--dry-run"]) == 2


@pytest.mark.parametrize("path", reproduce.select(reproduce.NOTEBOOKS), ids=lambda p: p.name)
def test_notebooks_are_stored_with_small_outputs(path):
    """nbval compares against the stored outputs, so they must be there; and they stay small."""
    nb = nbformat.read(path, as_version=4)
    assert nb.metadata["kernelspec"]["name"] == "python3"
    checked = [c for c in nb.cells if c.cell_type == "code" and "nbval-check-output" in c.metadata.get("tags", [])]
    assert checked, "no result cell is tagged nbval-check-output"
    for cell in checked:
        assert cell.outputs, f"result cell without stored output (run `make notebooks`): {cell.source[:60]!r}"
    assert any("parameters" in c.metadata.get("tags", []) for c in nb.cells)
    mimes = {m for c in nb.cells if c.cell_type == "code" for o in c.outputs for m in o.get("data", {})}
    assert "image/gif" not in mimes and "video/mp4" not in mimes  # no animations in notebooks
    assert path.stat().st_size < 1_500_000


@pytest.mark.slow  # ~13 s: the notebooks executed twice
def test_two_workers_give_the_files_and_table_of_one(folder, tmp_path, capsys):
    """--jobs 2 runs the notebooks in worker processes: the same executed notebooks, figures and
    time table (every notebook, by name) as --jobs 1; a failure is still reported with its cell."""
    _notebook(folder / "c_fails.ipynb", "x = 1.0", "y = 2\nraise ValueError(f'x is {x}, not {y}')")
    outs = {}
    for jobs in (1, 2):
        out = tmp_path / f"o{jobs}"
        assert main(["reproduce", "--notebooks", str(folder), "--out", str(out), "--no-site",
                     "--jobs", str(jobs)]) == 1
        printed = capsys.readouterr()
        # the one notebook meant to fail, with its cell, and no other (a kernel that died at start-up did)
        assert [li for li in (printed.out + printed.err).splitlines() if ": FAILED:" in li] == \
            ["c_fails.ipynb: FAILED: ValueError: x is 1.0, not 2 in cell 2 ('y = 2')"]
        table = [li.split()[0] for li in printed.out.splitlines() if li.endswith(" s") is False and ".ipynb" in li
                 and "FAILED:" not in li]
        assert table == ["a_with_fig_dir.ipynb", "b_png_param.ipynb", "c_fails.ipynb"]
        assert (out / "figures" / "a.png").stat().st_size > 0 and (out / "figures" / "b.png").stat().st_size > 0
        outs[jobs] = out
    for name in ("a_with_fig_dir.ipynb", "b_png_param.ipynb"):
        texts = []
        for jobs in (1, 2):
            nb = nbformat.read(outs[jobs] / "notebooks" / name, as_version=4)
            texts.append([o.get("text", "") for c in nb.cells if c.cell_type == "code" for o in c.outputs])
        assert texts[0] == texts[1] and any("S0 =" in t for t in texts[0])
    assert list(json.loads((outs[2] / "timings.json").read_text())) == ["a_with_fig_dir.ipynb", "b_png_param.ipynb",
                                                                         "c_fails.ipynb"]


KERNEL_SOCKETS = """
from ipykernel.kernelapp import IPKernelApp
app = IPKernelApp.instance()
print(app.transport, app.ip)
"""


@pytest.mark.parametrize("where", ["out", "inplace"])
def test_the_kernels_listen_on_sockets_of_their_own(tmp_path, capsys, where):
    """The kernels reproduce starts (papermill, and nbclient for --inplace) listen on Unix sockets
    in a fresh folder, not on TCP ports that a kernel started at the same moment by another process
    can be handed too (CI, --jobs 2: a kernel died with "Address already in use"); the folder is
    removed after the run."""
    d = tmp_path / "nbs"
    d.mkdir()
    _notebook(d / "k.ipynb", "x = 1.0", KERNEL_SOCKETS)
    args = ["--inplace"] if where == "inplace" else ["--out", str(tmp_path / "o"), "--no-site"]
    assert main(["reproduce", "--notebooks", str(d), "--jobs", "1", *args]) == 0
    capsys.readouterr()
    executed = d / "k.ipynb" if where == "inplace" else tmp_path / "o" / "notebooks" / "k.ipynb"
    printed = "".join(o.get("text", "") for o in nbformat.read(executed, as_version=4).cells[-1].outputs)
    transport, ip = printed.split()
    assert transport == "ipc", printed
    assert ip.startswith("/") and not Path(ip).parent.exists(), printed


@pytest.mark.parametrize("where", ["out", "inplace"])
def test_a_kernel_is_shut_down_without_an_interrupt(tmp_path, capsys, monkeypatch, where):
    """jupyter_client interrupts a kernel before it shuts it down; landing in a message handler of
    the idle kernel, that SIGINT made ipykernel print "ERROR | KeyboardInterrupt caught in kernel"
    in a make reproduce that went well. The kernels reproduce starts (papermill, and nbclient for
    --inplace) are shut down with no signal but the shutdown's own."""
    import signal

    from jupyter_client import AsyncKernelManager

    signals, original = [], AsyncKernelManager._async_signal_kernel

    async def recording(self, signum):
        signals.append((signum, self.shutting_down))
        await original(self, signum)

    monkeypatch.setattr(AsyncKernelManager, "_async_signal_kernel", recording)
    d = tmp_path / "nbs"
    d.mkdir()
    _notebook(d / "q.ipynb", "x = 1.0", "print(x)")
    args = ["--inplace"] if where == "inplace" else ["--out", str(tmp_path / "o"), "--no-site"]
    assert main(["reproduce", "--notebooks", str(d), "--jobs", "1", *args]) == 0
    capsys.readouterr()
    assert (signal.SIGINT, True) not in signals, signals


def test_an_interrupt_outside_a_shutdown_is_still_sent(monkeypatch):
    import asyncio

    from jupyter_client import AsyncKernelManager

    sent = []

    async def interrupt(self):
        sent.append(self.shutting_down)

    monkeypatch.setattr(AsyncKernelManager, "_async_interrupt_kernel", interrupt)
    km = reproduce.quiet_shutdown_manager()()
    asyncio.run(km._async_interrupt_kernel())  # nbclient's own, on a cell's timeout
    km.shutting_down = True
    asyncio.run(km._async_interrupt_kernel())  # shutdown_kernel's
    assert sent == [False]


def test_the_longest_notebook_starts_first(folder, tmp_path):
    paths = reproduce.select(folder)
    previous = tmp_path / "timings.json"
    previous.write_text(json.dumps({"a_with_fig_dir.ipynb": 1.0, "b_png_param.ipynb": 30.0}))
    expected = reproduce.expected_seconds(paths, previous)
    assert [p.name for p in reproduce.longest_first(paths, expected)] == ["b_png_param.ipynb", "a_with_fig_dir.ipynb"]
    # without an earlier run: the times the stored notebooks recorded, the longest first
    real = reproduce.select(reproduce.NOTEBOOKS)
    order = reproduce.longest_first(real, reproduce.expected_seconds(real))
    recorded = [reproduce.stored_seconds(p) for p in order]
    assert recorded == sorted(recorded, reverse=True) and recorded[-1] > 0.0
    assert len(set(recorded)) > len(recorded) // 2  # the stored notebooks do record their cells' times


@pytest.mark.parametrize("jobs", ["0", "65"])
def test_jobs_out_of_range_is_refused(folder, tmp_path, capsys, jobs):
    assert main(["reproduce", "--notebooks", str(folder), "--out", str(tmp_path / "o"), "--jobs", jobs]) == 2
    assert "--jobs" in capsys.readouterr().err


def test_the_notebooks_get_the_run_cache_unless_no_cache(tmp_path, capsys, monkeypatch):
    monkeypatch.delenv("TETHERLIB_RUN_CACHE", raising=False)
    d = tmp_path / "nbs"
    d.mkdir()
    _notebook(d / "env.ipynb", "x = 1", "import os\nprint('cache:', os.environ.get('TETHERLIB_RUN_CACHE'))")
    seen = {}
    for flag in ([], ["--no-cache"]):
        out = tmp_path / ("off" if flag else "on")
        assert main(["reproduce", "--notebooks", str(d), "--out", str(out), "--no-site", *flag]) == 0
        nb = nbformat.read(out / "notebooks" / "env.ipynb", as_version=4)
        seen[bool(flag)] = "".join(o.get("text", "") for c in nb.cells if c.cell_type == "code" for o in c.outputs)
    capsys.readouterr()
    assert seen[False].strip() == f"cache: {(tmp_path / 'on' / 'cache').resolve()}"
    assert seen[True].strip() == "cache: None"
    import os
    assert "TETHERLIB_RUN_CACHE" not in os.environ  # restored afterwards


def test_the_notebooks_get_the_stored_runs_and_the_recompute_flag(tmp_path, capsys, monkeypatch):
    for name in ("TETHERLIB_STORED_RUNS", "TETHERLIB_RECOMPUTE_STORED", "TETHERLIB_RUN_CACHE"):
        monkeypatch.delenv(name, raising=False)
    d = tmp_path / "nbs"
    d.mkdir()
    _notebook(d / "env.ipynb", "x = 1", "import os\nprint([os.environ.get(v) for v in ('TETHERLIB_STORED_RUNS', "
              "'TETHERLIB_RECOMPUTE_STORED', 'TETHERLIB_RUN_CACHE')])")
    seen = {}
    for flag in ([], ["--no-stored"], ["--recompute-stored"]):
        out = tmp_path / (flag[0].strip("-") if flag else "plain")
        assert main(["reproduce", "--notebooks", str(d), "--out", str(out), "--no-site", *flag]) == 0
        nb = nbformat.read(out / "notebooks" / "env.ipynb", as_version=4)
        seen[tuple(flag)] = "".join(o.get("text", "") for c in nb.cells if c.cell_type == "code" for o in c.outputs)
    stored = str(d.resolve() / "stored")
    assert seen[()].strip() == repr([stored, None, str((tmp_path / "plain" / "cache").resolve())])
    assert seen[("--no-stored",)].strip() == repr([None, None, str((tmp_path / "no-stored" / "cache").resolve())])
    # recomputing: no run cache (it would hand back the runs being made again)
    assert seen[("--recompute-stored",)].strip() == repr([stored, "1", None])
    assert main(["reproduce", "--notebooks", str(d), "--out", str(tmp_path / "x"), "--no-stored",
                 "--recompute-stored"]) == 2
    assert "--no-stored and --recompute-stored" in capsys.readouterr().err
    import os
    assert "TETHERLIB_STORED_RUNS" not in os.environ and "TETHERLIB_RECOMPUTE_STORED" not in os.environ
