"""Air density tables for atmospheric drag (``docs/model.md`` 16).

``density_table`` tabulates a model's natural log of density on a uniform altitude grid
``H_MIN ... H_MAX`` in steps of ``DH`` (1421 nodes; ``density`` interpolates it linearly, exact
for a piecewise-exponential model whose band edges are on nodes): the reference for plots and
checks. The compiled kernel does not interpolate it: a run fits the model's log density on its
own altitude band with a smooth Chebyshev series (``fit_band``; ``docs/model.md`` 16.3), since a
kink at every node would cost the integrator rejected steps. Altitude is height above the
central body's equatorial radius (``params.r_earth``), m; density is in kg/m^3.

Models (``TetherParams.atmosphere``):

- ``constant``: ``air_density`` at every node.
- ``exponential``: the piecewise-exponential atmosphere of D. A. Vallado, *Fundamentals of
  Astrodynamics and Applications*, 4th ed. (Microcosm Press, 2013), Table 8-4, p. 567 (the U.S.
  Standard Atmosphere 1976 at 0 km, CIRA-72 from 25 to 500 km, CIRA-72 with an exospheric
  temperature of 1000 K from 500 to 1000 km): ``rho0 exp(-(h - h0) / H)`` in the band
  ``h0 <= h < h1``, the 1000 km band extended above 1000 km. No solar-cycle dependence.
- ``msis``: NRLMSIS 2.1 (J. T. Emmert et al., "NRLMSIS 2.0: A whole-atmosphere empirical model
  of temperature and neutral species densities", Earth and Space Science 8, e2020EA001321,
  2021; version 2.1 adds NO) through ``pymsis``, at the stated ``f107``, ``f107a``, ``ap`` (no
  space-weather file is read or downloaded), at ``MSIS_EPOCH``, latitude 0, averaged over 24
  longitudes: over local time, the diurnal bulge as an equatorial orbit sees it.
"""
from __future__ import annotations

import functools
import math
from typing import NamedTuple

import numpy as np

from .declare import PARAMS

H_MIN = 80e3  #: m, lowest node of the density grid
H_MAX = 1500e3  #: m, highest node of the density grid
DH = 1e3  #: m, node spacing
N_NODES = int(round((H_MAX - H_MIN) / DH)) + 1  #: 1421 nodes
RHO_FLOOR = 1e-300  #: kg/m^3, tabulated for air_density = 0 (log 0 is -inf); its drag is nothing

#: Vallado (2013) Table 8-4: base altitude h0 (km), nominal density rho0 (kg/m^3), scale height
#: H (km). Only the bands from 80 km up reach the grid.
VALLADO_TABLE = (
    (0.0, 1.225, 7.249), (25.0, 3.899e-2, 6.349), (30.0, 1.774e-2, 6.682),
    (40.0, 3.972e-3, 7.554), (50.0, 1.057e-3, 8.382), (60.0, 3.206e-4, 7.714),
    (70.0, 8.770e-5, 6.549), (80.0, 1.905e-5, 5.799), (90.0, 3.396e-6, 5.382),
    (100.0, 5.297e-7, 5.877), (110.0, 9.661e-8, 7.263), (120.0, 2.438e-8, 9.473),
    (130.0, 8.484e-9, 12.636), (140.0, 3.845e-9, 16.149), (150.0, 2.070e-9, 22.523),
    (180.0, 5.464e-10, 29.740), (200.0, 2.789e-10, 37.105), (250.0, 7.248e-11, 45.546),
    (300.0, 2.418e-11, 53.628), (350.0, 9.518e-12, 53.298), (400.0, 3.725e-12, 58.515),
    (450.0, 1.585e-12, 60.828), (500.0, 6.967e-13, 63.822), (600.0, 1.454e-13, 71.835),
    (700.0, 3.614e-14, 88.667), (800.0, 1.170e-14, 124.64), (900.0, 5.245e-15, 181.05),
    (1000.0, 3.019e-15, 268.00),
)
#: UTC epoch of the MSIS table: 12:00 on 2020-03-20, the day of the March equinox (03:50 UTC),
#: so the Sun is over the equator and the season is neither hemisphere's summer
MSIS_EPOCH = np.datetime64("2020-03-20T12:00:00")
MSIS_VERSION = 2.1  #: NRLMSIS version evaluated by pymsis
#: deg, longitudes averaged over: 24 equally spaced, so at MSIS_EPOCH every hour of local solar time
MSIS_LONGITUDES = np.arange(24) * 15.0


class AirTable(NamedTuple):
    """Natural log of the air density on a uniform altitude grid.

    Attributes
    ----------
    h0 : float
        Altitude of the first node, m.
    dh : float
        Node spacing, m.
    log_rho : numpy.ndarray
        ``log(rho)`` at the nodes ``h0 + k dh``, k = 0 ... K-1 (float64, rho in kg/m^3).
    """

    h0: float
    dh: float
    log_rho: np.ndarray


def grid() -> np.ndarray:
    """Altitudes of the table's nodes, ``H_MIN ... H_MAX`` in steps of ``DH``, m."""
    return H_MIN + DH * np.arange(N_NODES)


def density(table: AirTable, h):
    """Air density at altitude ``h`` from a table, as the compiled kernel computes it.

    ``log rho`` is interpolated linearly between the nodes bracketing ``h``,
    ``a + w (b - a)`` with ``w`` the fraction of the step, and ``h`` is clamped to the grid
    ``[h0, h0 + (K-1) dh]`` (below it the lowest node's density, above it the highest's).

    Parameters
    ----------
    table : AirTable
        The table.
    h : float or array_like
        Altitude above the equatorial radius, m (NaN gives NaN).

    Returns
    -------
    float or numpy.ndarray
        Density, kg/m^3, of the shape of ``h``.
    """
    h = np.asarray(h, dtype=float)
    lr = np.asarray(table.log_rho, dtype=float)
    x = np.clip((h - table.h0) / table.dh, 0.0, lr.size - 1.0)
    i = np.floor(np.nan_to_num(x)).astype(np.intp)  # at the top node: i = K-1, w = 0
    j = np.minimum(i + 1, lr.size - 1)
    w = x - i
    rho = np.exp(lr[i] + w * (lr[j] - lr[i]))
    return float(rho) if rho.ndim == 0 else rho


def _exponential_log_rho(h: np.ndarray) -> np.ndarray:
    """``log rho`` (rho in kg/m^3) of Vallado's Table 8-4 at altitudes ``h`` (m, >= 0)."""
    h0, rho0, scale = (np.array(c) * f for c, f in zip(zip(*VALLADO_TABLE), (1e3, 1.0, 1e3)))
    k = np.searchsorted(h0, h, side="right") - 1
    return np.log(rho0[k]) - (h - h0[k]) / scale[k]


def msis_density(h, lon, lat, *, f107: float, f107a: float, ap: float,
                 date=MSIS_EPOCH) -> np.ndarray:
    """Total mass density of NRLMSIS 2.1 (pymsis) on a longitude x altitude grid, one call.

    The space weather is passed explicitly (``ap`` as the 7-value array, the daily ap in all
    7: pymsis's default daily-ap mode reads only the first), so pymsis reads and fetches no
    space-weather data.

    Parameters
    ----------
    h : float or array_like
        Geodetic altitudes, m (at latitude 0: height above the WGS84 equatorial radius).
    lon : float or array_like
        Geodetic longitudes, deg.
    lat : float
        Geodetic latitude, deg.
    f107, f107a : float
        Daily (previous day) and 81-day mean 10.7 cm solar radio flux, sfu.
    ap : float
        Daily geomagnetic index ap.
    date : numpy.datetime64
        UTC epoch (default ``MSIS_EPOCH``).

    Returns
    -------
    numpy.ndarray
        Density, kg/m^3, of shape ``(len(lon), len(h))``.
    """
    try:
        import pymsis
    except ImportError as exc:  # pragma: no cover - pymsis is a dependency
        raise ImportError("atmosphere='msis' needs pymsis (pip install pymsis==0.13.0)") from exc
    h_km = np.atleast_1d(np.asarray(h, dtype=float)) / 1e3
    lon = np.atleast_1d(np.asarray(lon, dtype=float))
    out = pymsis.calculate(np.datetime64(date), lon, [float(lat)], h_km, [float(f107)], [float(f107a)],
                           [[float(ap)] * 7], version=MSIS_VERSION)
    return np.asarray(out[..., pymsis.Variable.MASS_DENSITY], dtype=float).reshape(lon.size, h_km.size)


def density_table(params) -> AirTable | None:
    """The air density table of a system, on the grid ``H_MIN ... H_MAX`` step ``DH``.

    Parameters
    ----------
    params : TetherParams
        The system; ``params.atmosphere`` chooses the model and ``params.drag`` gives the
        values in use (defaults filled in).

    Returns
    -------
    AirTable or None
        None for ``atmosphere="none"``. ``constant``: ``log(max(air_density, RHO_FLOOR))`` at
        every node (air_density = 0 becomes 1e-300 kg/m^3, whose drag is nothing).
        ``exponential``: Vallado's Table 8-4. ``msis``: NRLMSIS 2.1 at ``MSIS_EPOCH``,
        latitude 0, the mean density over ``MSIS_LONGITUDES``.
    """
    if params.atmosphere == "none":
        return None
    log_rho = log_density(params, grid())
    return AirTable(H_MIN, DH, np.ascontiguousarray(log_rho, dtype=np.float64))


def check_range(params) -> None:
    """Refuse a system whose tether leaves the density table's altitudes.

    The lowest point is the perigee altitude minus the tether length, the highest the apogee
    altitude ``a (1 + e) - r_earth`` plus the length; both must lie in ``[H_MIN, H_MAX]``
    for every atmosphere but ``none``.

    Parameters
    ----------
    params : TetherParams
        The system.

    Raises
    ------
    ValueError
        One line naming the parameter, its value and the allowed range.
    """
    if params.atmosphere == "none":
        return
    low = params.altitude - params.length
    if low < H_MIN:
        raise ValueError(
            f"altitude={params.altitude!r} m puts the tether's lowest point (altitude - length) at "
            f"{low / 1e3:.6g} km, below the air tables' {H_MIN / 1e3:g} km; with "
            f"atmosphere={params.atmosphere!r} allowed is altitude >= {(H_MIN + params.length) / 1e3:.6g} km")
    high = params.semi_major_axis * (1.0 + params.eccentricity) - params.r_earth + params.length
    if high > H_MAX:
        # the message leads with the parameter that puts the tether there (the CLI names its flag):
        # the altitude on a circular orbit, the eccentricity on an eccentric one
        first, second = f"altitude={params.altitude!r} m", f"eccentricity={params.eccentricity!r}"
        if params.eccentricity > 0.0:
            first, second = second, first
        raise ValueError(
            f"{first} with {second} puts the tether's highest point (apogee altitude + length) at "
            f"{high / 1e3:.6g} km, above the air tables' {H_MAX / 1e3:g} km; with "
            f"atmosphere={params.atmosphere!r} the apogee altitude must be <= {(H_MAX - params.length) / 1e3:.6g} km")


#: m, the run's altitude band reaches this far beyond the tether's lowest and highest point at
#: the start: the orbit's decay over a run (at 400 km, ~0.1 m/s for MAST with its tether's drag)
MARGIN = 20e3
FIT_TOL = 3e-6  #: largest error of the band's fit of log density (relative density error); MSIS
#: itself is noisy at ~1e-6 (pymsis passes its inputs to the model in single precision)
MAX_DEGREE = 24  #: highest degree of the band's Chebyshev fit


class AirBand(NamedTuple):
    """log density (kg/m^3) as a Chebyshev series in x = (h - center) / half_width on the
    altitudes a run sees (``fit_band``): smooth, so that the integrator's error control does
    not meet the table's kinks at every node a body crosses.

    Attributes
    ----------
    center, half_width : float
        m.
    coef : ndarray
        Chebyshev coefficients, lowest degree first.
    max_error : float
        Largest |fit - table| of log density over the band.
    """

    center: float
    half_width: float
    coef: np.ndarray
    max_error: float


def band(params, radii: tuple[float, float] | None = None) -> tuple[float, float]:
    """(lowest, highest) altitude, m, of the run's band: the tether's extent over the reference
    orbit from perigee to apogee (or over ``radii``, the reference orbit's least and greatest radius
    in m, given: the J2 orbit's), ``MARGIN`` beyond it, within the table."""
    if radii is None:
        lo_ref, hi_ref = params.altitude, params.semi_major_axis * (1.0 + params.eccentricity) - params.r_earth
    else:
        lo_ref, hi_ref = radii[0] - params.r_earth, radii[1] - params.r_earth
    low = lo_ref - params.length - MARGIN
    high = hi_ref + params.length + MARGIN
    return max(low, H_MIN), min(high, H_MAX)


def density_fields(model: str) -> tuple[str, ...]:
    """The parameters the density of atmosphere ``model`` depends on: those the declaration
    (``declare.PARAMS``) gives to that atmosphere alone (``air_density``; ``f107``, ``f107a``, ``ap``)."""
    return tuple(p.name for p in PARAMS if p.when is not None and p.when.field == "atmosphere"
                 and p.when.op == "in" and p.when.values == (model,))


def _density_key(params) -> tuple:
    d = params.drag
    return params.atmosphere, tuple(float(d[n]) for n in density_fields(params.atmosphere))


def log_density(params, h) -> np.ndarray:
    """Natural log of the model's density (kg/m^3) at altitudes h (m), from the model itself,
    not its table: MSIS evaluated there, the exponential model's bands exactly."""
    return _log_density(*_density_key(params), np.atleast_1d(np.asarray(h, dtype=float)))


def _log_density(model: str, values: tuple, h: np.ndarray) -> np.ndarray:
    if model == "constant":
        return np.full(h.size, math.log(max(values[0], RHO_FLOOR)))
    if model == "exponential":
        return _exponential_log_rho(h)
    if model == "msis":
        f107, f107a, ap = values
        rho = msis_density(h, MSIS_LONGITUDES, 0.0, f107=f107, f107a=f107a, ap=ap)
        return np.log(np.maximum(rho.mean(axis=0), RHO_FLOOR))
    raise ValueError(f"atmosphere={model!r} has no density; choose 'constant', 'exponential' or 'msis'")


def fit_band(params, radii: tuple[float, float] | None = None) -> AirBand:
    """:func:`log_density` on :func:`band` (``radii`` as there) as a Chebyshev series of the lowest
    degree (<= ``MAX_DEGREE``) within ``FIT_TOL``. A model with kinks (the exponential one's band
    edges) keeps the best fit and says its error in ``max_error`` (4e-4 at 400 km).

    Kept per model, density parameters and band (its ``coef`` read-only): MSIS on the fit's 801
    altitudes and the fit itself were ~15 ms of every run's set-up, twice per ``simulate``,
    as much as a 1000 s run of N = 101 takes to integrate."""
    lo, hi = band(params, radii)
    return _fit_band(*_density_key(params), float(lo), float(hi))


@functools.lru_cache(maxsize=64)
def _fit_band(model: str, values: tuple, lo: float, hi: float) -> AirBand:
    c, w = 0.5 * (lo + hi), 0.5 * (hi - lo)
    x = np.cos(np.pi * (np.arange(801) + 0.5) / 801)  # Chebyshev points: no Runge wiggles
    y = _log_density(model, values, c + w * x)
    full = np.polynomial.chebyshev.chebfit(x, y, 64)  # truncations of it are near-best fits
    best = None
    for deg in range(2, MAX_DEGREE + 1):
        coef = full[:deg + 1].copy()
        err = float(np.max(np.abs(np.polynomial.chebyshev.chebval(x, coef) - y)))
        if best is None or err < best.max_error:
            best = AirBand(c, w, coef, err)
        if err < FIT_TOL:
            break
    best.coef.setflags(write=False)  # shared by every run that asks for this band
    return best
