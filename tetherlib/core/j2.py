"""J2: the Earth's oblateness on an inclined orbit, in the LVLH frame of a J2 reference orbit.

With the bit ``ENV_J2`` of ``System.env`` :func:`applied` replaces gravity (``docs/model.md`` 16.6).
The frame's origin moves on a reference orbit R(t) integrated under central gravity + J2 in the
Earth-centred inertial frame (pole = inertial z) by the model layer
(``tetherlib.model.j2_orbit``), which hands the kernel a table: on every interval [t_i, t_i + dt]
of a uniform grid the septic Hermite polynomial of R matching R, V, A = g(R) and the jerk
J = (grad g) V at both ends, ``System.j2_tab`` (K, 3, 9), coefficients in s = (t - t_i) / dt
(slot 8: the low part of R(t_i), the reference orbit carried in compensated sums).

The kernel takes the polynomial, not the orbit, as the origin's motion: R, R', R'', R''' at t are
the polynomial's, and the frame (X = R/|R|, Z = H/|H| with H = R x R', Y = Z x X), its angular
velocity omega = (r A.Z / h, 0, h / r^2) and omega' are computed from them exactly. The relative
equation

    rho'' = [g(R + rho) - R''] - 2 omega x rho' - omega' x rho - omega x (omega x rho)

then holds for whatever smooth curve the polynomial is: the table's error (against the true J2
orbit) moves the frame, it does not enter the tether's physics. g(R + rho) - R'' is evaluated as
[g_c(R + rho) - g_c(R)] (``gravity.exact_difference3``, cancellation-free) + [g_J2(R + rho) -
g_J2(R)] (direct: |g_J2| ~ 1.5e-2 m/s^2, so the difference of ~1e-5 m/s^2 across a kilometre
keeps ~13 digits) + [g(R) - R''] (the polynomial's residual, below 4e-12 m/s^2 measured, the same
for every body).
"""
from __future__ import annotations

import math

import numpy as np

from .gravity import exact_difference3
from .jit import kernel

#: slots of ``System.j2_par``: node spacing (s), J2, the central body's equatorial radius (m),
#: number of intervals of the table
J2_DT, J2_J2, J2_RE, J2_K = 0, 1, 2, 3
J2_SLOTS = 4
#: rows of ``System.j2_ws`` (written by :func:`frame`): R, V, A, J (ECI), the axes X, Y, Z (ECI
#: unit vectors), (r, h, 0), omega = (wx, 0, wz), omega' (LVLH), g(R) - R'' (LVLH)
WS_R, WS_V, WS_A, WS_J, WS_X, WS_Y, WS_Z, WS_RH, WS_W, WS_WD, WS_RES = range(11)
WS_ROWS = 11


@kernel
def accel_j2(x, y, z, mu, j2, re):
    """The J2 part of gravity at the ECI point (x, y, z) (m), m/s^2 (the pole along z):
    -grad of mu J2 re^2 (3 z^2 / r^2 - 1) / (2 r^3)."""
    r2 = x * x + y * y + z * z
    w = z * z / r2
    k = -1.5 * mu * j2 * re * re / (r2 * r2 * math.sqrt(r2))
    return k * x * (1.0 - 5.0 * w), k * y * (1.0 - 5.0 * w), k * z * (3.0 - 5.0 * w)


@kernel
def potential_j2(x, y, z, mu, j2, re):
    """The J2 part of the gravitational potential at (x, y, z) (m), J/kg (``accel_j2`` = -grad)."""
    r2 = x * x + y * y + z * z
    return 0.5 * mu * j2 * re * re * (3.0 * z * z / r2 - 1.0) / (r2 * math.sqrt(r2))


@kernel
def gravity_and_jerk(p, v, mu, j2, re, a, jk):
    """Central + J2 gravity a (m/s^2) at the ECI point p and its rate of change jk = (grad g) v
    (m/s^3) along the velocity v, into ``a`` and ``jk`` (3,)."""
    x, y, z = p[0], p[1], p[2]
    r2 = x * x + y * y + z * z
    r = math.sqrt(r2)
    rv = x * v[0] + y * v[1] + z * v[2]
    c = -mu / (r2 * r)
    ax, ay, az = accel_j2(x, y, z, mu, j2, re)
    w = z * z / r2
    wd = 2.0 * z * v[2] / r2 - 2.0 * z * z * rv / (r2 * r2)
    k = -1.5 * mu * j2 * re * re / (r2 * r2 * r)
    kd = -5.0 * k * rv / r2  # d/dt of k ~ r^-5
    f = (1.0 - 5.0 * w, 1.0 - 5.0 * w, 3.0 - 5.0 * w)
    for i in range(3):
        a[i] = c * p[i] + (ax, ay, az)[i]
        jk[i] = c * v[i] - 3.0 * c * p[i] * rv / r2 + kd * p[i] * f[i] + k * (v[i] * f[i] - 5.0 * p[i] * wd)


@kernel
def _cross(a, b):
    return a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]


@kernel
def frame(t, tab, par, mu, ws):
    """The origin's motion and the LVLH frame at t (s) from the table into ``ws`` (rows ``WS_*``)."""
    dt = par[J2_DT]
    K = int(par[J2_K])
    i = min(max(int(math.floor(t / dt)), 0), K - 1)  # beyond the table's ends: its end polynomials
    s = t / dt - i
    for c in range(3):  # Horner for the polynomial and its first three derivatives in s
        q = tab[i, c]
        p0 = q[7]
        p1 = 0.0
        p2 = 0.0
        p3 = 0.0
        for j in range(6, 0, -1):
            p3 = p3 * s + p2  # P'''/6, P''/2, P', P
            p2 = p2 * s + p1
            p1 = p1 * s + p0
            p0 = p0 * s + q[j]
        p3 = p3 * s + p2  # the last step with the low part q[8] of R(t_i) in place of q[0] ...
        p2 = p2 * s + p1
        p1 = p1 * s + p0
        p0 = p0 * s + q[8]
        ws[WS_R, c] = q[0] + p0  # ... then its high part: the small terms summed first
        ws[WS_V, c] = p1 / dt
        ws[WS_A, c] = 2.0 * p2 / (dt * dt)
        ws[WS_J, c] = 6.0 * p3 / (dt * dt * dt)
    R, V, A, J = ws[WS_R], ws[WS_V], ws[WS_A], ws[WS_J]
    r = math.sqrt(R[0] * R[0] + R[1] * R[1] + R[2] * R[2])
    hx, hy, hz = _cross(R, V)
    h = math.sqrt(hx * hx + hy * hy + hz * hz)
    for c in range(3):
        ws[WS_X, c] = R[c] / r
    ws[WS_Z, 0], ws[WS_Z, 1], ws[WS_Z, 2] = hx / h, hy / h, hz / h
    X, Z = ws[WS_X], ws[WS_Z]
    ws[WS_Y, 0], ws[WS_Y, 1], ws[WS_Y, 2] = _cross(Z, X)
    # omega and its rate from R, R', R'', R''': H' = R x A, h' = H'.Z, Z' = (H' - Z h') / h
    rax, ray, raz = _cross(R, A)
    hd = rax * Z[0] + ray * Z[1] + raz * Z[2]
    rd = (R[0] * V[0] + R[1] * V[1] + R[2] * V[2]) / r
    az = A[0] * Z[0] + A[1] * Z[1] + A[2] * Z[2]
    zd0, zd1, zd2 = (rax - Z[0] * hd) / h, (ray - Z[1] * hd) / h, (raz - Z[2] * hd) / h
    azd = J[0] * Z[0] + J[1] * Z[1] + J[2] * Z[2] + A[0] * zd0 + A[1] * zd1 + A[2] * zd2
    wx = r * az / h
    wz = h / (r * r)
    ws[WS_RH, 0], ws[WS_RH, 1], ws[WS_RH, 2] = r, h, 0.0
    ws[WS_W, 0], ws[WS_W, 1], ws[WS_W, 2] = wx, 0.0, wz
    ws[WS_WD, 0] = rd * az / h + r * azd / h - r * az * hd / (h * h)
    ws[WS_WD, 1] = 0.0
    ws[WS_WD, 2] = hd / (r * r) - 2.0 * h * rd / (r * r * r)
    # g(R) - R'' in LVLH: the polynomial's residual as a free orbit, the same for every body
    gx, gy, gz = accel_j2(R[0], R[1], R[2], mu, par[J2_J2], par[J2_RE])
    c = -mu / (r * r * r)
    ex, ey, ez = c * R[0] + gx - A[0], c * R[1] + gy - A[1], c * R[2] + gz - A[2]
    for row, col in ((WS_X, 0), (WS_Y, 1), (WS_Z, 2)):
        ws[WS_RES, col] = ex * ws[row, 0] + ey * ws[row, 1] + ez * ws[row, 2]


@kernel
def frames(ts, tab, par, mu, out):
    """:func:`frame` at every time of ``ts`` (s) into ``out`` (n, WS_ROWS, 3)."""
    for i in range(ts.shape[0]):
        frame(ts[i], tab, par, mu, out[i])


@kernel
def applied(t, pos, vel, sys, out):
    """Accelerations (M, 3) in the LVLH frame of the J2 reference orbit, m/s^2: gravity (central
    + J2) minus the origin's acceleration, and the frame's inertial terms (module docstring)."""
    ws = sys.j2_ws
    par = sys.j2_par
    mu = sys.mu
    frame(t, sys.j2_tab, par, mu, ws)
    j2, re = par[J2_J2], par[J2_RE]
    R, EX, EY, EZ = ws[WS_R], ws[WS_X], ws[WS_Y], ws[WS_Z]
    r = ws[WS_RH, 0]
    wx, wz = ws[WS_W, 0], ws[WS_W, 2]
    wxd, wzd = ws[WS_WD, 0], ws[WS_WD, 2]
    w2 = wx * wx + wz * wz
    jx0, jy0, jz0 = accel_j2(R[0], R[1], R[2], mu, j2, re)
    res = ws[WS_RES]
    for i in range(pos.shape[0]):
        X, Y, Z = pos[i, 0], pos[i, 1], pos[i, 2]
        vx, vy, vz = vel[i, 0], vel[i, 1], vel[i, 2]
        gx, gy, gz = exact_difference3(X, Y, Z, mu, r)
        px = R[0] + EX[0] * X + EY[0] * Y + EZ[0] * Z
        py = R[1] + EX[1] * X + EY[1] * Y + EZ[1] * Z
        pz = R[2] + EX[2] * X + EY[2] * Y + EZ[2] * Z
        jx, jy, jz = accel_j2(px, py, pz, mu, j2, re)
        dx, dy, dz = jx - jx0, jy - jy0, jz - jz0
        wr = wx * X + wz * Z  # omega . rho
        # -2 omega x v - omega' x rho - omega x (omega x rho), omega = (wx, 0, wz)
        out[i, 0] = (gx + dx * EX[0] + dy * EX[1] + dz * EX[2] + res[0]
                     + 2.0 * wz * vy + wzd * Y - (wx * wr - w2 * X))
        out[i, 1] = (gy + dx * EY[0] + dy * EY[1] + dz * EY[2] + res[1]
                     - 2.0 * (wz * vx - wx * vz) - (wzd * X - wxd * Z) + w2 * Y)
        out[i, 2] = (gz + dx * EZ[0] + dy * EZ[1] + dz * EZ[2] + res[2]
                     - 2.0 * wx * vy - wxd * Y - (wz * wr - w2 * Z))
