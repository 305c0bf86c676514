"""Every parameter of ``TetherParams`` declared once: unit, range, default, help, group, and the model
it belongs to.

Derived from :data:`PARAMS`: the validation of ``TetherParams`` (:func:`check`: choices, ranges, and
a field that does not apply to the chosen model refused), the flags of ``simulate``, ``sweep`` and
``ensemble`` (``tetherlib.apps.cli``), the sweep axes and table columns
(``tetherlib.analysis.sweeps``), the units of tables, the Parameters section of ``TetherParams``'
docstring and ``docs/parameters.md`` (``tetherlib.model.param_docs``; ``python -m tetherlib params
--write docs/parameters.md``), and the app's controls (``tetherlib.views.widgets``). The choices and
their meanings, and the model's values of fields left unset, are those of ``tetherlib.model.options``.
Rules that tie fields together (the tether below the altitude, a stop on the tether, ...) are
``TetherParams``' own.
"""
from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from . import options as opt

MU_EARTH = 3.986004418e14  #: Earth's gravitational parameter, m^3/s^2
R_EARTH = 6378137.0  #: Earth's equatorial radius, m
OMEGA_EARTH = 7.292115e-5  #: Earth's rotation rate (WGS 84), rad/s: the air's with ``corotation``
MAX_PARTICLES = 1_000_000  #: largest n_particles

#: the groups of parameters, in the order the docs and the command lines show them
GROUPS = ("system", "tether model", "drive", "orbit", "atmosphere")


@dataclass(frozen=True)
class When:
    """The model a parameter belongs to: it applies while ``field`` (an earlier parameter) is one of
    ``values`` (``op="in"``), none of them (``"not in"``), or above ``values[0]`` (``">"``)."""

    field: str
    op: str
    values: tuple
    model: str  #: the model in words, "the elastic tether"
    fix: str = ""  #: how to make it apply (default: "set <condition>")

    def holds(self, values: Mapping) -> bool:
        v = values[self.field]
        return v in self.values if self.op == "in" else (v not in self.values if self.op == "not in"
                                                          else v > self.values[0])

    def __str__(self) -> str:  # tether='elastic'; atmosphere != 'none'; eccentricity > 0
        if self.op == ">":
            return f"{self.field} > {self.values[0]:g}"
        join = " or " if self.op == "in" else " and "
        return join.join(f"{self.field}{'=' if self.op == 'in' else ' != '}{v!r}" for v in self.values)

    def flags(self) -> str:  # --tether elastic; --atmosphere other than none; --eccentricity > 0
        flag = PARAM[self.field].flag
        if self.op == ">":
            return f"{flag} > {self.values[0]:g}"
        return f"{flag} {'' if self.op == 'in' else 'other than '}{'|'.join(map(str, self.values))}"


ELASTIC = When("tether", "in", ("elastic",), "the elastic tether")
SLACK = When("tether", "in", ("slack",), "the slack tether")
SPEED = When("drive", "in", ("speed",), "the speed drive", "give drive_speed (the speed drive)")
FORCE = When("drive", "in", ("force",), "the force drive", "give drive_force (the force drive)")
ECCENTRIC = When("eccentricity", ">", (0.0,), "an eccentric orbit")
AIR = When("atmosphere", "not in", ("none",), "the drag", "choose an atmosphere")
CONSTANT = When("atmosphere", "in", ("constant",), "atmosphere='constant'")
MSIS = When("atmosphere", "in", ("msis",), "atmosphere='msis'")


@dataclass(frozen=True)
class Param:
    """One parameter: a field of ``TetherParams``.

    ``kind`` is ``"real"``, ``"int"``, ``"bool"`` or ``"choice"`` (choices and their meanings:
    ``options.OPTIONS``). ``low``/``high`` bound a number (``high_open``: ``< high``); a bound
    naming another field (``"length"``) is checked by ``TetherParams``' rules. ``default`` is the
    dataclass default; for a field left None the model uses ``unset`` (``unset_from`` says where it
    comes from, or what None means). ``when``: the model the field belongs to (None: every model);
    set while it does not apply, it is refused; ``needed``: it must be given when it applies.
    ``label``: the short name on a control (default the name); ``flag``: the command-line flag.
    """

    name: str
    group: str
    help: str
    unit: str = ""
    default: object = None
    low: float | str | None = None
    high: float | str | None = None
    high_open: bool = False
    kind: str = "real"
    when: When | None = None
    needed: bool = False
    unset: float | None = None
    unset_from: str = ""
    label: str = ""
    cli: str = ""

    @property
    def choices(self) -> tuple[str, ...]:
        return opt.choices(self.name) if self.kind == "choice" else ()

    @property
    def flag(self) -> str:
        return self.cli or "--" + self.name.replace("_", "-")

    @property
    def control_label(self) -> str:
        """A control's description: the label and the unit, "EA (N)"."""
        label = self.label or self.name
        return f"{label} ({self.unit})" if self.unit else label

    def is_set(self, value) -> bool:
        """Whether ``value`` sets the field (differs from its default: None or 0.0)."""
        return value is not None if self.default is None else value != self.default

    def span(self) -> str:
        """The allowed values in words: ``1000 <= altitude <= 1e+09 m``, ``one of 'paper', 'conserve'``."""
        if self.kind == "choice":
            return "one of " + ", ".join(map(repr, self.choices))
        if self.kind == "bool":
            return "True or False"
        text = f"{num(self.low)} <= {self.name} {'<' if self.high_open else '<='} {num(self.high)}"
        return f"{text} {self.unit}" if self.unit else text

    def check(self, value):
        """``value`` checked against the choices or range and converted; ValueError naming the field,
        the value and what is allowed."""
        name = self.name
        if self.kind == "choice":
            if value not in self.choices:
                raise ValueError(f"{name}={value!r} is not allowed; choose one of {', '.join(map(repr, self.choices))}")
            return value
        if self.kind == "bool":
            if not isinstance(value, (bool, np.bool_)) and value not in (0, 1):
                raise ValueError(f"{name}={value!r} must be True or False")
            return bool(value)
        if self.kind == "int":
            whole = isinstance(value, (int, np.integer)) and not isinstance(value, bool)
            if not whole or not self.low <= value <= self.high:
                raise ValueError(f"{name}={value!r} must be an integer, {self.span()}")
            return int(value)
        try:
            v = float(value)
        except (TypeError, ValueError):
            raise ValueError(f"{name}={value!r} is not a number; a finite real number is required") from None
        if not math.isfinite(v):
            raise ValueError(f"{name}={value!r} is outside the allowed range {self.span()} (not finite; a finite "
                             "real number is required)")
        if isinstance(self.low, str) or isinstance(self.high, str):
            return v  # bounded by another field: a rule of TetherParams checks it
        if not (self.low <= v and (v < self.high if self.high_open else v <= self.high)):
            raise ValueError(f"{name}={value!r} is outside the allowed range {self.span()}")
        return v


def num(x) -> str:
    """A bound as written in messages and docs: 1e+09, 0.1, 2 pi, or a field's name."""
    if isinstance(x, str):
        return x
    k = x / math.pi
    if x and float(k).is_integer() and abs(k) <= 4:
        return ("-" if k < 0 else "") + ("" if abs(k) == 1 else f"{abs(int(k))} ") + "pi"
    return f"{x:g}"


def _p(name, group, help, unit="", default=None, low=None, high=None, **kw) -> Param:
    return Param(name, group, help, unit, default, low, high, **kw)


_CHOICE = {"kind": "choice"}
#: every parameter, in the order of the ``TetherParams`` fields (a ``When`` names an earlier one). The
#: ranges are where the model means something and double precision neither overflows (altitude 1e300)
#: nor divides by zero (length 1e-300)
PARAMS: tuple[Param, ...] = (
    _p("altitude", "orbit", "altitude of the reference orbit above the equatorial radius, of its perigee if "
       "eccentric", "m", 400e3, 1e3, 1e9),
    _p("length", "system", "tether length L from the mother (top) to the subsatellite (bottom), below the altitude",
       "m", 1000.0, 1.0, 1e8, label="L"),
    _p("line_density", "system", "tether line density rho", "kg/m", 0.0004, 0.0, 1e3),
    _p("m_mother", "system", "mother satellite m_0, the top end body, farther from the Earth", "kg", 0.6, 1e-6, 1e9),
    _p("m_sub", "system", "subsatellite m_{N-1}, the bottom end body", "kg", 1.0, 1e-6, 1e9),
    _p("m_crawler", "system", "crawler mass m_c", "kg", 1.0, 1e-6, 1e9),
    _p("n_particles", "system", "number of particles N, end bodies included; each string is L/(N-1) long", "", 101,
       2, MAX_PARTICLES, kind="int", label="N", cli="--particles"),
    _p("lumping", "system", "tether mass lumping", "", opt.default("lumping"), **_CHOICE),
    _p("gravity", "orbit", "gravity model", "", opt.default("gravity"), **_CHOICE),
    _p("crossing", "tether model", "joint-crossing map, 'paper' for the rigid tether only", "",
       opt.default("crossing"), **_CHOICE),
    _p("tether", "tether model", "tether model", "", opt.default("tether"), **_CHOICE),
    _p("axial_stiffness", "tether model", "axial stiffness EA of each string", "N", None, 1.0, 1e12, when=ELASTIC,
       unset=opt.AXIAL_STIFFNESS, unset_from="options.AXIAL_STIFFNESS", label="EA"),
    _p("damping_ratio", "tether model", "damping ratio zeta of each string's axial mode", "", None, 0.0, 10.0,
       when=ELASTIC, unset=opt.DAMPING_RATIO, unset_from="options.DAMPING_RATIO", label="zeta"),
    _p("restitution", "tether model", "coefficient of restitution e of a string snapping taut: 0 it stays taut, "
       "1 it bounces back with its speed", "", None, 0.0, 1.0, when=SLACK, unset=opt.RESTITUTION,
       unset_from="options.RESTITUTION", label="restitution e"),
    _p("drive", "drive", "the crawler's drive", "", None, **_CHOICE,
       unset_from="inferred: 'speed' with drive_speed, 'force' with drive_force, else 'none'"),
    _p("drive_speed", "drive", "cruise speed V along the tether, > 0 toward the subsatellite, 0 holds the crawler",
       "m/s", None, -1e3, 1e3, when=SPEED, needed=True, unset_from="no speed drive", label="speed"),
    _p("drive_ramp", "drive", "duration of the (1 - cos) speed ramps at the start and before a stop", "s", 0.0,
       0.0, 1e7, when=SPEED, label="ramps"),
    _p("stop_at", "drive", "arc length from the mother where the crawler stops and the run ends, ahead of S0",
       "m", None, 0.0, "length", when=SPEED, unset_from="no stop: it drives on to the end body"),
    _p("drive_force", "drive", "thrust along the tether on the crawler, > 0 toward the subsatellite, its "
       "reaction on the tether", "N", None, -1e6, 1e6, when=FORCE, needed=True, unset_from="no force drive"),
    _p("friction", "drive", "Coulomb friction coefficient between crawler and tether", "", 0.0, 0.0, 10.0,
       when=FORCE),
    _p("friction_viscous", "drive", "viscous friction coefficient", "N s/m", 0.0, 0.0, 1e6, when=FORCE),
    _p("eccentricity", "orbit", "eccentricity e of the reference Keplerian orbit: 0 the paper's circular orbit, "
       "else altitude is the perigee's", "", 0.0, 0.0, 1.0, high_open=True),
    _p("true_anomaly", "orbit", "true anomaly of the reference orbit at t = 0; 0: the run starts at perigee",
       "rad", 0.0, -2 * math.pi, 2 * math.pi, when=ECCENTRIC),
    _p("inclination", "orbit", "inclination of the reference orbit to the equator, its ascending node on the "
       "inertial x axis and its perigee there: it matters with j2 and with the air's corotation only, a Kepler "
       "orbit's gravity not depending on it", "deg", 0.0, 0.0, 180.0),
    _p("j2", "orbit", "the Earth's oblateness J2 on every body, in the frame of a J2 reference orbit that starts "
       "at its ascending node: a 3D run, with gravity='exact'", "", False, kind="bool"),
    _p("atmosphere", "atmosphere", "air drag model, the air at rest in the inertial frame unless corotation", "",
       opt.default("atmosphere"), **_CHOICE),
    _p("air_density", "atmosphere", "the air density everywhere", "kg/m^3", None, 0.0, 10.0, when=CONSTANT,
       needed=True),
    _p("f107", "atmosphere", "daily solar radio flux at 10.7 cm", "sfu", None, 0.0, 500.0, when=MSIS,
       unset=opt.F107, unset_from="options.F107"),
    _p("f107a", "atmosphere", "81-day mean solar radio flux at 10.7 cm", "sfu", None, 0.0, 500.0, when=MSIS,
       unset=opt.F107A, unset_from="options.F107A"),
    _p("ap", "atmosphere", "daily geomagnetic index ap", "", None, 0.0, 400.0, when=MSIS, unset=opt.AP,
       unset_from="options.AP"),
    _p("drag_coefficient", "atmosphere", "drag coefficient of every body and of the strings in cross-flow", "",
       None, 0.0, 10.0, when=AIR, unset=opt.DRAG_COEFFICIENT, unset_from="options.DRAG_COEFFICIENT"),
    _p("tether_diameter", "atmosphere", "diameter of the line", "m", None, 1e-6, 0.1, when=AIR,
       unset_from="a solid Dyneema line of line_density: sqrt(4 rho / (pi options.LINE_MATERIAL_DENSITY)), "
                  "0.72 mm for MAST"),
    *(_p(f"area_{body}", "atmosphere", f"frontal area of the {what}", "m^2", None, 0.0, 100.0, when=AIR,
         unset=opt.BODY_AREA, unset_from="options.BODY_AREA")
      for body, what in (("mother", "mother"), ("sub", "subsatellite"), ("crawler", "crawler"))),
    _p("corotation", "atmosphere", "the air turns with the Earth (OMEGA_EARTH about its pole): a head wind of "
       "OMEGA_EARTH r cos i (0.49 km/s at 400 km on the equator) and, on an inclined orbit, a cross-track wind "
       "OMEGA_EARTH r sin i cos u that pushes out of the plane (a 3D state then); False: the air at rest in the "
       "inertial frame", "", False, when=AIR, kind="bool"),
    _p("mu", "orbit", "gravitational parameter of the central body", "m^3/s^2", MU_EARTH, 1e5, 1e21),
    _p("r_earth", "orbit", "equatorial radius of the central body", "m", R_EARTH, 1.0, 1e9),
)
#: parameters by name
PARAM: dict[str, Param] = {p.name: p for p in PARAMS}
NAMES = tuple(PARAM)
assert len(NAMES) == len(PARAMS) and all(p.group in GROUPS for p in PARAMS)
assert all(p.when is None or NAMES.index(p.when.field) < NAMES.index(p.name) for p in PARAMS)


def default(name: str):
    """The dataclass default of a parameter."""
    return PARAM[name].default


def in_use(name: str, value):
    """The value the model uses: ``value``, or the declared ``unset`` value when it is None."""
    return PARAM[name].unset if value is None else value


def units() -> dict[str, str]:
    """Parameter -> unit, for the parameters that have one."""
    return {p.name: p.unit for p in PARAMS if p.unit}


def check(values: Mapping) -> dict:
    """Every declared field of ``values`` (a mapping of all of them, ``drive`` resolved) checked and
    converted, in order: a field set where its model does not apply is refused, one that applies is
    checked against its choices or range, and a needed field must be given. Returns the new values."""
    out = dict(values)
    for p in PARAMS:
        value = out[p.name]
        if p.when is not None and not p.when.holds(out):
            if p.is_set(value):
                w = p.when
                raise ValueError(f"{p.name}={value!r} is an option of {w.model}; with {w.field}={out[w.field]!r} "
                                 f"leave it unset ({p.default!r}), or {w.fix or f'set {w}'}")
            continue
        if value is not None:
            out[p.name] = p.check(value)
    for p in PARAMS:
        if p.needed and out[p.name] is None and p.when.holds(out):
            raise ValueError(f"{p.when.field}={out[p.when.field]!r} needs {p.name}: {p.help}, {p.span()}")
    return out
