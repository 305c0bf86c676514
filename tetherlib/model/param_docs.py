"""The parameters' documentation, written from their declaration (``tetherlib.model.declare``): the
Parameters section of ``TetherParams``' docstring and the page ``docs/parameters.md``.

``python -m tetherlib params --write docs/parameters.md`` (``make parameters``) rewrites the page;
a test checks that the committed page is the one :func:`markdown` writes.
"""
from __future__ import annotations

from .declare import GROUPS, PARAMS, Param, num
from .options import OPTIONS

#: the page's path in the repository
PAGE = "docs/parameters.md"


def interval(p: Param) -> str:
    """The allowed values: ``[1, 1e+08]``, ``[0, 1)``, ``[0, length]``; the choices of an option."""
    if p.kind == "choice":
        return ", ".join(f"`{c}`" for c in p.choices)
    if p.kind == "bool":
        return "`True`, `False`"
    return f"[{num(p.low)}, {num(p.high)}{')' if p.high_open else ']'}"


def default_text(p: Param, none: str = "None") -> str:
    """The default in words: ``400000``, ``'paper'``, ``None: 5e+04 (options.AXIAL_STIFFNESS)``."""
    if p.default is not None:
        return repr(p.default) if isinstance(p.default, (str, bool)) else f"{p.default:.12g}"
    if p.unset is not None:
        return f"{none}: {p.unset:g} ({p.unset_from})"
    if p.needed:
        return f"{none}: needed with {p.when}"
    return f"{none}: {p.unset_from}" if p.unset_from else none


def _type(p: Param) -> str:
    if p.kind == "choice":
        text = "{" + ", ".join(f'"{c}"' for c in p.choices) + "}"
    else:
        text = {"int": "int", "bool": "bool"}.get(p.kind, "float")
    return text + (" or None" if p.default is None else "")


def _meanings(p: Param, quote: str) -> str:
    return "; ".join(f"{quote}{c}{quote}: {m}" for c, m in OPTIONS[p.name].items()) if p.kind == "choice" else ""


def numpydoc() -> str:
    """The Parameters section of ``TetherParams``' docstring (numpydoc), one entry per field."""
    lines = ["Parameters", "----------"]
    for p in PARAMS:
        unit = f", {p.unit}" if p.unit else ""
        text = f"{p.help[0].upper()}{p.help[1:]}{unit} ({interval(p).replace('`', '``')}; default {default_text(p)})."
        if p.kind == "choice":
            text += " " + _meanings(p, "``") + "."
        if p.when is not None:
            model = "" if p.when.model == str(p.when) else f" ({p.when.model})"
            text += f" Only with {p.when}{model}: refused with any other."
        lines += [f"{p.name} : {_type(p)}", f"    {text}"]
    return "\n".join(lines) + "\n"


def _cell(text: str) -> str:
    return text.replace("|", "\\|").replace("*", "\\*")


def markdown() -> str:
    """The page ``docs/parameters.md``: one table per group of parameters."""
    out = ["# Parameters", "",
           f"<!-- written by `python -m tetherlib params --write {PAGE}` (make parameters) from "
           "tetherlib/model/declare.py: edit the declaration, not this page -->", "",
           "Every field of `TetherParams`, declared once in `tetherlib/model/declare.py`: its unit, the "
           "values allowed, the default, the model it belongs to, and its flag on the command lines "
           "(`simulate`, `sweep` as a comma list, `ensemble`). A field set for a model it does not belong to "
           "(\"applies with\") is refused with a `ValueError` naming the field, its value and the model; a "
           "field left unset (None) takes the model's value in the default column. Rules that tie fields "
           "together (the tether shorter than the altitude, interior particles of at least 1e-9 kg, a stop on "
           "the tether, `crossing='paper'` for the rigid tether only, the speed drive with "
           "`crossing='elastic'`) are described in [the model](model.md).", ""]
    for group in GROUPS:
        out += [f"## {group[0].upper()}{group[1:]}", "",
                "| field | flag | unit | allowed | default | applies with | meaning |",
                "|---|---|---|---|---|---|---|"]
        for p in (p for p in PARAMS if p.group == group):
            meaning = p.help + (": " + _meanings(p, "`") if p.kind == "choice" else "")
            when = f"`{p.when}`" if p.when is not None else "every model"
            out.append(f"| `{p.name}` | `{p.flag}` | {_cell(p.unit) or '-'} | {_cell(interval(p))} | "
                       f"{_cell(default_text(p))} | {_cell(when)} | {_cell(meaning)} |")
        out.append("")
    return "\n".join(out)
