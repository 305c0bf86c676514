"""``build_system``: a ``TetherParams`` turned into the compiled kernels' ``System``.

This is the one place where option strings become kernel codes and where the inverse masses,
lengths and work arrays are made.
"""
from __future__ import annotations

import functools
import math

import numpy as np

from ..core import environment as environment_core
from ..core import j2 as j2_core
from ..core import system as cs
from . import atmosphere, j2_orbit
from . import options as opt
from .declare import OMEGA_EARTH
from .drive import parameters as drive_parameters
from .params import TetherParams

#: option field -> {choice: kernel code}
CODES = {
    "gravity": {"exact": cs.GRAV_EXACT, "linear": cs.GRAV_LINEAR},
    "crossing": {"elastic": cs.CROSS_ELASTIC, "plastic": cs.CROSS_PLASTIC, "paper": cs.CROSS_PAPER},
    "tether": {"rigid": cs.TETHER_RIGID, "elastic": cs.TETHER_ELASTIC, "slack": cs.TETHER_SLACK},
    "drive": {"none": cs.DRIVE_NONE, "speed": cs.DRIVE_SPEED, "force": cs.DRIVE_FORCE},
}


def build_system(params: TetherParams, with_crawler: bool = True, S0: float | None = None,
                 dims: int = 2, t_end: float | None = None) -> cs.System:
    """The kernels' view of ``params``.

    Parameters
    ----------
    params : TetherParams
    with_crawler : bool
        False: the crawler's slot has mass 0 (a run without a crawler); its inverse mass stays
        finite, and no constraint or force ever touches it.
    S0 : float or None
        The crawler's arc length from the mother at t = 0, m: where a speed drive's profile
        starts (None: the profile is undefined, NaN, and a speed-driven run fails at once).
    dims : int
        Columns of the states the system will integrate: 2 (X, Y; the orbit plane) or 3 (X, Y, Z;
        Z the orbit normal, ``docs/model.md`` 15.1), which size the multiplier work arrays (every
        tether model and drive).
    t_end : float or None
        With j2: the time (s) the J2 reference orbit's table must reach (None: ``options.T_END``);
        its nodes do not depend on it (``tetherlib.model.j2_orbit``).

    Returns
    -------
    tetherlib.core.system.System
    """
    if not isinstance(params, TetherParams):
        raise ValueError(f"params={params!r} is not a TetherParams")
    m = np.append(np.asarray(params.tether_masses, dtype=float),
                  params.m_crawler if with_crawler else 0.0)
    minv = np.zeros_like(m)
    minv[:-1] = 1.0 / m[:-1]
    minv[-1] = 1.0 / params.m_crawler
    ws, lam = cs.workspace(params.n_particles, dims)
    k_axial, c_damp = 0.0, np.zeros(max(params.n_particles - 1, 1))
    n_acc = 0
    if params.tether == "elastic":
        k_axial = params.EA / params.string_length
        mt = m[:-1]
        mu_j = mt[:-1] * mt[1:] / (mt[:-1] + mt[1:])  # reduced mass of each string's two particles
        c_damp = 2.0 * params.zeta * np.sqrt(k_axial * mu_j)
        n_acc = cs.ACC_ROWS
    drive = CODES["drive"][params.drive]
    if drive != cs.DRIVE_NONE:
        # the drive's border column and its solution (speed), the friction pair's right-hand side
        # (force): rows 5, 6 in the plane, 7, 8 in 3D; lam gets the drive and friction forces after
        # the crawler's D - 1 multipliers; the accumulators carry the clock
        ws = np.zeros((5 + 2 * (dims - 1), ws.shape[1]))
        lam = np.zeros(params.n_particles + dims)
        n_acc = cs.ACC_ROWS
    if params.corotation and dims != 3 and 0.0 < params.inclination < 180.0:
        raise ValueError(f"corotation=True with inclination={params.inclination!r} deg needs a 3D state (3 columns): "
                         "the air turning with the Earth blows across an inclined orbit's plane (docs/model.md 16.7)")
    if params.j2 and dims != 3:
        raise ValueError("j2=True needs a 3D state (3 columns): J2 on an inclined orbit pushes the tether "
                         "out of the plane (docs/model.md 16.6)")
    env = environment(params, t_end)
    if env["env"]:
        n_acc = cs.ACC_ROWS_ENV
    return cs.System(
        m=m, minv=minv, Lc=float(params.string_length), n=float(params.mean_motion),
        mu=float(params.mu), R0=float(params.orbit_radius),
        gravity=CODES["gravity"][params.gravity], crossing=CODES["crossing"][params.crossing],
        tether=CODES["tether"][params.tether], k_axial=float(k_axial), c_damp=c_damp,
        n_acc=n_acc, ws=ws, lam=lam, drive=drive, drive_par=drive_parameters(params, S0),
        taut=np.ones(max(params.n_particles - 1, 1)),
        restitution=float(params.e if params.tether == "slack" else 0.0),
        last_snap=np.full(max(params.n_particles - 1, 1), -np.inf),
        capture=np.full(1, -1, dtype=np.int64), **env)


def mean_anomaly(e: float, nu: float) -> float:
    """Mean anomaly (rad) of true anomaly ``nu`` (rad) on an orbit of eccentricity e, whole turns
    of nu kept."""
    turns = np.floor(nu / (2.0 * np.pi) + 0.5)
    nu_r = nu - 2.0 * np.pi * turns
    E = 2.0 * np.arctan2(np.sqrt(1.0 - e) * np.sin(0.5 * nu_r), np.sqrt(1.0 + e) * np.cos(0.5 * nu_r))
    return float(E - e * np.sin(E) + 2.0 * np.pi * turns)


def orbit_elements(params: TetherParams) -> np.ndarray:
    """``System.orbit``: semi-major axis (m), eccentricity, mean motion (rad/s), mean anomaly at
    t = 0 (rad) of the reference orbit."""
    e = float(params.eccentricity)
    return np.array([params.semi_major_axis, e, params.mean_motion, mean_anomaly(e, params.true_anomaly)])


#: the relative error the drag kernel's density series may add to the band's fit: a hundredth
#: of the fit's own error (``atmosphere.fit_band``), and at least 1e-10
SERIES_TOL = 1e-10


def series_reach(air: np.ndarray, coef: np.ndarray, length: float, fit_error: float = 0.0) -> float:
    """Altitude offset (m) from the reference orbit within which the drag kernel's series of the
    density holds to max(``SERIES_TOL``, fit_error / 100) of the band's fit, wherever the
    reference is in the band.

    The largest of length + 1 km halved until it holds (0: the fit's series for every body).
    The series is a Taylor expansion about the reference altitude: fine across a kilometre of
    tether, not across tens of kilometres of a high-degree fit. Kept per band, fit and length
    (~5 ms of a run's set-up otherwise).
    """
    return _series_reach(np.ascontiguousarray(air, dtype=np.float64).tobytes(),
                         np.ascontiguousarray(coef, dtype=np.float64).tobytes(), float(length), float(fit_error))


@functools.lru_cache(maxsize=64)
def _series_reach(air_bytes: bytes, coef_bytes: bytes, length: float, fit_error: float) -> float:
    # writable copies: the kernels are compiled for writable arrays (a read-only one is another type)
    air, coef = np.frombuffer(air_bytes).copy(), np.frombuffer(coef_bytes).copy()
    centre, half = air[environment_core.AIR_HC], air[environment_core.AIR_HW]
    h_refs = centre + half * np.linspace(-0.95, 0.95, 39)
    tol = max(SERIES_TOL, 0.01 * fit_error)
    trial = air.copy()
    reach = float(length) + 1000.0
    while reach > 1.0:
        trial[environment_core.AIR_REACH] = np.inf
        worst = 0.0
        for h in h_refs:
            for dh in np.linspace(-reach, reach, 21):
                if abs(h + dh - centre) > half:  # beyond the band the fit is held constant
                    continue
                exact = math.exp(environment_core.log_density(h + dh, air, coef))
                worst = max(worst, abs(environment_core.density_near(h, dh, trial, coef) / exact - 1.0))
        if worst <= tol:
            return reach
        reach *= 0.5
    return 0.0


def _air_fr() -> np.ndarray:
    # the air's frame and the density series' cache (``environment.FR_HREF``), empty: NaN never
    # equals a reference altitude
    fr = np.zeros(environment_core.AIR_FR_SLOTS)
    fr[environment_core.FR_HREF] = np.nan
    return fr


def environment(params: TetherParams, t_end: float | None = None) -> dict:
    """The ``System`` fields of the orbit, the air and J2 (``tetherlib.core.environment``,
    ``tetherlib.core.j2``); ``t_end`` (s, None: ``options.T_END``) the J2 table's reach."""
    orbit = orbit_elements(params)
    bits = cs.ENV_ORBIT if params.eccentricity > 0.0 else 0
    j2_tab, j2_par = np.zeros((1, 3, 9)), np.zeros(j2_core.J2_SLOTS)
    if params.j2:
        # the J2 frame replaces the Keplerian one (ENV_ORBIT's reference_state is not used)
        bits = cs.ENV_J2
        j2_tab, j2_par = j2_orbit.reference_table(params, opt.T_END if t_end is None else t_end)
    air = np.zeros(environment_core.AIR_SLOTS)
    air_rho = np.zeros(1)
    cda = np.zeros(params.n_particles + 1)
    drag = params.drag
    if drag is not None:
        atmosphere.check_range(params)
        # with J2 the reference orbit's radius is the table's, not the Kepler orbit's
        fit = atmosphere.fit_band(params, j2_orbit.radius_range(j2_tab) if params.j2 else None)
        bits |= cs.ENV_AIR
        cd = drag["drag_coefficient"]
        air[:4] = (fit.center, fit.half_width, params.r_earth, 0.5 * cd * drag["tether_diameter"])
        if drag["corotation"]:
            inc = math.radians(params.inclination)
            air[environment_core.AIR_WE:] = (OMEGA_EARTH, math.sin(inc), math.cos(inc))
        air_rho = environment_core.density_blocks(fit.coef)
        air[environment_core.AIR_REACH] = series_reach(air, air_rho, params.length, fit.max_error)
        cda[0] = 0.5 * cd * drag["area_mother"]
        cda[params.n_particles - 1] = 0.5 * cd * drag["area_sub"]
        cda[params.n_particles] = 0.5 * cd * drag["area_crawler"]
    air_ws = np.zeros((environment_core.AIR_WS_ROWS, params.n_particles + 1 if drag is not None else 1))
    return {"env": bits, "orbit": orbit, "air": air, "air_rho": air_rho, "cda": cda, "env_pw": np.zeros(2),
            "air_ws": air_ws, "air_fr": _air_fr(), "j2_tab": j2_tab, "j2_par": j2_par, "j2_ws": np.zeros((j2_core.WS_ROWS, 3))}
