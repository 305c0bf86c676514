"""Invariants and frame changes on stored states (vectorised numpy; no model state).

States are arrays ``Y`` of shape (..., 2M, 2) in the Hill frame of the reference orbit (see
``tetherlib.chain``); ``m`` holds the M masses (crawler last; 0 where there is no crawler).
Energies are given relative to the constant sum(m) * (V0^2/2 - mu/R0) of the reference orbit,
angular momenta relative to sum(m) * n * R0^2, so that the ~1e8 J orbital energy does not bury
the ~1 J of the tether's motion; both offsets are constants, so drifts are unaffected.
"""
from __future__ import annotations

import numpy as np


def _split(Y: np.ndarray, m: np.ndarray):
    M = m.shape[0]
    return Y[..., :M, 0], Y[..., :M, 1], Y[..., M:, 0], Y[..., M:, 1]


def kinetic_energy(Y: np.ndarray, m: np.ndarray, n: float, R0: float) -> np.ndarray:
    """Inertial kinetic energy minus sum(m) V0^2 / 2, J."""
    X, Yp, vX, vY = _split(Y, m)
    # inertial velocity in rotating axes: V_ref + v + n z x r, V_ref = (0, n R0)
    wx = vX - n * Yp
    wy = vY + n * X
    return np.sum(m * (n * R0 * wy + 0.5 * (wx * wx + wy * wy)), axis=-1)


def potential_energy(Y: np.ndarray, m: np.ndarray, mu: float, R0: float) -> np.ndarray:
    """Exact point-mass gravitational potential energy minus -sum(m) mu / R0, J."""
    X, Yp, _, _ = _split(Y, m)
    r = np.hypot(R0 + X, Yp)
    dr = -(2.0 * R0 * X + X * X + Yp * Yp) / (R0 + r)  # R0 - r, without cancellation
    return np.sum(-mu * m * dr / (r * R0), axis=-1)


def energy(Y: np.ndarray, m: np.ndarray, n: float, mu: float, R0: float) -> np.ndarray:
    """Total energy (kinetic + exact gravitational) relative to the reference orbit's, J."""
    return kinetic_energy(Y, m, n, R0) + potential_energy(Y, m, mu, R0)


def angular_momentum(Y: np.ndarray, m: np.ndarray, n: float, R0: float) -> np.ndarray:
    """Angular momentum about the Earth's centre minus sum(m) n R0^2, kg m^2/s."""
    X, Yp, vX, vY = _split(Y, m)
    wx = vX - n * Yp
    wy = vY + n * X
    return np.sum(m * (R0 * (vY + 2.0 * n * X) + X * wy - Yp * wx), axis=-1)


def linear_momentum(Y: np.ndarray, m: np.ndarray, n: float) -> np.ndarray:
    """Inertial linear momentum minus sum(m) V_ref, in rotating axes, kg m/s (shape (..., 2))."""
    X, Yp, vX, vY = _split(Y, m)
    return np.stack([np.sum(m * (vX - n * Yp), axis=-1), np.sum(m * (vY + n * X), axis=-1)], axis=-1)


def string_lengths(Y: np.ndarray, n_particles: int) -> np.ndarray:
    """Length of every string (..., N-1) from the positions of the states Y, m."""
    p = Y[..., :n_particles, :]
    return np.hypot(*np.moveaxis(p[..., 1:, :] - p[..., :-1, :], -1, 0))


def strain_energy(Y: np.ndarray, n_particles: int, Lc: float, EA: float) -> np.ndarray:
    """Elastic energy of tension-only strings, sum EA (l - Lc)^2 / (2 Lc) over stretched ones, J."""
    stretch = np.maximum(string_lengths(Y, n_particles) - Lc, 0.0)
    return 0.5 * EA / Lc * np.sum(stretch * stretch, axis=-1)


def jacobi_linear(Y: np.ndarray, m: np.ndarray, n: float) -> np.ndarray:
    """Jacobi integral of the Hill (Clohessy-Wiltshire) frame, sum m (|v|^2/2 - 3 n^2 X^2 / 2), J."""
    X, _, vX, vY = _split(Y, m)
    return np.sum(m * (0.5 * (vX * vX + vY * vY) - 1.5 * n * n * X * X), axis=-1)


def centre_of_mass(Y: np.ndarray, m: np.ndarray) -> np.ndarray:
    """Centre of mass offset in the Hill frame, m (shape (..., 2))."""
    M = m.shape[0]
    return np.einsum("...ic,i->...c", Y[..., :M, :], m) / m.sum()


def to_orbiting_frame(Y: np.ndarray, m: np.ndarray, R0: float) -> np.ndarray:
    """Positions in the paper's orbiting frame (``docs/model.md``, frames), m, shape (..., M, 2).

    Origin at the system's centre of mass, x along the flight direction (local horizontal),
    z toward the Earth's centre. Component 0 is x, component 1 is z.
    """
    M = m.shape[0]
    cm = centre_of_mass(Y, m)
    phi = np.arctan2(cm[..., 1], R0 + cm[..., 0])[..., None]
    rel = Y[..., :M, :] - cm[..., None, :]
    c, s = np.cos(phi), np.sin(phi)
    radial = c * rel[..., 0] + s * rel[..., 1]
    along = -s * rel[..., 0] + c * rel[..., 1]
    return np.stack([along, -radial], axis=-1)


def to_inertial(Y: np.ndarray, t: np.ndarray, m: np.ndarray, n: float, R0: float):
    """Positions and velocities in the Earth-centred inertial frame, m and m/s.

    The reference orbit starts on the inertial x axis at t = 0 moving toward +y.
    """
    M = m.shape[0]
    th = (n * np.asarray(t))[..., None]
    c, s = np.cos(th), np.sin(th)
    X = R0 + Y[..., :M, 0]
    Yp = Y[..., :M, 1]
    vx = Y[..., M:, 0] - n * Yp
    vy = Y[..., M:, 1] + n * X
    pos = np.stack([c * X - s * Yp, s * X + c * Yp], axis=-1)
    vel = np.stack([c * vx - s * vy, s * vx + c * vy], axis=-1)
    return pos, vel
