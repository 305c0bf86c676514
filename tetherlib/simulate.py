"""``simulate``: validate, integrate segment by segment, cross joints in time order, collect."""
from __future__ import annotations

import math
import time

import numpy as np
from numba import njit

from . import invariants as inv
from .chain import constrained_accel, crawler_sigma, residual, workspace
from .crossing import CROSSING_CODES, bend_angle, cross_joint, joint_geometry
from .initial import GRAVITY_CODES, check_s0, starting_string, straight_state, system_arrays
from .integrator import (COEFFS, EVENT_FORWARD, REACHED_T_STOP, STATUS_TEXT,
                         integrate_segment)
from .params import MAST, TetherParams, _check_positive
from .result import CROSSING_DTYPE, SimulationError, SimulationResult


@njit(cache=True)
def _diagnostics(Ys, ks, minv, Lc, n, mu, R0, grav, tension, sigma, res, ws, lam):
    M = minv.shape[0]
    N = M - 1
    acc = np.zeros((M, 2))
    for i in range(Ys.shape[0]):
        pos = Ys[i, :M]
        k = ks[i]
        constrained_accel(pos, Ys[i, M:], minv, k, n, mu, R0, grav, acc, lam, ws)
        for j in range(1, N):
            dx = pos[j, 0] - pos[j - 1, 0]
            dy = pos[j, 1] - pos[j - 1, 1]
            tension[i, j - 1] = -lam[j - 1] * math.sqrt(dx * dx + dy * dy)
        sigma[i] = crawler_sigma(pos, k) if k > 0 else np.nan
        res[i] = residual(pos, k, Lc)


def _check_initial(params: TetherParams, S0, initial) -> tuple[np.ndarray, int]:
    if S0 is not None:
        raise ValueError(f"S0={S0!r} with initial=...: give one of them (S0=None with an initial state)")
    try:
        Y0, k0 = initial
        Y0 = np.array(Y0, dtype=float)
    except (TypeError, ValueError):
        raise ValueError("initial must be a pair (Y0, k0): Y0 of shape (2(N+1), 2), k0 an int") from None
    N = params.n_particles
    if Y0.shape != (2 * (N + 1), 2) or not np.all(np.isfinite(Y0)):
        raise ValueError(f"initial Y0 has shape {Y0.shape}; a finite array of shape {(2 * (N + 1), 2)} is required")
    if isinstance(k0, bool) or not isinstance(k0, (int, np.integer)) or not 0 <= k0 <= N - 1:
        raise ValueError(f"initial k0={k0!r} must be an integer string index in 0..{N - 1} (0: no crawler)")
    res = residual(Y0[: N + 1], int(k0), params.string_length)
    if res > 1e-8:
        raise ValueError(f"initial Y0 violates the constraints by {res:.3e} m; at most 1e-8 m is allowed")
    if k0 > 0:
        sig = crawler_sigma(Y0[: N + 1], int(k0))
        if not -1e-9 <= sig <= params.string_length + 1e-9:
            raise ValueError(f"initial crawler sigma={sig!r} m is off string {k0} (0..{params.string_length} m)")
    return Y0, int(k0)


def simulate(params: TetherParams = MAST, S0: float | None = 600.0, t_end: float = 20000.0,
             dt_out: float = 10.0, *, rtol: float = 1e-11, atol: float = 1e-9,
             max_step: float | None = None, proj_tol: float = 1e-10,
             max_steps: int = 5_000_000, progress: bool = False,
             initial: tuple[np.ndarray, int] | None = None) -> SimulationResult:
    """Simulate the tether and crawler from the straight equilibrium (MODEL.md section 3).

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
        Relative tolerance of the integrator (local error per step).
    atol : float
        Absolute tolerance on positions, m; on velocities atol * n, m/s.
    max_step : float or None
        Largest step, s (default: no limit beyond t_end).
    proj_tol : float
        Constraint residual (m) above which the state is projected back after a step.
    max_steps : int
        Step budget; when it runs out the run fails (with its partial result kept).
    progress : bool
        Show a tqdm progress bar over simulated time.
    initial : (Y0, k0) or None
        Start from this Hill-frame state instead of the straight equilibrium: ``Y0`` of shape
        (2(N+1), 2) as in ``SimulationResult.Y`` and the crawler's string ``k0`` (0: no
        crawler). It must satisfy the constraints to 1e-8 m; S0 must then be None.

    Returns
    -------
    SimulationResult

    Raises
    ------
    ValueError
        A parameter is out of range (the message names it, its value and what is allowed).
    SimulationError
        The integration failed; ``err.result`` holds everything up to the failure.
    """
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
    if not isinstance(max_steps, (int, np.integer)) or max_steps < 1:
        raise ValueError(f"max_steps={max_steps!r} must be an integer >= 1")
    if rtol < 1e-14:
        raise ValueError(f"rtol={rtol!r} is below what double precision can deliver; use >= 1e-14")

    wall0 = time.perf_counter()
    N = params.n_particles
    M = N + 1
    Lc = params.string_length
    n, mu, R0 = params.mean_motion, params.mu, params.orbit_radius
    grav = GRAVITY_CODES[params.gravity]
    mode = CROSSING_CODES[params.crossing]
    ws, lam = workspace(N)

    if initial is not None:
        Y, k = _check_initial(params, S0, initial)
        joined = None
        if k > 0:
            S0 = float((k - 1) * Lc + crawler_sigma(Y[:M], k))
    else:
        Y = straight_state(params, S0)
        if S0 is None:
            k, joined = 0, None
        else:
            k, joined = starting_string(params, S0, Y)
    m, minv = system_arrays(params, with_crawler=k > 0)

    grid = np.arange(1, int(math.floor(t_end / dt_out)) + 1) * dt_out
    grid = grid[grid < t_end]
    grid = np.append(grid, t_end)
    out_Y = np.zeros((grid.size, 2 * M, 2))
    grid_k = np.zeros(grid.size, dtype=np.int64)
    ev_t, ev_Y, ev_k = [0.0], [Y.copy()], [k]
    crossings: list[tuple] = []
    stats = {"steps": 0, "rhs_evaluations": 0, "projections": 0, "segments": 0}
    max_res = residual(Y[:M], k, Lc)

    t, h, i_out = 0.0, 0.0, 0
    end = joined or "t_end"
    failure = None
    bar = None
    if progress:
        from tqdm.auto import tqdm
        bar = tqdm(total=t_end, unit="s", desc="simulate", leave=False)
    while joined is None:
        i0 = i_out
        status, t_new, Y, h, i_out, ns, nr, npj, mres = integrate_segment(
            t, Y, t_end, h, k, minv, Lc, n, mu, R0, grav, rtol, atol, atol * n, max_step,
            proj_tol, max_steps - stats["steps"], grid, out_Y, i_out, COEFFS, lam, ws)
        grid_k[i0:i_out] = k
        stats["steps"] += ns
        stats["rhs_evaluations"] += nr
        stats["projections"] += npj
        stats["segments"] += 1
        max_res = max(max_res, mres)
        if bar is not None:
            bar.update(t_new - t)
        t = t_new
        if status < 0:
            failure = f"integration stopped at t = {t:.6g} s (string {k}): {STATUS_TEXT[status]}"
            end = "failed"
            ev_t.append(t)
            ev_Y.append(Y.copy())
            ev_k.append(k)
            break
        if status == REACHED_T_STOP:
            break
        forward = status == EVENT_FORWARD
        J = k if forward else k - 1
        if J == N - 1 or J == 0:
            end = "subsatellite" if J == N - 1 else "mother"
            ev_t.append(t)
            ev_Y.append(Y.copy())
            ev_k.append(k)
            break
        pre = Y.copy()
        old, new, _, _ = joint_geometry(Y[:M], J, forward)
        bend = bend_angle(Y[:M], old, new)
        u = Y[2 * M - 1] - Y[M + J]
        d_old = Y[old] - Y[old - 1]
        sdot_before = float(np.dot(u, d_old) / np.linalg.norm(d_old))
        k, sdot_after, cstat = cross_joint(Y[:M], Y[M:], minv, J, forward, mode, ws, lam)
        if cstat != 0:
            failure = (f"at t = {t:.6g} s the {params.crossing} map left the crawler no speed "
                       f"past joint {J} (sdot after = {sdot_after:.3e} m/s)")
            end = "failed"
            ev_t.append(t)
            ev_Y.append(Y.copy())
            ev_k.append(k)
            break
        dke = float(inv.kinetic_energy(Y, m, n, R0) - inv.kinetic_energy(pre, m, n, R0))
        dp = float(np.linalg.norm(inv.linear_momentum(Y, m, n) - inv.linear_momentum(pre, m, n)))
        dh = float(inv.angular_momentum(Y, m, n, R0) - inv.angular_momentum(pre, m, n, R0))
        crossings.append((t, J, 1 if forward else -1, bend, sdot_before, sdot_after, dke, dp, dh))
        ev_t.append(t)
        ev_Y.append(Y.copy())
        ev_k.append(k)
    if bar is not None:
        bar.close()
    stats["wall_time"] = time.perf_counter() - wall0

    # merge the grid samples reached with the event samples, in time order
    n_grid = i_out
    ts = np.concatenate([grid[:n_grid], np.asarray(ev_t)])
    Ys = np.concatenate([out_Y[:n_grid], np.asarray(ev_Y)])
    ks = np.concatenate([grid_k[:n_grid], np.asarray(ev_k, dtype=np.int64)])
    is_ev = np.concatenate([np.zeros(n_grid, bool), np.ones(len(ev_t), bool)])
    is_ev[n_grid] = False  # t = 0 is the initial state, not an event
    order = np.argsort(ts, kind="stable")
    ts, Ys, ks, is_ev = ts[order], Ys[order], ks[order], is_ev[order]

    tension = np.zeros((ts.size, N - 1))
    sigma = np.zeros(ts.size)
    res = np.zeros(ts.size)
    _diagnostics(Ys, ks, minv, Lc, n, mu, R0, grav, tension, sigma, res, ws, lam)
    s_arc = np.where(ks > 0, (ks - 1) * Lc + sigma, np.nan)
    result = SimulationResult(
        params=params, S0=S0, t=ts, Y=Ys, k=ks, sigma=sigma, s=s_arc, tension=tension,
        energy=inv.energy(Ys, m, n, mu, R0), angular_momentum=inv.angular_momentum(Ys, m, n, R0),
        jacobi=inv.jacobi_linear(Ys, m, n), residual=res,
        is_event=is_ev, crossings=np.array(crossings, dtype=CROSSING_DTYPE),
        end=end, t_final=float(t), max_residual=float(max_res), stats=stats)
    if failure is not None:
        raise SimulationError(failure + "; the partial result is on this exception's .result", result)
    return result
