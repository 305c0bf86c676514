"""Run monitors: event times the integrators locate on their own interpolants, never on the grid.

A monitor is one float array ``mon`` that a run passes to every segment it integrates (so that
it survives the segments and the joint crossings between them). Its slots:

- ``MON_SLACK_T``, ``MON_SLACK_J``: the first time a string goes slack and which string
  (1..N-1): for the rigid tether the first instant a tension turns negative (a string that
  pushes, where a real tether would go slack), for the elastic tether the first instant a
  string is no longer stretched (l <= Lc); NaN until it happens.
- ``MON_LOSS``: the energy lost so far in impacts (the slack tether's snaps, the crawler's
  captures at joints), J: a ledger, as these losses happen at instants, not at a rate;
- ``MON_N_RELEASE``, ``MON_N_SNAP``, ``MON_N_PIVOT``: how many strings went slack and snapped
  taut, and the pivots their complementarity problems took (slack tether);
- from ``MON_MARKS`` on, two slots per arc-length mark: the mark s (m from the mother) and the
  first time the crawler's arc length reaches it (NaN until it does).

The integrator fills a slot where the event happens inside a step, located on the step's dense
output (DOP853) or its Hermite interpolant (Verlet) to the integrator's accuracy; the segment
driver fills a mark that lies on a joint when the crawler crosses it. Kernels here are small and
pure; the locating loops live with each integrator.
"""
from __future__ import annotations

import math

import numpy as np

from .geometry import string_length2
from .jit import kernel
from .system import TETHER_ELASTIC, TETHER_SLACK

MON_SLACK_T = 0
MON_SLACK_J = 1
MON_LOSS = 2
MON_N_RELEASE = 3
MON_N_SNAP = 4
MON_N_PIVOT = 5
MON_MARKS = 6
#: a mark within this fraction of Lc from a joint is on the joint (the driver times it there)
ON_JOINT = 1e-9


def new_monitor(marks) -> np.ndarray:
    """A fresh monitor for the arc-length marks ``marks`` (m from the mother)."""
    marks = np.asarray(marks, dtype=float).ravel()
    mon = np.full(MON_MARKS + 2 * marks.size, np.nan)
    mon[MON_LOSS] = mon[MON_N_RELEASE] = mon[MON_N_SNAP] = mon[MON_N_PIVOT] = 0.0
    mon[MON_MARKS::2] = marks
    return mon


@kernel
def mark_target(mon, i, k, Lc):
    """Mark i as a position along string k (m from particle k-1), or NaN when it is not strictly
    inside that string (a mark on a joint is the driver's) or it has been reached already."""
    slot = MON_MARKS + 2 * i
    if not math.isnan(mon[slot + 1]):
        return np.nan
    tgt = mon[slot] - (k - 1) * Lc
    if ON_JOINT * Lc < tgt < (1.0 - ON_JOINT) * Lc:
        return tgt
    return np.nan


@kernel
def n_marks(mon):
    return (mon.shape[0] - MON_MARKS) // 2


@kernel
def watching_slack(mon):
    """True while the first slack string has not been seen."""
    return math.isnan(mon[MON_SLACK_T])


@kernel
def slack_gap(pos, sys):
    """The elastic tether's slack measure from positions alone: max_j (Lc^2 - l_j^2) / 2 (m^2),
    > 0 when some string is not stretched; and that string (1..N-1)."""
    L2 = sys.Lc * sys.Lc
    worst = -np.inf
    jw = 0
    for j in range(1, pos.shape[0] - 1):
        g = 0.5 * (L2 - string_length2(pos, j))
        if g > worst:
            worst = g
            jw = j
    return worst, jw


@kernel
def compression(pos, lam, n_strings):
    """The rigid tether's compression measure from the multipliers of the last solve: the largest
    -T_j = lam_j l_j (N), > 0 when some string pushes; and that string (1..N-1)."""
    worst = -np.inf
    jw = 0
    for j in range(1, n_strings + 1):
        g = lam[j - 1] * math.sqrt(string_length2(pos, j))
        if g > worst:
            worst = g
            jw = j
    return worst, jw


#: columns of the per-sample mode record before the taut flags: the loss ledger (J), the joint
#: the crawler is captured at (-1: none)
MODE_LOSS = 0
MODE_CAPTURE = 1
MODE_TAUT = 2


@kernel
def mode_columns(sys):
    """Columns of a run's per-sample mode record (``write_mode``): the loss ledger, the capture
    joint, then (slack tether) the taut flag of every string."""
    return MODE_TAUT + (sys.taut.shape[0] if sys.tether == TETHER_SLACK else 0)


@kernel
def write_mode(mon, sys, out):
    """The mode of the run now into one row ``out`` of its per-sample record."""
    out[MODE_LOSS] = mon[MON_LOSS]
    out[MODE_CAPTURE] = sys.capture[0]
    for j in range(out.shape[0] - MODE_TAUT):
        out[MODE_TAUT + j] = sys.taut[j]


@kernel
def slack_measure(pos, sys):
    """The tether model's slack measure of positions ``pos`` whose multipliers (rigid) are in
    ``sys.lam`` from a solve at these positions: (value, string); value > 0 means slack."""
    if sys.tether == TETHER_ELASTIC:
        return slack_gap(pos, sys)
    return compression(pos, sys.lam, sys.minv.shape[0] - 2)
