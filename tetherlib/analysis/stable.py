"""Printed numbers that hold on every machine: bounds for round-off, and no digits of chaos.

Another CPU changes the last bits of a run (other BLAS/LAPACK kernels, other vector code); a
residual at 1e-14 then changes its leading digit, and a run in the chaotic late phase of the
101-mass tether (after its first compression or slack string) changes its arrival by hundreds of
seconds. The notebooks print such numbers through these functions, and ``make test`` checks the
printed text under a round-off perturbation (``tetherlib.model.roundoff``).
"""
from __future__ import annotations

import math

#: the rungs of :func:`bound`: a factor 1000 apart, so that round-off (which moves a residual by
#: a factor of a few) rarely carries it across one
RUNGS = (1e-15, 1e-12, 1e-9, 1e-6, 1e-3, 1.0)


def bound(x: float | None, limit: float | None = None) -> str:
    """|x| as a bound, ``"< 1e-9"``; ``"n/a"`` for None or NaN.

    With ``limit``: ``"< limit"`` whenever |x| < limit, the same text for every value below it,
    so that the text is as stable as the check it states (choose the limit a factor 10 or more
    above the values seen); |x| itself (``"3e-07"``) when it is not below the limit. Without:
    the smallest rung of :data:`RUNGS` above |x| (``"0"`` for zero; a value near a rung can
    still cross it on another machine, which the round-off check of ``make test`` shows)."""
    if x is None or (isinstance(x, float) and math.isnan(x)):
        return "n/a"
    a = abs(float(x))
    if limit is not None:
        return f"< {limit:g}" if a < limit else f"{a:.0e}"
    if a == 0.0:
        return "0"
    for r in RUNGS:
        if a < r:
            return f"< 1e{round(math.log10(r)):d}" if r < 1.0 else "< 1"
    return f"{a:.2g}"


def is_late(t: float | None, late_from: float | None) -> bool:
    """True when the time t (s) lies after ``late_from`` (s), the start of the chaotic phase (the
    first negative tension of a rigid run, the first slack string of the others; None: never)."""
    return t is not None and late_from is not None and t > late_from


def late_from(result) -> float | None:
    """Where the chaotic late phase of a run begins (s): its first negative tension (rigid tether)
    or first slack string (elastic and slack tethers), located on the dense output; None if never."""
    return result.slack()["first_time"]


def time_text(t: float | None, late: float | None, fmt: str = "{:.1f}", chaotic: str = "chaotic") -> str:
    """A time (s) formatted with ``fmt`` where it is well-conditioned; ``chaotic`` where it lies
    after ``late`` (see :func:`is_late`), whose digits another machine would not reproduce;
    ``"n/a"`` for None."""
    if t is None or (isinstance(t, float) and math.isnan(t)):
        return "n/a"
    return chaotic if is_late(t, late) else fmt.format(t)


def arrival_text(result, fmt: str = "{:.1f}") -> str:
    """The run's end time as :func:`time_text` gives it, the late phase taken from the run."""
    return time_text(result.t_final, late_from(result), fmt)


def under(x: float, ladder: tuple[float, ...] = (0.5, 1.0, 2.0, 5.0, 10.0, 20.0, 50.0, 100.0)) -> str:
    """``"under L"`` for the smallest rung L of ``ladder`` above x: a value of a chaotic phase
    shown to the coarseness its spread allows (its unit is the caller's); ``"over L"`` beyond
    the last rung."""
    for r in ladder:
        if x < r:
            return f"under {r:g}"
    return f"over {ladder[-1]:g}"


def at_least(fraction: float, step: float = 0.1) -> str:
    """A fraction (0..1) as ``"80 % or more"``: rounded down to ``step``, for shares of a
    chaotic quantity (a libration removed, members arriving)."""
    k = math.floor(fraction / step + 1e-9) * step
    return f"{100 * k:.0f} % or more"
