"""The tether problem on scipy's terms: flat right-hand side, joint events, the segment driver.

``tetherlib.simulate`` runs the compiled integrator; this module states the same problem for
``scipy.integrate.solve_ivp`` so that the compiled integrator can be checked against scipy's
DOP853 and the dense reference (``tetherlib.reference.dense``) integrated the same way. Both go
through the one segment driver (``tetherlib.model.segments``), so crossings and end bodies are
handled identically. The flat state is ``Y.ravel()`` of the (2M, 2) state of
``tetherlib.core.system``: entry ``2*i + c`` is coordinate c of row i.
"""
from __future__ import annotations

import math
import time
from typing import Callable

import numpy as np

from ..core import integrator as ci
from ..core.dynamics import rhs
from ..model import options as opt
from ..model.initial import check_s0, starting_string, straight_state
from ..model.params import TetherParams
from ..model.result import SimulationError, SimulationResult
from ..model.segments import Outcome, collect_result, run_segments
from ..model.system import build_system
from .dense import dense_rhs


def scipy_rhs(params: TetherParams, k: int, with_crawler: bool = True) -> Callable:
    """``f(t, y_flat) -> dy_flat`` of the compiled O(N) right-hand side, crawler on string k.

    Parameters
    ----------
    params : TetherParams
    k : int
        String carrying the crawler, 1..N-1 (0: no crawler constraint).
    with_crawler : bool
        Whether the crawler has its mass (False: an inert massless body, as ``S0=None``).
    """
    N = params.n_particles
    if not isinstance(k, (int, np.integer)) or not 0 <= k <= N - 1:
        raise ValueError(f"k={k!r} must be an integer string index 0..{N - 1}")
    sys = build_system(params, with_crawler)
    shape = (2 * (N + 1), 2)
    k = int(k)

    def f(t, y):
        F = np.empty(shape)
        rhs(float(t), np.ascontiguousarray(y).reshape(shape), F, k, sys)
        return F.ravel()

    return f


def dense_rhs_factory(params: TetherParams, k: int, with_crawler: bool = True) -> Callable:
    """``f(t, y_flat)`` of the dense KKT reference (``tetherlib.reference.dense``), as ``scipy_rhs``."""
    return dense_rhs(build_system(params, with_crawler), k)


class JointEvent:
    """Event for ``solve_ivp``: the crawler on string k reaches an end of the string.

    ``forward=True``: value ``sigma - Lc``, direction +1 (reaches particle k, moving toward the
    subsatellite); ``forward=False``: value ``sigma``, direction -1 (reaches particle k-1).
    ``sigma`` is the crawler's projection on the string, measured from particle k-1, m.
    A crawler exactly on the joint has value 0; scipy then reports the event at the start time
    if it moves on in the event's direction.
    """

    def __init__(self, params: TetherParams, k: int, forward: bool = True, terminal: bool = True):
        N = params.n_particles
        if not isinstance(k, (int, np.integer)) or not 1 <= k <= N - 1:
            raise ValueError(f"k={k!r} must be a string index 1..{N - 1} (the crawler's string)")
        self.k = int(k)
        self.forward = bool(forward)
        self.terminal = bool(terminal)
        self.direction = 1.0 if forward else -1.0
        self.target = params.string_length if forward else 0.0
        self._ia, self._ib, self._ic = 2 * (k - 1), 2 * k, 2 * N

    def sigma(self, y) -> float:
        """Crawler arc length along string k from particle k-1 for the flat state y, m."""
        a, b, c = self._ia, self._ib, self._ic
        dx, dy = y[b] - y[a], y[b + 1] - y[a + 1]
        ln = math.hypot(dx, dy)
        if not ln > 0.0:
            raise ValueError(f"string k={self.k} has length {ln!r}: its direction is undefined")
        return ((y[c] - y[a]) * dx + (y[c + 1] - y[a + 1]) * dy) / ln

    def __call__(self, t, y) -> float:
        return self.sigma(y) - self.target

    def __repr__(self) -> str:
        end = "forward" if self.forward else "backward"
        return f"JointEvent(k={self.k}, {end}, terminal={self.terminal})"


def joint_events(params: TetherParams, k: int, terminal: bool = True) -> list[JointEvent]:
    """The forward and backward events of string k, in that order."""
    return [JointEvent(params, k, True, terminal), JointEvent(params, k, False, terminal)]


def atol_vector(params: TetherParams, atol: float) -> np.ndarray:
    """Absolute tolerances on the flat state as ``simulate`` uses them: atol on positions, atol*n on velocities."""
    M = params.n_particles + 1
    a = np.full((2 * M, 2), float(atol))
    a[M:] *= params.mean_motion
    return a.ravel()


class _ScipyIntegrator:
    """``integrate(t, Y, k, t_stop)`` of the segment driver on ``solve_ivp(method="DOP853")``."""

    def __init__(self, params, rhs_factory, rtol, atol, grid, first_step):
        self.params, self.rhs_factory, self.rtol = params, rhs_factory, rtol
        self.atol = atol_vector(params, atol)
        self.grid, self.first_step = grid, first_step
        self.t, self.Y, self.k = [], [], []
        self.nfev = 0
        self.segments = 0

    def __call__(self, t, Y, k, t_stop) -> Outcome:
        from scipy.integrate import solve_ivp

        self.segments += 1
        shape = Y.shape
        t_eval = self.grid[(self.grid > t) & (self.grid < t_stop)]
        t_eval = np.append(t_eval, t_stop)
        opts = {} if self.first_step is None else {"first_step": min(self.first_step, t_stop - t)}
        events = joint_events(self.params, k) if k > 0 else None
        sol = solve_ivp(self.rhs_factory(self.params, k, True), (t, t_stop), Y.ravel(),
                        method="DOP853", t_eval=t_eval, events=events, rtol=self.rtol,
                        atol=self.atol, **opts)
        self.nfev += sol.nfev
        # scipy returns an empty list, not an array, when no t_eval point preceded the event
        t_seg = np.asarray(sol.t, dtype=float)
        for j in range(t_seg.size):
            self.t.append(float(t_seg[j]))
            self.Y.append(sol.y[:, j].reshape(shape))
            self.k.append(k)
        if sol.status < 0:
            t_fail = float(t_seg[-1]) if t_seg.size else t
            Yf = sol.y[:, -1].reshape(shape).copy() if t_seg.size else Y
            return Outcome(ci.FAIL_NOT_FINITE, t_fail, Yf, f"solve_ivp failed: {sol.message}")
        if sol.status == 0:
            # the last t_eval point is t_stop itself: it is a grid sample, the state goes on
            return Outcome(ci.REACHED_T_STOP, float(t_stop), sol.y[:, -1].reshape(shape).copy())
        forward = sol.t_events[0].size > 0
        which = 0 if forward else 1
        Ye = np.ascontiguousarray(sol.y_events[which][0]).reshape(shape).copy()
        return Outcome(ci.EVENT_FORWARD if forward else ci.EVENT_BACKWARD,
                       float(sol.t_events[which][0]), Ye)


def scipy_simulate(params: TetherParams, S0: float, t_end: float, *, rhs_factory: Callable = scipy_rhs,
                   rtol: float = opt.RTOL, atol: float = opt.ATOL, dt_out: float = opt.DT_OUT,
                   first_step: float | None = 1.0) -> SimulationResult:
    """The run of ``simulate`` driven by ``scipy.integrate.solve_ivp(method="DOP853")``.

    The crawler starts as in ``simulate``; each segment integrates on one string until a joint
    event (located by scipy on its dense output) or ``t_end``; the segment driver crosses the
    joint (``tetherlib.core.crossing``) and the integration restarts. No projection is done, so
    the constraint residual reported is what the integrator alone keeps.
    ``rhs_factory(params, k, with_crawler)`` supplies the right-hand side (default: compiled).
    ``first_step`` is the first step of every segment (1 s, as the compiled integrator; None:
    scipy chooses).

    Returns
    -------
    SimulationResult
        As ``simulate``'s; ``stats`` holds ``rhs_evaluations`` (scipy's nfev), ``segments`` and
        ``wall_time`` (s); ``max_residual`` is the largest residual of the stored samples, m.

    Raises
    ------
    SimulationError
        solve_ivp failed; ``err.result`` holds the partial result.
    """
    if params.drive != "none" or params.tether != "rigid":
        raise ValueError(f"scipy_simulate drives the rigid tether's free crawler only (params.drive="
                         f"{params.drive!r}, params.tether={params.tether!r}): use tetherlib.simulate")
    S0 = check_s0(params, S0)
    if not (t_end > 0 and math.isfinite(t_end)):
        raise ValueError(f"t_end={t_end!r} must be a finite time > 0 s")
    wall0 = time.perf_counter()
    sys = build_system(params)
    Y = straight_state(params, S0)
    k, joined = starting_string(params, S0, Y)
    grid = np.arange(1, int(t_end // dt_out) + 1) * dt_out
    integ = _ScipyIntegrator(params, rhs_factory, rtol, atol, grid, first_step)
    log = run_segments(sys, Y, k, float(t_end), integ, crossing_name=params.crossing, joined=joined)
    stats = {"rhs_evaluations": integ.nfev, "segments": integ.segments,
             "wall_time": time.perf_counter() - wall0}
    M = sys.m.shape[0]
    samples = (integ.t, np.asarray(integ.Y).reshape(len(integ.t), 2 * M + sys.n_acc, 2), integ.k)
    result = collect_result(params, S0, sys, samples, log, 0.0, stats)
    result.max_residual = float(np.max(result.residual))
    if log.failure is not None:
        raise SimulationError(log.failure + "; the partial result is on this exception's .result", result)
    return result
