"""The tether problem on scipy's terms: flat right-hand side, joint events, a segment driver.

``tetherlib.simulate`` runs the compiled integrator; this module states the same problem for
``scipy.integrate.solve_ivp`` so that the compiled integrator can be checked against scipy's
DOP853 and so that the dense reference (``tetherlib.dense``) can be integrated the same way.
The flat state is ``Y.ravel()`` of the (2M, 2) state of ``tetherlib.chain``: entry ``2*i + c``
is coordinate c of row i.
"""
from __future__ import annotations

import math
import time
from typing import Callable

import numpy as np

from .params import TetherParams


def _arrays(params: TetherParams, with_crawler: bool):
    from .chain import workspace
    from .initial import GRAVITY_CODES, system_arrays

    m, minv = system_arrays(params, with_crawler=with_crawler)
    ws, lam = workspace(params.n_particles)
    return m, minv, ws, lam, GRAVITY_CODES[params.gravity]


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
    from .integrator import rhs

    N = params.n_particles
    if not isinstance(k, (int, np.integer)) or not 0 <= k <= N - 1:
        raise ValueError(f"k={k!r} must be an integer string index 0..{N - 1}")
    _, minv, ws, lam, grav = _arrays(params, with_crawler)
    n, mu, R0 = params.mean_motion, params.mu, params.orbit_radius
    shape = (2 * (N + 1), 2)

    def f(t, y):
        F = np.empty(shape)
        rhs(np.ascontiguousarray(y).reshape(shape), F, minv, k, n, mu, R0, grav, lam, ws)
        return F.ravel()

    return f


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


def scipy_simulate(params: TetherParams, S0: float, t_end: float, *, rhs_factory: Callable = scipy_rhs,
                   rtol: float = 1e-11, atol: float = 1e-9, dt_out: float = 10.0,
                   first_step: float | None = 1.0) -> dict:
    """The run of ``simulate`` driven by ``scipy.integrate.solve_ivp(method="DOP853")``.

    The crawler starts as in ``simulate``; each segment integrates on one string until a joint
    event (located by scipy on its dense output) or ``t_end``; a joint is crossed with
    ``tetherlib.crossing.cross_joint`` and the integration restarts. No projection is done, so
    the constraint residual reported is what the integrator alone keeps.
    ``rhs_factory(params, k, with_crawler)`` supplies the right-hand side (default: compiled).
    ``first_step`` is the first step of every segment (1 s, as the compiled integrator; None:
    scipy chooses).

    Returns
    -------
    dict
        ``t``, ``Y`` (output grid, crossings and the final state), ``k``, ``crossings`` (list of
        (t, joint, direction)), ``end``, ``t_final``, ``nfev``, ``wall_time`` (s),
        ``energy_drift`` (max |E - E0| / (M n^2 L^2)), ``max_residual`` (m).
    """
    from scipy.integrate import solve_ivp

    from . import invariants as inv
    from .chain import residual
    from .crossing import CROSSING_CODES, cross_joint
    from .initial import check_s0, starting_string, straight_state

    S0 = check_s0(params, S0)
    if not (t_end > 0 and math.isfinite(t_end)):
        raise ValueError(f"t_end={t_end!r} must be a finite time > 0 s")
    wall0 = time.perf_counter()
    N, M, Lc = params.n_particles, params.n_particles + 1, params.string_length
    m, minv, ws, lam, _ = _arrays(params, True)
    mode = CROSSING_CODES[params.crossing]
    atol_v = atol_vector(params, atol)
    Y = straight_state(params, S0)
    k, joined = starting_string(params, S0, Y)
    ts, Ys, ks, crossings = [0.0], [Y.copy()], [k], []
    t, nfev, end = 0.0, 0, joined or "t_end"
    grid = np.arange(1, int(t_end // dt_out) + 1) * dt_out
    while joined is None and t < t_end:
        t_eval = grid[(grid > t) & (grid < t_end)]
        t_eval = np.append(t_eval, t_end)
        opts = {} if first_step is None else {"first_step": min(first_step, t_end - t)}
        sol = solve_ivp(rhs_factory(params, k, True), (t, t_end), Y.ravel(), method="DOP853",
                        t_eval=t_eval, events=joint_events(params, k), rtol=rtol, atol=atol_v,
                        **opts)
        nfev += sol.nfev
        if sol.status < 0:
            raise RuntimeError(f"solve_ivp failed at t = {sol.t[-1] if sol.t.size else t} s: {sol.message}")
        # scipy returns an empty list, not an array, when no t_eval point preceded the event
        t_seg = np.asarray(sol.t, dtype=float)
        for j in range(t_seg.size):
            ts.append(float(t_seg[j]))
            Ys.append(sol.y[:, j].reshape(2 * M, 2))
            ks.append(k)
        if sol.status == 0:
            t = t_end
            Y = sol.y[:, -1].reshape(2 * M, 2).copy()
            break
        forward = sol.t_events[0].size > 0
        which = 0 if forward else 1
        t = float(sol.t_events[which][0])
        Y = np.ascontiguousarray(sol.y_events[which][0]).reshape(2 * M, 2).copy()
        ts.append(t)
        Ys.append(Y.copy())
        ks.append(k)
        J = k if forward else k - 1
        if J in (0, N - 1):
            end = "subsatellite" if J == N - 1 else "mother"
            break
        k, _, cstat = cross_joint(Y[:M], Y[M:], minv, J, forward, mode, ws, lam)
        if cstat != 0:
            raise RuntimeError(f"at t = {t} s the crossing map left the crawler no speed past joint {J}")
        crossings.append((t, J, 1 if forward else -1))
        ts.append(t)
        Ys.append(Y.copy())
        ks.append(k)
    wall = time.perf_counter() - wall0
    Ya = np.asarray(Ys)
    E = inv.energy(Ya, m, params.mean_motion, params.mu, params.orbit_radius)
    scale = m.sum() * params.mean_motion ** 2 * params.length ** 2
    res = max(residual(Ya[i, :M], int(ks[i]), Lc) for i in range(len(ts)))
    return {"t": np.asarray(ts), "Y": Ya, "k": np.asarray(ks), "crossings": crossings, "end": end,
            "t_final": t, "nfev": nfev, "wall_time": wall,
            "energy_drift": float(np.max(np.abs(E - E[0])) / scale), "max_residual": float(res)}


def dense_rhs_factory(params: TetherParams, k: int, with_crawler: bool = True) -> Callable:
    """``f(t, y_flat)`` of the dense KKT reference (``tetherlib.dense``), same use as ``scipy_rhs``."""
    from .dense import dense_rhs
    from .initial import GRAVITY_CODES, system_arrays

    _, minv = system_arrays(params, with_crawler=with_crawler)
    return dense_rhs(minv, k, params.mean_motion, params.mu, params.orbit_radius,
                     GRAVITY_CODES[params.gravity])
