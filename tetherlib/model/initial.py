"""Initial condition (``docs/model.md``, initial condition) and the crawler's starting string."""
from __future__ import annotations

import math

import numpy as np

from ..core.dynamics import rhs, tensions
from ..core.system import System
from . import drive
from .params import TetherParams
from .system import build_system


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
    orbit, so every body moves with the orbital rate n as one rigid body. An elastic tether
    starts stretched by the tension it needs to hang there (:func:`stretched_state`).
    """
    if params.tether == "elastic":
        return stretched_state(params, S0)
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


def turned_state(params: TetherParams, S0: float | None, pitch: float, roll: float, pitch_rate: float = 0.0,
                 roll_rate: float = 0.0) -> tuple[np.ndarray, int]:
    """A straight rigid tether turned by pitch and roll, turning rigidly: a 3D start for
    ``simulate(params, None, initial=turned_state(...))`` (``docs/model.md`` 15.6).

    The unit vector from the subsatellite toward the mother is
    e = (cos(roll) cos(pitch), cos(roll) sin(pitch), sin(roll)) in the Hill axes (X radial out, Y
    flight direction, Z orbit normal): pitch in the orbit plane from the local vertical toward the
    flight direction, roll out of the plane toward +Z. Body i at arc length s_i from the mother is
    at h_i e with velocity h_i e', h_i its height above the centre of mass of all the bodies
    (crawler included), which is at the origin at rest; e' = pitch_rate cos(roll) e_pitch +
    roll_rate e_roll, the rates in the rotating frame (0, 0: turning with the orbit). Every
    constraint and velocity constraint holds exactly.

    Parameters
    ----------
    params : TetherParams
        A rigid or slack tether, with or without a drive (every string at its length: taut).
        With a speed drive that has no ramp the crawler starts sliding at the drive's speed
        relative to the tether, the centre of mass at rest.
    S0 : float or None
        The crawler's arc length from the mother, m; None: no crawler. On a joint it starts on the
        string its acceleration points into (``starting_string``, as the planar start); at an end
        body that holds it, ValueError.
    pitch, roll : float
        rad (|roll| < pi/2).
    pitch_rate, roll_rate : float
        rad/s.

    Returns
    -------
    Y0 : ndarray (2(N+1), 3)
        The state, m and m/s.
    k0 : int
        The crawler's string (0 without a crawler).
    """
    if params.tether not in ("rigid", "slack"):
        raise ValueError(f"turned_state builds a tether of strings at their length (rigid or slack), "
                         f"not tether={params.tether!r} (docs/model.md 15.9)")
    N, Lc = params.n_particles, params.string_length
    s = np.append(np.arange(N) * Lc, 0.0 if S0 is None else check_s0(params, S0))
    m = np.append(np.asarray(params.tether_masses, dtype=float), 0.0 if S0 is None else params.m_crawler)
    h = float(np.dot(m, s) / m.sum()) - s
    cp, sp, ct, st = math.cos(roll), math.sin(roll), math.cos(pitch), math.sin(pitch)
    e = np.array([cp * ct, cp * st, sp])
    de = pitch_rate * cp * np.array([-st, ct, 0.0]) + roll_rate * np.array([-sp * ct, -sp * st, cp])
    Y = np.vstack([h[:, None] * e, h[:, None] * de])
    if S0 is None:
        Y[N] = Y[2 * N + 1] = 0.0
        return Y, 0
    # on a joint (the paper's 600 and 650 m are joints of every N it uses) the crawler starts on
    # the string its acceleration points into, as the planar start does
    k0, joined = starting_string(params, float(S0), Y)
    if joined is not None:
        raise ValueError(f"S0={S0!r} m is at the {joined}, which holds the crawler at t = 0: "
                         f"nothing to run; start it inside the tether")
    v0 = drive.initial_speed(params, drive.parameters(params, float(S0)))
    if v0 != 0.0:
        # a speed drive without a ramp starts the crawler sliding at v0 toward the subsatellite
        # (along -e) and the tether at -m_c v0 / M_total, so the centre of mass stays at rest
        # (``model.drive.start_moving`` for the straight start): a translation, which keeps every
        # constraint, the drive's rate included
        v_tether = params.m_crawler * v0 / float(m.sum())
        Y[N + 1:2 * N + 1] += v_tether * e
        Y[2 * N + 1] += (v_tether - v0) * e
    return Y, k0


def rigid_counterpart(params: TetherParams) -> TetherParams:
    """The same system with rigid strings (the elastic tether's limit EA -> infinity)."""
    if params.tether == "rigid":
        return params
    return params.with_(tether="rigid", axial_stiffness=None, damping_ratio=None)


def stretched_state(params: TetherParams, S0: float | None) -> np.ndarray:
    """The elastic tether's initial state: straight, at rest, each string stretched by T_j / EA.

    T_j are the tensions the rigid tether has in the same straight state at t = 0 (its
    multipliers: the gravity-gradient tensions, the crawler's pull included), so that the strings
    start in equilibrium with what they carry and no axial wave is launched; the crawler sits at
    the material coordinate S0 on the chord of its string; the centre of mass (crawler included)
    is at the origin, at rest.
    """
    # the strings' tensions at rest: those of the undriven rigid tether (a drive sets the crawler
    # sliding afterwards, ``model.drive.start_moving``); with J2 those of the Kepler frame (planar:
    # the start is straight along the local vertical either way)
    rigid = rigid_counterpart(params).with_(drive=None, drive_speed=None, drive_ramp=0.0, stop_at=None,
                                            drive_force=None, friction=0.0, friction_viscous=0.0, j2=False)
    Y = straight_state(rigid, S0)
    N, Lc = params.n_particles, params.string_length
    k = 0 if S0 is None else starting_string(rigid, S0, Y)[0]
    sys = build_system(rigid, with_crawler=S0 is not None)
    T = np.zeros(N - 1)
    tensions(0.0, Y, k, sys, np.zeros((N + 1, 2)), T)
    lengths = Lc * (1.0 + np.maximum(T, 0.0) / params.EA)
    X = np.concatenate([[0.0], -np.cumsum(lengths)])
    m = np.asarray(params.tether_masses, dtype=float)
    mass = float(m.sum())
    moment = float(np.dot(m, X))
    xc = 0.0
    if S0 is not None:
        j = min(int(S0 // Lc), N - 2)  # string j + 1 holds S0 (the bottom string holds S0 = L)
        xc = X[j] - lengths[j] * (S0 - j * Lc) / Lc
        mass += params.m_crawler
        moment += params.m_crawler * xc
    shift = moment / mass
    out = np.zeros((2 * (N + 1), 2))
    out[:N, 0] = X - shift
    if S0 is not None:
        out[N, 0] = xc - shift
    return out


def along_string_accel(sys: System, Y: np.ndarray, k: int) -> float:
    """d^2 sigma / dt^2 of the crawler on string k for state Y (at t = 0), m/s^2."""
    M = sys.minv.shape[0]
    F = np.zeros_like(Y)
    rhs(0.0, Y, F, k, sys)
    acc = F[M:]
    d = Y[k, :] - Y[k - 1, :]
    return float(np.dot(acc[M - 1] - acc[k - 1], d) / np.linalg.norm(d))


def starting_string(params: TetherParams, S0: float, Y: np.ndarray) -> tuple[int, str | None]:
    """The string k the crawler starts on, and the end body it joins at t = 0 (else None).

    Off a joint the string is the one containing S0. On a joint (S0 = j*Lc to 1e-9 Lc) the
    crawler starts on the string into which its along-tether acceleration points; at an end
    body whose pull holds it there, the run ends at t = 0. A speed-driven crawler starts on the
    string ahead of it.
    """
    N = params.n_particles
    Lc = params.string_length
    j = round(S0 / Lc)
    if abs(S0 - j * Lc) > 1e-9 * Lc:
        return min(int(S0 // Lc) + 1, N - 1), None
    if params.drive == "speed" and params.drive_speed != 0.0:
        # a speed drive leaves the joint the way it drives (its acceleration at t = 0 may be 0)
        ahead = params.drive_speed > 0.0
        return min(max(j + 1 if ahead else j, 1), N - 1), None
    sys = build_system(params, S0=S0, dims=Y.shape[1])  # its work arrays sized for Y's columns
    if j == 0:
        return 1, ("mother" if along_string_accel(sys, Y, 1) < 0.0 else None)
    if j == N - 1:
        return N - 1, ("subsatellite" if along_string_accel(sys, Y, N - 1) > 0.0 else None)
    return (j + 1 if along_string_accel(sys, Y, j) > 0.0 else j), None
