"""The J2 reference orbit and its table for the kernel (``docs/model.md`` 16.6).

The reference point starts at the ascending node on the inertial x axis (the Earth's pole the
inertial z axis), at the true anomaly ``true_anomaly`` of the osculating Keplerian orbit of
perigee radius r_earth + altitude, eccentricity e and inclination i (its perigee at the node
for true_anomaly = 0): R0 = (r, 0, 0), V0 = (v_r, v_t cos i, v_t sin i). It is integrated under
central gravity + J2 by a fixed-step DOP853 (8th order, ``STEP`` s): node i's state depends on i
only, not on how far the table reaches, so that every table of a run (the kernel's, the result's
invariants) agrees where they overlap. ``tests/test_j2.py`` measures it against scipy's adaptive
DOP853 at rtol 1e-13.

The kernel's table (``tetherlib.core.j2``): on every interval of ``NODE_DT`` s, the septic
Hermite polynomial of R in s = (t - t_i) / dt matching R, V, A = g(R) and J = (grad g) V at both
nodes (C^3: the frame's omega' is continuous).
"""
from __future__ import annotations

import math
from functools import lru_cache

import numpy as np
from numba import njit

from ..core import dop853 as tab
from ..core import j2 as cj2
from .params import TetherParams

J2_EARTH = 1.08262668e-3  #: the Earth's J2 (EGM2008's C20 = -4.84165e-4 times -sqrt 5)
NODE_DT = 20.0  #: s, spacing of the table's nodes
SUBSTEPS = 2  #: integration steps per node interval (STEP = NODE_DT / SUBSTEPS = 10 s)

_A = np.ascontiguousarray(tab.A[:tab.N_STAGES, :tab.N_STAGES])
_B = np.ascontiguousarray(tab.B[:tab.N_STAGES])
_C = np.ascontiguousarray(tab.C[:tab.N_STAGES])


def initial_state(params: TetherParams) -> tuple[np.ndarray, np.ndarray]:
    """ECI position (m) and velocity (m/s) of the reference point at t = 0 (module docstring)."""
    e, nu, inc = params.eccentricity, params.true_anomaly, math.radians(params.inclination)
    p = params.perigee_radius * (1.0 + e)  # semi-latus rectum
    r = p / (1.0 + e * math.cos(nu))
    s = math.sqrt(params.mu / p)
    vr, vt = s * e * math.sin(nu), s * (1.0 + e * math.cos(nu))
    return np.array([r, 0.0, 0.0]), np.array([vr, vt * math.cos(inc), vt * math.sin(inc)])


@njit(cache=True)
def _f(y, mu, j2, re, out):
    x, yy, z = y[0], y[1], y[2]
    r2 = x * x + yy * yy + z * z
    c = -mu / (r2 * math.sqrt(r2))
    ax, ay, az = cj2.accel_j2(x, yy, z, mu, j2, re)
    out[0], out[1], out[2] = y[3], y[4], y[5]
    out[3], out[4], out[5] = c * x + ax, c * yy + ay, c * z + az


@njit(cache=True)
def integrate_nodes(y0, n_nodes, h, substeps, mu, j2, re, A, B, C):
    """States (n_nodes, 6) at t = i h substeps, fixed-step DOP853 of step h (s) from y0."""
    out = np.empty((n_nodes, 6))
    y = y0.copy()
    out[0] = y
    K = np.empty((B.shape[0], 6))
    ys = np.empty(6)
    for i in range(1, n_nodes):
        for _ in range(substeps):
            for s in range(B.shape[0]):
                for c in range(6):
                    acc = 0.0
                    for j in range(s):
                        acc += A[s, j] * K[j, c]
                    ys[c] = y[c] + h * acc
                _f(ys, mu, j2, re, K[s])
            for c in range(6):
                acc = 0.0
                for s in range(B.shape[0]):
                    acc += B[s] * K[s, c]
                y[c] += h * acc
        out[i] = y
    return out


def _hermite_matrix() -> np.ndarray:
    # P(s) = sum c_k s^k: c0..c3 from the derivatives at s = 0, c4..c7 from those at s = 1
    M = np.zeros((4, 4))
    for d in range(4):
        for j, k in enumerate(range(4, 8)):
            M[d, j] = math.perm(k, d)
    return np.linalg.inv(M)


def table_from_nodes(nodes: np.ndarray, dt: float, mu: float, j2: float, re: float) -> np.ndarray:
    """``System.j2_tab`` (K, 3, 8) from node states (K + 1, 6) dt (s) apart: each interval's septic
    Hermite coefficients in s (module docstring)."""
    n = nodes.shape[0]
    d = np.zeros((n, 4, 3))  # R, V dt, A dt^2, J dt^3 at every node
    a, jk = np.zeros(3), np.zeros(3)
    for i in range(n):
        cj2.gravity_and_jerk(nodes[i, :3], nodes[i, 3:], mu, j2, re, a, jk)
        d[i] = (nodes[i, :3], nodes[i, 3:] * dt, a * dt * dt, jk * dt ** 3)
    lo, hi = d[:-1], d[1:]
    c = np.zeros((n - 1, 3, 8))
    fact = np.array([1.0, 1.0, 2.0, 6.0])
    c[:, :, :4] = np.transpose(lo / fact[None, :, None], (0, 2, 1))
    # derivatives at s = 1 of the low part, subtracted from the node's
    rest = np.zeros((n - 1, 4, 3))
    for dd in range(4):
        for k in range(4):
            if k >= dd:
                rest[:, dd] += math.perm(k, dd) * c[:, :, k]
    rhs = hi - rest
    c[:, :, 4:] = np.einsum("jd,ndc->ncj", _hermite_matrix(), rhs)
    return c


@lru_cache(maxsize=8)
def _table(key: tuple, n_intervals: int) -> tuple[np.ndarray, np.ndarray]:
    r0, v0, mu, j2, re = key
    y0 = np.concatenate([np.array(r0), np.array(v0)])
    nodes = integrate_nodes(y0, n_intervals + 1, NODE_DT / SUBSTEPS, SUBSTEPS, mu, j2, re, _A, _B, _C)
    coef = table_from_nodes(nodes, NODE_DT, mu, j2, re)
    coef.setflags(write=False)
    nodes.setflags(write=False)
    return coef, nodes


def reference_table(params: TetherParams, t_end: float) -> tuple[np.ndarray, np.ndarray]:
    """The table (K, 3, 8) covering [0, t_end] (s) with one interval to spare, and the
    ``System.j2_par`` of ``params`` (``tetherlib.core.j2``)."""
    r0, v0 = initial_state(params)
    key = (tuple(r0), tuple(v0), float(params.mu), J2_EARTH, float(params.r_earth))
    K = max(int(math.ceil(float(t_end) / NODE_DT)) + 1, 1)
    K = 1 << max(K - 1, 1).bit_length()  # powers of two: runs of similar length share one table
    coef, _ = _table(key, K)
    par = np.zeros(cj2.J2_SLOTS)
    par[cj2.J2_DT], par[cj2.J2_J2], par[cj2.J2_RE], par[cj2.J2_K] = NODE_DT, J2_EARTH, params.r_earth, K
    return np.array(coef), par


def reference_nodes(params: TetherParams, t_end: float) -> tuple[np.ndarray, np.ndarray]:
    """Node times (s) and ECI states (n, 6) of the reference orbit over [0, t_end] (for checks)."""
    r0, v0 = initial_state(params)
    key = (tuple(r0), tuple(v0), float(params.mu), J2_EARTH, float(params.r_earth))
    K = max(int(math.ceil(float(t_end) / NODE_DT)), 1)
    _, nodes = _table(key, K)
    return NODE_DT * np.arange(K + 1), np.array(nodes)
