"""The compiled system: everything a kernel needs about one tether, in one typed tuple.

A ``System`` is built from a ``TetherParams`` by ``tetherlib.model.system.build_system`` (the
only place where option strings become the integer codes below). Kernels take it instead of
rows of scalars, so a new string model or a new force on the crawler is a kernel module plus its
fields here, not a change of every signature. It is a ``NamedTuple``: numba passes it to
compiled functions as a typed tuple, and Python code reads its fields by name.

State layout shared by every kernel: ``Y`` of shape (2M, D), M = N + 1, in the Hill frame of the
reference circular orbit (origin on the reference orbit, X radially outward, Y along the
reference orbital velocity, axes rotating at the orbital rate n); D = 3 columns X, Y, Z (Z the
orbit normal, ``docs/model.md`` 15.1), or D = 2 for a planar array (the kernels converted to
three components read Z = 0 for it; the others are planar only, 15.9). Rows 0..N-1 are the positions
of tether particles 0 (mother) .. N-1 (subsatellite), row N the crawler, rows M..2M-1 the
velocities in the same order. ``k`` is the string carrying the crawler (1..N-1; 0: no crawler).
A model that does non-conservative work appends ``System.n_acc`` accumulator rows (2M..2M+n_acc-1)
whose time derivatives are powers, W: the integrator integrates them with the motion, so that
the energy balance closes to the integration tolerance (slots below).
"""
from __future__ import annotations

from typing import NamedTuple

import numpy as np

# gravity models
GRAV_EXACT = 0  #: point-Earth inverse-square gravity, as a cancellation-free difference
GRAV_LINEAR = 1  #: linearised gravity gradient (Hill / Clohessy-Wiltshire)

# joint-crossing maps
CROSS_ELASTIC = 0  #: internal impulse keeping kinetic energy and momentum
CROSS_PLASTIC = 1  #: the same impulse with the momentum-keeping, energy-losing speed
CROSS_PAPER = 2  #: the paper's Eqs. 14-15 as printed, then a projection

# tether models
TETHER_RIGID = 0  #: massless rigid strings (bilateral constraints)
TETHER_ELASTIC = 1  #: tension-only spring-damper strings
TETHER_SLACK = 2  #: inextensible strings that can go slack (unilateral constraints; ``core.slack``)

# the orbit and the air (``tetherlib.core.environment``): bits of ``System.env``
ENV_ORBIT = 1  #: an eccentric reference orbit (the frame's rate and radius change with time)
ENV_AIR = 2  #: air drag
ENV_J2 = 4  #: J2 on an inclined orbit: the LVLH frame of a J2 reference orbit (``tetherlib.core.j2``)

# accumulator slots (row offset from 2M, column): energies in J
ACC_ROWS = 2  #: accumulator rows a model with any of them appends
ACC_ROWS_ENV = 3  #: accumulator rows with an eccentric orbit or air (one more, ``ACC_AIR``)
ACC_AIR = (2, 0)  #: work done by drag (``tetherlib.core.environment``)
ACC_FRAME = (2, 1)  #: linear gravity, eccentric orbit: the Jacobi function's change through the frame
ACC_DISSIPATED = (0, 0)  #: energy dissipated inside the tether (string damping)
ACC_DRIVE_WORK = (0, 1)  #: work done by the crawler's drive on the system
ACC_FRICTION = (1, 0)  #: energy lost to friction between the crawler and the tether
ACC_CLOCK = (1, 1)  #: the time, s (rate 1): what a time-dependent constraint reads between steps

# crawler drives (``tetherlib.core.drive``)
DRIVE_NONE = 0  #: the paper's free crawler
DRIVE_SPEED = 1  #: prescribed arc length s(t): one more constraint, its multiplier the drive force
DRIVE_FORCE = 2  #: a thrust along the tether, with Coulomb and viscous friction


class System(NamedTuple):
    """Inputs of the compiled kernels for one tether (SI units throughout).

    Attributes
    ----------
    m : ndarray (M,)
        Masses, kg: tether particles 0..N-1, then the crawler (0 when there is none).
    minv : ndarray (M,)
        Inverse masses, 1/kg; an absent crawler keeps a finite value that nothing uses.
    Lc : float
        String length L/(N-1), m.
    n, mu, R0 : float
        Orbital rate of the reference orbit (rad/s), gravitational parameter (m^3/s^2) and
        reference orbit radius (m).
    gravity, crossing, tether : int
        Codes of the gravity model, the joint-crossing map and the tether model (above).
    k_axial : float
        Axial stiffness of one string, EA / Lc, N/m (elastic tether; 0 for the rigid one).
    c_damp : ndarray (N-1,)
        Damping coefficient of each string, N s/m (elastic tether; zeros for the rigid one).
    n_acc : int
        Accumulator rows appended to the state (0, or ``ACC_ROWS``).
    ws : ndarray (5, N-1), or (7, N-1) for 3D states or with a drive (planar), (9, N-1) with a
        drive in 3D
        Work arrays of the multiplier solve (tridiagonal, border columns, Thomas sweep).
    lam : ndarray (N,) planar, (N + 1,) for 3D states; (N + 2,) with a drive planar, (N + 3,)
        in 3D
        Multipliers of the last solve: strings 1..N-1, then the crawler's rows (one planar, at
        N - 1; two in 3D, at N - 1 and N); with a drive the last two slots
        (``tetherlib.core.drive.force_slot``) are the drive force and the friction force on the
        crawler along its string, N.
    drive : int
        Code of the crawler's drive (``DRIVE_*``); with one, ``ws`` has 7 (planar) or 9 (3D)
        rows and the state carries the accumulator rows.
    drive_par : ndarray (``tetherlib.core.drive.N_PAR``,)
        The drive's profile, thrust and friction (slots ``tetherlib.core.drive.PAR_*``).
    taut : ndarray (N-1,)
        The slack tether's mode of every string, 1.0 taut, 0.0 slack (changed by its events;
        all ones for the other models, which do not read it).
    restitution : float
        The slack tether's coefficient of restitution e of a string snapping taut (0 ... 1).
    last_snap : ndarray (N-1,)
        The slack tether's time of every string's last snap, s (-inf before the first).
    capture : ndarray (1,) int64
        The joint (particle index J) the crawler is captured at, -1 while it is not
        (``tetherlib.core.capture``); while captured ``minv[J]`` is that of J and crawler together.
    env : int
        Bits ``ENV_ORBIT``, ``ENV_AIR``: 0 is the paper's circular orbit without air, whose
        kernels run as they always did (``tetherlib.core.environment``).
    orbit : ndarray (4,)
        The reference Keplerian orbit: semi-major axis (m), eccentricity, mean motion (rad/s),
        mean anomaly at t = 0 (rad).
    air : ndarray (8,)
        The centre and half-width of the altitude band of the density's fit (m), the central
        body's radius (m), C_d d / 2 of the strings (m), the altitude offset within which the
        density's series holds (m), the air's rotation rate (rad/s, 0: at rest in the inertial
        frame) and the sine and cosine of the inclination (``tetherlib.core.environment``'s
        ``AIR_*`` slots).
    air_rho : ndarray (K,)
        Chebyshev coefficients of the natural log of the air density (kg/m^3) on that band.
    cda : ndarray (M,)
        C_d A / 2 of every body, m^2 (end bodies and crawler; 0 for interior particles).
    env_pw : ndarray (2,)
        The powers of the last evaluation, W: drag, frame (``tetherlib.core.environment``).
    air_ws : ndarray (AIR_WS_ROWS, N + 1)
        Scratch rows of the strings' drag (``tetherlib.core.environment``): contiguous copies of
        the positions and velocities and the strings' forces, so that its loop runs in SIMD lanes.
    air_fr : ndarray (AIR_FR_SLOTS,)
        The air seen from the rotating axes at the last evaluation (``environment.air_frame``),
        then the density series' coefficients at the last reference altitude (``FR_HREF``).
    j2_tab : ndarray (K, 3, 9)
        With ``ENV_J2``: the J2 reference orbit's septic Hermite coefficients per interval, m
        (``tetherlib.core.j2``; one zero interval otherwise).
    j2_par : ndarray (``tetherlib.core.j2.J2_SLOTS``,)
        The table's node spacing (s), J2, the equatorial radius (m), its number of intervals.
    j2_ws : ndarray (``tetherlib.core.j2.WS_ROWS``, 3)
        The frame of the last evaluation (``tetherlib.core.j2.frame``).
    """

    m: np.ndarray
    minv: np.ndarray
    Lc: float
    n: float
    mu: float
    R0: float
    gravity: int
    crossing: int
    tether: int
    k_axial: float
    c_damp: np.ndarray
    n_acc: int
    ws: np.ndarray
    lam: np.ndarray
    drive: int
    drive_par: np.ndarray
    taut: np.ndarray
    restitution: float
    last_snap: np.ndarray
    capture: np.ndarray
    env: int
    orbit: np.ndarray
    air: np.ndarray
    air_rho: np.ndarray
    cda: np.ndarray
    env_pw: np.ndarray
    air_ws: np.ndarray
    air_fr: np.ndarray
    j2_tab: np.ndarray
    j2_par: np.ndarray
    j2_ws: np.ndarray

    @property
    def n_particles(self) -> int:
        """Particles N, end bodies included."""
        return self.m.shape[0] - 1


def workspace(n_particles: int, dims: int = 2) -> tuple[np.ndarray, np.ndarray]:
    """Fresh work arrays for ``n_particles`` and states of ``dims`` (2 or 3) columns: ``ws`` of
    shape (5, N-1) and ``lam`` of length N in the plane; in 3D (7, N-1) (the crawler's second
    border column and its sweep in rows 5, 6) and N + 1 (its second row's multiplier)."""
    if dims not in (2, 3):
        raise ValueError(f"dims={dims!r}: states have 2 (X, Y) or 3 (X, Y, Z) columns")
    return np.zeros((5 + 2 * (dims - 2), max(n_particles - 1, 1))), np.zeros(n_particles + dims - 2)
