"""The parameters' one declaration (``tetherlib.model.declare``) against what is derived from it: the
dataclass, the validation (a field of another model refused), the command-line flags, the sweep
axes, the docs table and the app's controls."""
import math
import subprocess
import sys
from dataclasses import MISSING, fields
from pathlib import Path

import pytest

from tetherlib import MAST, TetherParams
from tetherlib.analysis import sweeps
from tetherlib.apps import sweep_cli
from tetherlib.apps.cli import build_parser, params_of
from tetherlib.model import declare
from tetherlib.model.declare import PARAM, PARAMS
from tetherlib.model.param_docs import PAGE, markdown

ROOT = Path(__file__).resolve().parent.parent


def test_every_field_is_declared_once_with_its_default():
    init = [f for f in fields(TetherParams) if f.init]
    assert sorted(f.name for f in init) == sorted(p.name for p in PARAMS)
    assert len({p.name for p in PARAMS}) == len(PARAMS)
    for f in init:
        assert f.default is not MISSING and f.default == PARAM[f.name].default, f.name
    assert [f.name for f in init] == list(declare.NAMES)  # the same order: sweep records and ids keep theirs
    assert MAST.as_dict().keys() == PARAM.keys()


def test_declarations_are_complete():
    for p in PARAMS:
        assert p.help and p.group in declare.GROUPS and p.flag.startswith("--"), p.name
        assert not p.help.endswith(")") and "%" not in p.help, p.name  # "help, unit (range; default)" reads
        assert p.kind in ("real", "int", "choice", "bool"), p.name
        if p.kind == "choice":
            assert p.choices and (p.default is None or p.default in p.choices), p.name
        elif p.kind == "bool":
            assert p.default is False and p.low is None and p.high is None, p.name
        else:
            assert p.low is not None and p.high is not None, p.name
            if p.default is not None:
                assert p.check(p.default) == p.default, p.name
            if p.unset is not None:
                assert p.check(p.unset) == p.unset, p.name  # the model's value is allowed
        if p.needed:
            assert p.when is not None and p.default is None, p.name
    assert len({p.flag for p in PARAMS}) == len(PARAMS)


def _inside(p):
    """A value of ``p`` that is allowed and differs from its default and its unset value."""
    if p.kind == "choice":
        return p.choices[-1]
    if p.kind == "bool":
        return True
    lo, hi = p.low, (MAST.length if isinstance(p.high, str) else p.high)
    if p.kind == "int":
        return lo + 1
    v = math.sqrt(lo * hi) if lo > 0 and hi / lo > 1e3 else lo + 0.3 * (hi - lo)
    return round(v, 3) if abs(v) > 1.0 else v


def _making_it_apply(when, extra=()):
    """Fields under which ``when`` holds (with what the model then needs)."""
    if when is None:
        kw = {}
    elif when.op == ">":
        kw = {when.field: 0.3}
    elif when.op == "in":
        kw = {when.field: when.values[0]}
    else:
        kw = {when.field: next(c for c in PARAM[when.field].choices if c not in when.values)}
    kw.update(extra)
    for p in PARAMS:  # what the model then needs: the speed drive its speed, constant air its density
        if p.needed and p.name not in kw and p.when.holds({**MAST.as_dict(), **kw}):
            kw[p.name] = _inside(p)
    return kw


def _refusing(when):
    """Fields (of MAST) under which ``when`` does not hold."""
    if when.op == ">":
        return {}
    wrong = next(c for c in PARAM[when.field].choices if not when.holds({when.field: c}))
    # a drive left None is inferred from its fields: name it
    kept = wrong == getattr(MAST, when.field) and PARAM[when.field].default is not None
    return _making_it_apply(None, {} if kept else {when.field: wrong})


WITH_A_MODEL = [p for p in PARAMS if p.when is not None]


@pytest.mark.parametrize("p", WITH_A_MODEL, ids=[p.name for p in WITH_A_MODEL])
def test_a_field_that_does_not_apply_is_refused(p):
    value = _inside(p)
    base = _refusing(p.when)
    assert not p.when.holds({**MAST.as_dict(), **base})
    with pytest.raises(ValueError) as err:
        TetherParams(**base, **{p.name: value})
    msg = str(err.value)
    assert msg.startswith(f"{p.name}={value!r} is an option of {p.when.model}") and "leave it unset" in msg, msg
    TetherParams(**base)  # without it the same model is fine
    # where the model applies it is taken, and kept
    ok = TetherParams(**_making_it_apply(p.when, {p.name: value}))
    assert getattr(ok, p.name) == value


@pytest.mark.parametrize("p", [p for p in PARAMS if p.needed], ids=lambda p: p.name)
def test_a_needed_field_is_asked_for(p):
    kw = _making_it_apply(p.when)
    kw.pop(p.name)
    if p.when.field == "drive":  # the drive is inferred from its field: name it
        kw["drive"] = p.when.values[0]
    with pytest.raises(ValueError, match=f"needs {p.name}"):
        TetherParams(**kw)


@pytest.mark.parametrize("p", [p for p in PARAMS if p.kind != "choice"], ids=lambda p: p.name)
def test_out_of_range_values_name_the_field_value_and_range(p):
    if isinstance(p.high, str):
        pytest.skip("bounded by another field: a rule of TetherParams")
    if p.kind == "bool":  # no range: anything but True and False (and 0, 1) is refused
        with pytest.raises(ValueError, match=f"{p.name}=2 must be True or False"):
            TetherParams(**{**_making_it_apply(p.when), p.name: 2})
        return
    kw = _making_it_apply(p.when)
    beyond = p.high * 2 + 1 if p.high > 0 else p.high + 1
    with pytest.raises(ValueError) as err:
        TetherParams(**{**kw, p.name: beyond})
    assert f"{p.name}={beyond!r}" in str(err.value) and p.span() in str(err.value)


@pytest.mark.parametrize("command", ["simulate", "ensemble", "sweep"])
@pytest.mark.parametrize("p", PARAMS, ids=[p.name for p in PARAMS])
def test_every_field_has_a_flag_that_reaches_the_params(command, p):
    value = _inside(p)
    argv = [command, "--s0", "600"]
    for name, v in _making_it_apply(p.when, {p.name: value}).items():
        argv += [PARAM[name].flag, str(v)]
    args = build_parser().parse_args(argv)
    if command == "sweep":
        (case,) = sweep_cli._cases(args)
        got = sweeps.normalise_case(case)[p.name]
    else:
        got = getattr(params_of(args), p.name)
    assert got == value and type(got) is type(value)


def test_the_help_gives_unit_range_default_and_model():
    out = subprocess.run([sys.executable, "-m", "tetherlib", "simulate", "--help"], capture_output=True,
                         text=True, check=True).stdout
    flat = " ".join(out.split())
    for p in PARAMS:
        assert p.flag in flat, p.flag
    assert "--axial-stiffness EA axial stiffness EA of each string, N ([1, 1e+12]; default 50000" in flat
    assert "only with --tether elastic" in flat and "only with --atmosphere msis" in flat
    assert "only with --eccentricity > 0" in flat and "only with --atmosphere other than none" in flat


def test_a_flag_of_another_model_is_refused_in_one_line():
    p = subprocess.run([sys.executable, "-m", "tetherlib", "simulate", "--s0", "600", "--particles", "6",
                        "--f107", "100"], capture_output=True, text=True)
    err = p.stderr.strip().splitlines()
    assert p.returncode == 2 and len(err) == 1, p.stderr
    assert "--f107: f107=100.0 is an option of atmosphere='msis'; with atmosphere='none'" in err[0]


def test_the_sweep_axes_and_columns_are_the_declared_fields():
    assert sweeps.PARAM_FIELDS == declare.NAMES
    cols = dict(sweeps.table_columns())
    assert all(cols[p.name] == {"choice": "U12", "int": "i8", "real": "f8", "bool": "?"}[p.kind] for p in PARAMS)


def test_the_docs_table_is_up_to_date():
    page = ROOT / PAGE
    assert page.read_text() == markdown(), f"{PAGE} is out of date: run make parameters"
    for p in PARAMS:
        assert f"| `{p.name}` | `{p.flag}` |" in page.read_text()
    assert "parameters" in (ROOT / "docs" / "index.md").read_text().split("```{toctree}")[1]


def test_the_docstring_lists_every_field():
    doc = TetherParams.__doc__
    assert all(f"    {p.name} : " in doc for p in PARAMS)


def test_the_app_controls_take_label_range_and_help_from_the_declaration():
    from tetherlib.views.widgets import option_controls, param_slider

    ea = param_slider("axial_stiffness", 5e4, 1e3, 1e6, log=True)
    assert ea.description == "EA (N)" and (ea.min, ea.max) == (3.0, 6.0) and "axial stiffness" in ea.tooltip
    e = param_slider("restitution", 0.5)
    assert (e.min, e.max, e.description) == (0.0, 1.0, "restitution e")
    with pytest.raises(ValueError, match="restitution"):
        param_slider("restitution", 0.5, 0.0, 2.0)  # beyond the declared range
    crossing = option_controls(MAST, ("crossing",))["crossing"]
    assert crossing.options == PARAM["crossing"].choices and "plastic:" in crossing.tooltip


def test_the_params_command_writes_and_checks_the_table(tmp_path):
    def run(*argv):
        return subprocess.run([sys.executable, "-m", "tetherlib", "params", *argv], capture_output=True, text=True)

    assert run("--check", str(ROOT / PAGE)).returncode == 0
    stale = tmp_path / "parameters.md"
    stale.write_text("# Parameters\n")
    assert run("--check", str(stale)).returncode == 1
    assert run("--write", str(stale)).returncode == 0 and stale.read_text() == markdown()
