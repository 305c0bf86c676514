"""Issue 12 for ``python -m tetherlib reproduce``: unknown ``-p`` names and values of the wrong type
are refused before anything runs, options are validated, huge or deeply nested literals are
refused cleanly, and a failing notebook reports its exception and the cell that raised (7)."""
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from test_reproduce import FIG, _notebook

from tetherlib.apps import reproduce
from tetherlib.apps.cli import main


@pytest.fixture()
def folder(tmp_path):
    d = tmp_path / "nbs"
    d.mkdir()
    _notebook(d / "a.ipynb", 'S0 = 600.0\nfig_dir = "../results/figures"\nlabel = "paper"\nflag = True',
              FIG.format(target='Path(fig_dir).mkdir(parents=True, exist_ok=True)\nout = Path(fig_dir, "a.png")'))
    _notebook(d / "b.ipynb", "N = 6\nwhere = None\nshape = (1, 2)\nscale = 2 * 3", "print(N)")
    return d


def _dry(folder, tmp_path, *params):
    argv = ["reproduce", "--notebooks", str(folder), "--out", str(tmp_path / "o"), "--dry-run"]
    for name, value in params:
        argv += ["-p", name, value]
    return main(argv)


def _one_line(capsys, *fragments):
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1, err
    for f in fragments:
        assert f in err[0], err[0]
    return err[0]


def test_an_unknown_name_is_refused_listing_the_known_ones(folder, tmp_path, capsys):
    assert _dry(folder, tmp_path, ("S0", "620.0"), ("s0", "620.0")) == 2
    _one_line(capsys, "-p s0", "no selected notebook", "known: N, S0, fig_dir, flag, label, scale, shape, where")


def test_only_the_selected_notebooks_count(folder, tmp_path, capsys):
    argv = ["reproduce", "--notebooks", str(folder), "--only", "b.ipynb", "--dry-run", "-p", "S0", "1.0"]
    assert main(argv) == 2
    _one_line(capsys, "-p S0", "known: N, scale, shape, where")


@pytest.mark.parametrize("name, value, fragment", [
    ("S0", "abc", "a.ipynb has S0 = 600.0 (float); a str is not allowed"),
    ("S0", "[1, 2]", "a list is not allowed"),
    ("S0", "True", "a bool is not allowed"),
    ("N", "6.5", "b.ipynb has N = 6 (int); a float is not allowed"),
    ("N", "True", "a bool is not allowed"),
    ("label", "3", "a.ipynb has label = \"paper\" (str); a int is not allowed"),
    ("flag", "1", "(bool); a int is not allowed"),
    ("shape", "[1, 2]", "(tuple); a list is not allowed"),
])
def test_a_value_of_another_type_is_refused(folder, tmp_path, capsys, name, value, fragment):
    assert _dry(folder, tmp_path, (name, value)) == 2
    _one_line(capsys, f"-p {name}", fragment)


def test_accepted_values_and_int_to_float(folder, tmp_path, capsys):
    assert _dry(folder, tmp_path, ("S0", "620"), ("N", "11"), ("label", "conserve"), ("where", "[3]"),
                ("scale", "'any'"), ("flag", "False")) == 0
    lines = dict(line.split(": ", 1) for line in capsys.readouterr().out.strip().splitlines())
    a, b = eval(lines["a.ipynb"]), eval(lines["b.ipynb"])
    assert a["S0"] == 620.0 and type(a["S0"]) is float and a["label"] == "conserve" and a["flag"] is False
    assert b == {"N": 11, "where": [3], "scale": "any"}  # None and non-literal defaults take any value


@pytest.mark.parametrize("timeout", ["-1", "0", "nan", "inf"])
def test_timeout_must_be_positive(folder, tmp_path, capsys, timeout):
    argv = ["reproduce", "--notebooks", str(folder), "--out", str(tmp_path / "o"), "--timeout", timeout]
    assert main(argv) == 2
    _one_line(capsys, f"--timeout={float(timeout)}", "> 0")


@pytest.mark.parametrize("value, fragment", [
    ("1" * 20_000, "20000 characters; at most 10000"),
    ("+" * 9000 + "1", "nested too deeply"),  # MemoryError inside the parser
    ("~" * 5000 + "1", "nested too deeply"),  # RecursionError
    ("[" * 5000 + "]" * 5000, "a str is not allowed"),  # the parser's own limit: a plain string
])
def test_huge_or_deep_literals_are_refused_cleanly(folder, tmp_path, capsys, value, fragment):
    assert _dry(folder, tmp_path, ("S0", value)) == 2
    _one_line(capsys, "-p S0", fragment)


def test_out_that_is_a_file_is_refused(folder, tmp_path, capsys):
    (tmp_path / "o").write_text("x")
    assert main(["reproduce", "--notebooks", str(folder), "--out", str(tmp_path / "o")]) == 2
    _one_line(capsys, "is a file")


def test_a_failing_notebook_reports_exception_and_cell(folder, tmp_path, capsys):
    _notebook(folder / "c_fails.ipynb", "x = 1.0", "y = 2\nraise ValueError(f'x is {x}, not {y}')")
    status = main(["reproduce", "--notebooks", str(folder), "--only", "c_fails", "--out", str(tmp_path / "o"),
                   "--no-site", "-p", "x", "3"])
    assert status == 1
    out = capsys.readouterr()
    line = next(li for li in (out.out + out.err).splitlines() if "FAILED:" in li)
    # cell 2 of the stored notebook (papermill's injected-parameters cell is not counted)
    assert line == "c_fails.ipynb: FAILED: ValueError: x is 3.0, not 2 in cell 2 ('y = 2')"


@settings(max_examples=300, deadline=None, database=None, derandomize=True)
@given(default=st.one_of(st.none(), st.booleans(), st.integers(), st.floats(allow_nan=False, allow_infinity=False),
                         st.text(),
                         st.lists(st.integers(), max_size=3), st.tuples(st.integers())),
       value=st.one_of(st.booleans(), st.integers(), st.floats(allow_nan=False), st.text(),
                       st.lists(st.integers(), max_size=3)))
def test_conform_keeps_the_default_type(default, value):
    source = repr(default)
    try:
        got = reproduce.conform("P", value, source, "n.ipynb")
    except ValueError as err:
        assert default is not None and type(value) is not type(default)
        assert str(err).startswith(f"-p P {value!r}: n.ipynb has P = {source}") and "\n" not in str(err)
        return
    if default is None:
        assert got is value
    elif type(default) is float and type(value) is int:
        assert type(got) is float and got == value
    else:
        assert type(got) is type(default) and got == value
