"""Every notebook follows the one skeleton and is stored clean for teaching.

Skeleton: title and purpose; imports from the package; a ``parameters`` cell of plain literals;
computation and figures; Explore; About (one call, ``tv.about()``); Testing (asserts), last.
Stored outputs: Explore cells show the explorer hint (no widget view, which a stored notebook
cannot display), no ``PosixPath(...)`` echoes, no progress bars, no unfilled ``{placeholders}``
in the text, no widget state, nothing pointing outside the repository.
"""
import ast
import re
from pathlib import Path

import nbformat
import pytest
import yaml

import tetherlib
from tetherlib.views.explorer import HINT, WIDGET_MIME

NOTEBOOKS = sorted((Path(__file__).resolve().parents[1] / "notebooks").glob("[0-9]*.ipynb"))
SECTIONS = ("Explore", "About", "Testing")


def _sections(nb) -> dict:
    """Section name -> the cells under its ``## Name`` heading, up to the next section heading."""
    heads = [(i, m.group(1)) for i, c in enumerate(nb.cells)
             if c.cell_type == "markdown" and (m := re.match(r"## (\w+)", c.source)) and m.group(1) in SECTIONS]
    bounds = [i for i, _ in heads] + [len(nb.cells)]
    return {name: (i, nb.cells[i + 1:bounds[k + 1]]) for k, (i, name) in enumerate(heads)}


def _tags(cell) -> list:
    return cell.metadata.get("tags", [])


@pytest.fixture(params=NOTEBOOKS, ids=lambda p: p.name)
def nb(request):
    return nbformat.read(request.param, as_version=4)


def test_notebooks_are_found():
    assert len(NOTEBOOKS) >= 11


def test_title_imports_and_parameters_come_first(nb):
    title, imports, params = nb.cells[:3]
    assert title.cell_type == "markdown" and title.source.startswith("# ") and len(title.source.splitlines()) > 2
    assert imports.cell_type == "code"
    tree = ast.parse(imports.source)
    assert all(isinstance(s, (ast.Import, ast.ImportFrom)) for s in tree.body), imports.source
    assert "import tetherlib.views as tv" in imports.source
    assert params.cell_type == "code" and "parameters" in _tags(params)
    for stmt in ast.parse(params.source).body:  # plain literals, for papermill
        assert isinstance(stmt, ast.Assign), ast.dump(stmt)
        ast.literal_eval(stmt.value)


def test_explore_about_testing_in_that_order_testing_last(nb):
    sections = _sections(nb)
    assert list(sections) == list(SECTIONS), list(sections)
    explore, about, testing = (sections[s][1] for s in SECTIONS)
    code = [c for c in explore if c.cell_type == "code"]
    assert code and all(re.search(r"\btv\.\w*explorer\(", c.source) for c in code)
    assert all("nbval-ignore-output" in _tags(c) for c in code)
    about_code = [c for c in about if c.cell_type == "code"]
    assert [c.source for c in about_code] == ["tv.about()"]
    assert "nbval-ignore-output" in _tags(about_code[0])
    assert any(c.cell_type == "code" and "assert" in c.source for c in testing)
    assert sections["Testing"][0] + len(testing) + 1 == len(nb.cells)


def test_explore_cells_are_stored_as_the_hint(nb):
    for c in _sections(nb)["Explore"][1]:
        if c.cell_type == "code":
            assert [o.output_type for o in c.outputs] == ["execute_result"], c.source
            assert c.outputs[0]["data"]["text/plain"] == HINT
            assert HINT in c.outputs[0]["data"]["text/html"]


def test_stored_outputs_are_clean(nb):
    for c in nb.cells:
        for o in c.get("outputs", []):
            data = o.get("data", {})
            assert WIDGET_MIME not in data, c.source[:60]
            text = o.get("text", "") + data.get("text/plain", "")
            assert not text.startswith("PosixPath("), c.source[:60]
            assert not re.search(r"\d+%\|", text), c.source[:60]  # a tqdm bar
            assert "VBox(" not in text and "interactive(" not in text
            assert o.output_type != "error"
    assert "widgets" not in nb.metadata
    assert nb.metadata["kernelspec"]["name"] == "python3"


def test_text_has_no_placeholders_and_no_outside_paths(nb):
    for c in nb.cells:
        if c.cell_type == "markdown":
            assert not re.search(r"(?<![\w^_\\$])\{[A-Za-z_]\w*\}", c.source), c.source[:80]
        assert "shared/" not in c.source and "MODEL.md" not in c.source, c.source[:80]


def test_citation_cff_names_the_software_and_the_paper():
    cff = yaml.safe_load((NOTEBOOKS[0].parents[1] / "CITATION.cff").read_text(encoding="utf-8"))
    assert cff["cff-version"] == "1.2.0" and cff["type"] == "software"
    assert cff["message"] and cff["title"] and cff["authors"]
    assert cff["version"] == tetherlib.__version__
    paper = cff["preferred-citation"]
    assert paper["type"] == "article"
    assert paper["title"] == "Dynamics of a Flexible Space Tether Equipped with a Crawler Mass"
    assert [a["family-names"] for a in paper["authors"]] == ["Fujii", "Watanabe", "Kusagaya", "Sato", "Ohta"]
    assert (paper["journal"], paper["volume"], paper["issue"], paper["start"], paper["end"], paper["year"]) == (
        "Journal of Guidance, Control, and Dynamics", 31, 2, 436, 440, 2008)
    assert "doi" not in paper  # none is given in the paper's text; none is invented
