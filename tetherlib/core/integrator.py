"""Compiled event-driven integrator: Dormand-Prince 8(5,3) with dense output and projection.

The method (Hairer, Norsett & Wanner; coefficients in ``tetherlib.core.dop853``), its error norm
and step-size control are those of scipy's ``DOP853``; the loop runs in numba so that per-step
overhead is microseconds. It integrates any tether model through ``tetherlib.core.dynamics``. A segment integrates with
the crawler on one string until t_stop or until the crawler reaches an end of the string
(sigma = Lc moving forward, sigma = 0 moving back), which is located on the dense output to
round-off. After every accepted step the constraints are restored by projection when their
residual exceeds ``proj_tol``.
"""
from __future__ import annotations

import math

import numpy as np

from typing import NamedTuple

from . import dop853
from .dynamics import crawler_sigma, residual, restore, rhs, string_coordinate3
from .geometry import diff3, z_of
from . import capture as cc
from . import slack as sl
from .jit import allocating_kernel, kernel
from .monitor import (MON_LOSS, MON_MARKS, MON_N_PIVOT, MON_N_RELEASE, MON_N_SNAP, MON_SLACK_J, MON_SLACK_T,
                      mark_target,
                      n_marks, slack_measure, watching_slack, write_mode)
from .system import ACC_DRIVE_WORK, DRIVE_SPEED, TETHER_ELASTIC, TETHER_SLACK

N_STAGES = dop853.N_STAGES
COEFFS = tuple(np.ascontiguousarray(a, dtype=np.float64)
               for a in (dop853.A, dop853.B, dop853.C, dop853.E3, dop853.E5, dop853.D))


class Control(NamedTuple):
    """Error and constraint control of a segment (what ``simulate`` validates and passes on).

    rtol: relative tolerance; atol_pos (m), atol_vel (m/s) and atol_acc (J): absolute
    tolerances on positions, velocities and accumulated energies; max_step: largest step, s;
    proj_tol: residual (m) above which the state is projected back onto the constraints.
    """

    rtol: float
    atol_pos: float
    atol_vel: float
    atol_acc: float
    max_step: float
    proj_tol: float


class Segment(NamedTuple):
    """What ``integrate_segment`` returns.

    status: REACHED_T_STOP, EVENT_FORWARD, EVENT_BACKWARD or a failure code (< 0); t (s) and
    Y: where it stopped; h: the step to try next, s; i_out: the next output index to fill;
    n_steps, n_rhs, n_proj: accepted steps, right-hand sides, projections; max_residual: the
    largest constraint violation seen before any projection, m.
    """

    status: int
    t: float
    Y: np.ndarray
    h: float
    i_out: int
    n_steps: int
    n_rhs: int
    n_proj: int
    max_residual: float

# status codes of integrate_segment
REACHED_T_STOP = 0
EVENT_FORWARD = 1  # sigma reached Lc: the crawler is at particle k
EVENT_BACKWARD = 2  # sigma reached 0: the crawler is at particle k-1
FAIL_STEP_TOO_SMALL = -1
FAIL_NOT_FINITE = -2
FAIL_MAX_STEPS = -3
FAIL_PROJECTION = -4
FAIL_ZENO = -5
FAIL_MODES = -6
#: internal status: a string of the slack tether goes slack or snaps taut inside the step
_MODE_SWITCH = 10
_RELEASE = 1
_SNAP = 2
#: most mode switches of the slack tether without time advancing by MODE_DT, before it fails
MAX_MODE_PILEUP = 100_000
MODE_DT = 1e-9
STATUS_TEXT = {
    FAIL_STEP_TOO_SMALL: "the step size fell below the round-off limit",
    FAIL_NOT_FINITE: "the state or its derivative became non-finite",
    FAIL_MAX_STEPS: "the step budget (max_steps) was used up",
    FAIL_PROJECTION: "the projection onto the constraints did not converge",
    FAIL_ZENO: "the crawler re-crossed its joint at once (trapped at a kink: crossings would pile up)",
    FAIL_MODES: "the slack tether's strings switched between slack and taut without end at one instant, "
                "or their complementarity problem found no solution",
}

SAFETY = 0.9
MIN_FACTOR = 0.2
MAX_FACTOR = 10.0


@kernel
def _err_norm(K, h, Y, Ynew, rtol, atol_pos, atol_vel, atol_acc, M, E3, E5):
    M2 = Y.shape[0]
    D = Y.shape[1]
    s5 = 0.0
    s3 = 0.0
    for i in range(M2):
        a = atol_pos if i < M else (atol_vel if i < 2 * M else atol_acc)
        for c in range(D):
            sc = a + rtol * max(abs(Y[i, c]), abs(Ynew[i, c]))
            e5 = 0.0
            e3 = 0.0
            for s in range(N_STAGES + 1):
                e5 += K[s, i, c] * E5[s]
                e3 += K[s, i, c] * E3[s]
            e5 /= sc
            e3 /= sc
            s5 += e5 * e5
            s3 += e3 * e3
    if s5 == 0.0 and s3 == 0.0:
        return 0.0
    # normalised by 2 M2 whatever D: a planar state in three columns (a zero Z column) then takes
    # exactly the planar run's steps (in 3D the norm is sqrt(3/2) stricter than an RMS, no matter)
    return abs(h) * s5 / math.sqrt((s5 + 0.01 * s3) * (2 * M2))


@kernel
def _stage(K, s, Y, h, A, out):
    # explicit loops: numba would allocate a temporary for every `out += c * K[j]`
    for i in range(Y.shape[0]):
        for c in range(Y.shape[1]):
            acc = 0.0
            for j in range(s):
                acc += A[s, j] * K[j, i, c]
            out[i, c] = Y[i, c] + h * acc


@allocating_kernel
def _dense_coeffs(K, t, Y, Ynew, h, A, C, D, Fd, tmp, k, sys):
    """Extra stages and the 7 interpolation coefficients of DOP853's dense output."""
    for s in range(N_STAGES + 1, 16):
        _stage(K, s, Y, h, A, tmp)
        rhs(t + C[s] * h, tmp, K[s], k, sys)
    dy = Ynew - Y
    Fd[0] = dy
    Fd[1] = h * K[0] - dy
    Fd[2] = 2.0 * dy - h * (K[N_STAGES] + K[0])
    for r in range(4):
        Fd[3 + r] = 0.0
        for s in range(16):
            if D[r, s] != 0.0:
                Fd[3 + r] += (h * D[r, s]) * K[s]


@kernel
def _dense_eval(Fd, Y, x, out):
    out[:, :] = 0.0
    for i in range(6, -1, -1):
        out += Fd[i]
        if (6 - i) % 2 == 0:
            out *= x
        else:
            out *= 1.0 - x
    out += Y


@kernel
def _dense_sigma(Fd, Y, x, k, N, rows, sys):
    # Evaluates only the three bodies that define sigma; rows is a (3, D) scratch array.
    idx = (k - 1, k, N)
    for r in range(3):
        for c in range(Y.shape[1]):
            rows[r, c] = _dense_at(Fd, Y, x, idx[r], c)
    return string_coordinate3(rows[0, 0], rows[0, 1], z_of(rows, 0), rows[1, 0], rows[1, 1], z_of(rows, 1),
                              rows[2, 0], rows[2, 1], z_of(rows, 2), sys, k)


@kernel
def _locate(Fd, Y, k, N, target, a, b, ga, gb, rows, sys):
    """Root of sigma(x) - target in [a, b] (ga, gb of opposite signs) by the Illinois method.

    Returns the bracket end on the far side of the root: the crawler has reached the joint.
    """
    side = 0
    for _ in range(200):
        # secant point; bisection when it leaves the bracket or the end values coincide
        x = (a * gb - b * ga) / (gb - ga) if gb != ga else 0.5 * (a + b)
        if not (a < x < b):
            x = 0.5 * (a + b)
        gx = _dense_sigma(Fd, Y, x, k, N, rows, sys) - target
        if gx == 0.0:
            return x
        if (gx > 0.0) == (gb > 0.0):
            b, gb = x, gx
            if side == -1:
                ga *= 0.5
            side = -1
        else:
            a, ga = x, gx
            if side == 1:
                gb *= 0.5
            side = 1
        if b - a < 1e-15:
            break
    return b


N_SCAN = 16
#: sigma within ROUND_OFF * Lc (5e-10 m on a 50 m string) of an end of its string is on that end:
#: above the projection's 1e-11 m, and small enough that moving the crawler onto the joint there
#: books no visible energy (m g times it: 5e-9 J for 1 kg; at 1e-9 the chatter in a fold leaked 1e-5)
ROUND_OFF = 1e-11


@kernel
def _on_string(sig, Lc):
    # a crawler beyond an end of its string by round-off only is on that end
    if -ROUND_OFF * Lc <= sig < 0.0:
        return 0.0
    if Lc < sig <= Lc * (1.0 + ROUND_OFF):
        return Lc
    return sig


@kernel
def _find_event(Fd, Y, k, N, Lc, sig0, rows, sys):
    """First time in the step at which the crawler leaves its string, by scanning the dense output.

    Returns (status, x): REACHED_T_STOP if it stays on the string, EVENT_FORWARD/BACKWARD with
    the located x in [0, 1], or FAIL_ZENO when it leaves again at once after a crossing.
    A step that begins on an end (just crossed, or started on a joint or an end body; to
    ROUND_OFF * Lc) and is still there to round-off at a scanned instant has not arrived there again.
    """
    tiny = ROUND_OFF * Lc
    xa, sa = 0.0, sig0
    # the end the step began on, to round-off (just crossed, or started on a joint or an end body:
    # the elastic material coordinate of a crawler started on the subsatellite reads Lc - 1e-14),
    # or -1: while the scan stays within round-off of it the crawler has not arrived there again
    start_end = Lc if abs(sig0 - Lc) <= tiny else (0.0 if abs(sig0) <= tiny else -1.0)
    on_end = start_end >= 0.0
    for i in range(1, N_SCAN + 1):
        xb = i / N_SCAN
        sb = _dense_sigma(Fd, Y, xb, k, N, rows, sys)
        if on_end:
            if abs(sb - start_end) <= tiny:
                continue
            on_end = False
            if (sb > Lc) if start_end == Lc else (sb < 0.0):
                # beyond the end it began on by more than round-off: find an instant inside first
                status = EVENT_FORWARD if start_end == Lc else EVENT_BACKWARD
                xi = xb
                found = False
                for _ in range(60):
                    xi *= 0.5
                    si = _dense_sigma(Fd, Y, xi, k, N, rows, sys)
                    if 0.0 < si < Lc:
                        found = True
                        break
                    xb, sb = xi, si
                if not found:
                    return FAIL_ZENO, 0.0
                return status, _locate(Fd, Y, k, N, start_end, xi, xb, si - start_end, sb - start_end, rows, sys)
        if sb >= Lc or sb <= 0.0:
            target = Lc if sb >= Lc else 0.0
            status = EVENT_FORWARD if sb >= Lc else EVENT_BACKWARD
            return status, _locate(Fd, Y, k, N, target, xa, xb, sa - target, sb - target, rows, sys)
        status, x_hid = _hidden_excursion(Fd, Y, k, N, Lc, xa, sa, xb, rows, sys)
        if status != REACHED_T_STOP:
            return status, x_hid
        xa, sa = xb, sb
    return REACHED_T_STOP, 1.0


@kernel
def _past_end_before(Fd, Y, k, N, Lc, sig0, x_m, rows, sys):
    """(EVENT_FORWARD or EVENT_BACKWARD, x) of the crossing before fraction x_m if the crawler is
    beyond an end of its string there (having begun the step inside it, sigma = sig0), else
    (REACHED_T_STOP, 1)."""
    if not (0.0 < sig0 < Lc):
        return REACHED_T_STOP, 1.0
    s_m = _dense_sigma(Fd, Y, x_m, k, N, rows, sys)
    if 0.0 < s_m < Lc:
        return REACHED_T_STOP, 1.0
    target = 0.0 if s_m <= 0.0 else Lc
    status = EVENT_BACKWARD if target == 0.0 else EVENT_FORWARD
    return status, _locate(Fd, Y, k, N, target, 0.0, x_m, sig0 - target, s_m - target, rows, sys)


@kernel
def _dense_rate(Fd, Y, x, k, N):
    """The sign-carrying rate of sigma on the dense output at fraction x: the crawler's velocity
    relative to particle k-1 along the chord of string k (m/s times the chord's length, m)."""
    M = N + 1
    r = 0.0
    for c in range(Y.shape[1]):
        d = _dense_at(Fd, Y, x, k, c) - _dense_at(Fd, Y, x, k - 1, c)
        r += (_dense_at(Fd, Y, x, M + N, c) - _dense_at(Fd, Y, x, M + k - 1, c)) * d
    return r


@kernel
def _dense_at(Fd, Y, x, i, c):
    """Row i, column c of the dense output at fraction x (what ``_dense_eval`` gives there)."""
    v = 0.0
    for q in range(6, -1, -1):
        v += Fd[q, i, c]
        if (6 - q) % 2 == 0:
            v *= x
        else:
            v *= 1.0 - x
    return v + Y[i, c]


@kernel
def _hidden_excursion(Fd, Y, k, N, Lc, xa, sa, xb, rows, sys):
    """An excursion past an end of the string and back between two scan points xa < xb at which
    the crawler is on it (sigma(xa) = sa): where sigma's rate turns from toward an end to away
    from it, its extremum is found by bisection on the rate and, if beyond the end, the crossing
    located between xa and it. Returns (EVENT_FORWARD or EVENT_BACKWARD, x) or (REACHED_T_STOP, 1).

    A long step (seconds, while the tether is slack) spans many scan points' worth of the
    crawler's motion near a fold: a dip of 1e-4 m past a joint inside one sixteenth of it was
    missed, and the crossing found later with the crawler 6e-5 m beyond the joint, where moving
    it onto the joint booked m g times that of energy (``tests/test_event_scan.py``)."""
    va = _dense_rate(Fd, Y, xa, k, N)
    vb = _dense_rate(Fd, Y, xb, k, N)
    if va < 0.0 < vb:
        target = 0.0  # toward particle k-1, then away: a minimum inside
    elif vb < 0.0 < va:
        target = Lc  # toward particle k, then away: a maximum inside
    else:
        return REACHED_T_STOP, 1.0
    if abs(sa - target) <= ROUND_OFF * Lc:  # the end the step began on: ``_find_event``'s case
        return REACHED_T_STOP, 1.0
    a, b = xa, xb
    for _ in range(60):  # the rate's root: sigma's extremum
        x = 0.5 * (a + b)
        if (_dense_rate(Fd, Y, x, k, N) < 0.0) == (va < 0.0):
            a = x
        else:
            b = x
        if b - a < 1e-15:
            break
    x_ext = 0.5 * (a + b)
    s_ext = _dense_sigma(Fd, Y, x_ext, k, N, rows, sys)
    if (s_ext > 0.0) if target == 0.0 else (s_ext < Lc):
        return REACHED_T_STOP, 1.0
    status = EVENT_BACKWARD if target == 0.0 else EVENT_FORWARD
    return status, _locate(Fd, Y, k, N, target, xa, x_ext, sa - target, s_ext - target, rows, sys)


@kernel
def _along(Y, F, k, M, sys):
    # sigma rate and acceleration of the crawler relative to particle k-1, along string k
    # (for the elastic tether scaled to material metres: a bound for the event scan, not exact)
    N = M - 1
    dx, dy, dz = diff3(Y, k, k - 1)
    ln = math.sqrt(dx * dx + dy * dy + dz * dz)
    vx, vy, vz = diff3(Y, M + N, M + k - 1)
    ax, ay, az = diff3(F, M + N, M + k - 1)
    v = (vx * dx + vy * dy + vz * dz) / ln
    a = (ax * dx + ay * dy + az * dz) / ln
    if sys.tether == TETHER_ELASTIC:
        scale = sys.Lc / ln
        return v * scale, a * scale
    return v, a


@kernel
def _slack_at(Fd, Y, x, t, hh, k, sys, state, F):
    """The slack measure (``monitor.slack_measure``) on the dense output at fraction x."""
    _dense_eval(Fd, Y, x, state)
    if sys.tether != TETHER_ELASTIC:  # the rigid measure reads the multipliers of a solve there
        rhs(t + x * hh, state, F, k, sys)
    return slack_measure(state[:sys.minv.shape[0]], sys)


@kernel
def _locate_slack(Fd, Y, t, hh, k, sys, state, F, g0, g1):
    """Fraction of the step at which the slack measure turns positive (g0 <= 0 < g1), by the
    Illinois method on the dense output; returns (x on the slack side, the string there)."""
    a, b, ga, gb = 0.0, 1.0, g0, g1
    side = 0
    for _ in range(200):
        x = (a * gb - b * ga) / (gb - ga) if gb != ga else 0.5 * (a + b)
        if not (a < x < b):
            x = 0.5 * (a + b)
        gx = _slack_at(Fd, Y, x, t, hh, k, sys, state, F)[0]
        if gx > 0.0:
            b, gb = x, gx
            if side == -1:
                ga *= 0.5
            side = -1
        else:
            a, ga = x, gx
            if side == 1:
                gb *= 0.5
            side = 1
        if b - a < 1e-15:
            break
    return b, _slack_at(Fd, Y, b, t, hh, k, sys, state, F)[1]


@kernel
def _dense_point(Fd, Y, x, i):
    """Row i (a position or velocity, 2 components) of the dense output at fraction x."""
    out0 = 0.0
    out1 = 0.0
    for q in range(6, -1, -1):
        out0 += Fd[q, i, 0]
        out1 += Fd[q, i, 1]
        if (6 - q) % 2 == 0:
            out0 *= x
            out1 *= x
        else:
            out0 *= 1.0 - x
            out1 *= 1.0 - x
    return out0 + Y[i, 0], out1 + Y[i, 1]


@kernel
def _excess(Fd, Y, x, j, L2):
    # (l_j^2 - Lc^2) / 2 of string j on the dense output at fraction x, m^2
    ax, ay = _dense_point(Fd, Y, x, j - 1)
    bx, by = _dense_point(Fd, Y, x, j)
    e = (bx - ax) ** 2 + (by - ay) ** 2
    if Y.shape[1] == 3:
        e += (_dense_z(Fd, Y, x, j) - _dense_z(Fd, Y, x, j - 1)) ** 2
    return 0.5 * (e - L2)


@kernel
def _dense_z(Fd, Y, x, i):
    # the third component of row i of the dense output at fraction x (3D states)
    out = 0.0
    for q in range(6, -1, -1):
        out += Fd[q, i, 2]
        out *= x if (6 - q) % 2 == 0 else 1.0 - x
    return out + Y[i, 2]


@kernel
def _snap_candidates(Y, Ynew, hh, sys, cand):
    """Mark in ``cand`` the slack strings that may pass Lc within the step from Y to Ynew (of
    length hh, s): past Lc at its end, or near enough that their rate at either end could take
    them there and back inside it (a bound as the crawler's). Returns how many."""
    M = sys.minv.shape[0]
    L2 = sys.Lc * sys.Lc
    tol = sl.SNAP_TOL * L2
    n = 0
    for j in range(1, M - 1):
        cand[j - 1] = False
        if sys.taut[j - 1] != 0.0:
            continue
        g0 = 0.5 * (sl._length2(Y, j) - L2)
        g1 = 0.5 * (sl._length2(Ynew, j) - L2)
        r0 = sl.string_rate(Y[:M], Y[M:2 * M], j)
        r1 = sl.string_rate(Ynew[:M], Ynew[M:2 * M], j)
        if max(g0, g1) + 0.5 * hh * (abs(r0) + abs(r1)) > tol:
            cand[j - 1] = True
            n += 1
    return n


@kernel
def _locate_snap(Fd, Y, sys, cand):
    """The earliest fraction of the step at which a candidate slack string (``cand``) reaches Lc
    (its excess passes ``slack.SNAP_TOL``), on its near side, and the string; (2.0, 0) if none
    does. Each is scanned at N_SCAN points first, so that an excursion past Lc and back inside the
    step is caught, and a string starting on Lc (one that has just bounced) is timed where it comes
    back, not where it left."""
    L2 = sys.Lc * sys.Lc
    tol = sl.SNAP_TOL * L2
    M = sys.minv.shape[0]
    best, jb = 2.0, 0
    for j in range(1, M - 1):
        if not cand[j - 1]:
            continue
        armed = True  # below Lc: the next passage upward is the snap
        if _excess(Fd, Y, 0.0, j, L2) > tol:
            # past Lc and lengthening (beyond the round-off rate closed_strings allows): at once
            if sl.string_rate(Y[:M], Y[M:2 * M], j) > 1e-3 * sl.V_REST * sys.Lc:
                best, jb = 0.0, j
                break
            armed = False  # on Lc and leaving it (it has just bounced): wait until it is below
        xa = 0.0
        for i in range(1, N_SCAN + 1):
            xb = i / N_SCAN
            if xa >= best:
                break
            above = _excess(Fd, Y, xb, j, L2) > tol
            if above and not armed:
                # it left Lc shortening and is past it again: a bounce too slow for the scan;
                # its lowest point (the excess is unimodal there) brackets the return
                lo, hi = xa, xb
                for _ in range(60):
                    m1, m2 = lo + (hi - lo) / 3.0, hi - (hi - lo) / 3.0
                    if _excess(Fd, Y, m1, j, L2) < _excess(Fd, Y, m2, j, L2):
                        hi = m2
                    else:
                        lo = m1
                    if hi - lo < 1e-15:
                        break
                if _excess(Fd, Y, lo, j, L2) > tol:  # it never got below: it snaps where it
                    if lo < best:                     # turns to lengthen again
                        best, jb = lo, j
                    break
                xa = lo
                armed = True
            if not above:
                armed = True
            elif armed:
                for _ in range(60):  # bisection: the excess is smooth, its scale is not
                    xm = 0.5 * (xa + xb)
                    if _excess(Fd, Y, xm, j, L2) > tol:
                        xb = xm
                    else:
                        xa = xm
                    if xb - xa < 1e-15:
                        break
                if xa < best:
                    best, jb = xa, j
                break
            xa = xb
    return best, jb


@kernel
def _locate_release(Fd, Y, t, hh, k, sys, state, F, x_max):
    """The earliest fraction of the step (below x_max) at which a taut string's tension turns
    negative (``slack.release_measure`` > 0, on its far side) and the string, by bisection on the
    dense output (a solve at every point); (2.0, 0) if the measure is not positive at x_max."""
    M = sys.minv.shape[0]
    a, b = 0.0, min(x_max, 1.0)
    _dense_eval(Fd, Y, b, state)
    rhs(t + b * hh, state, F, k, sys)
    if sl.release_measure(state[:M], sys)[0] <= 0.0:
        return 2.0, 0
    for _ in range(60):
        x = 0.5 * (a + b)
        _dense_eval(Fd, Y, x, state)
        rhs(t + x * hh, state, F, k, sys)
        if sl.release_measure(state[:M], sys)[0] > 0.0:
            b = x
        else:
            a = x
        if b - a < 1e-15:
            break
    _dense_eval(Fd, Y, b, state)
    rhs(t + b * hh, state, F, k, sys)
    return b, sl.release_measure(state[:M], sys)[1]


@kernel
def _locate_free(Fd, Y, t, hh, sys, state, F, x_max):
    """The earliest fraction of the step (below x_max) at which the captured crawler is let go
    (``capture.free_measure`` > 0, on its far side) and which way, by bisection on the dense
    output; (2.0, 0) if it is not let go by x_max."""
    a, b = 0.0, min(x_max, 1.0)
    _dense_eval(Fd, Y, b, state)
    if cc.free_measure(t + b * hh, state, sys, F)[0] <= 0.0:
        return 2.0, 0
    for _ in range(60):
        x = 0.5 * (a + b)
        _dense_eval(Fd, Y, x, state)
        if cc.free_measure(t + x * hh, state, sys, F)[0] > 0.0:
            b = x
        else:
            a = x
        if b - a < 1e-15:
            break
    _dense_eval(Fd, Y, b, state)
    return b, cc.free_measure(t + b * hh, state, sys, F)[1]


@allocating_kernel
def _settle_start(t, Y, k, sys, mon, closed, acc):
    """The slack tether at the start of a segment (t = 0, after a crossing): its modes settled
    (a crossing's jump can load a string into compression); releases counted and the first
    one recorded. Returns False if the complementarity problem found no solution."""
    M = sys.minv.shape[0]
    before = sys.taut.copy()
    piv, loss, work, n = sl.resolve(t, Y[:M], Y[M:2 * M], k, sys, closed, acc)
    mon[MON_LOSS] += loss
    mon[MON_N_SNAP] += n
    mon[MON_N_PIVOT] += max(piv, 0)
    if sys.drive == DRIVE_SPEED and Y.shape[0] > 2 * M:
        Y[2 * M + ACC_DRIVE_WORK[0], ACC_DRIVE_WORK[1]] += work
    if piv < 0:
        return False
    for j in range(before.shape[0]):
        if before[j] != 0.0 and sys.taut[j] == 0.0:
            mon[MON_N_RELEASE] += 1
            if watching_slack(mon):
                mon[MON_SLACK_T] = t
                mon[MON_SLACK_J] = j + 1
    return True


def settle_state(t, Y, k, sys, mon, closed, acc):
    """The slack tether's state at time t (s) made consistent in place (snaps of separating strings
    at Lc, then which closed strings pull), booked in the monitor ``mon``: what a segment does at
    its start, for the driver's samples taken right after an event. Returns False if the
    complementarity problem found no solution."""
    return _settle_start(t, Y, k, sys, mon, closed, acc)


@kernel
def _switch(t, Y, k, sys, mon, closed, acc, kind, j):
    """Apply the slack tether's event of ``kind`` on string j at time t (s) to the state Y in
    place: the modes, the impact's velocities, the loss ledger and the counts; False on failure."""
    M = sys.minv.shape[0]
    pos, vel = Y[:M], Y[M:2 * M]
    if kind == _SNAP:
        piv, loss, work = sl.snap(t, pos, vel, k, sys, j, closed)
        if piv < 0:
            return False
        p2, loss2, work2, n = sl.resolve(t, pos, vel, k, sys, closed, acc)
        mon[MON_LOSS] += loss + loss2
        mon[MON_N_SNAP] += 1 + n
        mon[MON_N_PIVOT] += piv + max(p2, 0)
        if sys.drive == DRIVE_SPEED and Y.shape[0] > 2 * M:
            Y[2 * M + ACC_DRIVE_WORK[0], ACC_DRIVE_WORK[1]] += work + work2
        return p2 >= 0
    piv = sl.release(t, pos, vel, k, sys, j, closed, acc)
    mon[MON_N_RELEASE] += 1
    mon[MON_N_PIVOT] += piv
    if watching_slack(mon):
        mon[MON_SLACK_T] = t
        mon[MON_SLACK_J] = j
    return piv >= 0


@kernel
def _mark_fraction(Fd, Y, k, N, tgt, sig0, rows, sys):
    """First fraction of the step at which sigma passes ``tgt`` on the dense output (scanned at
    N_SCAN points, then located), or 2.0 if it does not."""
    xa, sa = 0.0, sig0
    for i in range(1, N_SCAN + 1):
        xb = i / N_SCAN
        sb = _dense_sigma(Fd, Y, xb, k, N, rows, sys)
        if (sa - tgt) * (sb - tgt) <= 0.0 and sb != sa:
            return _locate(Fd, Y, k, N, tgt, xa, xb, sa - tgt, sb - tgt, rows, sys)
        xa, sa = xb, sb
    return 2.0


@allocating_kernel
def integrate_segment(t0, Y0, t_stop, h0, k, sys, ctl, max_steps, t_out, out_Y, i_out, mon, out_mode):
    """Integrate from (t0, Y0) with the crawler on string k until t_stop or a joint.

    Fills out_Y[i] for every requested output time t_out[i] passed (from index i_out on), and
    out_mode[i] with the run's mode there (``monitor.write_mode``); stops with FAIL_MAX_STEPS
    after ``max_steps`` accepted steps (the caller may go on from there). Fills the monitor
    ``mon`` (``tetherlib.core.monitor``): the first slack string and the arc marks reached,
    located on the dense output. The slack tether's strings go slack and snap taut inside the
    segment (``tetherlib.core.slack``), at events located on the dense output; the step goes on
    from there. Returns a ``Segment``.
    """
    A, Bc, C, E3, E5, D = COEFFS
    rtol, atol_pos, atol_vel, atol_acc, max_step, proj_tol = ctl
    Lc = sys.Lc
    M2 = Y0.shape[0]
    M = sys.minv.shape[0]
    ndim = Y0.shape[1]  # 2 (planar) or 3 columns (``D`` is the method's dense-output table)
    K = np.zeros((16, M2, ndim))
    Fd = np.zeros((7, M2, ndim))
    Y = Y0.copy()
    Ynew = np.zeros_like(Y)
    tmp = np.zeros_like(Y)
    Fmon = np.zeros_like(Y)
    rows = np.zeros((3, ndim))
    t = t0
    n_steps = 0
    n_rhs = 1
    n_proj = 0
    slack = sys.tether == TETHER_SLACK
    closed = np.zeros(max(M - 2, 1))
    cand = np.zeros(max(M - 2, 1), dtype=np.bool_)
    acc_m = np.zeros((M, ndim))
    if slack and not _settle_start(t, Y, k, sys, mon, closed, acc_m):
        return Segment(FAIL_MODES, t, Y, h0, i_out, 0, 1, 0, 0.0)
    max_res = residual(Y, k, sys)
    captured = sys.capture[0] >= 0
    if captured:
        g_free, way = cc.free_measure(t, Y, sys, Fmon)
        if g_free > 0.0:  # let go at once
            return Segment(way, t, Y, h0, i_out, 0, 5, 0, max_res)
    rhs(t, Y, K[0], k, sys)
    t_pile = t
    n_pile = 0
    g_prev = -1.0
    if watching_slack(mon) and not slack:
        g_prev, j_prev = slack_measure(Y[:M], sys)
        if g_prev > 0.0:  # slack from the start of the segment (a crossing's jump, or the start)
            mon[MON_SLACK_T] = t
            mon[MON_SLACK_J] = j_prev
    nm = n_marks(mon)
    h = h0
    if h <= 0.0:
        h = min(max_step, 1.0)
    if k > 0:
        sig = _on_string(crawler_sigma(Y[:M], k, sys), Lc)
    else:
        sig = 0.5 * Lc
    while True:
        if t >= t_stop:
            return Segment(REACHED_T_STOP, t, Y, h, i_out, n_steps, n_rhs, n_proj, max_res)
        if n_steps >= max_steps:
            return Segment(FAIL_MAX_STEPS, t, Y, h, i_out, n_steps, n_rhs, n_proj, max_res)
        h = min(h, max_step)
        min_step = 10.0 * (np.nextafter(t, np.inf) - t)
        rejected = False
        while True:
            if h < min_step:
                return Segment(FAIL_STEP_TOO_SMALL, t, Y, h, i_out, n_steps, n_rhs, n_proj, max_res)
            t_new = t + h
            if t_new > t_stop:
                t_new = t_stop
            hh = t_new - t
            for s in range(1, N_STAGES):
                _stage(K, s, Y, hh, A, tmp)
                rhs(t + C[s] * hh, tmp, K[s], k, sys)
            for i in range(M2):
                for c in range(ndim):
                    acc = 0.0
                    for s in range(N_STAGES):
                        acc += Bc[s] * K[s, i, c]
                    Ynew[i, c] = Y[i, c] + hh * acc
            rhs(t_new, Ynew, K[N_STAGES], k, sys)
            n_rhs += N_STAGES
            if not np.all(np.isfinite(K[N_STAGES])) or not np.all(np.isfinite(Ynew)):
                err = np.inf
            else:
                err = _err_norm(K, hh, Y, Ynew, rtol, atol_pos, atol_vel, atol_acc, M, E3, E5)
            if err < 1.0:
                if err == 0.0:
                    fac = MAX_FACTOR
                else:
                    fac = min(MAX_FACTOR, SAFETY * err ** (-1.0 / 8.0))
                if rejected:
                    fac = min(1.0, fac)
                h = hh * fac
                break
            if not np.isfinite(err):
                if hh < 1e-6:
                    return Segment(FAIL_NOT_FINITE, t, Y, h, i_out, n_steps, n_rhs, n_proj, max_res)
                h = hh * MIN_FACTOR
            else:
                h = hh * max(MIN_FACTOR, SAFETY * err ** (-1.0 / 8.0))
            rejected = True
        n_steps += 1
        # -- monitors: measured at the step's end from its last stage (sys.lam is that solve's)
        watch = watching_slack(mon) and not slack  # (the slack tether records its releases)
        g_end = -1.0
        if watch:
            g_end = slack_measure(Ynew[:M], sys)[0]
        rel_end = -1.0
        n_cand = 0
        if slack:
            rel_end = sl.release_measure(Ynew[:M], sys)[0]
            n_cand = _snap_candidates(Y, Ynew, hh, sys, cand)
        mode_now = rel_end > 0.0 or n_cand > 0
        free_now = captured and cc.free_measure(t_new, Ynew, sys, Fmon)[0] > 0.0
        # -- events: the crawler reaches an end of its string ---------------------------
        # The dense output is scanned whenever the crawler could have reached an end within
        # the step (a bound from its speed and acceleration at the step start), so that an
        # excursion past a joint and back inside one step is not missed.
        status = REACHED_T_STOP
        x_ev = 1.0
        dense = i_out < t_out.shape[0] and t_out[i_out] <= t_new
        near = False
        near_mark = False
        if k > 0:
            sig_new = crawler_sigma(Ynew[:M], k, sys)
            v0, a0 = _along(Y, K[0], k, M, sys)
            reach = 2.0 * (abs(v0) * hh + 0.5 * abs(a0) * hh * hh) + abs(sig_new - sig)
            near = min(sig, sig_new) - reach <= 0.0 or max(sig, sig_new) + reach >= Lc
            # an arc mark the crawler could have passed within the step (the same bound)
            for i in range(nm):
                tgt = mark_target(mon, i, k, Lc)
                if not math.isnan(tgt) and ((sig - tgt) * (sig_new - tgt) <= 0.0 or
                                            min(abs(sig - tgt), abs(sig_new - tgt)) <= reach):
                    near_mark = True
        slack_now = watch and g_end > 0.0
        if dense or near or near_mark or slack_now or mode_now or free_now:
            _dense_coeffs(K, t, Y, Ynew, hh, A, C, D, Fd, tmp, k, sys)
            n_rhs += 3
            if near:
                status, x_ev = _find_event(Fd, Y, k, M - 1, Lc, sig, rows, sys)
                if status == FAIL_ZENO:
                    return Segment(FAIL_ZENO, t, Y, h, i_out, n_steps, n_rhs, n_proj, max_res)
            kind = 0
            j_mode = 0
            if mode_now:  # the earliest snap or release, if before the crawler's joint
                x_m, j_mode = _locate_snap(Fd, Y, sys, cand) if n_cand > 0 else (2.0, 0)
                kind = _SNAP
                if rel_end > 0.0 or x_m < 1.0:  # (a snap can come before a release)
                    x_r, j_r = _locate_release(Fd, Y, t, hh, k, sys, tmp, Fmon, x_m)
                    if x_r < x_m:
                        x_m, j_mode, kind = x_r, j_r, _RELEASE
                if x_m <= 1.0 and status == REACHED_T_STOP and k > 0:
                    # the crawler past an end of its string at the switch: it reached the joint
                    # first, in a dip the scan did not see (the switch would leave it beyond it)
                    status, x_ev = _past_end_before(Fd, Y, k, M - 1, Lc, sig, x_m, rows, sys)
                if x_m <= 1.0 and (status == REACHED_T_STOP or x_m < x_ev):
                    status, x_ev = _MODE_SWITCH, x_m
                else:
                    kind = 0
            if free_now:  # the captured crawler let go (a mode switch first, if earlier)
                x_f, way = _locate_free(Fd, Y, t, hh, sys, tmp, Fmon, x_ev if status != REACHED_T_STOP else 1.0)
                if x_f <= 1.0 and (status == REACHED_T_STOP or x_f < x_ev):
                    status, x_ev = way, x_f
            if slack_now:
                x_s, j_s = _locate_slack(Fd, Y, t, hh, k, sys, tmp, Fmon, g_prev, g_end)
                if status == REACHED_T_STOP or x_s <= x_ev:
                    mon[MON_SLACK_T] = t + x_s * hh
                    mon[MON_SLACK_J] = j_s
            if near_mark:
                for i in range(nm):
                    tgt = mark_target(mon, i, k, Lc)
                    if not math.isnan(tgt):
                        x_m = _mark_fraction(Fd, Y, k, M - 1, tgt, sig, rows, sys)
                        if x_m <= x_ev:
                            mon[MON_MARKS + 2 * i + 1] = t + x_m * hh
            t_ev = t + x_ev * hh
            while i_out < t_out.shape[0] and t_out[i_out] <= t_new and (
                    status == REACHED_T_STOP or t_out[i_out] < t_ev):
                _dense_eval(Fd, Y, (t_out[i_out] - t) / hh, out_Y[i_out])
                write_mode(mon, sys, out_mode[i_out])
                i_out += 1
            if status == _MODE_SWITCH:
                _dense_eval(Fd, Y, x_ev, Ynew)
                if not _switch(t_ev, Ynew, k, sys, mon, closed, acc_m, kind, j_mode):
                    return Segment(FAIL_MODES, t_ev, Ynew, h, i_out, n_steps, n_rhs, n_proj, max_res)
                if t_ev - t_pile > MODE_DT:
                    t_pile, n_pile = t_ev, 0
                n_pile += 1
                if n_pile > MAX_MODE_PILEUP:
                    return Segment(FAIL_MODES, t_ev, Ynew, h, i_out, n_steps, n_rhs, n_proj, max_res)
                res = residual(Ynew, k, sys)
                if res > max_res:
                    max_res = res
                if res > proj_tol:
                    restore(Ynew, k, sys, 0.1 * proj_tol)
                    n_proj += 1
                t = t_ev
                Y[:, :] = Ynew
                rhs(t, Y, K[0], k, sys)
                n_rhs += 1
                if k > 0:
                    sig = _on_string(crawler_sigma(Y[:M], k, sys), Lc)
                continue
            if status != REACHED_T_STOP:
                _dense_eval(Fd, Y, x_ev, Ynew)
                res = residual(Ynew, k, sys)
                if res > max_res:
                    max_res = res
                if res > proj_tol:
                    restore(Ynew, k, sys, proj_tol)
                    n_proj += 1
                return Segment(status, t_ev, Ynew, h, i_out, n_steps, n_rhs, n_proj, max_res)
        t = t_new
        res = residual(Ynew, k, sys)
        if res > max_res:
            max_res = res
        Y[:, :] = Ynew
        if res > proj_tol:
            r_after = restore(Y, k, sys, 0.1 * proj_tol)
            if r_after > proj_tol:
                return Segment(FAIL_PROJECTION, t, Y, h, i_out, n_steps, n_rhs, n_proj, max_res)
            rhs(t, Y, K[0], k, sys)
            n_rhs += 1
            n_proj += 1
            if watch:
                g_prev = slack_measure(Y[:M], sys)[0]
        else:
            K[0] = K[N_STAGES]
            g_prev = g_end
        if k > 0:
            sig = _on_string(crawler_sigma(Y[:M], k, sys), Lc)
