"""What an ensemble's table says: the members' ends, the fraction reaching each end body, the
quantiles of the arrival times and of the first approach within 100 m, and a tidy record list.

A member's end is ``mother`` or ``subsatellite`` (it reached that end body), ``none`` (the run
reached t_end first, or ended ``stuck``) or ``failed`` (its run raised, or a number came out
non-finite). Event times are those located on the integrator's dense output (``arrival_time``,
``t_within_100m``, ``t_first_slack``), never read off the output grid.
"""
from __future__ import annotations

import math

import numpy as np

#: quantiles reported, %
QUANTILES = (5, 25, 50, 75, 95)
END_BODIES = ("mother", "subsatellite")
#: the ends a member can have, in the order they are reported
ENDS = END_BODIES + ("none", "failed")


def member_end(end: str, error: str = "") -> str:
    """A member's end (``ENDS``) from a record's ``end`` and ``error`` fields."""
    if error or end == "failed":
        return "failed"
    return end if end in END_BODIES else "none"


def quantiles(values) -> dict | None:
    """{q: the q % quantile} of the finite ``values`` (s), q in ``QUANTILES``; None if there are none."""
    v = np.asarray(values, dtype=float)
    v = v[np.isfinite(v)]
    if v.size == 0:
        return None
    return {q: float(x) for q, x in zip(QUANTILES, np.percentile(v, QUANTILES))}


def _spread(values) -> dict | None:
    v = np.asarray(values, dtype=float)
    v = v[np.isfinite(v)]
    if v.size == 0:
        return None
    return {"min": float(v.min()), "max": float(v.max()), "spread": float(v.max() - v.min())}


def summarise(table: np.ndarray) -> dict:
    """The distribution an ensemble's table describes (plain Python numbers, JSON-ready).

    Returns
    -------
    dict
        ``members``; ``ends`` (count of each of ``ENDS``) and ``fractions`` (of the members);
        ``stalled`` (how many of the failed used up their step budget, ``max_steps``);
        ``arrival`` (quantiles of the arrival time over the members that reached an end body, s,
        or None) and ``arrival_by_end`` (the same per end body); ``within_100m`` (quantiles, and
        min, max and spread, s, of the first time within 100 m of the end body headed for);
        ``first_slack`` (quantiles, s; None for a tether that never goes slack); ``impacts``
        (median strings snapping taut per member); the base case's ``S0`` (m) and the
        ``kind``, ``perturb`` and ``seed`` of the perturbation.
    """
    n = len(table)
    if n == 0:
        raise ValueError("an empty ensemble table has no distribution")
    ends = [member_end(e, err) for e, err in zip(table["end"], table["error"])]
    counts = {e: ends.count(e) for e in ENDS}
    stalled = int(sum(1 for e, err in zip(ends, table["error"]) if e == "failed" and "max_steps" in err))
    arrived = np.isin(ends, END_BODIES)
    t = np.where(arrived, table["arrival_time"], math.nan)
    by_end = {b: quantiles(np.where(np.array(ends) == b, t, math.nan)) for b in END_BODIES}
    within = quantiles(table["t_within_100m"])
    spread = _spread(table["t_within_100m"])
    if within is not None:
        within.update(spread)
    impacts = table["n_impacts"][table["n_impacts"] >= 0]
    return {
        "members": n, "S0": float(table["S0"][0]), "kind": str(table["kind"][0]),
        "perturb": float(table["perturb"][0]), "seed": int(table["seed"][0]),
        "ends": counts, "stalled": stalled, "fractions": {e: counts[e] / n for e in ENDS},
        "arrival": quantiles(t), "arrival_by_end": by_end, "within_100m": within,
        "first_slack": quantiles(table["t_first_slack"]),
        "impacts": float(np.median(impacts)) if impacts.size else None,
    }


def records(table: np.ndarray) -> list[dict]:
    """The table as a tidy list of dicts, one per member (None for missing numbers), each with its
    ``member_end``: ready for ``pandas.DataFrame(records(t))`` or ``xarray``."""
    out = []
    for row in table:
        rec = {}
        for name in table.dtype.names:
            v = row[name].item()
            rec[name] = None if isinstance(v, float) and not math.isfinite(v) else v
        rec["member_end"] = member_end(rec["end"], rec["error"])
        out.append(rec)
    return out


def text(summary: dict, digits: int = 0) -> str:
    """A few lines of a summary for people: ends, fractions, arrival and within-100 m quantiles
    (rounded to ``digits`` decimals of a second)."""
    def qs(d):
        return "none" if d is None else " / ".join(f"{d[q]:.{digits}f}" for q in QUANTILES)
    lines = [f"{summary['members']} members, S0 = {summary['S0']:g} m, {summary['kind']} perturbed by "
             f"{summary['perturb']:g} (seed {summary['seed']})",
             "ends: " + ", ".join(f"{e} {summary['ends'][e]} ({100 * summary['fractions'][e]:.0f} %)" for e in ENDS)
             + (f"; {summary['stalled']} failed on their step budget" if summary["stalled"] else ""),
             f"arrival quantiles {'/'.join(map(str, QUANTILES))} % (s): {qs(summary['arrival'])}",
             f"first within 100 m quantiles (s): {qs(summary['within_100m'])}"]
    w = summary["within_100m"]
    if w is not None:
        lines.append(f"first within 100 m spread (s): {w['spread']:.3g}")
    return "\n".join(lines)
