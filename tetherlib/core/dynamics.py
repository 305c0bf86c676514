"""The equations of motion of a tether model, behind one set of entry points.

Every integrator and diagnostic calls these, never a model's kernels directly, so a new tether
model is one kernel module plus a branch here:

- ``rhs(t, Y, F, k, sys)``: time derivative of the state;
- ``residual(Y, k, sys)``: largest constraint violation, m;
- ``restore(Y, k, sys, tol)``: project the state back onto the constraints;
- ``tensions(t, Y, k, sys, out)``: string tensions, N;
- ``drive_forces(ts, Ys, ks, sys, force, friction)``: the crawler's drive and friction forces, N;
- ``string_coordinate(p_prev, p_next, c, sys, k)``: where the crawler is along its string, m.
"""
from __future__ import annotations

import math

import numpy as np

from . import drive, elastic, elastic_drive, rigid, rigid_drive
from .geometry import diff3, z_of
from .jit import allocating_kernel, kernel
from .monitor import MODE_CAPTURE, MODE_TAUT
from .system import ACC_AIR, ACC_DISSIPATED, ACC_FRAME, DRIVE_NONE, DRIVE_SPEED, TETHER_ELASTIC, TETHER_SLACK


@kernel
def _rigid_accel(t, pos, vel, k, sys, acc):
    # the free crawler keeps the rigid chain's own solve: its numbers stay bit-identical
    if sys.drive == DRIVE_NONE or k == 0:
        rigid.accel(t, pos, vel, k, sys, acc)
    else:
        rigid_drive.accel(t, pos, vel, k, sys, acc)


@kernel
def rhs(t, Y, F, k, sys):
    """Time derivative of the state Y (shape (2M + n_acc, D), D = 2 or 3) at time t (s) into F; a
    crawler captured at joint J (``sys.capture``) moves with particle J: its row copies J's."""
    _rhs(t, Y, F, k, sys)
    M = sys.minv.shape[0]
    if sys.env and F.shape[0] > 2 * M + ACC_AIR[0]:  # the powers ``environment.applied`` left
        # (a bare (2M, D) state gets the motion only)
        F[2 * M + ACC_AIR[0], ACC_AIR[1]] = sys.env_pw[0]
        F[2 * M + ACC_FRAME[0], ACC_FRAME[1]] = sys.env_pw[1]
    J = sys.capture[0]
    if J >= 0:
        for c in range(Y.shape[1]):
            F[M + M - 1, c] = F[M + J, c]


@kernel
def _rhs(t, Y, F, k, sys):
    if sys.tether == TETHER_ELASTIC:
        M = sys.minv.shape[0]
        _velocities(Y, F, M)
        if sys.drive == DRIVE_NONE or k == 0:
            power = elastic.accel(t, Y[:M], Y[M:2 * M], k, sys, F[M:2 * M])
        else:
            power = elastic_drive.accel(t, Y[:M], Y[M:2 * M], k, sys, F[M:2 * M])
        if F.shape[0] > 2 * M + ACC_DISSIPATED[0]:  # the power dissipated in the strings
            F[2 * M + ACC_DISSIPATED[0], ACC_DISSIPATED[1]] = power
        if sys.drive != DRIVE_NONE:  # (without a crawler on a string, the clock alone)
            drive.accumulate(Y, F, k, sys)
        return
    M = sys.minv.shape[0]
    _velocities(Y, F, M)
    if sys.drive == DRIVE_NONE or k == 0:  # (as _rigid_accel, one call less on the hot path)
        rigid.accel(t, Y[:M], Y[M:2 * M], k, sys, F[M:2 * M])
        if sys.drive != DRIVE_NONE:
            drive.accumulate(Y, F, k, sys)
        return
    rigid_drive.accel(t, Y[:M], Y[M:2 * M], k, sys, F[M:2 * M])
    drive.accumulate(Y, F, k, sys)


@kernel
def _velocities(Y, F, M):
    # dq/dt = v, and zero rates for the accumulator rows; explicit loops: numba's slice
    # assignment costs as much as the rest of the wrapper at N ~ 100
    for i in range(M):
        for c in range(Y.shape[1]):
            F[i, c] = Y[M + i, c]
    for i in range(2 * M, F.shape[0]):
        for c in range(Y.shape[1]):
            F[i, c] = 0.0


@kernel
def string_coordinate(p0x, p0y, p1x, p1y, cx, cy, sys, k):
    """:func:`string_coordinate3` in the orbit plane (Z = 0), m."""
    return string_coordinate3(p0x, p0y, 0.0, p1x, p1y, 0.0, cx, cy, 0.0, sys, k)


@kernel
def string_coordinate3(p0x, p0y, p0z, p1x, p1y, p1z, cx, cy, cz, sys, k):
    """Position of the crawler along its string k from the string's first particle p0 to p1, m.

    Rigid: the projection of c - p0 on the string (its length is Lc). Elastic, and a slack
    string of the slack tether: the material coordinate Lc (w . d) / |d|^2, metres of tether
    (unstretched), so that the joints are at 0 and Lc however long the chord is; on a taut string
    of the slack tether both are the same, and the rigid one is used (its numbers are the rigid
    model's).
    """
    dx = p1x - p0x
    dy = p1y - p0y
    dz = p1z - p0z
    wd = (cx - p0x) * dx + (cy - p0y) * dy + (cz - p0z) * dz
    if sys.tether == TETHER_ELASTIC or (sys.tether == TETHER_SLACK and sys.taut[k - 1] == 0.0):
        return sys.Lc * wd / (dx * dx + dy * dy + dz * dz)
    return wd / math.sqrt(dx * dx + dy * dy + dz * dz)


@kernel
def crawler_sigma(pos, k, sys):
    """``string_coordinate3`` of the crawler on string k for the positions ``pos`` (M, D), m."""
    N = sys.minv.shape[0] - 1
    return string_coordinate3(pos[k - 1, 0], pos[k - 1, 1], z_of(pos, k - 1), pos[k, 0], pos[k, 1], z_of(pos, k),
                              pos[N, 0], pos[N, 1], z_of(pos, N), sys, k)


@kernel
def residual(Y, k, sys):
    """Largest constraint violation of the positions in Y, m."""
    if sys.tether == TETHER_ELASTIC:
        if sys.drive == DRIVE_SPEED and drive.has_clock(Y, sys):
            return elastic_drive.residual(drive.clock(Y, sys), Y[:sys.minv.shape[0]], k, sys)
        return elastic.residual(Y[:sys.minv.shape[0]], k)
    if sys.drive == DRIVE_SPEED and drive.has_clock(Y, sys):
        return rigid_drive.residual(drive.clock(Y, sys), Y[:sys.minv.shape[0]], k, sys)
    if sys.tether == TETHER_SLACK:
        return rigid.chain_residual(Y[:sys.minv.shape[0]], k, sys)
    return rigid.residual(Y[:sys.minv.shape[0]], k, sys.Lc)


@kernel
def sync_capture(Y, sys):
    """A captured crawler (``sys.capture``) is where particle J is and moves with it: its rows
    set to J's after anything that changed J's alone (a projection, an impulse)."""
    J = sys.capture[0]
    if J >= 0:
        M = sys.minv.shape[0]
        for c in range(Y.shape[1]):
            Y[M - 1, c] = Y[J, c]
            Y[2 * M - 1, c] = Y[M + J, c]


@kernel
def restore(Y, k, sys, tol):
    """Project positions (Newton, up to 5 iterations) and velocities back onto the constraints
    (a captured crawler kept on its joint); returns the positions' residual after it, m."""
    r = _restore(Y, k, sys, tol)
    sync_capture(Y, sys)
    return r


@kernel
def _restore(Y, k, sys, tol):
    M = sys.minv.shape[0]
    if sys.tether == TETHER_ELASTIC:
        if sys.drive == DRIVE_SPEED and drive.has_clock(Y, sys):
            return elastic_drive.restore(Y[:M], Y[M:2 * M], k, sys, drive.clock(Y, sys), tol, 5)
        return elastic.restore(Y[:M], Y[M:2 * M], k, sys, tol, 5)
    if sys.drive == DRIVE_SPEED and drive.has_clock(Y, sys):
        t = drive.clock(Y, sys)
        r = rigid_drive.project_positions(Y[:M], k, sys, t, tol, 5)
        rigid_drive.project_velocities(Y[:M], Y[M:2 * M], k, sys, t)
        return r
    r = rigid.project_positions(Y[:M], k, sys, tol, 5)
    rigid.project_velocities(Y[:M], Y[M:2 * M], k, sys)
    return r


@kernel
def tensions(t, Y, k, sys, acc, out):
    """String tensions (N-1,) of state Y into ``out``, N; ``acc`` is (M, D) scratch."""
    M = sys.minv.shape[0]
    if sys.tether == TETHER_ELASTIC:
        elastic.tensions(Y, sys, out)
        return
    pos = Y[:M]
    _rigid_accel(t, pos, Y[M:2 * M], k, sys, acc)
    for j in range(1, M - 1):
        dx, dy, dz = diff3(pos, j, j - 1)
        out[j - 1] = -sys.lam[j - 1] * math.sqrt(dx * dx + dy * dy + dz * dz)


@kernel
def _set_modes(sys, modes, i):
    # the mode of sample i (``monitor.write_mode`` rows): the capture and the string modes
    J = sys.capture[0]
    if J >= 0:
        sys.minv[J] = 1.0 / sys.m[J]
    J = int(modes[i, MODE_CAPTURE])
    sys.capture[0] = J
    if J >= 0:
        sys.minv[J] = 1.0 / (sys.m[J] + sys.m[sys.m.shape[0] - 1])
    for j in range(modes.shape[1] - MODE_TAUT):
        sys.taut[j] = modes[i, MODE_TAUT + j]


@allocating_kernel
def diagnose(ts, Ys, ks, sys, tension, sigma, res, modes):
    """Per stored sample (times ``ts``, s): string tensions (N), the crawler's sigma on its
    string (m; NaN without a crawler) and the constraint residual (m); ``modes`` the run's mode
    of each sample (rows of ``tetherlib.core.monitor.write_mode``: capture, string modes)."""
    M = sys.minv.shape[0]
    acc = np.zeros((M, Ys.shape[2]))
    for i in range(Ys.shape[0]):
        _set_modes(sys, modes, i)
        k = ks[i]
        tensions(ts[i], Ys[i], k, sys, acc, tension[i])
        sigma[i] = crawler_sigma(Ys[i, :M], k, sys) if k > 0 else np.nan
        res[i] = residual(Ys[i], k, sys)
        if sys.drive == DRIVE_SPEED and k > 0:  # the stored states have no clock: ts[i] is it
            res[i] = max(res[i], drive.speed_residual(ts[i], Ys[i, :M], k, sys))


@allocating_kernel
def drive_forces(ts, Ys, ks, sys, force, friction, modes):
    """Per stored sample: the drive's force and the friction force on the crawler along its
    string (N; > 0 toward the subsatellite; 0 without a drive or a crawler); ``modes`` as in
    ``diagnose``."""
    M = sys.minv.shape[0]
    acc = np.zeros((M, Ys.shape[2]))
    for i in range(Ys.shape[0]):
        _set_modes(sys, modes, i)
        force[i] = friction[i] = 0.0
        if sys.drive == DRIVE_NONE or ks[i] == 0:
            continue
        if sys.tether == TETHER_ELASTIC:
            elastic_drive.accel(ts[i], Ys[i, :M], Ys[i, M:2 * M], ks[i], sys, acc)
        else:
            rigid_drive.accel(ts[i], Ys[i, :M], Ys[i, M:2 * M], ks[i], sys, acc)
        force[i] = sys.lam[drive.force_slot(sys)]
        friction[i] = sys.lam[drive.force_slot(sys) + 1]
