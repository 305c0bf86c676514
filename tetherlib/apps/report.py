"""The HTML report of a reproduce run: one page per executed notebook and an index.

The pages show the notebooks' text and outputs with the code hidden. What a reader should not see is
taken out: widget views (replaced by a hint, progress bars dropped), reprs of returned paths and
objects, progress residue on stderr; ``{name}`` in markdown is filled from the notebook's
parameters. Text tables that the notebooks print (``a | b`` rows under a ``----`` rule, and
``- item`` lists of ``key: value`` lines) become HTML tables. The index links every page (titled
with its notebook's first heading), shows a thumbnail of every figure linking the full PNG, and
sets out the tables of the notebooks' result cells (tagged ``nbval-check-output``): the statements
of the paper beside ours, and the key numbers of each run. Nothing is loaded from the network: no
require.js, MathJax, widget manager or web font (LaTeX in markdown would show as source).
"""
from __future__ import annotations

import ast
import html
import os
import re
from pathlib import Path
from typing import TYPE_CHECKING

from .report_tables import Table, html_table, parse_table, text_html

if TYPE_CHECKING:
    from nbformat import NotebookNode

RESULT_TAG = "nbval-check-output"
WIDGET_MIME = "application/vnd.jupyter.widget-view+json"
WIDGET_HINT = ("Interactive controls: run this notebook in JupyterLab, or start the explorer app with "
               "<code>python -m tetherlib app</code>.")
_PROGRESS = re.compile(r"\d+%\|")
_REPR = re.compile(r"^(?:\w*Path\(.*\)|<.* at 0x[0-9a-f]+>|<Figure size [^>]*>)$", re.S)
_THUMB = (480, 320)

CSS = """
body { font: 16px/1.55 system-ui, -apple-system, "Segoe UI", "DejaVu Sans", sans-serif; color: #1d1d1f;
       background: #fafafa; margin: 0; }
main { max-width: 1100px; margin: 0 auto; padding: 0 24px 48px; background: #fff; }
nav.report { position: sticky; top: 0; background: #23395d; padding: 8px 24px; font-size: 14px; z-index: 1; }
nav.report a { color: #fff; margin-right: 18px; text-decoration: none; } nav.report a:hover { text-decoration: underline; }
h1 { font-size: 1.8em; margin: 0.8em 0 0.4em; } h2 { font-size: 1.35em; margin-top: 1.6em;
     border-bottom: 1px solid #ddd; padding-bottom: 4px; } h3 { font-size: 1.1em; }
a { color: #1f5fa8; } code { background: #f1f1f3; padding: 1px 4px; border-radius: 3px; font-size: 0.92em; }
pre { background: #f6f7f9; border: 1px solid #e3e5e8; border-radius: 4px; padding: 8px 10px; overflow-x: auto;
      font: 13px/1.45 "DejaVu Sans Mono", Menlo, Consolas, monospace; white-space: pre; }
img { max-width: 100%; height: auto; }
table { border-collapse: collapse; margin: 10px 0 18px; font-size: 14px; }
th, td { border: 1px solid #d6d9de; padding: 4px 9px; text-align: left; vertical-align: top; }
th { background: #eef1f5; } tr:nth-child(even) td { background: #fafbfc; }
caption { caption-side: top; text-align: left; font-weight: 600; padding: 4px 0; }
td small { display: block; color: #666; }
.hint { background: #fff8e1; border-left: 4px solid #f0b429; padding: 6px 10px; font-size: 14px; }
.jp-Cell { margin: 0 0 6px; } .jp-OutputArea-output { margin: 4px 0; } .jp-RenderedImage { text-align: center; }
.gallery { display: grid; grid-template-columns: repeat(auto-fill, minmax(240px, 1fr)); gap: 16px; }
.gallery figure { margin: 0; border: 1px solid #e3e5e8; border-radius: 4px; padding: 6px; background: #fff; }
.gallery img { display: block; margin: 0 auto; } .gallery figcaption { font-size: 13px; margin-top: 4px; }
.failed { color: #b00020; font-weight: 600; }
a.anchor-link { display: none; }
"""

TEMPLATE = """{%- extends 'index.html.j2' -%}
{% block html_head_js %}{% endblock html_head_js %}
{% block jupyter_widgets %}{% endblock jupyter_widgets %}
{% block notebook_css %}<style>{{ resources.report_css }}</style>{% endblock notebook_css %}
{% block html_head_js_mathjax %}{% endblock html_head_js_mathjax %}
{% block html_head_js_mermaidjs %}{% endblock html_head_js_mermaidjs %}
{% block body_header %}<body>{{ resources.report_nav }}<main>{% endblock body_header %}
"""


def notebook_title(nb: NotebookNode, fallback: str) -> str:
    """The first heading of the notebook's first markdown cell (plain text, not escaped)."""
    for cell in nb.cells:
        if cell.cell_type == "markdown" and cell.source.strip():
            first = cell.source.strip().splitlines()[0]
            if first.startswith("#"):
                return first.lstrip("#").strip() or fallback
            return fallback
    return fallback


def parameters(nb: NotebookNode) -> dict:
    """Literal values assigned in the ``parameters`` and papermill's ``injected-parameters`` cells."""
    values = {}
    for cell in nb.cells:
        tags = cell.metadata.get("tags", [])
        if cell.cell_type == "code" and ("parameters" in tags or "injected-parameters" in tags):
            try:
                tree = ast.parse(cell.source)
            except SyntaxError:
                continue
            for node in tree.body:
                if isinstance(node, ast.Assign) and len(node.targets) == 1 and isinstance(node.targets[0], ast.Name):
                    try:
                        values[node.targets[0].id] = ast.literal_eval(node.value)
                    except ValueError:
                        pass
    return values


def _clean_outputs(outputs: list, hinted: bool) -> tuple[list, bool]:
    """The outputs a reader should see, and whether the widget hint has been shown on the page."""
    import nbformat

    merged = []
    for out in outputs:  # one stream output per run of prints, as a reader sees it
        if out.output_type == "stream" and merged and merged[-1].output_type == "stream" \
                and merged[-1].name == out.name:
            merged[-1].text += out.text
        else:
            merged.append(out)
    cleaned = []
    for out in merged:
        data = out.get("data", {})
        if out.output_type == "stream":
            text = "\n".join(ln.rsplit("\r", 1)[-1] for ln in out.text.split("\n"))
            if out.name == "stderr" and (_PROGRESS.search(out.text) or not text.strip()):
                continue
            table = text_html(text) if out.name == "stdout" else None
            if table is not None:
                out = nbformat.v4.new_output("display_data", data={"text/html": table})
            else:
                out.text = text
        elif WIDGET_MIME in data:
            if _PROGRESS.search(data.get("text/plain", "")) or hinted:
                continue
            hinted = True
            out = nbformat.v4.new_output("display_data", data={"text/html": f'<p class="hint">{WIDGET_HINT}</p>'})
        elif set(data) == {"text/plain"} and _REPR.match(data["text/plain"].strip()):
            continue
        cleaned.append(out)
    return cleaned, hinted


def clean_notebook(nb: NotebookNode, title: str) -> NotebookNode:
    """The notebook as the report shows it (modified in place and returned)."""
    values, hinted = parameters(nb), False
    fill = lambda m: str(values[m.group(1)]) if m.group(1) in values else m.group(0)
    for cell in nb.cells:
        if cell.cell_type == "markdown":
            cell.source = re.sub(r"\{([A-Za-z_]\w*)\}", fill, cell.source)
        elif cell.cell_type == "code":
            cell.outputs, hinted = _clean_outputs(cell.outputs, hinted)
    nb.metadata.pop("widgets", None)
    nb.metadata["title"] = title
    return nb


def result_tables(nb: NotebookNode) -> list[Table]:
    """``(header, rows)`` of every table printed by the notebook's result cells."""
    tables = []
    for cell in nb.cells:
        if cell.cell_type == "code" and RESULT_TAG in cell.metadata.get("tags", []):
            text = "".join(o.get("text", "") for o in cell.outputs if o.get("name") == "stdout")
            table = parse_table(text)
            if table is not None:
                tables.append(table)
    return tables


def _key_numbers(runs: list) -> str:
    """One table of the runs' tables that set "paper" beside "this run": a column per run."""
    labels = []
    for _, _, (_, rows) in runs:
        labels += [r[0] for r in rows if r[0] not in labels]
    cols = [(page, title, {r[0]: (r[1], r[2]) for r in rows}) for page, title, (_, rows) in runs]
    head = "<th></th>" + "".join(f'<th><a href="{page}">{html.escape(title)}</a></th>' for page, title, _ in cols)
    body = []
    for label in labels:
        cells = []
        for _, _, values in cols:
            paper, ours = values.get(label, ("", ""))
            note = f"<small>paper: {html.escape(paper)}</small>" if paper.strip() not in ("", "-") else ""
            cells.append(f"<td>{html.escape(ours)}{note}</td>")
        body.append(f"<tr><th>{html.escape(label)}</th>{''.join(cells)}</tr>")
    return f"<table><thead><tr>{head}</tr></thead><tbody>{''.join(body)}</tbody></table>"


def _thumbnail(png: Path, thumbs: Path) -> tuple[int, int]:
    from PIL import Image

    with Image.open(png) as im:
        im.thumbnail(_THUMB)
        im.save(thumbs / png.name, optimize=True)
        return im.size


def _nav(pages: list, i: int | None) -> str:
    links = ['<a href="index.html">Report index</a>']
    if i is not None and i > 0:
        links.append(f'<a href="{pages[i - 1][0]}">&larr; {html.escape(pages[i - 1][1])}</a>')
    if i is not None and i + 1 < len(pages):
        links.append(f'<a href="{pages[i + 1][0]}">{html.escape(pages[i + 1][1])} &rarr;</a>')
    return f'<nav class="report">{"".join(links)}</nav>'


def write_report(executed: list[Path], report_dir: Path, timings: dict | None = None,
                 figures_dir: Path | None = None) -> Path:
    """Write one HTML page per executed notebook and ``index.html`` into ``report_dir``.

    Parameters
    ----------
    executed : list of Path
        Executed notebooks, in reading order.
    report_dir : Path
        Output folder (created); thumbnails go to ``report_dir/thumbs``.
    timings : dict, optional
        Notebook file name -> run time in s, shown on the index.
    figures_dir : Path, optional
        Folder of the figure PNGs (default: ``report_dir/../figures``); the index links them.

    Returns
    -------
    Path
        The index page.
    """
    # heavy, and every `python -m tetherlib` command imports this module (through reproduce)
    import nbformat
    from jinja2 import DictLoader
    from nbconvert import HTMLExporter

    timings = timings or {}
    report_dir = Path(report_dir)
    figures_dir = Path(figures_dir) if figures_dir is not None else report_dir.parent / "figures"
    report_dir.mkdir(parents=True, exist_ok=True)
    exporter = HTMLExporter(template_name="lab", extra_loaders=[DictLoader({"tetherlib_report.j2": TEMPLATE})],
                            template_file="tetherlib_report.j2", exclude_input=True,
                            exclude_input_prompt=True, exclude_output_prompt=True)
    notebooks = [nbformat.read(path, as_version=4) for path in executed]
    pages = [(f"{p.stem}.html", notebook_title(nb, p.stem)) for p, nb in zip(executed, notebooks)]
    rows, statements, runs, sources = [], [], [], {}
    for i, (path, nb) in enumerate(zip(executed, notebooks)):
        page, title = pages[i]
        sources[page] = "\n".join(c.source for c in nb.cells if c.cell_type == "code")
        failed = any(o.output_type == "error" for c in nb.cells if c.cell_type == "code" for o in c.outputs)
        for header, table in result_tables(nb):
            if header[1:] == ["paper", "this run"]:
                runs.append((page, title, (header, table)))
            else:
                statements.append(html_table(header, table, f'From <a href="{page}">{html.escape(title)}</a>'))
        body, _ = exporter.from_notebook_node(clean_notebook(nb, title), resources={
            "report_css": CSS, "report_nav": _nav(pages, i)})
        (report_dir / page).write_text(body, encoding="utf-8")
        status = '<span class="failed">failed</span>' if failed else "ran"
        secs = f"{timings[path.name]:.0f} s" if path.name in timings else ""
        rows.append(f'<tr><td><a href="{page}">{html.escape(title)}</a></td><td>{status}</td><td>{secs}</td></tr>')
    figures = sorted(figures_dir.glob("*.png")) if figures_dir.is_dir() else []
    thumbs = report_dir / "thumbs"
    thumbs.mkdir(exist_ok=True)
    gallery = []
    for png in figures:
        w, h = _thumbnail(png, thumbs)
        href = html.escape(Path(os.path.relpath(png, report_dir)).as_posix())
        made_by = [f'<a href="{page}">{html.escape(title)}</a>' for page, title in pages if png.name in sources[page]]
        gallery.append(f'<figure><a href="{href}"><img src="thumbs/{html.escape(png.name)}" width="{w}" height="{h}" '
                       f'alt="{html.escape(png.stem)}"></a><figcaption><a href="{href}">'
                       f'{html.escape(png.name)}</a>{"<br>" + ", ".join(made_by) if made_by else ""}'
                       f'</figcaption></figure>')
    parts = [f"<!DOCTYPE html><html lang='en'><head><meta charset='utf-8'><meta name='viewport' "
             f"content='width=device-width, initial-scale=1'><title>tetherlib report</title><style>{CSS}</style>"
             f"</head><body>{_nav(pages, None)}<main><h1>tetherlib: a reproduction of Fujii et al., "
             f"&ldquo;Dynamics of a Flexible Space Tether Equipped with a Crawler Mass&rdquo;</h1>",
             "<h2>Notebooks</h2><table><thead><tr><th>notebook</th><th>status</th><th>run time</th></tr></thead>"
             f"<tbody>{''.join(rows)}</tbody></table>"]
    if statements:
        parts.append("<h2>The paper's statements and ours</h2>" + "".join(statements))
    if runs:
        parts.append("<h2>Key numbers of the paper's cases</h2><p>This run's value; the paper's statement "
                     "below it where it makes one.</p>" + _key_numbers(runs))
    parts.append(f"<h2>Figures</h2><p>{len(figures)} figures; a click opens the full image.</p>"
                 f"<div class='gallery'>{''.join(gallery)}</div></main></body></html>")
    index = report_dir / "index.html"
    index.write_text("".join(parts), encoding="utf-8")
    return index
