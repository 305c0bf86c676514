"""The segment driver: integrate with the crawler on one string, cross the joint, repeat.

One protocol for every integrator (the compiled DOP853 of ``simulate``, scipy's ``solve_ivp``
in ``tetherlib.reference.scipy_driver``): an integrator advances the state until the crawler
reaches an end of its string, t_stop, a failure or an interruption, and stores its own output
samples; the driver crosses joints in time order, ends the run at an end body, and keeps a log
of the events (crossings, the arrival, the failure) with the state at each.
"""
from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from ..core import drive as cd
from ..core import integrator as ci
from ..core import capture as cap
from ..core import monitor as cm
from ..core.crossing import STUCK, cross_joint
from ..core.dynamics import crawler_sigma, diagnose, drive_forces
from ..core.geometry import bend_angle, joint_geometry
from ..core import j2 as cj2
from .j2_orbit import origin_invariants
from ..core.environment import reference_states
from ..core.system import (ACC_AIR, ACC_DISSIPATED, ACC_DRIVE_WORK, ACC_FRAME, ACC_FRICTION, ENV_J2, ENV_ORBIT, DRIVE_NONE, DRIVE_SPEED, GRAV_LINEAR,
                           TETHER_SLACK, System)
from . import drive as md
from . import invariants as inv
from . import options as opt
from .params import TetherParams
from .result import CAPTURE_DTYPE, CROSSING_DTYPE, EVENT_DTYPE, SimulationResult

#: status of an integrator that stopped because the user interrupted the run
INTERRUPTED = -100


@dataclass
class Outcome:
    """Where an integrator stopped: a status of ``tetherlib.core.integrator`` (or INTERRUPTED),
    the time (s) and the state there, and a message for a failure."""

    status: int
    t: float
    Y: np.ndarray
    message: str = ""


#: integrate(t, Y, k, t_stop) -> Outcome, the crawler on string k (0: none)
Integrate = Callable[[float, np.ndarray, int, float], Outcome]


@dataclass
class RunLog:
    """What the driver saw: event samples, crossings, how and when the run ended."""

    t: list = field(default_factory=list)
    Y: list = field(default_factory=list)
    k: list = field(default_factory=list)
    crossings: list = field(default_factory=list)
    end: str = "t_end"
    t_final: float = 0.0
    failure: str | None = None
    stuck: dict | None = None  #: where and why the crawler is stuck (end "stuck")
    captures: list = field(default_factory=list)  #: rows of ``CAPTURE_DTYPE``
    mode: list = field(default_factory=list)
    #: the run's mode now, a row as ``tetherlib.core.monitor.write_mode`` writes (None: [0.0])
    mode_of: Callable[[], np.ndarray] | None = None
    #: called with (t, Y, k) before a sample is kept (the slack tether's modes settled)
    settle: Callable[[float, np.ndarray, int], None] | None = None

    def sample(self, t: float, Y: np.ndarray, k: int) -> None:
        if self.settle is not None:
            self.settle(t, Y, k)
        self.t.append(t)
        self.Y.append(Y.copy())
        self.k.append(k)
        self.mode.append(np.zeros(1) if self.mode_of is None else self.mode_of())


def crossing_record(t, J, forward, pre, post, sys: System, bend, sdot_before, sdot_after) -> tuple:
    """One row of ``tetherlib.model.result.CROSSING_DTYPE`` for a crossing from ``pre`` to ``post``."""
    m, n, R0 = sys.m, sys.n, sys.R0
    M2 = 2 * m.shape[0]
    pre, post = pre[:M2], post[:M2]
    dke = float(inv.kinetic_energy(post, m, n, R0) - inv.kinetic_energy(pre, m, n, R0))
    dp = float(np.linalg.norm(inv.linear_momentum(post, m, n) - inv.linear_momentum(pre, m, n)))
    if pre.shape[-1] == 3:  # the norm of the vector's change (all three components are kept)
        dh = float(np.linalg.norm(inv.angular_momentum_vector(post, m, n, R0) - inv.angular_momentum_vector(pre, m, n, R0)))
    else:
        dh = float(inv.angular_momentum(post, m, n, R0) - inv.angular_momentum(pre, m, n, R0))
    return (t, J, 1 if forward else -1, bend, sdot_before, sdot_after, dke, dp, dh)


def run_segments(sys: System, Y: np.ndarray, k: int, t_end: float, integrate: Integrate,
                 crossing_name: str = "elastic", joined: str | None = None,
                 mon: np.ndarray | None = None) -> RunLog:
    """Run from (t = 0, Y, k) to an end body, ``t_end``, a stuck crawler or a failure.

    Parameters
    ----------
    sys : System
    Y : ndarray (2M, D)
        Initial state (not modified), D = 2 (planar) or 3 columns.
    k : int
        Initial string of the crawler (0: no crawler).
    t_end : float
        Time the run stops at, s.
    integrate : callable
        ``integrate(t, Y, k, t_stop) -> Outcome``.
    crossing_name : str
        Name of the crossing map, for messages.
    joined : str or None
        The end body the crawler joins at t = 0 (the run then ends at once).
    mon : ndarray or None
        The run's monitor (``tetherlib.core.monitor``), shared with ``integrate``: the driver
        times the arc marks that lie on a joint when the crawler reaches that joint.

    Returns
    -------
    RunLog
        ``end`` is ``mother``, ``subsatellite``, ``t_end``, ``stuck`` (the crawler cannot pass a
        joint: the crossing map leaves it no speed past it, or it re-crosses it at once, caught in
        a fold of the tether; the run ends there, ``stuck`` says where and why), ``stop`` (a speed-driven crawler at
        its stop position), ``interrupted`` or ``failed``.
    """
    N = sys.m.shape[0] - 1
    M = N + 1
    log = RunLog()
    if mon is not None:
        def mode_now() -> np.ndarray:
            row = np.zeros(cm.mode_columns(sys))
            cm.write_mode(mon, sys, row)
            return row
        log.mode_of = mode_now
        if sys.tether == TETHER_SLACK:
            held = []  # the capture, once it exists: a captured crawler is on no string

            def settle(t_s: float, Ys: np.ndarray, k_s: int) -> None:
                # a sample taken right after an event (a crossing, a capture) is settled first, so
                # that its string modes and tensions are those the next segment starts from: a
                # taut string left in compression by the event's jump goes slack before it is shown
                M = sys.minv.shape[0]
                k_run = 0 if held and held[0].active else k_s
                ci.settle_state(float(t_s), Ys, k_run, sys, mon, np.zeros(max(M - 2, 1)), np.zeros((M, Ys.shape[1])))
            log.settle = settle
    log.sample(0.0, Y, k)
    t = 0.0
    Y = Y.copy()
    if joined is not None:
        log.end = joined
        return log
    stop = _DriveStop(sys)
    capture = _Captures(sys, log, mon)
    if log.settle is not None:
        held.append(capture)
    while True:
        k_run = 0 if capture.active else k  # a captured crawler is on no string
        out = integrate(t, Y, k_run, stop.next_break(t, t_end))
        t, Y = out.t, out.Y
        if out.status == INTERRUPTED:
            log.end, log.failure = "interrupted", f"interrupted by the user at t = {t:.6g} s"
            log.sample(t, Y, k)
            break
        if out.status in (cap.FREE_FORWARD, cap.FREE_BACKWARD):
            J = capture.let_go(t)
            k = J + 1 if out.status == cap.FREE_FORWARD else J
            log.sample(t, Y, k)
            continue
        if out.status == ci.FAIL_ZENO:
            # it re-crosses the joint it just crossed at once: caught in a fold of the tether
            J = k - 1 if crawler_sigma(Y[:M], k, sys) < 0.5 * sys.Lc else k
            if capture.allowed(J):
                capture.take(t, Y, J, "it re-crosses the joint at once")
                log.sample(t, Y, k)
                continue
            log.end = "stuck"
            log.stuck = _stuck_record(Y, J, k, sys, fold_reason(sys))
            log.sample(t, Y, k)
            break
        if out.status < 0:
            log.end = "failed"
            log.failure = f"integration stopped at t = {t:.6g} s (string {k}): {out.message}"
            log.sample(t, Y, k)
            break
        if out.status == ci.REACHED_T_STOP:
            if stop.reached(t):
                log.end = stop.end
                log.sample(t, Y, k)
                break
            if t < t_end:  # a break of the drive's profile
                continue
            break
        forward = out.status == ci.EVENT_FORWARD
        J = k if forward else k - 1
        if mon is not None:
            _time_joint_marks(mon, J, t, sys.Lc)
        if stop.reached(t):  # at a joint as it comes to rest there
            log.end = stop.end
            log.sample(t, Y, k)
            break
        if J == N - 1 or J == 0:
            log.end = "subsatellite" if J == N - 1 else "mother"
            log.sample(t, Y, k)
            break
        if capture.allowed(J) and capture.rattles(t, J, forward):
            capture.take(t, Y, J, "it rattles back and forth across the joint")
            log.sample(t, Y, k)
            continue
        pre = Y.copy()
        old, new, _, _, _ = joint_geometry(Y[:M], J, forward)
        bend = bend_angle(Y[:M], old, new)
        u = Y[2 * M - 1] - Y[M + J]
        d_old = Y[old] - Y[old - 1]
        sdot_before = float(np.dot(u, d_old) / np.linalg.norm(d_old))
        k_new, sdot_after, status = cross_joint(t, Y, J, forward, sys)
        if sys.drive == DRIVE_SPEED:
            # the drive holds the crawler's speed across the joint: the energy the impulse changes
            # is its work, booked so that the energy balance closes
            row, col = ACC_DRIVE_WORK
            Y[2 * M + row, col] += _balance_energy(Y, sys) - _balance_energy(pre, sys)
        if status == STUCK:
            if capture.allowed(J):
                Y[:] = pre
                capture.take(t, Y, J, f"the {crossing_name} map leaves it no speed past the joint")
                log.sample(t, Y, k)
                continue
            log.end = "stuck"
            log.stuck = _stuck_record(pre, J, k, sys, (
                f"the {crossing_name} map leaves it moving {'back' if forward else 'forward'} at "
                f"{abs(sdot_after):.3g} m/s along the next string: it cannot pass the joint"))
            log.sample(t, pre, k)
            break
        k = k_new
        log.crossings.append(crossing_record(t, J, forward, pre, Y, sys, bend, sdot_before, sdot_after))
        log.sample(t, Y, k)
    capture.close(t)
    log.t_final = float(t)
    return log


class _Captures:
    """The driver's side of the crawler's captures (``tetherlib.core.capture``): when to capture,
    the capture itself with its loss booked, letting go, and the log of each (``CAPTURE_DTYPE``)."""

    def __init__(self, sys: System, log: RunLog, mon: np.ndarray | None):
        self.sys, self.log, self.mon = sys, log, mon
        self.active = False
        self.start = self.loss = 0.0
        self.joint = -1
        self.why = ""

    def allowed(self, J: int) -> bool:
        """A free or force-driven crawler at an interior joint, with a loss ledger to book the
        capture in. A speed-driven one is never captured: its speed is prescribed, so a crossing
        always exists (``crossing.speed_crossing``)."""
        return self.sys.drive != DRIVE_SPEED and self.mon is not None and 0 < J < self.sys.m.shape[0] - 2

    def rattles(self, t: float, J: int, forward: bool) -> bool:
        """It crosses joint J back within ``options.RATTLE_TIME`` of crossing it the other way."""
        if not self.log.crossings:
            return False
        t0, J0, direction = self.log.crossings[-1][:3]
        return J0 == J and (direction > 0) != forward and t - t0 < opt.RATTLE_TIME

    def take(self, t: float, Y: np.ndarray, J: int, why: str) -> None:
        M = self.sys.m.shape[0]
        self.loss = float(cap.merge(Y[:M], Y[M:2 * M], J, self.sys))
        self.mon[cm.MON_LOSS] += self.loss
        self.active, self.start, self.joint, self.why = True, t, J, why

    def let_go(self, t: float) -> int:
        J = int(cap.unmerge(self.sys))
        self.close(t)
        return J

    def close(self, t: float) -> None:
        if self.active:
            self.log.captures.append((self.start, self.joint, t - self.start, self.loss, self.why))
            self.active = False


def _time_joint_marks(mon: np.ndarray, J: int, t: float, Lc: float) -> None:
    """The crawler reached joint J at time t (s): time the arc marks that lie on it."""
    for i in range((mon.size - cm.MON_MARKS) // 2):
        slot = cm.MON_MARKS + 2 * i
        if math.isnan(mon[slot + 1]) and abs(mon[slot] - J * Lc) <= cm.ON_JOINT * Lc:
            mon[slot + 1] = t


def monitor_events(mon: np.ndarray | None) -> np.ndarray:
    """The events a run's monitor holds, as rows of ``EVENT_DTYPE`` in time order: the first slack
    string (``first_slack``, index = string) and every arc mark (``mark``, index = its number,
    value = its arc length in m, t = NaN when it was not reached)."""
    rows = []
    if mon is not None:
        if not math.isnan(mon[cm.MON_SLACK_T]):
            rows.append(("first_slack", mon[cm.MON_SLACK_T], int(mon[cm.MON_SLACK_J]), math.nan))
        for i in range((mon.size - cm.MON_MARKS) // 2):
            slot = cm.MON_MARKS + 2 * i
            rows.append(("mark", mon[slot + 1], i, mon[slot]))
    return np.array(rows, dtype=EVENT_DTYPE)


def fold_reason(sys: System) -> str:
    """Why a crawler caught in a fold ends the run: what is not modelled, in one line."""
    why = "it re-crosses the joint at once: caught in a fold"
    if sys.drive == DRIVE_SPEED:
        why += ("; a speed-driven crawler is not captured at a joint (its speed is prescribed, "
                "docs/model.md 14)")
    return why


def _stuck_record(Y: np.ndarray, J: int, k: int, sys: System, reason: str) -> dict:
    """Where the crawler is stuck: joint J, the bend of the tether there (deg), and why."""
    M = sys.m.shape[0]
    N = M - 1
    bend = None  # at an end body there is no bend
    if 0 < J < N - 1:
        bend = round(math.degrees(bend_angle(Y[:M], J, J + 1)), 6)
    return {"joint": int(J), "string": int(k), "bend_deg": bend, "reason": reason}


def _balance_energy(Y: np.ndarray, sys: System) -> float:
    """The energy of the balance (``SimulationResult.energy_balance``) of one state, J."""
    M2 = 2 * sys.m.shape[0]
    if sys.gravity == GRAV_LINEAR:
        return float(inv.jacobi_linear(Y[:M2], sys.m, sys.n))
    return float(inv.energy(Y[:M2], sys.m, sys.n, sys.mu, sys.R0))


class _DriveStop:
    """The speed drive's breaks (ramp ends) and stop for the driver; none for other drives."""

    def __init__(self, sys: System):
        self.breaks = md.breakpoints(sys.drive_par) if sys.drive == DRIVE_SPEED else ()
        par = sys.drive_par
        self.t_stop = float(par[cd.PAR_T_STOP]) if sys.drive == DRIVE_SPEED else math.inf
        self.par = par
        L = (sys.m.shape[0] - 2) * sys.Lc
        s_stop = float(par[cd.PAR_S_STOP])
        self.end = "mother" if s_stop == 0.0 else ("subsatellite" if s_stop == L else "stop")
        self.tol = 1e-9 * L  # m: a joint event this close to the stop is the stop
        # with J2 the nodes of the reference orbit's table: the frame is one polynomial between two,
        # and a step across one (where the polynomial's fourth derivative jumps) would defeat the
        # error estimate; ending every integration at a node keeps each step on one polynomial
        self.node_dt = float(sys.j2_par[cj2.J2_DT]) if sys.env & ENV_J2 else 0.0

    def next_break(self, t: float, t_end: float) -> float:
        b = next((b for b in self.breaks if t < b < t_end), t_end)
        if self.node_dt:
            node = (math.floor(t / self.node_dt) + 1.0) * self.node_dt
            if node - t < 1e-9 * self.node_dt:
                node += self.node_dt
            b = min(b, node)
        return b

    def reached(self, t: float) -> bool:
        if not math.isfinite(self.t_stop):
            return False
        return t >= self.t_stop or abs(float(cd.profile(t, self.par)[0]) - self.par[cd.PAR_S_STOP]) <= self.tol


def collect_result(params: TetherParams, S0, sys: System, samples, log: RunLog, max_residual: float,
                   stats: dict, mon: np.ndarray | None = None) -> SimulationResult:
    """The result of a run: the integrator's output ``samples`` (t, Y, k arrays, and optionally
    the mode rows of ``tetherlib.core.monitor.write_mode``) merged with the event samples of
    ``log`` in time order, diagnosed (tensions, sigma, residual, invariants), with the events of
    the run's monitor ``mon``."""
    t_grid, Y_grid, k_grid = samples[:3]
    n_grid = len(t_grid)
    M = sys.m.shape[0]
    rows = 2 * M + sys.n_acc
    ncol = cm.mode_columns(sys)
    mode_grid = samples[3] if len(samples) > 3 else np.zeros((n_grid, ncol))
    ts = np.concatenate([np.asarray(t_grid, dtype=float), np.asarray(log.t)])
    dims = np.asarray(log.Y[0]).shape[-1]  # 2 or 3 columns, those of the run's initial state
    Ys = np.concatenate([np.asarray(Y_grid, dtype=float).reshape(n_grid, rows, dims), np.asarray(log.Y)])
    ks = np.concatenate([np.asarray(k_grid, dtype=np.int64), np.asarray(log.k, dtype=np.int64)])
    modes = np.zeros((ts.size, ncol))
    modes[:, cm.MODE_CAPTURE] = -1.0  # (no mode rows: no capture, every string taut)
    modes[:, cm.MODE_TAUT:] = 1.0
    if n_grid:
        modes[:n_grid] = np.asarray(mode_grid, dtype=float).reshape(n_grid, -1)[:, :ncol]
    for i, row in enumerate(log.mode):
        modes[n_grid + i, :row.size] = row
    is_ev = np.concatenate([np.zeros(n_grid, bool), np.ones(len(log.t), bool)])
    is_ev[n_grid] = False  # t = 0 is the initial state, not an event
    order = np.argsort(ts, kind="stable")
    ts, Ys, ks, is_ev, modes = ts[order], Ys[order], ks[order], is_ev[order], modes[order]
    modes = np.ascontiguousarray(modes)
    taut = modes[:, cm.MODE_TAUT:]
    held = modes[:, cm.MODE_CAPTURE].astype(np.int64)  # the joint a captured crawler is at, or -1
    ks = np.where(held >= 0, 0, ks)  # on no string while captured (diagnosed so), then on joint J
    work = {name: np.zeros(ts.size) for name in ("dissipated", "drive_work", "friction_loss", "drag_work",
                                                 "frame_work")}
    slots = (("dissipated", ACC_DISSIPATED), ("drive_work", ACC_DRIVE_WORK), ("friction_loss", ACC_FRICTION))
    if sys.env:
        slots += (("drag_work", ACC_AIR), ("frame_work", ACC_FRAME))
    if sys.n_acc:
        for name, (row, col) in slots:
            work[name] = Ys[:, 2 * M + row, col].copy()
        Ys = np.ascontiguousarray(Ys[:, :2 * M])
    N = params.n_particles
    tension = np.zeros((ts.size, N - 1))
    sigma = np.zeros(ts.size)
    res = np.zeros(ts.size)
    diagnose(ts, Ys, ks, sys, tension, sigma, res, modes)
    force = np.zeros(ts.size)
    if sys.drive != DRIVE_NONE:
        drive_forces(ts, Ys, ks, sys, force, np.zeros(ts.size), modes)
    ks = np.where(held >= 0, held, ks)  # a captured crawler is at joint J: the end of string J
    sigma = np.where(held >= 0, sys.Lc, sigma)
    s_arc = np.where(ks > 0, (ks - 1) * sys.Lc + sigma, np.nan)
    m, n, mu, R0 = sys.m, sys.n, sys.mu, sys.R0
    strain = np.zeros(ts.size)
    if params.tether == "elastic":
        strain = inv.strain_energy(Ys, N, params.string_length, params.EA)
    if sys.env & ENV_J2:  # the J2 frame at every sample (docs/model.md 16.6)
        fr = np.zeros((ts.size, cj2.WS_ROWS, 3))
        cj2.frames(np.ascontiguousarray(ts), sys.j2_tab, sys.j2_par, sys.mu, fr)
        j2, re = sys.j2_par[cj2.J2_J2], sys.j2_par[cj2.J2_RE]
        e_o, h_o = origin_invariants(sys.j2_tab, sys.j2_par, ts, mu)
        energy = inv.energy_j2(Ys, m, mu, j2, re, fr, e_o)
        angular_momentum = inv.angular_momentum_j2(Ys, m, fr, h_o)
        jacobi = energy.copy()  # no rotating-frame integral: gravity is exact
    elif sys.env & ENV_ORBIT:  # the frame's radius and rate at every sample
        ref = np.zeros((ts.size, 5))
        reference_states(np.ascontiguousarray(ts), sys.orbit, sys.mu, ref)
        energy = inv.energy_orbit(Ys, m, mu, ref)
        angular_momentum = inv.angular_momentum_orbit(Ys, m, ref)
        jacobi = inv.jacobi_orbit(Ys, m, mu, ref)
    else:
        energy = inv.energy(Ys, m, n, mu, R0)
        angular_momentum = inv.angular_momentum(Ys, m, n, R0)
        jacobi = inv.jacobi_linear(Ys, m, n)
    return SimulationResult(
        params=params, S0=S0, t=ts, Y=Ys, k=ks, sigma=sigma, s=s_arc, tension=tension,
        energy=energy + strain, angular_momentum=angular_momentum,
        jacobi=jacobi + strain, strain_energy=strain, residual=res, **work, drive_force=force,
        impact_loss=modes[:, cm.MODE_LOSS].copy(), taut=taut.astype(bool), captured=held,
        is_event=is_ev, crossings=np.array(log.crossings, dtype=CROSSING_DTYPE), events=monitor_events(mon),
        captures=np.array(log.captures, dtype=CAPTURE_DTYPE),
        end=log.end, t_final=log.t_final, max_residual=float(max_residual),
        stats=stats if log.stuck is None else dict(stats, stuck=log.stuck))
