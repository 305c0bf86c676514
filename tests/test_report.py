"""The HTML report (tetherlib.apps.report) on small synthetic executed notebooks, no papermill:
titles escaped, residue removed, tables as HTML, thumbnails linking the figures, nothing from a CDN."""
import base64
import html
import io
import re

import nbformat
import pytest
from PIL import Image

from tetherlib.apps.report import write_report
from tetherlib.apps.report_tables import parse_table

TITLE = 'Tom & Jerry <b>run</b> "quoted"'
PIPE = """                    | paper             | this run
--------------------------------------------------------
case                | N = 6, S0 = 600 m | N = 6, S0 = 600 m
first within 100 m  |                   | 3163 s
crawler joins       | mother            | mother
"""
RECORDS = """- equilibrium near 620 m
    ours: 600.2 m
    verdict: NO <not quite>
- crawler joins the mother
    ours: mother at 8234 s
    verdict: YES
"""


def _png(color, size=(900, 600)) -> bytes:
    buf = io.BytesIO()
    Image.new("RGB", size, color).save(buf, format="PNG")
    return buf.getvalue()


def _code(source, outputs, tags=()):
    cell = nbformat.v4.new_code_cell(source)
    cell.outputs = [nbformat.from_dict(o) for o in outputs]
    cell.metadata["tags"] = list(tags)
    return cell


def _executed(path, title, failed=False):
    nb = nbformat.v4.new_notebook()
    png = base64.b64encode(_png("white", (40, 30))).decode()
    nb.cells = [
        nbformat.v4.new_markdown_cell(f"# {title}\n\nThe tether at {{n_frames}} times; {{not_a_parameter}} stays."),
        _code("n_frames = 9", [], ["parameters"]),
        _code("n_frames = 12", [], ["injected-parameters"]),
        _code("save()", [{"output_type": "execute_result", "execution_count": 1, "metadata": {},
                          "data": {"text/plain": "PosixPath('../results/figures/a.png')"}},
                         {"output_type": "display_data", "metadata": {},
                          "data": {"image/png": png, "text/plain": "<Figure size 40x30 with 1 Axes>"}}]),
        _code("sweep()", [{"output_type": "display_data", "metadata": {},
                           "data": {"application/vnd.jupyter.widget-view+json": {"model_id": "p", "version_major": 2,
                                                                                 "version_minor": 0},
                                    "text/plain": "sweep:   0%|          | 0/10 [00:00<?, ?case/s]"}},
                          {"output_type": "stream", "name": "stderr", "text": "  0%|   | 0/3\r 33%|#  | 1/3\r"},
                          {"output_type": "stream", "name": "stdout", "text": "swept 10 cases\n"}]),
        _code("print(table)", [{"output_type": "stream", "name": "stdout", "text": PIPE}], ["nbval-check-output"]),
        _code("print(rows)", [{"output_type": "stream", "name": "stdout", "text": RECORDS}], ["nbval-check-output"]),
        _code("explorer()", [{"output_type": "execute_result", "execution_count": 2, "metadata": {},
                              "data": {"application/vnd.jupyter.widget-view+json": {"model_id": "x", "version_major": 2,
                                                                                    "version_minor": 0},
                                       "text/plain": "VBox(children=(FloatSlider(value=600.0),))"}}]),
    ]
    if failed:
        nb.cells.append(_code("1/0", [{"output_type": "error", "ename": "ZeroDivisionError",
                                       "evalue": "division by zero", "traceback": []}]))
    nb.metadata["widgets"] = {"application/vnd.jupyter.widget-state+json": {"state": {}}}
    nbformat.write(nb, path)
    return path


@pytest.fixture()
def report(tmp_path):
    (tmp_path / "notebooks").mkdir()
    figures = tmp_path / "figures"
    figures.mkdir()
    (figures / "a.png").write_bytes(_png("red"))
    (figures / "b.png").write_bytes(_png("blue", (300, 200)))
    executed = [_executed(tmp_path / "notebooks" / "01_first.ipynb", TITLE),
                _executed(tmp_path / "notebooks" / "02_second.ipynb", "Second", failed=True)]
    index = write_report(executed, tmp_path / "report", {"01_first.ipynb": 12.4})
    return index.parent


def _text(page):
    return re.sub(r"<[^>]+>", " ", re.sub(r"<(style|script)\b.*?</\1>", " ", page, flags=re.S))


def test_titles_are_escaped_on_the_index_and_the_page(report):
    index = (report / "index.html").read_text()
    assert '<a href="01_first.html">Tom &amp; Jerry &lt;b&gt;run&lt;/b&gt; &quot;quoted&quot;</a>' in index
    assert "<b>run</b>" not in index
    page = (report / "01_first.html").read_text()
    title = re.search(r"<title>(.*?)</title>", page).group(1)
    assert "<" not in title and html.unescape(title) == TITLE
    assert "<title>Second</title>" in (report / "02_second.html").read_text()


def test_pages_have_no_reprs_progress_or_unfilled_parameters(report):
    page = (report / "01_first.html").read_text()
    text = _text(page)
    for residue in ("PosixPath(", "VBox(", "<Figure size", "0%|", "33%|", "{n_frames}"):
        assert residue not in page, residue
    assert "The tether at 12 times" in text  # the injected value, not the default
    assert "{not_a_parameter}" in text
    assert "swept 10 cases" in text and 'src="data:image/png;base64,' in page
    assert page.count("python -m tetherlib app") == 1  # the hint replaces the explorer's repr, once
    assert page.index("swept 10 cases") < page.index("python -m tetherlib app")  # not the progress bar's


def test_printed_tables_become_html_tables(report):
    page = (report / "01_first.html").read_text()
    assert "<th>paper</th><th>this run</th>" in page and "<td>3163 s</td>" in page
    assert "<th>ours</th><th>verdict</th>" in page and "<td>NO &lt;not quite&gt;</td>" in page
    index = (report / "index.html").read_text()
    assert "<td>NO &lt;not quite&gt;</td>" in index  # the statements, from the result cells
    assert "3163 s<small>" not in index and "<td>mother<small>paper: mother</small></td>" in index
    assert '<span class="failed">failed</span>' in index and "12 s" in index


def test_index_has_a_thumbnail_of_every_figure_linking_the_full_png(report):
    index = (report / "index.html").read_text()
    for name in ("a.png", "b.png"):
        assert f'<a href="../figures/{name}"><img src="thumbs/{name}"' in index
        with Image.open(report / "thumbs" / name) as im:
            assert im.width <= 480 and im.height <= 320
    assert 'width="480" height="320"' in index


def test_nothing_is_loaded_from_the_network(report):
    for path in report.glob("*.html"):
        page = path.read_text()
        assert "http" not in page, (path.name, page[page.index("http") - 80:page.index("http") + 80])
        assert "<script src" not in page and "@import" not in page


@pytest.mark.parametrize("text", [
    "plain text\nwith two lines\n",
    "a | b\n-----\n1 | 2 | 3\n",  # a row with a different number of cells
    "- item\nnot indented: here\n",
    "- item without fields\n",
])
def test_parse_table_refuses_what_is_not_a_table(text):
    assert parse_table(text) is None


def test_parse_table_reads_both_layouts():
    assert parse_table(PIPE)[0] == ["", "paper", "this run"]
    header, rows = parse_table(RECORDS)
    assert header == ["", "ours", "verdict"] and rows[1] == ["crawler joins the mother", "mother at 8234 s", "YES"]
