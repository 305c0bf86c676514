"""System parameters: one frozen object per tether system, Table 1 of the paper as the default.

Reference: H. A. Fujii, T. Watanabe, T. Kusagaya, D. Sato, M. Ohta, "Dynamics of a Flexible
Space Tether Equipped with a Crawler Mass", Engineering Note, Table 1 (MAST: multi-application
survivable tether experiment). Choices the paper leaves open are described in
``docs/model.md``; the options and their meanings are in ``tetherlib.model.options``.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field, fields, replace

import numpy as np

from . import drive as dr
from .atmosphere import density_fields
from .declare import MAX_PARTICLES, MU_EARTH, R_EARTH  # noqa: F401 -- part of this module's API
from .declare import AIR, PARAMS, check, default, in_use
from .options import LINE_MATERIAL_DENSITY
from .param_docs import numpydoc


def _check_finite(name: str, value) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name}={value!r} is not a number; a finite real number is required") from None
    if not math.isfinite(v):
        raise ValueError(f"{name}={value!r} is not finite; a finite real number is required")
    return v


def _check_positive(name: str, value) -> float:
    v = _check_finite(name, value)
    if v <= 0.0:
        raise ValueError(f"{name}={value!r} must be > 0")
    return v


#: (low, high, unit) of every real field with numeric bounds, from the declaration (``declare.PARAMS``)
RANGES = {p.name: (p.low, p.high, p.unit) for p in PARAMS
          if p.kind == "real" and all(isinstance(b, float) for b in (p.low, p.high))}
MIN_PARTICLE_MASS = 1.0e-9  #: kg, lightest interior particle rho * Lc (the chain solve needs it)


#: j2=True with these fields: what it needs (``docs/model.md`` 16.6)
_J2_NEEDS = (("gravity", "exact", "the J2 frame takes gravity exactly, the central part as a difference"),
             ("crossing", "elastic", "or 'plastic': the printed Eqs. 14-15 are planar"))


def _check_j2(p) -> None:
    for name, want, why in _J2_NEEDS:
        value = getattr(p, name)
        if value != want and not (name == "crossing" and value == "plastic"):
            raise ValueError(f"{name}={value!r} with j2=True is not built: use {name}={want!r} ({why})")


@dataclass(frozen=True)
class TetherParams:
    """A flexible tether of N particles joined by massless strings (rigid or elastic), with a crawler.

    All quantities are SI. Construct with keywords; every field is validated and a bad value
    raises ``ValueError`` naming the field, the value and what is allowed: its choices or range
    (declared in ``tetherlib.model.declare``, tabled in ``docs/parameters.md``), a field of a model
    other than the chosen one (``axial_stiffness`` with the rigid tether, ``f107`` without
    ``atmosphere="msis"``, ...) refused, and the rules that tie fields together: the tether below
    the altitude, interior particles of at least 1e-9 kg, ``crossing="paper"`` for the rigid
    tether only, the speed drive's stop on the tether. The drive, None by default, is inferred:
    ``speed`` with ``drive_speed``, ``force`` with ``drive_force``, else ``none``.


    """

    altitude: float = default("altitude")
    length: float = default("length")
    line_density: float = default("line_density")
    m_mother: float = default("m_mother")
    m_sub: float = default("m_sub")
    m_crawler: float = default("m_crawler")
    n_particles: int = default("n_particles")
    lumping: str = default("lumping")
    gravity: str = default("gravity")
    crossing: str = default("crossing")
    tether: str = default("tether")
    axial_stiffness: float | None = default("axial_stiffness")
    damping_ratio: float | None = default("damping_ratio")
    restitution: float | None = default("restitution")
    drive: str | None = default("drive")
    drive_speed: float | None = default("drive_speed")
    drive_ramp: float = default("drive_ramp")
    stop_at: float | None = default("stop_at")
    drive_force: float | None = default("drive_force")
    friction: float = default("friction")
    friction_viscous: float = default("friction_viscous")
    eccentricity: float = default("eccentricity")
    true_anomaly: float = default("true_anomaly")
    inclination: float = default("inclination")
    j2: bool = default("j2")
    atmosphere: str = default("atmosphere")
    air_density: float | None = default("air_density")
    f107: float | None = default("f107")
    f107a: float | None = default("f107a")
    ap: float | None = default("ap")
    drag_coefficient: float | None = default("drag_coefficient")
    tether_diameter: float | None = default("tether_diameter")
    area_mother: float | None = default("area_mother")
    area_sub: float | None = default("area_sub")
    area_crawler: float | None = default("area_crawler")
    corotation: bool = default("corotation")
    mu: float = default("mu")
    r_earth: float = default("r_earth")
    _masses: np.ndarray = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        values = {p.name: getattr(self, p.name) for p in PARAMS}
        values["drive"] = dr.resolve(values)
        # the declaration's checks: choices, ranges, a field of another model refused, needed fields
        for name, value in check(values).items():
            object.__setattr__(self, name, value)
        # the rules that tie fields together
        if self.length >= self.altitude:
            raise ValueError(f"length={self.length!r} m must be below altitude={self.altitude!r} m: "
                             "the tether hanging below the centre of mass would reach the ground")
        if self.tether != "rigid" and self.crossing == "paper":
            raise ValueError("crossing='paper' (the printed Eqs. 14-15) is written for rigid strings; "
                             f"with tether={self.tether!r} choose crossing='elastic' or 'plastic'")
        dr.check_rules(self)
        if self.j2:
            _check_j2(self)
        n, rho = self.n_particles, self.line_density
        m = np.full(n, rho * self.string_length)
        m[0], m[-1] = self.m_mother, self.m_sub
        if self.lumping == "conserve":
            m[0] += 0.5 * rho * self.string_length
            m[-1] += 0.5 * rho * self.string_length
        if n > 2 and rho * self.string_length < MIN_PARTICLE_MASS:
            # rho = 0 with interior particles leaves massless particles: the chain is singular.
            raise ValueError(
                f"line_density={rho!r} kg/m gives interior particles of {rho * self.string_length:.3g} kg "
                f"for n_particles={n}, below {MIN_PARTICLE_MASS:g} kg; use a larger line_density, "
                "fewer particles, or n_particles=2")
        m.setflags(write=False)
        object.__setattr__(self, "_masses", m)

    # -- the orbit and the air: values in use ---------------------------------------------
    @property
    def perigee_radius(self) -> float:
        """Perigee radius of the reference orbit, r_earth + altitude, m."""
        return self.r_earth + self.altitude

    @property
    def semi_major_axis(self) -> float:
        """Semi-major axis of the reference orbit, perigee radius / (1 - e), m."""
        return self.perigee_radius / (1.0 - self.eccentricity)

    @property
    def drag(self) -> dict | None:
        """The drag settings in use (unset fields at their defaults), None without air."""
        if self.atmosphere == "none":
            return None
        d = self.tether_diameter
        if d is None:
            d = math.sqrt(4.0 * self.line_density / (math.pi * LINE_MATERIAL_DENSITY))
        names = tuple(p.name for p in PARAMS if p.when is AIR) + density_fields(self.atmosphere)
        return {name: d if name == "tether_diameter" else in_use(name, getattr(self, name)) for name in names}

    # -- derived quantities ------------------------------------------------------------
    @property
    def EA(self) -> float | None:
        """Axial stiffness of the elastic tether, N (None for the rigid and slack tethers)."""
        return in_use("axial_stiffness", self.axial_stiffness) if self.tether == "elastic" else None

    @property
    def e(self) -> float | None:
        """Coefficient of restitution of the slack tether (None for the other tethers)."""
        return in_use("restitution", self.restitution) if self.tether == "slack" else None

    @property
    def zeta(self) -> float | None:
        """Damping ratio of each string's axial mode (None for the rigid and slack tethers)."""
        return in_use("damping_ratio", self.damping_ratio) if self.tether == "elastic" else None

    @property
    def string_length(self) -> float:
        """String length Lc = L/(N-1), m."""
        return self.length / (self.n_particles - 1)

    @property
    def orbit_radius(self) -> float:
        """Reference orbit radius R0 = r_earth + altitude, m: the circular orbit's, the perigee's of
        an eccentric one."""
        return self.r_earth + self.altitude

    @property
    def mean_motion(self) -> float:
        """Mean motion of the reference orbit n = sqrt(mu / a^3), rad/s (a = R0 on a circular orbit)."""
        return math.sqrt(self.mu / self.semi_major_axis**3)

    @property
    def tether_masses(self) -> np.ndarray:
        """Particle masses m_0 .. m_{N-1} (read-only), kg."""
        return self._masses

    @property
    def total_mass(self) -> float:
        """Total mass of tether particles and crawler, kg."""
        return float(self._masses.sum() + self.m_crawler)

    @property
    def neutral_point(self) -> float:
        """Arc length from the mother of the tether particles' centre of mass, m.

        A crawler placed there on a straight vertical tether stays put (linear gravity gradient).
        """
        s = np.arange(self.n_particles) * self.string_length
        return float(np.dot(self._masses, s) / self._masses.sum())

    def with_(self, **changes) -> "TetherParams":
        """A copy with some fields changed (validated again).

        Changing a drive field without ``drive`` infers the drive again (``drive=None``).
        """
        if "drive" not in changes and any(name in changes for name in dr.DRIVE_FIELD_NAMES):
            changes["drive"] = None
        return replace(self, **changes)

    def as_dict(self) -> dict:
        """Plain dict of the constructor fields (for JSON and ``.npz`` metadata)."""
        return {f.name: getattr(self, f.name) for f in fields(self) if f.init}


TetherParams.__doc__ += "\n" + "\n".join("    " + line if line else "" for line in numpydoc().splitlines())

#: Table 1 of the paper (MAST), 101 particles: the default parameter set of every figure.
MAST = TetherParams()
#: The paper's simplified six-mass model (Fig. 6): Table 1 with N = 6.
MAST_6 = TetherParams(n_particles=6)
