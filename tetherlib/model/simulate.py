"""``simulate``: validate, build the system, run the segments, collect the result."""
from __future__ import annotations

import math
import signal
import threading
import time

import numpy as np

from ..core import integrator as ci
from ..core import verlet
from ..core.monitor import MON_N_PIVOT, MON_N_RELEASE, MON_N_SNAP, mode_columns, new_monitor
from ..core.dynamics import crawler_sigma, residual
from . import drive
from . import options as opt
from .initial import check_s0, starting_string, straight_state
from .params import MAST, TetherParams, _check_positive
from .roundoff import perturbation
from .result import SimulationError, SimulationInterrupted, SimulationResult
from .segments import INTERRUPTED, Outcome, collect_result, run_segments
from .system import build_system

#: default limit on the memory a run's output may take, bytes (``max_output_bytes``)
MAX_OUTPUT_BYTES = 2 * 2**30


def simulate(params: TetherParams = MAST, S0: float | None = 600.0, t_end: float = opt.T_END,
             dt_out: float = opt.DT_OUT, *, rtol: float = opt.RTOL, atol: float = opt.ATOL,
             max_step: float | None = None, proj_tol: float = opt.PROJ_TOL,
             max_steps: int | None = None, progress: bool = False,
             initial: tuple[np.ndarray, int] | None = None,
             max_output_bytes: float = MAX_OUTPUT_BYTES, method: str | None = None,
             marks=None) -> SimulationResult:
    """Simulate the tether and crawler from the straight equilibrium (``docs/model.md``).

    Parameters
    ----------
    params : TetherParams
        The system (default: Table 1, 101 particles).
    S0 : float or None
        Crawler's initial arc length from the mother, m, 0 <= S0 <= L; None: no crawler.
    t_end : float
        Time the run stops at if the crawler has not reached an end body, s (> 0).
    dt_out : float
        Spacing of the uniform output grid, s (> 0). Crossing and arrival times are added.
    rtol : float
        Relative tolerance of the integrator (local error per step), 1e-14 <= rtol.
    atol : float
        Absolute tolerance on positions, m; on velocities atol * n, m/s.
    max_step : float or None
        Largest step, s (default: no limit beyond t_end).
    proj_tol : float
        Constraint residual (m) above which the state is projected back after a step.
    max_steps : int or None
        Step budget; when it runs out the run fails (with its partial result kept). None:
        ``options.MAX_STEPS`` for DOP853; for Verlet 1.5 times the steps of length h t_end needs
        (joint crossings split steps).
    progress : bool
        Show a tqdm progress bar over simulated time.
    initial : (Y0, k0) or None
        Start from this Hill-frame state instead of the straight equilibrium: ``Y0`` of shape
        (2(N+1), 2) (planar: X, Y) or (2(N+1), 3) (X, Y, Z, Z the orbit normal; ``docs/model.md``
        15.1, e.g. ``tetherlib.analysis.dumbbell3d.straight_start``) as in ``SimulationResult.Y``,
        and the crawler's string ``k0`` (0: no crawler). It must satisfy the constraints to 1e-8 m;
        S0 must then be None. Three columns: the run is integrated in 3D (every tether model and
        either method, with or without a drive, ``crossing`` elastic or plastic) and the result's
        states have three columns; two: the planar run, as before.
    max_output_bytes : float
        Refuse a run whose output arrays would take more memory than this, bytes (default 2 GiB).
    method : {"dop853", "verlet"} or None
        Integrator (``options.METHODS``): adaptive DOP853 (rtol, atol), or for the elastic
        tether fixed-step Störmer-Verlet/RATTLE (step ``verlet.STEP_FRACTION / omega_max``
        while every string is taut, ``verlet.SLACK_STEP_FRACTION / omega_max`` while a string is
        slack and for ``verlet.SLACK_HOLD_DAMPING_TIMES / (zeta omega_max)`` after (by default
        infinite: from the first slack string on), each step cut at slack/taut switches;
        ``max_step`` if smaller; rtol and atol unused). None: ``options.default_method``.
    marks : sequence of float or None
        Arc lengths from the mother (m, 0..L) whose first passage the integrator times on its
        dense output (``SimulationResult.time_to_reach``, ``.marks``); a joint needs no mark.
        ``options.WITHIN`` from either end body (the "first within 100 m") is always timed.

    Returns
    -------
    SimulationResult
        ``end`` says how the run ended: ``mother`` or ``subsatellite`` (arrival), ``t_end``.

    Raises
    ------
    ValueError
        A parameter is out of range (the message names it, its value and what is allowed), or
        the output would not fit in ``max_output_bytes``; raised before anything is computed.
    SimulationError
        The integration failed; ``err.result`` holds everything up to the failure.
    SimulationInterrupted
        Ctrl-C (SIGINT) during the run, a ``KeyboardInterrupt``; ``err.result`` holds the
        partial result.
    """
    eps = perturbation()
    asked = S0
    if eps and S0 is not None and 0.0 < S0 < params.length:
        # see tetherlib.model.roundoff (a test of printed digits); the result reports the S0 asked
        # for, so that a run rebuilt from it is perturbed once, not twice
        S0 = float(S0) * (1.0 + eps)
    run = _validate(params, S0, t_end, dt_out, rtol * (1.0 + eps), atol, max_step, proj_tol, max_steps,
                    max_output_bytes, initial)
    wall0 = time.perf_counter()
    sys = build_system(params, with_crawler=run["k"] > 0, S0=run["S0"], dims=run["Y"].shape[1],
                       t_end=run["t_end"])
    if run["taut"] is not None:
        sys.taut[:] = run["taut"]
    ctl = control(sys, params, run["rtol"], run["atol"], run["max_step"], run["proj_tol"])
    method = opt.check_method(params, method)
    stepper = _CompiledIntegrator(sys, ctl, run["grid"], run["max_steps"], progress and run["t_end"], method,
                                  budget_is_default=max_steps is None, zeta=params.zeta or 0.0,
                                  dims=run["Y"].shape[1])
    Y0 = with_accumulators(run["Y"], sys)
    mon = stepper.mon = new_monitor(check_marks(params, marks) if run["k"] > 0 else ())
    with _SigintFlag() as flag:
        stepper.interrupted = flag
        try:
            log = run_segments(sys, Y0, run["k"], run["t_end"], stepper,
                               crossing_name=params.crossing, joined=run["joined"], mon=mon)
        finally:
            stepper.close()
    stepper.stats["wall_time"] = time.perf_counter() - wall0
    if eps:
        stepper.stats["roundoff"] = eps
    n = stepper.i_out
    if method == "verlet":  # the step policy's counts (``verlet.new_clock``)
        c = stepper.clock
        stepper.stats.update(releases=int(c[verlet.CLOCK_RELEASES]), snaps=int(c[verlet.CLOCK_SNAPS]),
                             small_steps=int(c[verlet.CLOCK_SMALL_STEPS]))
    if params.tether == "slack":
        stepper.stats.update(releases=int(mon[MON_N_RELEASE]), snaps=int(mon[MON_N_SNAP]),
                             pivots=int(mon[MON_N_PIVOT]))
    result = collect_result(params, run["S0"] if not eps or asked is None else float(asked), sys, (stepper.grid[:n], stepper.out_Y[:n], stepper.grid_k[:n],
                                                     stepper.out_mode[:n]),
                            log, stepper.max_residual, stepper.stats, mon)
    if log.end == "interrupted":
        raise SimulationInterrupted(log.failure + "; the partial result is on this exception's .result", result)
    if log.failure is not None:
        raise SimulationError(log.failure + "; the partial result is on this exception's .result", result)
    return result


#: most arc marks one run times
MAX_MARKS = 1000


def check_marks(params: TetherParams, marks) -> tuple[float, ...]:
    """The arc marks of a run (``simulate``'s ``marks``), checked: finite, 0 <= s <= L, at most
    ``MAX_MARKS``; ``options.WITHIN`` from either end body comes first, always."""
    L = params.length
    within = (min(opt.WITHIN, L), max(L - opt.WITHIN, 0.0))
    if marks is None:
        return within
    try:
        values = [float(m) for m in marks]
    except (TypeError, ValueError):
        raise ValueError(f"marks={marks!r} must be a sequence of arc lengths from the mother, m") from None
    if len(values) > MAX_MARKS:
        raise ValueError(f"marks has {len(values)} entries; at most {MAX_MARKS} are allowed")
    for v in values:
        if not (math.isfinite(v) and 0.0 <= v <= L):
            raise ValueError(f"marks holds {v!r}; every mark must be an arc length 0 <= s <= length={L:g} m")
    return within + tuple(v for v in values if v not in within)


def control(sys, params: TetherParams, rtol: float, atol: float, max_step: float, proj_tol: float) -> ci.Control:
    """The integrator's tolerances: atol (m) on positions, atol * n (m/s) on velocities, and
    atol * M n^2 L (J) on accumulated energies (atol / L of the energy scale M n^2 L^2)."""
    scale = float(sys.m.sum()) * sys.n**2 * params.length
    return ci.Control(rtol, atol, atol * sys.n, atol * scale, max_step, proj_tol)


def with_accumulators(Y: np.ndarray, sys) -> np.ndarray:
    """The state with the system's accumulator rows (zero at the start) appended."""
    if sys.n_acc == 0:
        return Y
    return np.concatenate([Y, np.zeros((sys.n_acc, Y.shape[1]))])


def output_grid(t_end: float, dt_out: float) -> np.ndarray:
    """Output times of a run, s: every multiple of dt_out below t_end, then t_end."""
    grid = np.arange(1, int(math.floor(t_end / dt_out)) + 1) * dt_out
    grid = grid[grid < t_end]
    return np.append(grid, t_end)


def output_bytes(n_particles: int, t_end: float, dt_out: float) -> float:
    """Memory (bytes) the output arrays of a run take at least, for the size check."""
    ratio = t_end / dt_out
    if not math.isfinite(ratio) or ratio > 1e15:  # more samples than any memory holds
        return math.inf
    samples = math.floor(ratio) + 2.0
    M = n_particles + 1
    # states (2M x 2), tensions (N-1) and ~8 per-sample scalars, twice: collected, then ordered
    return 2.0 * samples * 8.0 * (4 * M + (n_particles - 1) + 8)


def _validate(params, S0, t_end, dt_out, rtol, atol, max_step, proj_tol, max_steps,
              max_output_bytes, initial) -> dict:
    if not isinstance(params, TetherParams):
        raise ValueError(f"params={params!r} is not a TetherParams")
    if S0 is not None:
        S0 = check_s0(params, S0)
    t_end = _check_positive("t_end", t_end)
    dt_out = _check_positive("dt_out", dt_out)
    rtol = _check_positive("rtol", rtol)
    atol = _check_positive("atol", atol)
    proj_tol = _check_positive("proj_tol", proj_tol)
    max_step = t_end if max_step is None else _check_positive("max_step", max_step)
    if max_steps is None:
        max_steps = opt.MAX_STEPS
    elif isinstance(max_steps, bool) or not isinstance(max_steps, (int, np.integer)) or max_steps < 1:
        raise ValueError(f"max_steps={max_steps!r} must be an integer >= 1")
    if rtol < 1e-14:
        raise ValueError(f"rtol={rtol!r} is below what double precision can deliver; use >= 1e-14")
    limit = _check_positive("max_output_bytes", max_output_bytes)
    need = output_bytes(params.n_particles, t_end, dt_out)
    if need > limit:
        raise ValueError(
            f"t_end={t_end:g} s with dt_out={dt_out:g} s and n_particles={params.n_particles} needs "
            f"~{need / 2**30:.3g} GiB of output, above the limit max_output_bytes={limit / 2**30:.3g} GiB; "
            "raise dt_out, lower t_end or N, or raise max_output_bytes")
    N = params.n_particles
    taut = None
    if initial is not None:
        Y, k, taut = _check_initial(params, S0, initial)
        joined = None
        if k > 0:
            sys0 = build_system(params, dims=Y.shape[1])
            if taut is not None:
                sys0.taut[:] = taut
            S0 = float((k - 1) * params.string_length + crawler_sigma(Y[: N + 1], k, sys0))
        drive.check_run(params, S0)
        if k > 0:
            drive.check_initial_speed(params, S0, Y, k)
    else:
        drive.check_run(params, S0)
        Y = straight_state(params, S0)
        if params.j2:  # J2 on an inclined orbit pushes out of the plane: the straight start in 3D
            Y = np.column_stack([Y, np.zeros(Y.shape[0])])
        k, joined = 0, None
        if S0 is not None:
            k, joined = starting_string(params, S0, Y)  # from positions only: before the slip
            Y = drive.start_moving(params, Y, drive.initial_slip(params, S0, Y, k))
    return {"S0": S0, "t_end": t_end, "rtol": rtol, "atol": atol, "proj_tol": proj_tol,
            "max_step": max_step, "max_steps": int(max_steps), "grid": output_grid(t_end, dt_out),
            "Y": Y, "k": int(k), "joined": joined, "taut": taut}


def _check_initial(params: TetherParams, S0, initial) -> tuple[np.ndarray, int, np.ndarray | None]:
    if S0 is not None:
        raise ValueError(f"S0={S0!r} with initial=...: give one of them (S0=None with an initial state)")
    try:
        Y0, k0 = initial
        Y0 = np.array(Y0, dtype=float)
    except (TypeError, ValueError):
        raise ValueError("initial must be a pair (Y0, k0): Y0 of shape (2(N+1), 2) or (2(N+1), 3), k0 an int") from None
    N = params.n_particles
    if Y0.shape not in ((2 * (N + 1), 2), (2 * (N + 1), 3)) or not np.all(np.isfinite(Y0)):
        raise ValueError(f"initial Y0 has shape {Y0.shape}; a finite array of shape {(2 * (N + 1), 2)} (planar) "
                         f"or {(2 * (N + 1), 3)} (3D) is required")
    if Y0.shape[1] == 3 and params.crossing == "paper":
        raise ValueError(f"crossing={params.crossing!r} is planar by construction: a 3D initial state (3 columns) "
                         "runs the elastic or plastic crossing (docs/model.md 15.5); give 2 columns for a planar run")
    if isinstance(k0, bool) or not isinstance(k0, (int, np.integer)) or not 0 <= k0 <= N - 1:
        raise ValueError(f"initial k0={k0!r} must be an integer string index in 0..{N - 1} (0: no crawler)")
    sys = build_system(params, dims=Y0.shape[1])
    taut = None
    if params.tether == "slack":
        taut = slack_start_modes(params, Y0)
        sys.taut[:] = taut
    res = residual(Y0, int(k0), sys)
    if res > INITIAL_TOL:
        what = "the unilateral constraints (l <= Lc) and the crawler's chord" if params.tether == "slack" else (
            "the crawler's chord" if params.tether == "elastic" else "the constraints")
        raise ValueError(f"initial Y0 violates {what} by {res:.3e} m; at most {INITIAL_TOL:g} m is allowed")
    if k0 > 0:
        sig = crawler_sigma(Y0[: N + 1], int(k0), sys)
        if not -1e-9 <= sig <= params.string_length + 1e-9:
            raise ValueError(f"initial crawler sigma={sig!r} m is off string {k0} (0..{params.string_length} m)")
    return Y0, int(k0), taut


#: m, how far a given start may be from its constraints (``simulate(initial=...)``)
INITIAL_TOL = 1e-8


def slack_start_modes(params: TetherParams, Y0: np.ndarray) -> np.ndarray:
    """The slack tether's string modes of a start: taut (1.0) where a string is at Lc (to
    ``INITIAL_TOL``) and not shortening, slack (0.0) where it is shorter or its ends approach.

    Raises ValueError, naming the string, where one is longer than Lc or at Lc and lengthening
    (the start violates the unilateral constraint or its rate)."""
    N = params.n_particles
    M = N + 1
    d = Y0[1:N] - Y0[:N - 1]
    dv = Y0[M + 1:M + N] - Y0[M:M + N - 1]
    ell = np.linalg.norm(d, axis=1)
    Lc = params.string_length
    rate = np.einsum("ij,ij->i", d, dv) / ell  # m/s, > 0 lengthening
    v_tol = INITIAL_TOL * params.mean_motion
    for j in np.nonzero(ell > Lc + INITIAL_TOL)[0]:
        raise ValueError(f"initial Y0: string {j + 1} is {ell[j] - Lc:.3e} m longer than Lc = {Lc:g} m; "
                         "an inextensible string is at most Lc long")
    at = np.abs(ell - Lc) <= INITIAL_TOL
    for j in np.nonzero(at & (rate > v_tol))[0]:
        raise ValueError(f"initial Y0: string {j + 1} is at Lc and lengthening at {rate[j]:.3e} m/s; "
                         "a taut string's ends cannot separate")
    return (at & (rate >= -v_tol)).astype(float)


class _SigintFlag:
    """While active (main thread only), Ctrl-C sets a flag instead of raising inside a kernel."""

    def __init__(self):
        self.set = False
        self._old = None

    def _handler(self, signum, frame):
        self.set = True

    def __enter__(self):
        if threading.current_thread() is threading.main_thread():
            try:
                self._old = signal.signal(signal.SIGINT, self._handler)
            except ValueError:  # not the main interpreter's thread (e.g. some embedders)
                self._old = None
        return self

    def __exit__(self, *exc):
        if self._old is not None:
            signal.signal(signal.SIGINT, self._old)
        return False


class _CompiledIntegrator:
    """``integrate(t, Y, k, t_stop)`` of the segment driver on the compiled DOP853.

    Output samples go straight into the preallocated grid. A segment runs in chunks of steps
    (under a second of wall time each) so that Ctrl-C and the progress bar are served between
    chunks; chunking changes no number (the integrator restarts from the same state and step).
    """

    def __init__(self, sys, ctl, grid, max_steps, progress, method="dop853", budget_is_default=False,
                 zeta=0.0, dims=2):
        M = sys.minv.shape[0]
        self.method = method
        self.sys, self.ctl, self.grid, self.max_steps = sys, ctl, grid, max_steps
        self.out_Y = np.zeros((grid.size, 2 * M + sys.n_acc, dims))
        self.out_mode = np.zeros((grid.size, mode_columns(sys)))
        self.grid_k = np.zeros(grid.size, dtype=np.int64)
        self.i_out, self.h = 0, 0.0
        if method == "verlet":
            w = verlet.omega_max(sys)
            self.h = min(ctl.max_step, verlet.STEP_FRACTION / w)
            self.h_slack = min(ctl.max_step, verlet.SLACK_STEP_FRACTION / w)
            self.clock = verlet.new_clock(zeta, w)
            if budget_is_default:  # joints and slack/taut switches split steps
                self.max_steps = int(1.5 * grid[-1] / self.h_slack) + 10_000
        self.chunk = max(200, int(2_000_000 // M))
        self.stats = {"steps": 0, "rhs_evaluations": 0, "projections": 0, "segments": 0}
        self.max_residual = 0.0
        self.interrupted = None
        self.mon = new_monitor(())  #: the run's monitor (``tetherlib.core.monitor``), set by simulate
        self.bar = None
        if progress:
            from tqdm.auto import tqdm
            self.bar = tqdm(total=float(progress), unit="s", desc="simulate", leave=False)

    def __call__(self, t, Y, k, t_stop) -> Outcome:
        self.stats["segments"] += 1
        self.max_residual = max(self.max_residual, residual(Y, k, self.sys))
        while True:
            left = self.max_steps - self.stats["steps"]
            if self.method == "verlet":
                seg = verlet.integrate_segment(t, Y, t_stop, self.h, self.h_slack, k, self.sys,
                                               min(self.chunk, left),
                                               self.grid, self.out_Y, self.i_out, self.mon, self.out_mode,
                                               self.clock)
            else:
                seg = ci.integrate_segment(t, Y, t_stop, self.h, k, self.sys, self.ctl,
                                           min(self.chunk, left), self.grid, self.out_Y, self.i_out, self.mon,
                                           self.out_mode)
            self.grid_k[self.i_out:seg.i_out] = k
            self.i_out, self.h = seg.i_out, seg.h
            self.stats["steps"] += seg.n_steps
            self.stats["rhs_evaluations"] += seg.n_rhs
            self.stats["projections"] += seg.n_proj
            self.max_residual = max(self.max_residual, seg.max_residual)
            if self.bar is not None:
                self.bar.update(seg.t - t)
            t, Y = seg.t, seg.Y
            if self.interrupted is not None and self.interrupted.set:
                return Outcome(INTERRUPTED, t, Y)
            if seg.status != ci.FAIL_MAX_STEPS or self.stats["steps"] >= self.max_steps:
                return Outcome(seg.status, t, Y, ci.STATUS_TEXT.get(seg.status, ""))

    def close(self):
        if self.bar is not None:
            self.bar.close()
