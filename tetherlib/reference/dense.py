"""Dense reference formulation: the paper's Eqs. 9-13 assembled and solved as written.

This is the test oracle and the benchmark baseline, deliberately plain and independent of the
O(N) kernels in ``tetherlib.core`` (it reads only the data of a ``System``):

- the constraints Phi(q) are written once as functions of the positions; the Jacobian Phi_q and
  gamma = -(Phi_q qdot)_q qdot are obtained from Phi itself by central differences, which are
  exact (to round-off) because every constraint is a quadratic polynomial of the positions;
- the applied forces use extended precision for the gravity difference instead of the
  cancellation-free rewrite of the production path;
- the full (cM + n_c) x (cM + n_c) KKT system of Eq. 11 is solved by LU (O(N^3)), or, with
  ``method="eq12"``, the corrected Eq. 12 (the printed one lacks the M^-1 Q term):
  q'' = M^-1 Q - M^-1 Phi_q^T (Phi_q M^-1 Phi_q^T)^-1 (Phi_q M^-1 Q - gamma).

Sign convention as in the production path: M q'' = Q + Phi_q^T lambda (the paper's Eq. 13 uses
the opposite sign of lambda).

Three dimensions (``docs/model.md``, section 15): positions and velocities have c = 2 (X, Y) or
c = 3 (X, Y, Z: Z the orbit normal) components, and every function computes in 3D. A planar
array is lifted with a zero Z column (``as_3d``), and what the plane lacks is dropped: its Z
columns and the crawler's out-of-plane row, which are decoupled from the rest for Z = 0 (zero
coupling, zero right side). There are n_c = N - 1 + (c - 1) constraints with the crawler: the
strings, then the crawler's c - 1 rows (one planar, two in 3D).
"""
from __future__ import annotations

import numpy as np

from ..core import drive as cdp  # the layout of System.drive_par only
from ..core.system import DRIVE_SPEED, GRAV_EXACT, System


def as_3d(a: np.ndarray) -> np.ndarray:
    """Rows of 2 or 3 components as rows of 3: a planar array gets a Z column of zeros.

    The planar problem is the three-dimensional one restricted to Z = 0 (``docs/model.md``,
    section 15), so every function of this module lifts its input with this and computes in 3D.
    """
    a = np.asarray(a, dtype=float)
    if a.shape[-1] == 3:
        return a
    if a.shape[-1] != 2:
        raise ValueError(f"rows of shape {a.shape}: give 2 (X, Y) or 3 (X, Y, Z) components")
    out = np.zeros(a.shape[:-1] + (3,))
    out[..., :2] = a
    return out


def crawler_axes(dk: np.ndarray) -> np.ndarray:
    """Two orthonormal directions (2, 3) perpendicular to the crawler's string ``dk`` (2 or 3 components).

    The crawler's constraint rows are (d_k x w) . a_1 and (d_k x w) . a_2 with these held fixed
    during one evaluation (section 15.4): a_1 is the part of the orbit normal Z perpendicular to
    the string (exactly Z for a string in the orbit plane, so that row is the planar psi), or of X
    if the string is within 45 deg of Z; a_2 = e x a_1, e the string's unit vector.
    """
    d = as_3d(dk)
    e = d / np.sqrt(np.dot(d, d))
    ref = np.array([0.0, 0.0, 1.0]) if abs(e[2]) < np.sqrt(0.5) else np.array([1.0, 0.0, 0.0])
    a1 = ref - np.dot(ref, e) * e
    a1 = a1 / np.sqrt(np.dot(a1, a1))
    return np.array([a1, np.cross(e, a1)])


def _length(d: np.ndarray) -> float:
    """|d| of a 2- or 3-component vector, m; for a planar one exactly the planar np.hypot."""
    return float(np.hypot(np.hypot(d[0], d[1]), d[2] if d.size == 3 else 0.0))


def _components(q: np.ndarray, N: int) -> int:
    c = q.size // (N + 1)
    if c not in (2, 3) or c * (N + 1) != q.size:
        raise ValueError(f"q has {q.size} entries: give 2 or 3 components for each of the {N + 1} bodies")
    return c


def constraints(q: np.ndarray, N: int, k: int, Lc: float, axes: np.ndarray | None = None) -> np.ndarray:
    """Phi(q): N-1 string constraints (|d|^2 - Lc^2)/2, then the crawler's rows if k > 0.

    ``q`` is the flat positions, 2 or 3 components per body (N + 1 bodies, crawler last). The
    crawler rows are (d_k x w) . a_i, w = c - p_{k-1}, a_i = ``axes`` (default
    ``crawler_axes(d_k)`` of this q): two rows in 3D; for a planar q the first only, which is
    the planar d_k x w (the second, out of the plane, has no column to act on).
    """
    c = _components(q, N)
    p = as_3d(q.reshape(N + 1, c))
    d = p[1:N] - p[0:N - 1]
    phi = 0.5 * (np.sum(d * d, axis=1) - Lc * Lc)
    if k == 0:
        return phi
    (dx, dy, dz), (wx, wy, wz) = p[k] - p[k - 1], p[N] - p[k - 1]
    if axes is None:
        axes = crawler_axes(p[k] - p[k - 1])
    cross = (dy * wz - dz * wy, dz * wx - dx * wz, dx * wy - dy * wx)  # d_k x w (np.cross is slow here)
    psi = [a[0] * cross[0] + a[1] * cross[1] + a[2] * cross[2] for a in axes[:c - 1]]
    return np.concatenate([phi, psi])


def _frozen_axes(q: np.ndarray, N: int, k: int) -> np.ndarray | None:
    if k == 0:
        return None
    p = as_3d(q.reshape(N + 1, _components(q, N)))
    return crawler_axes(p[k] - p[k - 1])


def constraint_jacobian(q: np.ndarray, N: int, k: int, Lc: float,
                        axes: np.ndarray | None = None) -> np.ndarray:
    """Phi_q by central differences (exact for quadratic constraints), shape (n_c, q.size).

    The crawler's axes are those of the unperturbed q (``axes``, default ``crawler_axes``), so
    every row differentiated is one fixed quadratic polynomial."""
    if axes is None:
        axes = _frozen_axes(q, N, k)
    h = Lc  # any step is exact for a quadratic; one of the size of q keeps round-off small
    cols = []
    for i in range(q.size):
        e = np.zeros_like(q)
        e[i] = h
        cols.append((constraints(q + e, N, k, Lc, axes) - constraints(q - e, N, k, Lc, axes)) / (2.0 * h))
    return np.array(cols).T


def gamma(q: np.ndarray, qdot: np.ndarray, N: int, k: int, Lc: float,
          axes: np.ndarray | None = None) -> np.ndarray:
    """gamma = -qdot^T Phi_qq qdot, by the exact second difference of the quadratic Phi (axes as
    ``constraint_jacobian``)."""
    if axes is None:
        axes = _frozen_axes(q, N, k)
    c = _components(q, N)
    vmax = np.max(np.abs(qdot))
    if vmax == 0.0:
        return np.zeros(N - 1 + (c - 1) * (k > 0))
    eps = Lc / vmax
    second = (constraints(q + eps * qdot, N, k, Lc, axes) - 2.0 * constraints(q, N, k, Lc, axes)
              + constraints(q - eps * qdot, N, k, Lc, axes)) / (eps * eps)
    return -second


def applied_forces(pos: np.ndarray, vel: np.ndarray, m: np.ndarray, sys: System) -> np.ndarray:
    """Q: gravity difference, centrifugal and Coriolis forces in the Hill frame, N, shape (M, c).

    ``pos``, ``vel`` have c = 2 (X, Y) or 3 (X, Y, Z) components; ``m`` are the masses the
    forces act on (the crawler's slot may be 0). In 3D the frame adds nothing along Z (it turns
    about Z); gravity's Z component is -mu Z / r^3 (exact) or -n^2 Z (linear)."""
    c = pos.shape[1]
    pos, vel = as_3d(pos), as_3d(vel)
    n, mu, R0 = sys.n, sys.mu, sys.R0
    if sys.gravity == GRAV_EXACT:
        X = pos[:, 0].astype(np.longdouble)
        Y = pos[:, 1].astype(np.longdouble)
        Z = pos[:, 2].astype(np.longdouble)
        R = np.longdouble(R0)
        r3 = np.sqrt((R + X) ** 2 + Y * Y + Z * Z) ** 3
        gx = -np.longdouble(mu) * ((R + X) / r3 - 1.0 / (R * R))
        gy = -np.longdouble(mu) * Y / r3
        gz = -np.longdouble(mu) * Z / r3
        a = np.stack([gx + n * n * X, gy + n * n * Y, gz], axis=1).astype(float)
    else:
        a = np.stack([3.0 * n * n * pos[:, 0], np.zeros(pos.shape[0]), -n * n * pos[:, 2]], axis=1)
    a[:, 0] += 2.0 * n * vel[:, 1]
    a[:, 1] -= 2.0 * n * vel[:, 0]
    return (m[:, None] * a)[:, :c]


def jacobi_integral(pos: np.ndarray, vel: np.ndarray, m: np.ndarray, sys: System) -> float:
    """Jacobi integral of the Hill frame, J, for 2 or 3 components and either gravity model.

    Linear gravity: sum m [|v|^2/2 - 3 n^2 X^2/2 + n^2 Z^2/2]; exact gravity:
    sum m [|v|^2/2 - n^2 (2 R0 X + X^2 + Y^2)/2 - mu (R0 - r)/(r R0)] (the rotating frame's
    energy minus the reference orbit's constants). ``v`` are Hill-frame velocities."""
    pos, vel = as_3d(pos), as_3d(vel)
    n, mu, R0 = sys.n, sys.mu, sys.R0
    X, Y, Z = pos[:, 0], pos[:, 1], pos[:, 2]
    kin = 0.5 * np.sum(vel * vel, axis=1)
    if sys.gravity == GRAV_EXACT:
        r = np.sqrt((R0 + X) ** 2 + Y * Y + Z * Z)
        dr = -(2.0 * R0 * X + X * X + Y * Y + Z * Z) / (R0 + r)  # R0 - r, without cancellation
        pot = -0.5 * n * n * (2.0 * R0 * X + X * X + Y * Y) - mu * dr / (r * R0)
    else:
        pot = -1.5 * n * n * X * X + 0.5 * n * n * Z * Z
    return float(np.sum(m * (kin + pot)))


def accelerations(pos: np.ndarray, vel: np.ndarray, k: int, sys: System,
                  method: str = "kkt", axes: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Accelerations (M, c) and multipliers from the dense system, c = 2 or 3 components.

    Same layout as ``tetherlib.core.rigid.accel`` (k = 0: no crawler; the crawler's slot then
    gets zero acceleration and zero multipliers). Multipliers: N - 1 strings, then the crawler's
    c - 1 rows ((N,) planar, (N + 1,) in 3D). ``axes``: the crawler rows' directions
    (``crawler_axes``); on the constraints the accelerations do not depend on them.
    """
    M = pos.shape[0]
    N = M - 1
    c = pos.shape[1]
    d1 = pos[1] - pos[0]
    Lc = _length(d1)
    m = 1.0 / sys.minv
    Q = applied_forces(pos, vel, m, sys)
    if k == 0:
        Q[N] = 0.0
    q, qd = pos.ravel(), vel.ravel()
    if axes is None:
        axes = _frozen_axes(q, N, k)
    Pq = constraint_jacobian(q, N, k, Lc, axes)
    g = gamma(q, qd, N, k, Lc, axes)
    Mdiag = np.repeat(m, c)
    nq, nc = q.size, Pq.shape[0]
    if method == "kkt":
        kkt = np.zeros((nq + nc, nq + nc))
        kkt[:nq, :nq] = np.diag(Mdiag)
        kkt[:nq, nq:] = -Pq.T
        kkt[nq:, :nq] = Pq
        sol = np.linalg.solve(kkt, np.concatenate([Q.ravel(), g]))
        a, lam = sol[:nq], sol[nq:]
    elif method == "eq12":
        Minv = np.diag(1.0 / Mdiag)
        A = Pq @ Minv @ Pq.T
        lam = np.linalg.solve(A, g - Pq @ Minv @ Q.ravel())
        a = Minv @ Q.ravel() + Minv @ Pq.T @ lam
    else:
        raise ValueError(f"method={method!r}: choose 'kkt' or 'eq12'")
    acc = a.reshape(M, c)
    if k == 0:
        acc[N] = 0.0
        lam = np.append(lam, np.zeros(c - 1))
    return acc, lam


def prescribed(t: float, par: np.ndarray) -> tuple[float, float, float]:
    """The speed drive's s_p (m), speed (m/s), acceleration (m/s^2) at t, written independently of
    ``tetherlib.core.drive.profile``: s_p = S0 + V [R(t) - R(t - t_down)], R the integral of the
    ramp shape r(x) = (1 - cos pi x) / 2 on 0 <= x < 1 (0 before, 1 after), x = time / ramp."""
    S0, V, T = par[cdp.PAR_S0], par[cdp.PAR_SPEED], par[cdp.PAR_RAMP]
    t_down = par[cdp.PAR_T_DOWN]

    def shape(tau):  # (R, r, r') at tau
        if tau <= 0.0:
            return 0.0, 0.0, 0.0
        if T == 0.0 or tau >= T:
            return tau - 0.5 * T, 1.0, 0.0
        x = np.pi * tau / T
        return 0.5 * tau - T / (2.0 * np.pi) * np.sin(x), 0.5 * (1.0 - np.cos(x)), 0.5 * np.pi / T * np.sin(x)

    a, b = shape(t), shape(t - t_down) if np.isfinite(t_down) else (0.0, 0.0, 0.0)
    return S0 + V * (a[0] - b[0]), V * (a[1] - b[1]), V * (a[2] - b[2])


def driven_accelerations(pos: np.ndarray, vel: np.ndarray, k: int, sys: System, t: float = 0.0,
                         max_iter: int = 200, elastic: tuple[float, float] | None = None
                         ) -> tuple[np.ndarray, np.ndarray]:
    """Accelerations (M, c) and (string, crawler) multipliers plus the drive and friction forces
    along the string (N - 1 + (c - 1),) + 2, from the dense KKT system with the crawler on
    string k > 0 driven; c = 2 or 3 components. ``elastic=(EA, zeta)`` (N, 1): the elastic
    tether, its strings' pulls applied forces (as in :func:`elastic_accelerations`) and only the
    crawler's rows constraints; the multipliers are then the crawler's (c - 1,) plus the two
    forces.

    Speed drive: the constraint chi = w . d - u_p(t) |d|^2 is one more row; its Jacobian by
    central differences (exact: chi is quadratic in q), gamma = -(chi_qq[qdot, qdot]
    + 2 chi_qt qdot + chi_tt) with chi_qt qdot = -u_p' (|d|^2)_q qdot and chi_tt = -u_p'' |d|^2.
    Force drive: the thrust, viscous and Coulomb friction as a tangential pair of applied forces,
    the Coulomb force found by fixed-point iteration on the crawler's normal force, whose
    magnitude is |d_k| times the norm of the crawler rows' multipliers (their gradients on the
    crawler, a_i x d_k, are orthogonal and of length |d_k|).
    """
    M = pos.shape[0]
    c = pos.shape[1]
    nr = c - 1  # crawler rows
    N = M - 1
    Lc = sys.Lc
    m = 1.0 / sys.minv
    par = sys.drive_par
    q, qd = pos.ravel(), vel.ravel()
    d = pos[k] - pos[k - 1]
    ell = _length(d)
    e = d / ell
    u = float(np.dot(pos[N] - pos[k - 1], d) / ell ** 2)
    sdot = float(np.dot(vel[N] - (1.0 - u) * vel[k - 1] - u * vel[k], e))
    Pq = constraint_jacobian(q, N, k, Lc)
    g = gamma(q, qd, N, k, Lc)
    Q0 = applied_forces(pos, vel, m, sys)
    n_strings = N - 1
    if elastic is not None:
        Q0 += _string_pulls(pos, vel, m, sys, *elastic)[1]
        Pq, g, n_strings = Pq[-nr:], g[-nr:], 0
    speed = sys.drive == DRIVE_SPEED
    if speed:
        s_p, v_p, a_p = prescribed(t, par)
        u_p, du, ddu = (s_p - (k - 1) * Lc) / Lc, v_p / Lc, a_p / Lc

        def chi(x, up):
            p = x.reshape(M, c)
            dd = p[k] - p[k - 1]
            return np.dot(p[N] - p[k - 1], dd) - up * np.dot(dd, dd)

        h = Lc
        row = np.array([(chi(q + h * ei, u_p) - chi(q - h * ei, u_p)) / (2.0 * h) for ei in np.eye(q.size)])
        eps = Lc / max(np.max(np.abs(qd)), 1e-300)
        chi_qq = (chi(q + eps * qd, u_p) - 2.0 * chi(q, u_p) + chi(q - eps * qd, u_p)) / eps ** 2
        B = -chi(q, 1.0) + chi(q, 0.0)  # |d|^2
        B_q = (-(chi(q + eps * qd, 1.0) - chi(q + eps * qd, 0.0)) + (chi(q - eps * qd, 1.0) - chi(q - eps * qd, 0.0))) / (2.0 * eps)
        Pq = np.vstack([Pq, row])
        g = np.append(g, -chi_qq + 2.0 * du * B_q + ddu * B)
    nq, nc = q.size, Pq.shape[0]
    kkt = np.zeros((nq + nc, nq + nc))
    kkt[:nq, :nq] = np.diag(np.repeat(m, c))
    kkt[:nq, nq:] = -Pq.T
    kkt[nq:, :nq] = Pq
    thrust = 0.0 if speed else par[cdp.PAR_THRUST]
    visc = 0.0 if speed else -par[cdp.PAR_VISCOUS] * sdot
    f_c = 0.0
    for _ in range(max_iter):
        Q = Q0.copy()
        f = thrust + visc + f_c
        Q[N] += f * e
        Q[k - 1] -= (1.0 - u) * f * e
        Q[k] -= u * f * e
        sol = np.linalg.solve(kkt, np.concatenate([Q.ravel(), g]))
        lam = sol[nq:]
        f_new = 0.0 if speed else -par[cdp.PAR_MU] * float(np.sqrt(np.sum(lam[n_strings:n_strings + nr] ** 2))) * ell * np.tanh(sdot / par[cdp.PAR_CREEP])
        if abs(f_new - f_c) <= 1e-15 * max(abs(f_new), 1e-300):
            f_c = f_new
            break
        f_c = f_new
    force = lam[n_strings + nr] * float(np.dot(Pq[-1].reshape(M, c)[N], e)) if speed else thrust
    return sol[:nq].reshape(M, c), np.concatenate([lam[:n_strings + nr], [force, visc + f_c]])


def dense_rhs(sys: System, k: int):
    """f(t, y) on the flattened state (positions then velocities) for scipy's solve_ivp.

    The flat state is ``Y.ravel()`` of a (2M, c) state, c = 2 or 3 (read from ``y.size``)."""
    M = sys.minv.shape[0]

    def f(t, y):
        Y = y.reshape(2 * M, y.size // (2 * M))
        acc, _ = accelerations(Y[:M], Y[M:], k, sys)
        return np.concatenate([Y[M:].ravel(), acc.ravel()])

    return f


def elastic_accelerations(pos: np.ndarray, vel: np.ndarray, k: int, sys: System,
                          EA: float, zeta: float) -> tuple[np.ndarray, np.ndarray]:
    """Accelerations (M, c) and string tensions (N-1,) of the elastic tether, from a dense KKT solve
    (c = 2 or 3 components).

    Written apart from ``tetherlib.core.elastic``: each string's tension from its definition,
    T = max(0, EA/Lc (l - Lc) + c dl/dt) while l > Lc (0 while slack), with c = 2 zeta sqrt(EA/Lc mu)
    and mu the reduced mass of the string's two particles; the strings' pulls added to Q; the
    crawler on the chord of string k (k > 0) as the constraint rows of Eq. 11 (the crawler rows
    of ``constraints``, one planar, two in 3D, their Jacobian and gamma by the same exact
    central differences).
    """
    M = pos.shape[0]
    c = pos.shape[1]
    nr = c - 1
    N = M - 1
    Lc = sys.Lc
    m = 1.0 / sys.minv
    Q = applied_forces(pos, vel, m, sys)
    if k == 0:
        Q[N] = 0.0
    T, pulls = _string_pulls(pos, vel, m, sys, EA, zeta)
    Q += pulls
    if k == 0:
        acc = Q / m[:, None]
        acc[N] = 0.0
        return acc, T
    q, qd = pos.ravel(), vel.ravel()
    row = constraint_jacobian(q, N, k, Lc)[-nr:]  # the crawler rows only
    g = gamma(q, qd, N, k, Lc)[-nr:]
    nq = q.size
    kkt = np.zeros((nq + nr, nq + nr))
    kkt[:nq, :nq] = np.diag(np.repeat(m, c))
    kkt[:nq, nq:] = -row.T
    kkt[nq:, :nq] = row
    sol = np.linalg.solve(kkt, np.concatenate([Q.ravel(), g]))
    return sol[:nq].reshape(M, c), T


def _string_pulls(pos: np.ndarray, vel: np.ndarray, m: np.ndarray, sys: System, EA: float,
                  zeta: float) -> tuple[np.ndarray, np.ndarray]:
    """The elastic strings' tensions (N-1,), N, from their definition (:func:`elastic_accelerations`)
    and their pulls on the bodies (M, c), N."""
    M, N, Lc = pos.shape[0], pos.shape[0] - 1, sys.Lc
    T = np.zeros(N - 1)
    Q = np.zeros_like(pos)
    for j in range(1, N):
        d = pos[j] - pos[j - 1]
        ell = _length(d)
        if ell <= Lc:
            continue
        rate = float(np.dot(d, vel[j] - vel[j - 1])) / ell
        mu = m[j - 1] * m[j] / (m[j - 1] + m[j])
        T[j - 1] = max(0.0, EA / Lc * (ell - Lc) + 2.0 * zeta * np.sqrt(EA / Lc * mu) * rate)
        Q[j - 1] += T[j - 1] * d / ell
        Q[j] -= T[j - 1] * d / ell
    return T, Q
