"""The crawler's drive on the model side: its fields checked, its profile, its start and stop.

The drive is part of ``TetherParams`` (fields ``drive``, ``drive_speed``, ``drive_ramp``,
``stop_at``, ``drive_force``, ``friction``, ``friction_viscous``), so results, sweeps and caches
carry it; they are declared in ``tetherlib.model.declare`` and checked there, the inferred drive
and the rules that tie them together here (``resolve``, ``check_rules``); what depends on the crawler's
start S0 (direction, stop, ramps that fit) is checked by ``check_run`` before a run. The
kernels are in ``tetherlib.core.drive``; the derivations in ``docs/model.md``, driven crawler.
"""
from __future__ import annotations

import math

import numpy as np

from ..core import drive as cd
from .declare import PARAMS
from .options import FRICTION_CREEP_SPEED, choices

#: the fields each drive may set (every other drive field must keep its default), from the declaration
DRIVE_FIELDS = {d: tuple(p.name for p in PARAMS if p.when is not None and p.when.field == "drive"
                         and d in p.when.values) for d in choices("drive")}
#: every field of a drive
DRIVE_FIELD_NAMES = tuple(p.name for p in PARAMS if p.group == "drive" and p.name != "drive")


def resolve(values) -> str:
    """The drive of ``TetherParams`` fields ``values`` (a mapping): ``drive``, or when it is None
    (the default) inferred: ``speed`` if ``drive_speed`` is given, ``force`` if ``drive_force`` is,
    else ``none``. ValueError for two drives at once. The rest (a field of the other drive, values
    out of range, a drive without its speed or force) is checked by the declaration
    (``tetherlib.model.declare.check``)."""
    speed, force = values["drive_speed"] is not None, values["drive_force"] is not None
    if speed and force:
        raise ValueError(f"drive_speed={values['drive_speed']!r} m/s and drive_force={values['drive_force']!r} N: "
                         "two drives at once; give one of them")
    if values["drive"] is not None:
        return values["drive"]
    return "speed" if speed else ("force" if force else "none")


def check_rules(p) -> None:
    """The drive's rules that tie fields together, for a ``TetherParams`` whose fields are checked:
    a stop on the tether that a moving crawler reaches, the speed drive with the elastic crossing."""
    if p.drive != "speed":
        return
    if p.stop_at is not None:
        if not 0.0 <= p.stop_at <= p.length:
            raise ValueError(f"stop_at={p.stop_at!r} m is outside the tether: allowed 0 <= stop_at <= "
                             f"L = {p.length} m")
        if p.drive_speed == 0.0:
            raise ValueError(f"stop_at={p.stop_at!r} m with drive_speed=0.0: a held crawler never reaches a stop "
                             "position")
    if p.crossing != "elastic":
        raise ValueError(f"crossing={p.crossing!r} with the speed drive: a driven crawler keeps its prescribed "
                         "speed across a joint (the speed-keeping impulse); leave crossing='elastic'")


def stop_time(V: float, ramp: float, S0: float, stop_at: float) -> float:
    """When a crawler starting at S0 (m) at speed V (m/s) with (1 - cos) ramps of ``ramp`` s at
    both ends is at rest at ``stop_at`` (m), s: the distance over V plus one ramp."""
    return abs(stop_at - S0) / abs(V) + ramp


def check_run(params, S0) -> None:
    """Checks that need the crawler's start S0 (m): a crawler to drive, a direction that stays
    on the tether, a stop ahead of it and ramps that fit in the distance."""
    if params.drive == "none":
        return
    if S0 is None:
        raise ValueError(f"drive={params.drive!r} with S0=None: a drive needs a crawler")
    if params.drive != "speed":
        return
    V, L = params.drive_speed, params.length
    if V == 0.0:
        Lc = params.string_length
        j = round(S0 / Lc)
        if abs(S0 - j * Lc) <= 1e-6 * Lc:
            # round-off would make it arrive at the joint again and again (or at the end body)
            raise ValueError(f"drive_speed=0.0 holds the crawler at S0={S0!r} m, on particle {j} (a joint or an "
                             f"end body): hold it off the particles by more than 1e-6 Lc = {1e-6 * Lc:.3g} m")
        return
    if params.stop_at is None:
        if (V > 0.0 and S0 >= L) or (V < 0.0 and S0 <= 0.0):
            end = "subsatellite" if V > 0.0 else "mother"
            raise ValueError(f"S0={S0!r} m is at the {end} and drive_speed={V!r} m/s drives the crawler off the "
                             "tether; reverse the speed")
        return
    ahead = params.stop_at - S0
    if ahead == 0.0 or (ahead > 0.0) != (V > 0.0):
        raise ValueError(f"stop_at={params.stop_at!r} m is not ahead of S0={S0!r} m for drive_speed={V!r} m/s "
                         "(> 0 moves toward the subsatellite)")
    need = abs(V) * params.drive_ramp
    if abs(ahead) < need * (1.0 - 1e-9):  # round-off of an S0 taken from a state
        raise ValueError(f"drive_ramp={params.drive_ramp!r} s: the two ramps need |stop_at - S0| >= "
                         f"|drive_speed| * drive_ramp = {need:.6g} m, and the stop is {abs(ahead):.6g} m away")


def parameters(params, S0) -> np.ndarray:
    """``System.drive_par`` for a run from S0 (m; None or NaN: the profile is not used)."""
    par = np.zeros(cd.N_PAR)
    par[cd.PAR_S0] = math.nan if S0 is None else float(S0)
    par[cd.PAR_T_DOWN] = par[cd.PAR_T_STOP] = math.inf
    par[cd.PAR_S_STOP] = math.nan
    par[cd.PAR_CREEP] = FRICTION_CREEP_SPEED
    if params.drive == "speed":
        par[cd.PAR_SPEED] = params.drive_speed
        par[cd.PAR_RAMP] = params.drive_ramp
        if params.stop_at is not None and S0 is not None:
            t_stop = stop_time(params.drive_speed, params.drive_ramp, float(S0), params.stop_at)
            par[cd.PAR_T_STOP] = t_stop
            par[cd.PAR_T_DOWN] = t_stop - params.drive_ramp
            par[cd.PAR_S_STOP] = params.stop_at
    elif params.drive == "force":
        par[cd.PAR_THRUST] = params.drive_force
        par[cd.PAR_MU] = params.friction
        par[cd.PAR_VISCOUS] = params.friction_viscous
    return par


def breakpoints(par: np.ndarray) -> tuple[float, ...]:
    """Times (s) where the profile's acceleration has a kink (ends of the ramps) or the stop: the
    segment driver ends an integration step there."""
    T, t_down, t_stop = par[cd.PAR_RAMP], par[cd.PAR_T_DOWN], par[cd.PAR_T_STOP]
    out = [b for b in (T if T > 0.0 else math.inf, t_down, t_stop) if math.isfinite(b) and b > 0.0]
    return tuple(sorted(set(out)))


def prescribed(par: np.ndarray, t) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The speed drive's arc length (m), speed (m/s) and acceleration (m/s^2) at the times t (s)."""
    t = np.atleast_1d(np.asarray(t, dtype=float))
    out = np.array([cd.profile(float(x), par) for x in t]).reshape(t.size, 3)
    return out[:, 0], out[:, 1], out[:, 2]


def initial_speed(params, par: np.ndarray) -> float:
    """The crawler's speed along the tether relative to it at t = 0, m/s."""
    return float(cd.profile(0.0, par)[1]) if params.drive == "speed" else 0.0


def initial_slip(params, S0: float, Y: np.ndarray, k: int) -> float:
    """The crawler's speed along the tether relative to it at t = 0 that the drive prescribes,
    m/s: the profile's rate of the material coordinate, on an elastic string of length l times
    l / Lc (the crawler on a stretched string passes l / Lc metres of chord per metre of
    tether), so that the speed row chi = w . d - u_p |d|^2 holds to first order at t = 0."""
    v0 = initial_speed(params, parameters(params, S0))
    if v0 != 0.0 and params.tether == "elastic" and k > 0:
        d = Y[k] - Y[k - 1]
        ell = math.hypot(float(d[0]), float(d[1]))
        if d.size == 3:  # hypot(h, 0) = h: a planar state in three columns starts as the plane does
            ell = math.hypot(ell, float(d[2]))
        v0 *= ell / params.string_length
    return v0


def start_moving(params, Y: np.ndarray, v0: float) -> np.ndarray:
    """The straight state Y with the crawler sliding at v0 (m/s, > 0 toward the subsatellite)
    relative to the tether, and the centre of mass still at rest on the reference orbit.

    The tether (straight along the local vertical, the subsatellite below: e = (-1, 0) in the
    Hill frame) moves as a whole at -m_c v0 / M_total along e, the crawler at v0 more: the
    string constraints hold (a translation), and so do the crawler's and the drive's.
    """
    if v0 == 0.0:
        return Y
    N = params.n_particles
    M = N + 1
    mass = float(np.sum(params.tether_masses)) + params.m_crawler
    out = Y.copy()
    v_tether = params.m_crawler * v0 / mass  # along -e = +X
    out[M:M + N, 0] += v_tether
    out[M + N, 0] += v_tether - v0
    return out


def check_initial_speed(params, S0: float, Y: np.ndarray, k: int) -> None:
    """A given initial state must have the crawler sliding at the profile's speed at t = 0 (the
    speed drive) relative to the tether, to 1e-9 m/s (relative 1e-9)."""
    if params.drive != "speed":
        return
    M = params.n_particles + 1
    v0 = initial_slip(params, S0, Y, k)
    v = float(cd.slip_speed(Y[:M], Y[M:2 * M], k, M - 1))
    if abs(v - v0) > 1e-9 * (1.0 + abs(v0)):
        raise ValueError(f"initial state: the crawler slides at {v:.9g} m/s along the tether, and the speed drive "
                         f"prescribes {v0:.9g} m/s at t = 0; use drive_ramp > 0 to start from rest relative "
                         "to the tether, or a state that moves at the drive's speed")
