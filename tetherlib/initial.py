"""Initial condition of MODEL.md section 3 and the crawler's starting string."""
from __future__ import annotations

import math

import numpy as np

from .chain import constrained_accel, workspace
from .params import TetherParams

#: grav code of each gravity option, as the kernels take it
GRAVITY_CODES = {"exact": 0, "linear": 1}


def system_arrays(params: TetherParams, with_crawler: bool = True):
    """Masses m (M = N+1, crawler last; 0 when absent) and inverse masses for the kernels."""
    m = np.append(np.asarray(params.tether_masses, dtype=float),
                  params.m_crawler if with_crawler else 0.0)
    minv = np.zeros_like(m)
    minv[:-1] = 1.0 / m[:-1]
    # an absent crawler keeps a finite inverse mass; no constraint or force ever touches it
    minv[-1] = 1.0 / params.m_crawler
    return m, minv


def check_s0(params: TetherParams, S0) -> float:
    """Validate the crawler's initial arc length from the mother, m."""
    try:
        v = float(S0)
    except (TypeError, ValueError):
        raise ValueError(f"S0={S0!r} is not a number; give the crawler's arc length in m") from None
    if not math.isfinite(v) or v < 0.0 or v > params.length:
        raise ValueError(f"S0={S0!r} m is outside the tether: allowed 0 <= S0 <= L = {params.length} m")
    return v


def straight_state(params: TetherParams, S0: float | None) -> np.ndarray:
    """Tether straight along the local vertical, mother on top, at rest in the Hill frame.

    The centre of mass of the whole system (crawler included) is on the reference circular
    orbit, so every body moves with the orbital rate n as one rigid body.
    """
    N = params.n_particles
    s = np.arange(N) * params.string_length
    m = np.asarray(params.tether_masses)
    moment = float(np.dot(m, s))
    mass = float(m.sum())
    if S0 is not None:
        moment += params.m_crawler * S0
        mass += params.m_crawler
    x_top = moment / mass  # height of the mother above the centre of mass
    Y = np.zeros((2 * (N + 1), 2))
    Y[:N, 0] = x_top - s
    if S0 is not None:
        Y[N, 0] = x_top - S0
    return Y


def along_string_accel(params: TetherParams, Y: np.ndarray, k: int) -> float:
    """d^2 sigma / dt^2 of the crawler on string k for state Y, m/s^2."""
    _, minv = system_arrays(params)
    M = minv.shape[0]
    ws, lam = workspace(params.n_particles)
    acc = np.zeros((M, 2))
    constrained_accel(Y[:M], Y[M:], minv, k, params.mean_motion, params.mu, params.orbit_radius,
                      GRAVITY_CODES[params.gravity], acc, lam, ws)
    d = Y[k, :] - Y[k - 1, :]
    return float(np.dot(acc[M - 1] - acc[k - 1], d) / np.linalg.norm(d))


def starting_string(params: TetherParams, S0: float, Y: np.ndarray) -> tuple[int, str | None]:
    """The string k the crawler starts on, and the end body it joins at t = 0 (else None).

    Off a joint the string is the one containing S0. On a joint (S0 = j*Lc to 1e-9 Lc) the
    crawler starts on the string into which its along-tether acceleration points; at an end
    body whose pull holds it there, the run ends at t = 0.
    """
    N = params.n_particles
    Lc = params.string_length
    j = round(S0 / Lc)
    if abs(S0 - j * Lc) > 1e-9 * Lc:
        return min(int(S0 // Lc) + 1, N - 1), None
    if j == 0:
        return 1, ("mother" if along_string_accel(params, Y, 1) < 0.0 else None)
    if j == N - 1:
        return N - 1, ("subsatellite" if along_string_accel(params, Y, N - 1) > 0.0 else None)
    return (j + 1 if along_string_accel(params, Y, j) > 0.0 else j), None
