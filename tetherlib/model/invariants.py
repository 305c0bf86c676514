"""Invariants and frame changes on stored states (vectorised numpy; no model state).

States are arrays ``Y`` of shape (..., 2M, D) in the Hill frame of the reference orbit (see
``tetherlib.core.system``), D = 2 (X, Y: the orbit plane) or 3 (X, Y, Z: Z the orbit normal,
``docs/model.md`` 15.1; a planar array is the 3D one with Z = 0, and gives the planar numbers bit
for bit); ``m`` holds the M masses (crawler last; 0 where there is no crawler).
Energies are given relative to the constant sum(m) * (V0^2/2 - mu/R0) of the reference orbit,
angular momenta relative to sum(m) * n * R0^2, so that the ~1e8 J orbital energy does not bury
the ~1 J of the tether's motion; both offsets are constants, so drifts are unaffected.
"""
from __future__ import annotations

import math

import numpy as np


def _split(Y: np.ndarray, m: np.ndarray):
    M = m.shape[0]
    return Y[..., :M, 0], Y[..., :M, 1], Y[..., M:, 0], Y[..., M:, 1]


def _split_z(Y: np.ndarray, m: np.ndarray):
    """The Z positions and velocities (..., M) of the states, zeros for planar ones."""
    M = m.shape[0]
    if Y.shape[-1] == 3:
        return Y[..., :M, 2], Y[..., M:2 * M, 2]
    zero = np.zeros(Y.shape[:-2] + (M,))
    return zero, zero


def kinetic_energy(Y: np.ndarray, m: np.ndarray, n: float, R0: float) -> np.ndarray:
    """Inertial kinetic energy minus sum(m) V0^2 / 2, J."""
    X, Yp, vX, vY = _split(Y, m)
    # inertial velocity in rotating axes: V_ref + v + n z x r, V_ref = (0, n R0); the frame adds
    # nothing along Z (it turns about Z)
    wx = vX - n * Yp
    wy = vY + n * X
    w2 = wx * wx + wy * wy
    if Y.shape[-1] == 3:
        w2 = w2 + Y[..., m.shape[0]:2 * m.shape[0], 2] ** 2
    return np.sum(m * (n * R0 * wy + 0.5 * w2), axis=-1)


def potential_energy(Y: np.ndarray, m: np.ndarray, mu: float, R0: float) -> np.ndarray:
    """Exact point-mass gravitational potential energy minus -sum(m) mu / R0, J."""
    X, Yp, _, _ = _split(Y, m)
    if Y.shape[-1] == 3:
        Z = Y[..., :m.shape[0], 2]
        r = np.sqrt((R0 + X) ** 2 + Yp * Yp + Z * Z)
        dr = -(2.0 * R0 * X + X * X + Yp * Yp + Z * Z) / (R0 + r)  # R0 - r, without cancellation
    else:  # (the planar expressions as they were, bit for bit)
        r = np.hypot(R0 + X, Yp)
        dr = -(2.0 * R0 * X + X * X + Yp * Yp) / (R0 + r)
    return np.sum(-mu * m * dr / (r * R0), axis=-1)


def energy(Y: np.ndarray, m: np.ndarray, n: float, mu: float, R0: float) -> np.ndarray:
    """Total energy (kinetic + exact gravitational) relative to the reference orbit's, J."""
    return kinetic_energy(Y, m, n, R0) + potential_energy(Y, m, mu, R0)


def angular_momentum(Y: np.ndarray, m: np.ndarray, n: float, R0: float) -> np.ndarray:
    """Angular momentum about the Earth's centre along the orbit normal Z, minus sum(m) n R0^2,
    kg m^2/s (the Z component of :func:`angular_momentum_vector`)."""
    X, Yp, vX, vY = _split(Y, m)
    wx = vX - n * Yp
    wy = vY + n * X
    return np.sum(m * (R0 * (vY + 2.0 * n * X) + X * wy - Yp * wx), axis=-1)


def angular_momentum_vector(Y: np.ndarray, m: np.ndarray, n: float, R0: float,
                            t: np.ndarray | float | None = None) -> np.ndarray:
    """Angular momentum about the Earth's centre, (..., 3), its Z component minus sum(m) n R0^2 as
    :func:`angular_momentum`, kg m^2/s: in the rotating axes (X, Y, Z), or, given the times ``t``
    (s) of the states, in the inertial axes of :func:`to_inertial` (the frame turns by n t about Z).

    sum m R x V with R = (R0 + X, Y, Z) and the inertial velocity V = (vX - n Y, n R0 + vY + n X, vZ).
    With exact gravity the inertial vector is an invariant of the free rigid tether (the field is
    central): its in-plane components, zero for a planar state, turn at -n in the rotating axes."""
    X, Yp, vX, vY = _split(Y, m)
    Z, vZ = _split_z(Y, m)
    wx = vX - n * Yp
    Vy = n * R0 + vY + n * X
    Lx = np.sum(m * (Yp * vZ - Z * Vy), axis=-1)
    Ly = np.sum(m * (Z * wx - (R0 + X) * vZ), axis=-1)
    if t is not None:
        th = n * np.asarray(t, dtype=float)
        c, s = np.cos(th), np.sin(th)
        Lx, Ly = c * Lx - s * Ly, s * Lx + c * Ly
    return np.stack([Lx, Ly, angular_momentum(Y, m, n, R0)], axis=-1)


def linear_momentum(Y: np.ndarray, m: np.ndarray, n: float) -> np.ndarray:
    """Inertial linear momentum minus sum(m) V_ref, in rotating axes, kg m/s (shape (..., D))."""
    X, Yp, vX, vY = _split(Y, m)
    comps = [np.sum(m * (vX - n * Yp), axis=-1), np.sum(m * (vY + n * X), axis=-1)]
    if Y.shape[-1] == 3:
        comps.append(np.sum(m * _split_z(Y, m)[1], axis=-1))
    return np.stack(comps, axis=-1)


def string_lengths(Y: np.ndarray, n_particles: int) -> np.ndarray:
    """Length of every string (..., N-1) from the positions of the states Y, m."""
    p = Y[..., :n_particles, :]
    d = p[..., 1:, :] - p[..., :-1, :]
    if d.shape[-1] == 3:
        return np.sqrt(np.sum(d * d, axis=-1))
    return np.hypot(d[..., 0], d[..., 1])


def strain_energy(Y: np.ndarray, n_particles: int, Lc: float, EA: float) -> np.ndarray:
    """Elastic energy of tension-only strings, sum EA (l - Lc)^2 / (2 Lc) over stretched ones, J."""
    stretch = np.maximum(string_lengths(Y, n_particles) - Lc, 0.0)
    return 0.5 * EA / Lc * np.sum(stretch * stretch, axis=-1)


def jacobi_linear(Y: np.ndarray, m: np.ndarray, n: float) -> np.ndarray:
    """Jacobi integral of the Hill (Clohessy-Wiltshire) frame,
    sum m (|v|^2/2 - 3 n^2 X^2 / 2 + n^2 Z^2 / 2), J (``docs/model.md`` 15.2; Z = 0 in the plane)."""
    X, _, vX, vY = _split(Y, m)
    if Y.shape[-1] == 3:
        Z, vZ = _split_z(Y, m)
        return np.sum(m * (0.5 * (vX * vX + vY * vY + vZ * vZ) - 1.5 * n * n * X * X + 0.5 * n * n * Z * Z), axis=-1)
    return np.sum(m * (0.5 * (vX * vX + vY * vY) - 1.5 * n * n * X * X), axis=-1)


def centre_of_mass(Y: np.ndarray, m: np.ndarray) -> np.ndarray:
    """Centre of mass offset in the Hill frame, m (shape (..., D))."""
    M = m.shape[0]
    return np.einsum("...ic,i->...c", Y[..., :M, :], m) / m.sum()


def to_orbiting_frame(Y: np.ndarray, m: np.ndarray, R0: float) -> np.ndarray:
    """Positions in the paper's orbiting frame (``docs/model.md``, frames), m, shape (..., M, D).

    Origin at the system's centre of mass, x along the flight direction (local horizontal),
    z toward the Earth's centre. Component 0 is x, component 1 is z; for 3D states component 2
    is the cross-track offset along the orbit normal Z from the centre of mass (the frame turns
    about Z by the centre of mass' angle in the orbit plane).
    """
    M = m.shape[0]
    cm = centre_of_mass(Y, m)
    phi = np.arctan2(cm[..., 1], R0 + cm[..., 0])[..., None]
    rel = Y[..., :M, :] - cm[..., None, :]
    c, s = np.cos(phi), np.sin(phi)
    radial = c * rel[..., 0] + s * rel[..., 1]
    along = -s * rel[..., 0] + c * rel[..., 1]
    if Y.shape[-1] == 3:
        return np.stack([along, -radial, rel[..., 2]], axis=-1)
    return np.stack([along, -radial], axis=-1)


def to_inertial(Y: np.ndarray, t: np.ndarray, m: np.ndarray, n: float, R0: float, inclination: float = 0.0):
    """Positions and velocities in the Earth-centred inertial frame, m and m/s.

    The reference orbit starts on the inertial x axis at t = 0, its ascending node, moving toward
    +y; on the equator (``inclination`` 0, rad) its plane is the inertial x-y plane, so a 3D state's
    Z (and vZ) is the inertial z (and its rate); else that plane turned about x by the inclination.
    """
    t = np.atleast_1d(np.asarray(t, dtype=float))
    ref = np.column_stack([np.full(t.size, R0), np.zeros(t.size), np.full(t.size, n), np.zeros(t.size), n * t])
    pos, vel = to_inertial_orbit(Y.reshape((t.size,) + Y.shape[-2:]), m, ref, inclination)
    return pos.reshape(Y.shape[:-2] + pos.shape[-2:]), vel.reshape(Y.shape[:-2] + vel.shape[-2:])


# -- an eccentric reference orbit (``docs/model.md`` 16): the frame's radius r, rate r', angular
# rate nu' and angle nu at every sample, ``ref`` (n, 5) = (r, r', nu', nu'', nu) from
# ``tetherlib.core.environment.reference_states``; on a circular orbit each reduces to the
# function above it (r = R0, r' = 0, nu' = n)

def _ref(ref: np.ndarray):
    return ref[:, 0, None], ref[:, 1, None], ref[:, 2, None]


def energy_orbit(Y: np.ndarray, m: np.ndarray, mu: float, ref: np.ndarray) -> np.ndarray:
    """Inertial energy (kinetic + exact gravitational) minus sum(m) (-mu / 2a), J: conserved by
    the free tether in exact gravity; V_ref = (r', r nu') the reference orbit's velocity."""
    X, Yp, vX, vY = _split(Y, m)
    Z, vZ = _split_z(Y, m)
    r, rd, w = _ref(ref)
    wx = vX - w * Yp
    wy = vY + w * X
    kin = rd * wx + r * w * wy + 0.5 * (wx * wx + wy * wy + vZ * vZ)
    rb = np.sqrt((r + X) ** 2 + Yp * Yp + Z * Z)
    dr = -(2.0 * r * X + X * X + Yp * Yp + Z * Z) / (r + rb)  # r - rb, without cancellation
    return np.sum(m * (kin - mu * dr / (rb * r)), axis=-1)


def jacobi_orbit(Y: np.ndarray, m: np.ndarray, mu: float, ref: np.ndarray) -> np.ndarray:
    """The linear-gravity frame's Jacobi function sum m (|v|^2/2 - nu'^2 (X^2 + Y^2)/2 +
    mu (-2X^2 + Y^2 + Z^2) / (2 r^3)), J; not conserved on an eccentric orbit: its change is
    booked in ``frame_work``."""
    X, Yp, vX, vY = _split(Y, m)
    Z, vZ = _split_z(Y, m)
    r, _, w = _ref(ref)
    k1 = mu / r**3
    return np.sum(m * (0.5 * (vX * vX + vY * vY + vZ * vZ) - 0.5 * w * w * (X * X + Yp * Yp)
                       + 0.5 * k1 * (-2.0 * X * X + Yp * Yp + Z * Z)), axis=-1)


def angular_momentum_orbit(Y: np.ndarray, m: np.ndarray, ref: np.ndarray) -> np.ndarray:
    """Angular momentum about the Earth's centre along Z minus sum(m) r^2 nu' (the reference
    orbit's, a constant), kg m^2/s."""
    X, Yp, vX, vY = _split(Y, m)
    r, rd, w = _ref(ref)
    return np.sum(m * (r * (vY + 2.0 * w * X) + X * (vY + w * X) - Yp * (rd + vX - w * Yp)), axis=-1)


def to_inertial_orbit(Y: np.ndarray, m: np.ndarray, ref: np.ndarray, inclination: float = 0.0):
    """:func:`to_inertial` on an eccentric reference orbit: its perigee on the inertial x axis (the
    ascending node of an inclined orbit, ``inclination`` in rad: the plane turned about x), the
    frame's X axis at the true anomaly nu from it. An inclined orbit needs a 3D state."""
    if inclination != 0.0:
        if Y.shape[-1] != 3:
            raise ValueError(f"inclination={math.degrees(inclination)!r} deg: the inertial frame of an inclined "
                             "orbit needs a 3D state (3 columns)")
        pos, vel = to_inertial_orbit(Y, m, ref)
        ci, si = math.cos(inclination), math.sin(inclination)
        for a in (pos, vel):
            y, z = a[..., 1].copy(), a[..., 2].copy()
            a[..., 1], a[..., 2] = ci * y - si * z, si * y + ci * z
        return pos, vel
    M = m.shape[0]
    r, rd, w = _ref(ref)
    th = ref[:, 4, None]
    c, s = np.cos(th), np.sin(th)
    X = r + Y[..., :M, 0]
    Yp = Y[..., :M, 1]
    vx = rd + Y[..., M:2 * M, 0] - w * Yp
    vy = Y[..., M:2 * M, 1] + w * X
    pos = [c * X - s * Yp, s * X + c * Yp]
    vel = [c * vx - s * vy, s * vx + c * vy]
    if Y.shape[-1] == 3:
        pos.append(Y[..., :M, 2])
        vel.append(Y[..., M:2 * M, 2])
    return np.stack(pos, axis=-1), np.stack(vel, axis=-1)


# -- J2 on an inclined orbit (``docs/model.md`` 16.6): ``fr`` (n, WS_ROWS, 3) the frames of
# ``tetherlib.core.j2.frames`` at the samples (origin R, V in the inertial frame, the axes, omega)

def _j2_offsets(Y: np.ndarray, m: np.ndarray, fr: np.ndarray):
    """Inertial offsets of every body from the origin, rho_E (m) and u_E = C (omega x rho + rho')
    (m/s), (n, M, 3)."""
    from ..core import j2 as cj2
    M = m.shape[0]
    rho, vel = Y[:, :M, :], Y[:, M:2 * M, :]
    u = vel + np.cross(fr[:, None, cj2.WS_W, :], rho)
    axes = fr[:, cj2.WS_X:cj2.WS_Z + 1, :]  # axes[n, k] the inertial vector of LVLH axis k
    return np.einsum("nmk,nkc->nmc", rho, axes), np.einsum("nmk,nkc->nmc", u, axes)


def _potential_j2(p: np.ndarray, mu: float, j2: float, re: float) -> np.ndarray:
    r2 = np.sum(p * p, axis=-1)
    return 0.5 * mu * j2 * re * re * (3.0 * p[..., 2] ** 2 / r2 - 1.0) / (r2 * np.sqrt(r2))


def energy_j2(Y: np.ndarray, m: np.ndarray, mu: float, j2: float, re: float, fr: np.ndarray,
              e_o: np.ndarray) -> np.ndarray:
    """Inertial energy (kinetic + central + J2 potential) minus its value for all the mass at the
    origin at t = 0, J: conserved by the free tether (the J2 field is static in the inertial frame).

    sum m [E_o(t) - E_o(0) + V_o . u + |u|^2 / 2 + U(R + rho) - U(R)]: the origin's own energy
    change ``e_o`` (J/kg, ``tetherlib.model.j2_orbit.origin_invariants``; the table's polynomial
    keeps it to ~1e-13 relative, not exactly) is kept, so the sum is the bodies' energy; the
    central part of U(R + rho) - U(R) cancellation-free as in :func:`energy_orbit`."""
    from ..core import j2 as cj2
    R, V = fr[:, cj2.WS_R, :], fr[:, cj2.WS_V, :]
    r = fr[:, cj2.WS_RH, 0]
    rE, uE = _j2_offsets(Y, m, fr)
    M = m.shape[0]
    X, Yp, Z = Y[:, :M, 0], Y[:, :M, 1], Y[:, :M, 2]
    rc = r[:, None]
    rb = np.sqrt((rc + X) ** 2 + Yp * Yp + Z * Z)
    dr = -(2.0 * rc * X + X * X + Yp * Yp + Z * Z) / (rc + rb)  # r - rb
    du_j2 = _potential_j2(R[:, None, :] + rE, mu, j2, re) - _potential_j2(R, mu, j2, re)[:, None]
    body = (np.einsum("nc,nmc->nm", V, uE) + 0.5 * np.sum(uE * uE, axis=-1) - mu * dr / (rb * rc) + du_j2)
    return np.sum(m * (body + e_o[:, None]), axis=-1)


def angular_momentum_j2(Y: np.ndarray, m: np.ndarray, fr: np.ndarray, h_o: np.ndarray) -> np.ndarray:
    """Inertial angular momentum about the pole (z), minus its value for all the mass at the
    origin at t = 0, kg m^2/s: conserved by the free tether (the J2 field is axisymmetric);
    ``h_o`` the origin's own change (m^2/s, as ``e_o`` of :func:`energy_j2`)."""
    from ..core import j2 as cj2
    R, V = fr[:, cj2.WS_R, :], fr[:, cj2.WS_V, :]
    rE, uE = _j2_offsets(Y, m, fr)
    body = (R[:, None, 0] * uE[..., 1] - R[:, None, 1] * uE[..., 0] + rE[..., 0] * V[:, None, 1]
            - rE[..., 1] * V[:, None, 0] + rE[..., 0] * uE[..., 1] - rE[..., 1] * uE[..., 0])
    return np.sum(m * (body + h_o[:, None]), axis=-1)


def to_inertial_j2(Y: np.ndarray, m: np.ndarray, fr: np.ndarray):
    """Earth-centred inertial positions and velocities (n, M, 3), m and m/s, the pole along z."""
    from ..core import j2 as cj2
    rE, uE = _j2_offsets(Y, m, fr)
    return fr[:, None, cj2.WS_R, :] + rE, fr[:, None, cj2.WS_V, :] + uE
