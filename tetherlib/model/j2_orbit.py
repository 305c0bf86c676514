"""The J2 reference orbit and its table for the kernel (``docs/model.md`` 16.6).

The osculating Keplerian orbit at t = 0 has perigee radius r_earth + altitude, eccentricity e,
inclination i, its ascending node on the inertial x axis (the Earth's pole the inertial z axis) and
its perigee at the node; the reference point starts at the true anomaly ``true_anomaly`` (= its
argument of latitude): for true_anomaly = 0 R0 = (r, 0, 0), V0 = (v_r, v_t cos i, v_t sin i), as
``result.inertial()`` puts every Keplerian reference orbit. It is integrated under
central gravity + J2 by a fixed-step DOP853 (8th order, steps of NODE_DT / SUBSTEPS = 10 s, the
state carried in compensated sums): node i's state depends on i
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
NODE_DT = 20.0  #: s, spacing of the table's nodes (every integration ends at one: ``segments``)
SUBSTEPS = 2  #: integration steps per node interval (STEP = NODE_DT / SUBSTEPS = 10 s)

_A = np.ascontiguousarray(tab.A[:tab.N_STAGES, :tab.N_STAGES])
_B = np.ascontiguousarray(tab.B[:tab.N_STAGES])
_C = np.ascontiguousarray(tab.C[:tab.N_STAGES])


def secular_node_rate(mu: float, a: float, e: float, inclination: float, r_earth: float) -> float:
    """The textbook secular regression of the node under J2, rad/s: -3/2 n J2 (R_E / p)^2 cos i,
    n = sqrt(mu / a^3), p = a (1 - e^2); mu (m^3/s^2), a (m), inclination (rad), r_earth (m)."""
    n = math.sqrt(mu / a**3)
    return -1.5 * n * J2_EARTH * (r_earth / (a * (1.0 - e * e))) ** 2 * math.cos(inclination)


def initial_state(params: TetherParams) -> tuple[np.ndarray, np.ndarray]:
    """ECI position (m) and velocity (m/s) of the reference point at t = 0 (module docstring)."""
    e, nu, inc = params.eccentricity, params.true_anomaly, math.radians(params.inclination)
    p = params.perigee_radius * (1.0 + e)  # semi-latus rectum
    r = p / (1.0 + e * math.cos(nu))
    s = math.sqrt(params.mu / p)
    vr, vt = s * e * math.sin(nu), s * (1.0 + e * math.cos(nu))
    # the radial and along-track unit vectors at the argument of latitude nu (perigee at the node)
    c, sn, ci, si = math.cos(nu), math.sin(nu), math.cos(inc), math.sin(inc)
    er = np.array([c, sn * ci, sn * si])
    et = np.array([-sn, c * ci, c * si])
    return r * er, vr * er + vt * et


def radius_range(coef: np.ndarray) -> tuple[float, float]:
    """Least and greatest radius (m) of the reference orbit at the nodes of its table ``coef``
    (``System.j2_tab``); between nodes it differs by far less than the air band's margin."""
    R = coef[:, :, 0] + coef[:, :, 8]
    r = np.sqrt(np.sum(R * R, axis=1))
    return float(r.min()), float(r.max())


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
    lo_out = np.zeros((n_nodes, 6))
    y = y0.copy()
    lo = np.zeros(6)  # compensated summation: y + lo carries the state beyond one double's ulp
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
                inc = h * acc + lo[c]
                hi = y[c] + inc
                lo[c] = inc - (hi - y[c])  # Fast2Sum (|y| > |inc|)
                y[c] = hi
        out[i] = y
        lo_out[i] = lo
    return out, lo_out


def _hermite_matrix() -> np.ndarray:
    # P(s) = sum c_k s^k: c0..c3 from the derivatives at s = 0, c4..c7 from those at s = 1
    M = np.zeros((4, 4))
    for d in range(4):
        for j, k in enumerate(range(4, 8)):
            M[d, j] = math.perm(k, d)
    return np.linalg.inv(M)


def table_from_nodes(nodes: np.ndarray, low: np.ndarray, dt: float, mu: float, j2: float, re: float) -> np.ndarray:
    """``System.j2_tab`` (K, 3, 9) from node states (K + 1, 6) dt (s) apart and their low parts
    ``low`` (the compensated sums' remainders): each interval's septic Hermite coefficients in s,
    slot 8 the low part of R at the interval's start (module docstring)."""
    n = nodes.shape[0]
    raw = np.zeros((n, 4, 3))  # R, V, A, J at every node
    a, jk = np.zeros(3), np.zeros(3)
    for i in range(n):
        cj2.gravity_and_jerk(nodes[i, :3], nodes[i, 3:], mu, j2, re, a, jk)
        raw[i] = (nodes[i, :3], nodes[i, 3:], a, jk)
    scale = dt ** np.arange(4.0)[None, :, None]  # derivatives in s: R, V dt, A dt^2, J dt^3
    lo = raw[:-1] * scale
    c = np.zeros((n - 1, 3, 9))
    fact = np.array([1.0, 1.0, 2.0, 6.0])
    c[:, :, :4] = np.transpose(lo / fact[None, :, None], (0, 2, 1))
    # the conditions at s = 1 as the change of each node quantity over the interval minus the low
    # coefficients' share, in extended precision: rounded to doubles (~1e-11 m at ~1e5 m for the
    # position's) they would make the polynomial wiggle within dt, an acceleration ~100 x that /
    # dt^2 that every body would feel; R's and V's low parts (compensated sums) included
    ld = np.longdouble
    rhs = raw[1:].astype(ld) - raw[:-1].astype(ld)
    rhs[:, 0] += low[1:, :3].astype(ld) - low[:-1, :3].astype(ld)
    rhs[:, 1] += low[1:, 3:].astype(ld) - low[:-1, 3:].astype(ld)
    rhs *= scale.astype(ld)
    for dd in range(4):
        for k in range(dd + 1, 4):
            rhs[:, dd] -= math.perm(k, dd) * c[:, :, k].astype(ld)
    rhs = rhs.astype(float)
    c[:, :, 4:8] = np.einsum("jd,ndc->ncj", _hermite_matrix(), rhs)
    c[:, :, 8] = low[:-1, :3]
    return c


@lru_cache(maxsize=8)
def _table(key: tuple, n_intervals: int) -> tuple[np.ndarray, np.ndarray]:
    r0, v0, mu, j2, re = key
    y0 = np.concatenate([np.array(r0), np.array(v0)])
    nodes, lo = integrate_nodes(y0, n_intervals + 1, NODE_DT / SUBSTEPS, SUBSTEPS, mu, j2, re, _A, _B, _C)
    coef = table_from_nodes(nodes, lo, NODE_DT, mu, j2, re)
    coef.setflags(write=False)
    nodes.setflags(write=False)
    return coef, nodes


def reference_table(params: TetherParams, t_end: float) -> tuple[np.ndarray, np.ndarray]:
    """The table (K, 3, 9) covering at least [0, t_end] (s; K a power of two, so that runs of
    similar length share one), and the ``System.j2_par`` of ``params`` (``tetherlib.core.j2``;
    beyond the table the kernel extrapolates its last polynomial)."""
    r0, v0 = initial_state(params)
    key = (tuple(r0), tuple(v0), float(params.mu), J2_EARTH, float(params.r_earth))
    K = max(int(math.ceil(float(t_end) / NODE_DT)) + 1, 1)
    K = 1 << max(K - 1, 1).bit_length()
    coef, _ = _table(key, K)
    par = np.zeros(cj2.J2_SLOTS)
    par[cj2.J2_DT], par[cj2.J2_J2], par[cj2.J2_RE], par[cj2.J2_K] = NODE_DT, J2_EARTH, params.r_earth, K
    return np.array(coef), par


def origin_invariants(coef: np.ndarray, par: np.ndarray, ts: np.ndarray, mu: float) -> tuple[np.ndarray, np.ndarray]:
    """The origin's specific energy (J/kg, central + J2 potential) and polar angular momentum
    (m^2/s) at the times ``ts`` (s) minus their values at t = 0, from the table's polynomial.

    Evaluated in extended precision: in doubles R is rounded to ~5e-10 m, which is ~4e-9 J/kg of
    potential energy, above what the tether's energy balance resolves (``invariants.energy_j2``)."""
    ld = np.longdouble
    t = np.concatenate([[0.0], np.asarray(ts, dtype=float)]).astype(ld)
    dt = ld(par[cj2.J2_DT])
    K = int(par[cj2.J2_K])
    i = np.clip(np.floor(t / dt).astype(np.int64), 0, K - 1)
    s = (t - i.astype(ld) * dt) / dt
    q = coef[i].astype(ld)  # (n, 3, 9)
    lowpart = np.zeros(q.shape[:2], dtype=ld)
    vel = np.zeros(q.shape[:2], dtype=ld)
    sc = s[:, None]
    for j in range(7, 0, -1):  # Horner: the terms j >= 1, then the low part, then the high part
        lowpart = lowpart * sc + q[:, :, j]
        vel = vel * sc + j * q[:, :, j] if j > 1 else vel * sc + q[:, :, 1]
    R = q[:, :, 0] + (lowpart * sc + q[:, :, 8])
    V = vel / dt
    r2 = np.sum(R * R, axis=1)
    r = np.sqrt(r2)
    j2, re = ld(par[cj2.J2_J2]), ld(par[cj2.J2_RE])
    E = (0.5 * np.sum(V * V, axis=1) - ld(mu) / r
         + 0.5 * ld(mu) * j2 * re * re * (3.0 * R[:, 2] ** 2 / r2 - 1.0) / (r2 * r))
    H = R[:, 0] * V[:, 1] - R[:, 1] * V[:, 0]
    return (E[1:] - E[0]).astype(float), (H[1:] - H[0]).astype(float)
