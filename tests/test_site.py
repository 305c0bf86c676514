"""The documentation site's sources (tetherlib.apps.site) on small synthetic notebooks: notebooks by
glob, executed copies preferred; what a reader should not see removed; tables as HTML; the README
as a page; broken local links and Sphinx warnings fail the build."""
import base64
import io

import nbformat
import pytest
from PIL import Image

from tetherlib.apps import site
from tetherlib.apps.report_tables import parse_table

PIPE = """                    | paper             | this run
--------------------------------------------------------
case                | N = 6, S0 = 600 m | N = 6, S0 = 600 m
first within 100 m  |                   | 3163 s
"""
RECORDS = """- equilibrium near 620 m
    ours: 600.2 m
    verdict: NO <not quite>
- crawler joins the mother
    ours: mother at 8234 s
    verdict: YES
"""
WIDGET = {"model_id": "x", "version_major": 2, "version_minor": 0}


def _png() -> str:
    buf = io.BytesIO()
    Image.new("RGB", (40, 30), "red").save(buf, format="PNG")
    return base64.b64encode(buf.getvalue()).decode()


def _code(source, outputs, tags=()):
    cell = nbformat.v4.new_code_cell(source)
    cell.outputs = [nbformat.from_dict(o) for o in outputs]
    cell.metadata["tags"] = list(tags)
    return cell


def _notebook(path, title, extra_markdown=""):
    nb = nbformat.v4.new_notebook()
    nb.cells = [
        nbformat.v4.new_markdown_cell(f"# {title}\n\nThe tether at {{n_frames}} times; {{not_a_parameter}} "
                                      f"stays; $\\frac{{a}}{{b}}$.{extra_markdown}"),
        _code("n_frames = 9", [], ["parameters"]),
        _code("n_frames = 12", [], ["injected-parameters"]),
        _code("save()", [{"output_type": "execute_result", "execution_count": 1, "metadata": {},
                          "data": {"text/plain": "PosixPath('../results/figures/a.png')"}},
                         {"output_type": "display_data", "metadata": {},
                          "data": {"image/png": _png(), "text/plain": "<Figure size 40x30 with 1 Axes>"}}]),
        _code("sweep()", [{"output_type": "display_data", "metadata": {},
                           "data": {"application/vnd.jupyter.widget-view+json": WIDGET,
                                    "text/plain": "sweep:   0%|          | 0/10 [00:00<?, ?case/s]"}},
                          {"output_type": "stream", "name": "stderr", "text": "  0%|   | 0/3\r 33%|#  | 1/3\r"},
                          {"output_type": "stream", "name": "stdout", "text": "swept 10 cases\n"}]),
        _code("print(table)", [{"output_type": "stream", "name": "stdout", "text": PIPE}]),
        _code("print(rows)", [{"output_type": "stream", "name": "stdout", "text": RECORDS}]),
        _code("explorer()", [{"output_type": "execute_result", "execution_count": 2, "metadata": {},
                              "data": {"application/vnd.jupyter.widget-view+json": WIDGET,
                                       "text/plain": "VBox(children=(FloatSlider(value=600.0),))"}}]),
    ]
    nb.metadata["widgets"] = {"application/vnd.jupyter.widget-state+json": {"state": {}}}
    nbformat.write(nb, path)
    return path


def _outputs(nb) -> str:
    return repr([o for c in nb.cells if c.cell_type == "code" for o in c.outputs])


def test_clean_notebook_removes_reprs_progress_widgets_and_fills_parameters(tmp_path):
    nb = site.clean_notebook(nbformat.read(_notebook(tmp_path / "a.ipynb", "A"), as_version=4))
    text = _outputs(nb)
    for residue in ("PosixPath(", "VBox(", "0%|", "33%|", "widget-view"):
        assert residue not in text, residue
    assert "The tether at 12 times" in nb.cells[0].source  # the injected value, not the default
    assert "{not_a_parameter}" in nb.cells[0].source and "widgets" not in nb.metadata
    assert "swept 10 cases" in text and "image/png" in text
    assert text.count("python -m tetherlib app") == 1  # one hint for the widgets, not the progress bar's
    assert "<th>paper</th><th>this run</th>" in text and "<td>3163 s</td>" in text
    assert "<td>NO &lt;not quite&gt;</td>" in text


def test_notebooks_by_glob_executed_copies_first(tmp_path):
    stored, executed = tmp_path / "notebooks", tmp_path / "executed"
    stored.mkdir(), executed.mkdir()
    for name in ("01_a", "02_b", "14_new"):
        _notebook(stored / f"{name}.ipynb", name)
    _notebook(executed / "02_b.ipynb", "02_b executed")
    paths = site.notebook_sources(stored, executed)
    assert [p.name for p in paths] == ["01_a.ipynb", "02_b.ipynb", "14_new.ipynb"]
    assert paths[1].parent == executed and paths[0].parent == paths[2].parent == stored
    assert site.notebook_sources(stored, tmp_path / "missing")[1].parent == stored
    import os
    os.utime(executed / "02_b.ipynb", (1e9, 1e9))  # the stored notebook was edited since: it wins
    assert site.notebook_sources(stored, executed)[1].parent == stored


def test_stage_writes_pages_figures_and_drops_removed_notebooks(tmp_path):
    stored, src = tmp_path / "notebooks", tmp_path / "src"
    stored.mkdir()
    a, b = _notebook(stored / "01_a.ipynb", "First & <b>"), _notebook(stored / "02_b.ipynb", "Second")
    assert site.stage(src, [a, b]) == ["01_a", "02_b"]
    assert (src / "_figures" / "01_a_1.png").read_bytes()[:4] == b"\x89PNG"
    assert {"index.md", "model.md", "api.md", "readme.md"} <= {p.name for p in src.iterdir()}
    gallery = (src / "_generated" / "gallery.md").read_text()
    assert 'href="notebooks/01_a.html"' in gallery and "First &amp; &lt;b&gt;" in gallery
    before = (src / "notebooks" / "01_a.ipynb").stat().st_mtime_ns
    site.stage(src, [a])  # 02_b removed; an unchanged page is not rewritten (incremental builds)
    assert not (src / "notebooks" / "02_b.ipynb").exists()
    assert (src / "notebooks" / "01_a.ipynb").stat().st_mtime_ns == before


def test_readme_page_points_into_the_site():
    page = site.readme_page("# Title\n\nSee [`docs/model.md`](docs/model.md), [the cff](CITATION.cff) and "
                            "[x](https://example.org).\n")
    assert page.startswith("# Guide") and "(model.md)" in page
    assert "the cff (`CITATION.cff`)" in page and "(https://example.org)" in page


def test_broken_links_finds_missing_files_and_anchors(tmp_path):
    (tmp_path / "a.html").write_text('<h1 id="top">A</h1><a href="b.html#here">b</a><a href="#top">t</a>'
                                     '<a href="https://example.org/x">x</a><img src="img/missing.png">')
    (tmp_path / "b.html").write_text('<p id="there">B</p><a href="a.html">a</a><a href="gone.html">g</a>')
    assert site.broken_links(tmp_path) == ["a.html: b.html#here (no such anchor)",
                                           "a.html: img/missing.png (no such file)",
                                           "b.html: gone.html (no such file)"]


@pytest.mark.slow  # ~10 s: a whole Sphinx build (test_broken_links_finds_missing_files_and_anchors is the quick one)
def test_a_broken_link_in_a_notebook_fails_the_build(tmp_path):
    stored = tmp_path / "notebooks"
    stored.mkdir()
    _notebook(stored / "01_a.ipynb", "A", extra_markdown="\n\nSee [the missing page](nowhere.md).")
    with pytest.raises(RuntimeError, match="sphinx-build failed"):
        site.build(tmp_path / "site", stored, None)


@pytest.mark.parametrize("text", ["plain text\nwith two lines\n", "a | b\n-----\n1 | 2 | 3\n",
                                  "- item\nnot indented: here\n", "- item without fields\n"])
def test_parse_table_refuses_what_is_not_a_table(text):
    assert parse_table(text) is None


def test_parse_table_reads_both_layouts():
    assert parse_table(PIPE)[0] == ["", "paper", "this run"]
    header, rows = parse_table(RECORDS)
    assert header == ["", "ours", "verdict"] and rows[1] == ["crawler joins the mother", "mother at 8234 s", "YES"]
