"""Text tables that notebooks print, read back as data and written as HTML tables.

Two layouts are read: rows of ``|``-separated cells under a header line and a rule of dashes
(``analysis.paper.figure_table``), and ``- item`` lines each followed by indented ``key: value``
lines (notebook 11's statements). Anything else is left as text.
"""
from __future__ import annotations

import html
import re

_RULE = re.compile(r"^-{3,}$")

Table = tuple[list[str], list[list[str]]]


def parse_table(text: str) -> Table | None:
    """A printed text table as ``(header, rows)``, or None if ``text`` is no such table.

    Two layouts: rows of ``|``-separated cells under a header and a ``----`` rule; or items
    ``- name`` each followed by indented ``key: value`` lines (header: "", the keys).
    """
    lines = [ln.rstrip() for ln in text.strip("\n").splitlines() if ln.strip()]
    if len(lines) >= 3 and _RULE.match(lines[1].strip()) and "|" in lines[0]:
        header = [c.strip() for c in lines[0].split("|")]
        rows = [[c.strip() for c in ln.split("|")] for ln in lines[2:]]
        if all(len(r) == len(header) for r in rows):
            return header, rows
        return None
    if not lines or not lines[0].startswith("- "):
        return None
    keys, items = [], []
    for ln in lines:
        if ln.startswith("- "):
            items.append({"": ln[2:].strip()})
        elif ln.startswith(" ") and ":" in ln:
            key, value = (s.strip() for s in ln.split(":", 1))
            if key not in keys:
                keys.append(key)
            items[-1][key] = value
        else:
            return None
    if not keys:
        return None
    return [""] + keys, [[item.get(k, "") for k in [""] + keys] for item in items]


def html_table(header: list[str], rows: list[list[str]], caption: str | None = None) -> str:
    """An HTML table of text cells (escaped); ``caption`` is HTML."""
    esc = html.escape
    head = "".join(f"<th>{esc(h)}</th>" for h in header)
    body = "".join("<tr>" + "".join(f"<td>{esc(c)}</td>" for c in r) + "</tr>" for r in rows)
    cap = f"<caption>{caption}</caption>" if caption else ""
    return f"<table>{cap}<thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>"


def _pre(lines: list[str]) -> str:
    return f"<pre>{html.escape(chr(10).join(lines))}</pre>" if any(s.strip() for s in lines) else ""


def text_html(text: str) -> str | None:
    """HTML for a stream's text when it holds a table (text around it kept preformatted), or None."""
    lines = text.splitlines()
    for i in range(len(lines) - 2):
        if "|" in lines[i] and _RULE.match(lines[i + 1].strip()):
            j = i + 2
            while j < len(lines) and lines[j].count("|") == lines[i].count("|"):
                j += 1
            spans = [(i, j)]
            break
    else:
        starts = [i for i, ln in enumerate(lines) if ln.startswith("- ")]
        spans = [(starts[0], len(lines))] if starts else []
    for i, j in spans:
        table = parse_table("\n".join(lines[i:j]))
        if table is not None:
            return _pre(lines[:i]) + html_table(*table) + _pre(lines[j:])
    return None
