"""What the paper states about Figs. 2-6, what a run shows, and a table setting them side by side.

The paper's statements are quoted from its Section III (the text, not read off the figures,
which are not available to us). A run's motion is summarised in the paper's orbiting frame:
x flight direction, z toward the Earth, origin at the system's centre of mass.
"""
from __future__ import annotations

import math

import numpy as np

from ..model.result import SimulationResult

#: the paper's statements per figure, in its own words where possible
PAPER = {
    "neutral_point": "approximately 620 m from the mother; S0 = 600 m 'about 25 m higher', "
                     "S0 = 650 m 'about 25 m lower' than the centre of mass",
    "fig2": {"S0": 600.0, "N": 101, "crawler": "moves toward the mother, accelerated 'toward the zenith'",
             "crawler_x": "drifts toward +x (Coriolis)", "ends_x": "mother and subsatellite move to -x early on",
             "end": "mother", "arrival": 4816.0},
    "fig4": {"S0": 650.0, "N": 101, "crawler": "moves toward the Earth ('free fall')",
             "crawler_x": "opposite to Fig. 2", "ends_x": "opposite to Fig. 2", "end": "subsatellite",
             "arrival": None},
    "fig6": {"S0": 600.0, "N": 6, "crawler": "- (only: 'a significant difference' from Fig. 3)",
             "end": None, "arrival": None},
}


def early_index(result: SimulationResult, fraction: float = 0.25) -> int:
    """First sample at which the crawler has covered ``fraction`` of its way to the end body
    it heads for (``SimulationResult.heading``)."""
    if not 0.0 < fraction <= 1.0:
        raise ValueError(f"fraction={fraction!r} must be in (0, 1]")
    if result.S0 is None:
        raise ValueError("result has no crawler (S0=None); its motion cannot be summarised")
    s = np.nan_to_num(result.s, nan=result.S0)
    target = 0.0 if result.heading == "mother" else result.params.length
    goal = result.S0 + fraction * (target - result.S0)
    done = (s <= goal) if target == 0.0 else (s >= goal)
    return int(np.argmax(done)) if done.any() else result.t.size - 1


def motion_summary(result: SimulationResult, fraction: float = 0.25) -> dict:
    """The motion the figures show, as numbers.

    Parameters
    ----------
    result : SimulationResult
    fraction : float
        "Early on" is the time the crawler has covered this fraction of its way (see :func:`early_index`).

    Returns
    -------
    dict
        ``t_early`` (s); ``x_early`` and ``dz_early`` per body (m, displacement since t = 0 in x
        and z); ``crawler_moves`` ("up" toward the mother, -z, or "down"); ``coriolis_ok``
        (the crawler's x drift has the sign Coriolis gives a body moving that way: rising -> -x);
        ``end``; ``arrival_time`` (s or None); ``neutral_point`` and ``displacement`` (S0 minus
        the neutral point, m); ``linear_time`` (s), the rigid-tether linear estimate
        arccosh(d_end / |displacement|) / (sqrt(3) n) of the time to reach the end body;
        ``t_within_100m`` (s), ``SimulationResult.time_within(100.0)``.
    """
    i = early_index(result, fraction)
    out = {"t_early": float(result.t[i]), "x_early": {}, "dz_early": {}}
    for b in ("mother", "subsatellite", "crawler"):
        xz = result.body(b)
        out["x_early"][b] = float(xz[i, 0] - xz[0, 0])
        out["dz_early"][b] = float(xz[i, 1] - xz[0, 1])
    rising = out["dz_early"]["crawler"] < 0.0
    out["crawler_moves"] = "up" if rising else "down"
    out["coriolis_ok"] = (out["x_early"]["crawler"] < 0.0) == rising
    out["end"], out["arrival_time"] = result.end, result.arrival_time
    out["t_within_100m"] = result.time_within(100.0)
    p = result.params
    d = result.S0 - p.neutral_point
    out["neutral_point"], out["displacement"] = p.neutral_point, d
    d_end = p.neutral_point if d < 0 else p.length - p.neutral_point
    out["linear_time"] = (math.acosh(d_end / abs(d)) / (math.sqrt(3.0) * p.mean_motion)
                          if d != 0.0 else math.inf)
    return out


def _sign(v: float, tol: float = 1e-6) -> str:
    return "0" if abs(v) < tol else ("+x" if v > 0 else "-x")


def figure_table(result: SimulationResult, figure: str, fraction: float = 0.25,
                 stable: bool = False) -> str:
    """A plain-text table: the paper's statement about ``figure`` beside what ``result`` shows.

    Numbers are rounded to what is stable (times to 1 s, lengths to 0.1 m).

    Parameters
    ----------
    result : SimulationResult
    figure : {"fig2", "fig4", "fig6"}
    fraction : float
        See :func:`motion_summary`.
    stable : bool
        Only what is stable under tolerances and machines: signs instead of drift values, no
        arrival time (the 101-mass arrival moves by hundreds of seconds with the tolerance).

    Returns
    -------
    str
    """
    if figure not in ("fig2", "fig4", "fig6"):
        raise ValueError(f"figure={figure!r}: choose 'fig2', 'fig4' or 'fig6'")
    paper = PAPER[figure]
    m = motion_summary(result, fraction)
    x = m["x_early"]
    arr = "none" if m["arrival_time"] is None else f"{m['arrival_time']:.0f} s"
    rows = [
        ("case", f"N = {paper['N']}, S0 = {paper['S0']:g} m",
         f"N = {result.params.n_particles}, S0 = {result.S0:g} m"),
        ("crawler moves", paper["crawler"], f"{m['crawler_moves']} "
         f"({'toward the mother, -z' if m['crawler_moves'] == 'up' else 'toward the Earth, +z'})"),
        ("crawler x drift", paper.get("crawler_x", "-"),
         f"{_sign(x['crawler'])} ({x['crawler']:.1f} m at t = {m['t_early']:.0f} s)"),
        ("mother, sub x early", paper.get("ends_x", "-"),
         f"mother {_sign(x['mother'])} ({x['mother']:.1f} m), sub {_sign(x['subsatellite'])} "
         f"({x['subsatellite']:.1f} m)"),
        ("crawler joins", paper["end"] or "-", m["end"]),
        ("arrival time", "-" if paper["arrival"] is None else f"{paper['arrival']:.0f} s", arr),
        ("first within 100 m", "", "never" if m["t_within_100m"] is None else f"{m['t_within_100m']:.0f} s"),
        ("neutral point", "~620 m (25 m from 600 and 650: ~625 m)", f"{m['neutral_point']:.1f} m"),
        ("S0 - neutral point", "", f"{m['displacement']:.1f} m"),
        ("linear estimate", "", f"{m['linear_time']:.0f} s (rigid tether, to the end body)"),
    ]
    w0 = max(len(r[0]) for r in rows)
    w1 = max(len(r[1]) for r in rows)
    lines = [f"{'':{w0}} | {'paper':{w1}} | this run", "-" * (w0 + w1 + 40)]
    if stable:
        rows = [(a, b, "(see the sensitivity study)" if a == "arrival time" else
                 c.split(" (")[0] if a == "crawler x drift" else
                 f"mother {_sign(x['mother'])}, sub {_sign(x['subsatellite'])}" if a == "mother, sub x early"
                 else c) for a, b, c in rows]
    lines += [f"{a:{w0}} | {b:{w1}} | {c}" for a, b, c in rows]
    return "\n".join(lines)
