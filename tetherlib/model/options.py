"""Every option of the model and of a run, defined once: choices, their meaning, the defaults.

``tetherlib.model.declare`` declares each field of ``TetherParams`` with its choices and the
model's defaults from here (validation, command lines, widgets and ``docs/parameters.md`` are
derived from that declaration); ``build_system`` turns the choices into kernel codes.
"""
from __future__ import annotations

from typing import Literal, get_args

Lumping = Literal["paper", "conserve"]
Gravity = Literal["exact", "linear"]
Crossing = Literal["elastic", "plastic", "paper"]
Tether = Literal["rigid", "elastic", "slack"]
Drive = Literal["none", "speed", "force"]
Atmosphere = Literal["none", "constant", "exponential", "msis"]

#: option field -> {choice: meaning}; the first choice is the default
OPTIONS: dict[str, dict[str, str]] = {
    "lumping": {
        "paper": "interior particles rho*Lc, end bodies exactly m_0 and m_{N-1} (Table 1 literally)",
        "conserve": "end bodies get rho*Lc/2 more: total mass m_0 + m_{N-1} + rho*L for every N",
    },
    "gravity": {
        "exact": "point-Earth inverse-square gravity on every body",
        "linear": "linearised gravity gradient (Hill / Clohessy-Wiltshire) about the reference orbit",
    },
    "crossing": {
        "elastic": "internal impulse that keeps kinetic energy and momentum (the paper's principle)",
        "plastic": "the same impulse keeping momentum only (energy is lost; the crawler may stick)",
        "paper": "the paper's Eqs. 14-15 as printed, then a projection onto the new constraints",
    },
    "tether": {
        "rigid": "massless rigid strings of constant length (the paper's assumption 4; they may push)",
        "elastic": "tension-only spring-damper strings: EA * strain + damping while stretched, 0 while slack",
        "slack": "inextensible strings that go slack (length <= Lc, tension >= 0) and snap taut with "
                 "restitution e",
    },
    "drive": {
        "none": "the paper's free crawler (no driving force)",
        "speed": "prescribed arc length: speed drive_speed (m/s) with (1 - cos) ramps of drive_ramp (s), "
                 "optionally stopping at stop_at (m); the drive force is the constraint's multiplier",
        "force": "thrust drive_force (N) along the tether, reaction on the tether, Coulomb friction "
                 "coefficient friction and viscous friction friction_viscous (N s/m)",
    },
    "atmosphere": {
        "none": "no air (the paper's assumption 2)",
        "constant": "one air density air_density (kg/m^3) everywhere: for tests and teaching",
        "exponential": "piecewise-exponential standard atmosphere (Vallado, Fundamentals of Astrodynamics, "
                       "Table 8-4, from CIRA-72)",
        "msis": "NRLMSIS 2.1 (pymsis) at solar flux f107, f107a and geomagnetic ap, tabulated once per run",
    },
}
_TYPES = {"lumping": Lumping, "gravity": Gravity, "crossing": Crossing, "tether": Tether, "drive": Drive,
          "atmosphere": Atmosphere}
assert all(tuple(OPTIONS[k]) == get_args(t) for k, t in _TYPES.items())


def choices(field: str) -> tuple[str, ...]:
    """The allowed values of an option field, the default first."""
    return tuple(OPTIONS[field])


def default(field: str) -> str:
    """The default value of an option field."""
    return next(iter(OPTIONS[field]))


# -- the orbit and the air (``docs/model.md`` 16): defaults of the fields left unset ----------
#: drag coefficient of a body or of a string in cross-flow, free-molecular flow (Cook 1965: ~2.2)
DRAG_COEFFICIENT = 2.2
#: kg/m^3, density of a solid Dyneema (UHMWPE) line: the tether's diameter sqrt(4 rho_l / (pi rho))
LINE_MATERIAL_DENSITY = 970.0
#: m^2, frontal area of an end body or the crawler: the 10 cm x 10 cm face of a 1U CubeSat
#: (MAST's end bodies and crawler were CubeSat-class; the paper gives no areas)
BODY_AREA = 0.01
#: solar radio flux at 10.7 cm, daily and 81-day mean, sfu (moderate activity), and the daily ap
F107 = 150.0
F107A = 150.0
AP = 4.0

# -- the elastic tether's defaults (``docs/model.md``, elastic tether) -----------------------
#: N, axial stiffness of a ~1 mm Dyneema/Kevlar-class tether: E ~ 100 GPa on ~5e-7 m^2 of fibre
#: (the MAST line density 0.4 g/m at 970 kg/m^3 is 4.1e-7 m^2, a 1 mm braid ~60 % filled 4.7e-7 m^2)
AXIAL_STIFFNESS = 5.0e4
#: damping ratio of each string's axial mode (the loss factor of such fibres is a few percent)
DAMPING_RATIO = 0.02

# -- the slack tether's default (``docs/model.md``, slack tether) ------------------------------
#: coefficient of restitution of a string snapping taut: that of the elastic tether's string as an
#: impact, a spring-dashpot of damping ratio DAMPING_RATIO rebounding after half its period,
#: e = exp(-pi zeta / sqrt(1 - zeta^2)) = 0.939 for zeta = 0.02, rounded
RESTITUTION = 0.94

# -- the crawler's capture at a joint (``docs/model.md``, capture) -----------------------------
#: s: a free crawler that crosses a joint back within this time of crossing it the other way is
#: rattling in a fold there and is captured (its own motion along a 10 m string takes seconds)
RATTLE_TIME = 0.1

# -- the driven crawler (``docs/model.md``, driven crawler) -----------------------------------
#: m/s, creep speed of the regularised Coulomb friction -mu |N| tanh(sdot / v): below it the
#: friction falls smoothly to zero, so a crawler that would stick creeps at about this speed
FRICTION_CREEP_SPEED = 1e-3

# -- integrators -----------------------------------------------------------------------------
#: integrator -> meaning
METHODS = {
    "dop853": "adaptive Dormand-Prince 8(5,3) with dense output, events and projection (rtol, atol)",
    "verlet": "fixed-step Störmer-Verlet with RATTLE in the non-rotating frame (elastic tether only)",
}


def default_method(tether: str, drive: str = "none") -> str:
    """The integrator a tether model runs with by default (``docs/model.md``, integration): Verlet
    for the free crawler on the elastic tether, DOP853 otherwise (the drive's rows need it)."""
    return "verlet" if tether == "elastic" and drive == "none" else "dop853"


def check_method(params, method: str | None) -> str:
    """The integrator for ``params`` (None: its default); ValueError for one that does not apply."""
    drive = getattr(params, "drive", "none")
    # the Verlet step is written in the non-rotating frame of a circular orbit, without air
    plain = (getattr(params, "eccentricity", 0.0) == 0.0 and getattr(params, "atmosphere", "none") == "none"
             and not getattr(params, "j2", False))
    if method is None:
        return default_method(params.tether, drive) if plain else "dop853"
    if method not in METHODS:
        raise ValueError(f"method={method!r} is not allowed; choose one of {', '.join(map(repr, METHODS))}")
    if method == "verlet" and params.tether != "elastic":
        raise ValueError("method='verlet' integrates the elastic tether only; the rigid one has "
                         "constraints on every string: use method='dop853'")
    if method == "verlet" and drive != "none":
        raise ValueError(f"method='verlet' integrates the free crawler only (drive={drive!r}): the "
                         "drive's rows are integrated with method='dop853'")
    if method == "verlet" and not plain:
        raise ValueError(f"method='verlet' integrates a circular orbit without air or J2 (eccentricity="
                         f"{params.eccentricity!r}, atmosphere={params.atmosphere!r}, j2={params.j2!r}): "
                         "use method='dop853'")
    return method


# -- run settings: the defaults of ``simulate`` (and of everything that runs it) ---------------
T_END = 20000.0  #: s, when a run stops if the crawler has not reached an end body
DT_OUT = 10.0  #: s, spacing of the uniform output grid
RTOL = 1e-11  #: relative tolerance of the integrator
ATOL = 1e-9  #: m on positions (atol * n in m/s on velocities)
PROJ_TOL = 1e-10  #: m, constraint residual above which the state is projected back
MAX_STEPS = 5_000_000  #: step budget of one run
WITHIN = 100.0  #: m, "first within WITHIN of the end body", the well-conditioned climb time
