"""The driven crawler on the elastic tether: the drive's rows beside the crawler's own constraint.

On the elastic tether only the crawler is constrained (on the chord of its string: psi, one row
in the plane, two in 3D, ``docs/model.md`` 15.4), so the drive adds at most one row: the speed
drive's chi = w . d - u_p(t) |d|^2 (``core.drive``), which fixes the crawler's material
coordinate; the force drive adds no row but the thrust and friction pairs (``drive.add_pair``),
the Coulomb part consistent with the normal force it causes (``drive.coulomb``, ``coulomb2``).
Every row acts on the three bodies c, p_k and p_{k-1}, so every solve is a D x D (speed) or
(D - 1) x (D - 1) (force) system; the strings' pulls are those of ``core.elastic``. Integrated by
DOP853 (the drive's clock and powers in the accumulator rows, as on the rigid tether).
"""
from __future__ import annotations

import math

from . import drive, elastic
from .environment import applied_accel
from .geometry import add_row, crawler_axes, crawler_row, crawler_row_gamma, crawler_row_value, row_corner, row_times
from .jit import kernel
from .system import DRIVE_SPEED


@kernel
def _pair_response(pos, k, sys, g):
    """g . (accelerations of a unit tangential pair): how a pair moves the row g, 1/kg."""
    N = pos.shape[0] - 1
    minv = sys.minv
    u, ex, ey, ez, _ = drive.chord(pos, k, N)
    return (minv[N] * (g[0] * ex + g[1] * ey + g[2] * ez) - minv[k] * u * (g[3] * ex + g[4] * ey + g[5] * ez)
            - minv[k - 1] * (1.0 - u) * (g[6] * ex + g[7] * ey + g[8] * ez))


@kernel
def _rows(pos, k, N):
    a = crawler_axes(pos, k)
    g1 = crawler_row(pos, k, N, a[0], a[1], a[2])
    g2 = crawler_row(pos, k, N, a[3], a[4], a[5]) if pos.shape[1] == 3 else g1
    return a, g1, g2


@kernel
def _solve_driven(minv, k, N, g1, g2, g, r1, r2, rd, three):
    """The crawler rows and the speed row: [[C, c_d], [c_d^T, c_dd]] [l; l_d] = [r; r_d]. In the
    plane today's 2x2 formula; in 3D the crawler's 2x2 block bordered by the drive's row."""
    c11 = row_corner(minv, k, N, g1, g1)
    c1d = row_corner(minv, k, N, g1, g)
    cdd = row_corner(minv, k, N, g, g)
    if not three:
        det = c11 * cdd - c1d * c1d
        return (r1 * cdd - rd * c1d) / det, 0.0, (c11 * rd - c1d * r1) / det
    c12 = row_corner(minv, k, N, g1, g2)
    c22 = row_corner(minv, k, N, g2, g2)
    c2d = row_corner(minv, k, N, g2, g)
    if c12 == 0.0 and c2d == 0.0:  # psi_2 decoupled (a planar state): the planar formula, bit for bit
        det = c11 * cdd - c1d * c1d
        return (r1 * cdd - rd * c1d) / det, r2 / c22, (c11 * rd - c1d * r1) / det
    z1, z2 = elastic._solve_rows(c11, c12, c22, r1, r2, True)
    y1, y2 = elastic._solve_rows(c11, c12, c22, c1d, c2d, True)
    ld = (rd - c1d * z1 - c2d * z2) / (cdd - c1d * y1 - c2d * y2)
    return z1 - ld * y1, z2 - ld * y2, ld


@kernel
def _solve2(c11, c12, c22, r1, r2):
    # the crawler's two rows; decoupled (c12 = 0: a planar state) as the plane's 1x1, bit for bit
    if c12 == 0.0:
        return r1 / c11, r2 / c22
    return elastic._solve_rows(c11, c12, c22, r1, r2, True)


@kernel
def _add(minv, k, N, g1, g2, g, l1, l2, ld, out, three):
    add_row(minv, k, N, g1, l1, out)
    if three:
        add_row(minv, k, N, g2, l2, out)
    add_row(minv, k, N, g, ld, out)


@kernel
def accel(t, pos, vel, k, sys, acc):
    """Accelerations of the driven elastic system (crawler on string k > 0; positions (M, D))
    into ``acc``; returns the strings' dissipated power (W). ``sys.lam[N-1]`` (and ``[N]`` in
    3D) gets the crawler's multipliers, the last two slots (``drive.force_slot``) the drive and
    friction forces along the string (N)."""
    N = pos.shape[0] - 1
    three = pos.shape[1] == 3
    minv, lam = sys.minv, sys.lam
    fs = drive.force_slot(sys)
    applied_accel(t, pos, vel, sys, acc)
    power = elastic.string_forces(pos, vel, sys, acc, sys.lam[:0].reshape((0, 2)), sys.lam[:0])
    a, g1, g2 = _rows(pos, k, N)
    if sys.drive == DRIVE_SPEED:
        u_p, du, ddu = drive.string_target(t, k, sys)
        g = drive.speed_gradients(pos, k, N, u_p)
        r1 = crawler_row_gamma(vel, k, N, a[0], a[1], a[2]) - row_times(k, N, g1, acc)
        r2 = crawler_row_gamma(vel, k, N, a[3], a[4], a[5]) - row_times(k, N, g2, acc) if three else 0.0
        rd = drive.speed_gamma(pos, vel, k, N, u_p, du, ddu) - row_times(k, N, g, acc)
        l1, l2, ld = _solve_driven(minv, k, N, g1, g2, g, r1, r2, rd, three)
        _add(minv, k, N, g1, g2, g, l1, l2, ld, acc, three)
        lam[N - 1] = l1
        if three:
            lam[N] = l2
        lam[fs] = ld * math.sqrt(g[0] * g[0] + g[1] * g[1] + g[2] * g[2])  # the gradient on c is d: along e, |d|
        lam[fs + 1] = 0.0
        return power
    f_thrust, f_visc = drive.known_forces(pos, vel, k, sys)
    drive.add_pair(pos, k, sys, f_thrust + f_visc, acc)
    c11 = row_corner(minv, k, N, g1, g1)
    r1 = crawler_row_gamma(vel, k, N, a[0], a[1], a[2]) - row_times(k, N, g1, acc)
    if three:
        c12, c22 = row_corner(minv, k, N, g1, g2), row_corner(minv, k, N, g2, g2)
        r2 = crawler_row_gamma(vel, k, N, a[3], a[4], a[5]) - row_times(k, N, g2, acc)
        l1, l2 = _solve2(c11, c12, c22, r1, r2)
    else:
        l1, l2 = r1 / c11, 0.0
    f_c = 0.0
    if sys.drive_par[drive.PAR_MU] > 0.0:
        _, _, _, _, ell = drive.chord(pos, k, N)
        sdot = drive.slip_speed(pos, vel, k, N)
        if three:
            b1, b2 = _solve2(c11, c12, c22, -_pair_response(pos, k, sys, g1), -_pair_response(pos, k, sys, g2))
            f_c = drive.coulomb2(l1, l2, b1, b2, ell, sdot, sys.drive_par)
        else:
            b1, b2 = -_pair_response(pos, k, sys, g1) / c11, 0.0
            f_c = drive.coulomb(l1, b1, ell, sdot, sys.drive_par)
        drive.add_pair(pos, k, sys, f_c, acc)  # NaN included: it stops the integration
        l1 += b1 * f_c
        l2 += b2 * f_c
    add_row(minv, k, N, g1, l1, acc)
    lam[N - 1] = l1
    if three:
        add_row(minv, k, N, g2, l2, acc)
        lam[N] = l2
    lam[fs] = f_thrust
    lam[fs + 1] = f_visc + f_c
    return power


@kernel
def residual(t, pos, k, sys):
    """Distance of the crawler from its chord and, with the speed drive, from its prescribed
    place along the string, m."""
    r = elastic.residual(pos, k)
    if sys.drive == DRIVE_SPEED and k > 0:
        r = max(r, drive.speed_residual(t, pos, k, sys))
    return r


@kernel
def restore(pos, vel, k, sys, t, tol, max_iter):
    """Mass-weighted projection onto the crawler rows and chi = 0 (positions, Newton; the rows'
    axes those of each iterate) and onto their rates (velocities; chi's rate is the prescribed
    one), in place; returns the residual, m."""
    if sys.drive != DRIVE_SPEED or k == 0:
        return elastic.restore(pos, vel, k, sys, tol, max_iter)
    N = pos.shape[0] - 1
    three = pos.shape[1] == 3
    minv = sys.minv
    u_p, du, _ = drive.string_target(t, k, sys)
    for _ in range(max_iter):
        if residual(t, pos, k, sys) <= tol:
            break
        a, g1, g2 = _rows(pos, k, N)
        g = drive.speed_gradients(pos, k, N, u_p)
        r1 = -crawler_row_value(pos, k, N, a[0], a[1], a[2])
        r2 = -crawler_row_value(pos, k, N, a[3], a[4], a[5]) if three else 0.0
        l1, l2, ld = _solve_driven(minv, k, N, g1, g2, g, r1, r2, -drive.speed_value(pos, k, N, u_p), three)
        _add(minv, k, N, g1, g2, g, l1, l2, ld, pos, three)
    a, g1, g2 = _rows(pos, k, N)
    g = drive.speed_gradients(pos, k, N, u_p)
    r2 = -row_times(k, N, g2, vel) if three else 0.0
    rd = drive.speed_velocity_target(pos, k, N, du) - row_times(k, N, g, vel)
    l1, l2, ld = _solve_driven(minv, k, N, g1, g2, g, -row_times(k, N, g1, vel), r2, rd, three)
    _add(minv, k, N, g1, g2, g, l1, l2, ld, vel, three)
    return residual(t, pos, k, sys)
