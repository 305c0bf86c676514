"""Checks on simulation runs: tolerance study, dense-formulation comparison, crossing maps,
slack strings, drift directions, convergence tables. Every function takes results or params
and returns plain numbers or structured arrays for the notebooks to print."""
from __future__ import annotations

import math
import time

import numpy as np

from ..model import options as opt
from ..model.initial import starting_string, straight_state
from ..model.params import TetherParams
from ..model.result import SimulationError
from ..model.simulate import simulate
from ..model.system import build_system
from ..core.dynamics import rhs
from ..reference import dense
from .closed_forms import escape_check


def tolerance_study(params: TetherParams, S0: float, rtols=(1e-6, 1e-8, 1e-10, 1e-12),
                    t_end: float = opt.T_END) -> np.ndarray:
    """Arrival time, crossings, drifts and cost of one case for each integrator rtol.

    ``atol`` is set to 100 m * rtol (positions are hundreds of metres). Returns a structured
    array with fields rtol, end, arrival_time (s; NaN if none), n_crossings, energy_drift,
    max_residual (m), steps, wall_time (s), t_escape_100m (s: when |s - s_n|, the distance from
    the neutral point, first reached 100 m, an early-phase marker before the tether folds).
    """
    dt = [("rtol", "f8"), ("end", "U12"), ("arrival_time", "f8"), ("n_crossings", "i8"),
          ("energy_drift", "f8"), ("max_residual", "f8"), ("steps", "i8"), ("wall_time", "f8"),
          ("t_escape_100m", "f8")]
    rows = []
    for rtol in rtols:
        r = simulate(params, S0, t_end=t_end, dt_out=50.0, rtol=rtol, atol=100.0 * rtol)
        rows.append((rtol, r.end, math.nan if r.arrival_time is None else r.arrival_time,
                     r.n_crossings, r.energy_drift, r.max_residual, r.stats["steps"],
                     r.stats["wall_time"], escape_check(r, (100.0,))["t_sim"][0]))
    return np.array(rows, dtype=dt)


def dense_agreement(result, n_samples: int = 20) -> dict:
    """Accelerations and multipliers of the O(N) path against the dense KKT solve (Eq. 11).

    Evaluated on ``n_samples`` stored states of ``result``; returns the largest differences
    relative to the largest magnitude: {"acc": ..., "lam": ..., "samples": ...}.
    """
    p = result.params
    sys = build_system(p, with_crawler=result.S0 is not None)
    M = sys.minv.size
    F = np.zeros((2 * M, 2))
    da = dl = 0.0
    for i in np.linspace(0, result.t.size - 1, n_samples).astype(int):
        Y, k = result.Y[i].copy(), int(result.k[i])
        rhs(float(result.t[i]), Y, F, k, sys)
        acc, lam = F[M:], sys.lam
        a2, l2 = dense.accelerations(Y[:M], Y[M:], k, sys)
        nl = p.n_particles if k > 0 else p.n_particles - 1
        da = max(da, float(np.max(np.abs(acc - a2)) / np.max(np.abs(a2))))
        dl = max(dl, float(np.max(np.abs(lam[:nl] - l2[:nl])) / np.max(np.abs(l2[:nl]))))
    return {"acc": da, "lam": dl, "samples": n_samples}


def dense_trajectory(params: TetherParams, S0: float, t_end: float, rtol: float = 1e-11) -> dict:
    """Integrate the dense formulation with scipy's DOP853 to t_end (before the first crossing)
    and compare with ``simulate``: the largest position difference (m) and the wall times (s)."""
    from scipy.integrate import solve_ivp

    r = simulate(params, S0, t_end=t_end, dt_out=t_end / 10.0, rtol=rtol, atol=opt.ATOL)
    if r.n_crossings:
        raise ValueError(f"t_end={t_end!r} s: the crawler crosses a joint before it; choose a "
                         f"t_end before {r.crossings['t'][0]:.0f} s")
    sys = build_system(params)
    Y0 = straight_state(params, S0)
    k, _ = starting_string(params, S0, Y0)
    M = sys.minv.size
    f = dense.dense_rhs(sys, k)
    w0 = time.perf_counter()
    sol = solve_ivp(f, (0.0, t_end), Y0.ravel(), method="DOP853", rtol=rtol, atol=opt.ATOL,
                    t_eval=r.t[~r.is_event])
    wall = time.perf_counter() - w0
    Yd = sol.y.T.reshape(-1, 2 * M, 2)
    diff = np.abs(Yd[:, :M] - r.Y[~r.is_event][:, :M])
    return {"max_position_difference": float(diff.max()), "dense_wall_time": wall,
            "production_wall_time": r.stats["wall_time"], "dense_rhs_evaluations": int(sol.nfev),
            "production_rhs_evaluations": int(r.stats["rhs_evaluations"])}


def crossing_summary(result) -> dict:
    """Energy and momentum change per crossing and bend angles, for one run.

    Energies relative to M n^2 L^2, momenta relative to M n L (linear) and M n L^2 (angular).
    """
    c = result.crossings
    p = result.params
    Mtot = float(result.masses.sum())
    n = p.mean_motion
    if c.size == 0:
        return {"n": 0}
    dke = c["d_kinetic_energy"] / result.energy_scale
    return {"n": int(c.size), "sum_dE": float(dke.sum()), "max_abs_dE": float(np.abs(dke).max()),
            "max_dp": float(np.abs(c["d_momentum"]).max() / (Mtot * n * p.length)),
            "max_dH": float(np.abs(c["d_angular_momentum"]).max() / result.angular_momentum_scale),
            "max_bend_deg": float(np.degrees(np.abs(c["bend_angle"]).max())),
            "mean_bend_deg": float(np.degrees(np.abs(c["bend_angle"]).mean())),
            "min_sdot_ratio": float(np.min(np.abs(c["sdot_after"] / c["sdot_before"]))),
            "max_sdot_ratio": float(np.max(np.abs(c["sdot_after"] / c["sdot_before"])))}


def slack_summary(result) -> dict:
    """Where and when a string would have to push (negative tension).

    Returns min tension (N) with its time (s) and arc position (m, string midpoint), the
    fraction of (sample, string) pairs that push, the first time any string pushes (s or
    None), the share of the run's duration with some string pushing, and the largest tension.
    """
    T = result.tension
    p = result.params
    i, j = np.unravel_index(np.argmin(T), T.shape)
    neg = T < 0.0
    any_neg = neg.any(axis=1)
    first = float(result.t[np.argmax(any_neg)]) if any_neg.any() else None
    return {"min_tension": float(T[i, j]), "t_min": float(result.t[i]),
            "s_min": float((j + 0.5) * p.string_length), "fraction_pushing": float(neg.mean()),
            "first_push_time": first, "time_share_pushing": float(any_neg.mean()),
            "max_tension": float(T.max())}


def drift_directions(result, fraction: float = 0.5) -> dict:
    """Sign of the along-track (flight direction) displacement x of each body.

    Evaluated at the output sample nearest ``fraction`` of the run's regular phase (up to its
    first negative tension or slack string, else its end: what follows is chaotic, and a time
    taken from it would move with round-off), in the paper's orbiting frame (m), plus the
    crawler's direction of travel along the tether and in z.
    """
    span = result.slack()["first_time"] or result.t_final
    i = int(np.argmin(np.abs(result.t - fraction * span)))
    out = {"t": float(result.t[i])}
    for name in ("crawler", "mother", "subsatellite"):
        xz = result.body(name)
        out[name + "_x"] = float(xz[i, 0])
    cz = result.body("crawler")[:, 1]
    out["crawler_dz"] = float(cz[i] - cz[0])  # z toward the Earth: negative = rising
    out["crawler_ds"] = float(result.s[i] - result.s[0])
    return out


def convergence_table(table: np.ndarray, value: str = "arrival_time") -> np.ndarray:
    """Per lumping, ``value`` against N and its change from the largest N of that lumping."""
    rows = []
    for lump in np.unique(table["lumping"]):
        sub = np.sort(table[table["lumping"] == lump], order="n_particles")
        ref = sub[value][-1]
        for r in sub:
            rows.append((lump, r["n_particles"], r["neutral_point"], r[value], r[value] - ref,
                         r["n_crossings"], r["first_slack"], sub["first_slack"][-1]))
    # first_slack: where the run's chaotic phase begins (NaN: never); finest_first_slack the same
    # for the largest N, against which minus_finest is taken
    dt = [("lumping", "U12"), ("n_particles", "i8"), ("neutral_point", "f8"), (value, "f8"),
          ("minus_finest", "f8"), ("n_crossings", "i8"), ("first_slack", "f8"), ("finest_first_slack", "f8")]
    return np.array(rows, dtype=dt)


def arrival_slope(S0: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Centred finite-difference d t_arrival / d S0 (s per m) on a sorted S0 grid."""
    S0 = np.asarray(S0, dtype=float)
    return np.gradient(np.asarray(t, dtype=float), S0)


def eq12_check(result, index: int | None = None) -> dict:
    """The paper's Eq. 12 as printed against the full KKT solve (Eq. 11) on one stored state.

    As printed, the projector {I - M^-1 Phi_q^T (Phi_q M^-1 Phi_q^T)^-1 Phi_q} multiplies
    nothing; read literally only the gamma term is left. Returns the relative error
    (max-norm) of that literal reading and of the corrected form (projector times M^-1 Q).
    """
    p = result.params
    i = result.t.size // 2 if index is None else int(index)
    sys = build_system(p, with_crawler=result.S0 is not None)
    m = sys.m
    M = m.size
    pos, vel, k = result.Y[i, :M], result.Y[i, M:], int(result.k[i])
    Q = dense.applied_forces(pos, vel, m, sys).ravel()
    q, qd = pos.ravel(), vel.ravel()
    P = dense.constraint_jacobian(q, p.n_particles, k, p.string_length)
    g = dense.gamma(q, qd, p.n_particles, k, p.string_length)
    Minv = np.diag(np.repeat(1.0 / m, 2))
    A = P @ Minv @ P.T
    nq, nc = q.size, P.shape[0]
    kkt = np.zeros((nq + nc, nq + nc))
    kkt[:nq, :nq] = np.diag(np.repeat(m, 2))
    kkt[:nq, nq:] = -P.T
    kkt[nq:, :nq] = P
    a_kkt = np.linalg.solve(kkt, np.concatenate([Q, g]))[:nq]
    gterm = Minv @ P.T @ np.linalg.solve(A, g)
    literal = gterm
    corrected = (np.eye(nq) - Minv @ P.T @ np.linalg.solve(A, P)) @ (Minv @ Q) + gterm
    scale = float(np.max(np.abs(a_kkt)))
    return {"t": float(result.t[i]),
            "literal_rel_error": float(np.max(np.abs(literal - a_kkt)) / scale),
            "corrected_rel_error": float(np.max(np.abs(corrected - a_kkt)) / scale)}


def simulate_or_partial(params: TetherParams, S0, **kwargs):
    """``simulate``, but a numerical failure returns (partial result, message) instead of raising.

    Returns (result, error) with error "" when the run succeeded.
    """
    try:
        return simulate(params, S0, **kwargs), ""
    except SimulationError as err:
        return err.result, str(err).split(";")[0]
