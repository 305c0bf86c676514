"""Air density tables (tetherlib.model.atmosphere) against numbers from their sources.

Exponential: Vallado, Fundamentals of Astrodynamics and Applications, 4th ed., Table 8-4, typed
in below from the book's table (not from the module). MSIS: the reference output that NRL
ships with NRLMSIS 2.1 (``msis2.1_test_ref_dp.txt`` of the NRLMSIS 2.1 distribution,
double-precision build, 4 significant digits, cgs units).
"""
from __future__ import annotations

import math
import socket

import numpy as np
import pytest

from tetherlib.model import atmosphere as atm
from tetherlib.model.params import TetherParams

# Vallado Table 8-4 rows used here: h0 (km), rho0 (kg/m^3), H (km)
V80 = (80.0, 1.905e-5, 5.799)
V100 = (100.0, 5.297e-7, 5.877)
V200 = (200.0, 2.789e-10, 37.105)
V400 = (400.0, 3.725e-12, 58.515)
V700 = (700.0, 3.614e-14, 88.667)
V1000 = (1000.0, 3.019e-15, 268.00)


def vallado(row, h):
    """rho0 exp(-(h - h0) / H) of one Vallado band at altitude h (m)."""
    h0, rho0, scale = row
    return rho0 * math.exp(-(h / 1e3 - h0) / scale)


@pytest.fixture(scope="module")
def exponential():
    return atm.density_table(TetherParams(atmosphere="exponential"))


def test_grid():
    table = atm.density_table(TetherParams(atmosphere="exponential"))
    assert (table.h0, table.dh, table.log_rho.shape, table.log_rho.dtype) == (80e3, 1e3, (1421,), np.float64)
    assert atm.density_table(TetherParams()) is None


@pytest.mark.parametrize("row", [V80, V100, V200, V400, V700, V1000])
def test_exponential_band_bases(exponential, row):
    assert atm.density(exponential, row[0] * 1e3) == pytest.approx(row[1], rel=1e-12)


@pytest.mark.parametrize("h, row", [(80.5e3, V80), (107.25e3, V100), (212.345e3, V200),
                                    (400.5e3, V400), (449.999e3, V400), (787.65e3, V700),
                                    (1000.25e3, V1000), (1234.567e3, V1000), (1499.9e3, V1000)])
def test_exponential_between_nodes(exponential, h, row):
    assert atm.density(exponential, h) == pytest.approx(vallado(row, h), rel=1e-12)


def test_exponential_vectorised_and_clamped(exponential):
    h = np.array([50e3, 80e3, 400.5e3, 1500e3, 3000e3])
    want = [V80[1], V80[1], vallado(V400, 400.5e3), vallado(V1000, 1500e3), vallado(V1000, 1500e3)]
    np.testing.assert_allclose(atm.density(exponential, h), want, rtol=1e-12)
    assert isinstance(atm.density(exponential, 400e3), float)
    assert math.isnan(atm.density(exponential, math.nan))


# NRLMSIS 2.1 reference output (NRL, msis2.1_test_ref_dp.txt): iyd, sec, alt (km), glat, glong,
# f107a, f107, Ap, and the total mass density rho in g/cm^3 as printed (4 digits). The two cases
# closest to 400 km.
MSIS21_REF = [
    (80228, 60210, 400.6, 15.2, -112.7, 180.0, 186.9, 5.0, 0.4354e-14),
    (74213, 39510, 399.1, -24.4, 119.1, 86.5, 84.8, 6.0, 0.9457e-15),
]


@pytest.mark.parametrize("iyd, sec, alt, lat, lon, f107a, f107, ap, rho_cgs", MSIS21_REF)
def test_msis_against_nrl_reference(iyd, sec, alt, lat, lon, f107a, f107, ap, rho_cgs):
    year, doy = 1900 + iyd // 1000, iyd % 1000
    date = np.datetime64(f"{year}-01-01T00:00:00") + np.timedelta64(doy - 1, "D") + np.timedelta64(sec, "s")
    rho = atm.msis_density(alt * 1e3, lon, lat, f107=f107, f107a=f107a, ap=ap, date=date)
    assert rho.shape == (1, 1)
    want = rho_cgs * 1e3  # g/cm^3 -> kg/m^3
    # 4 printed digits: allow one unit in the last one (rounding, plus pymsis passing its inputs
    # to the Fortran in single precision: at 400.6 km it is off by 1.2e-5, half a unit is 1.1e-4)
    unit = 10.0 ** (math.floor(math.log10(want)) - 3)
    assert abs(rho[0, 0] - want) <= unit


def msis_table(f107, ap=4.0):
    return atm.density_table(TetherParams(atmosphere="msis", f107=f107, f107a=f107, ap=ap))


def test_msis_table_is_the_local_time_mean_at_the_equator():
    import pymsis  # the 24-longitude mean at 400 km, computed here straight from pymsis

    lons = np.arange(24) * 15.0
    out = pymsis.calculate(np.datetime64("2020-03-20T12:00"), lons, 0.0, 400.0, [150.0], [150.0], [[4.0] * 7])
    want = float(np.mean(out[..., 0]))
    assert atm.density(msis_table(150.0), 400e3) == pytest.approx(want, rel=1e-6)


def test_msis_solar_cycle():
    # The solar-cycle change of the density at 400 km is about an order of magnitude (King-Hele,
    # Satellite Orbits in an Atmosphere, 1987; Emmert 2015, Adv. Space Res. 56, 773): accept a
    # factor 5 ... 30 between f107 = f107a = 250 and 70 (ap 4). Ignored fluxes give 1.
    low, high = (atm.density(msis_table(f), 400e3) for f in (70.0, 250.0))
    assert 5.0 < high / low < 30.0


def test_msis_near_vallado_at_moderate_activity(exponential):
    # Vallado's table is CIRA-72 at moderate activity: MSIS at f107 = 150 within a factor 2
    msis = msis_table(150.0)
    for h in (300e3, 400e3, 500e3):
        assert 0.5 < atm.density(msis, h) / atm.density(exponential, h) < 2.0


def test_msis_makes_no_network_access(monkeypatch):
    import pymsis.utils

    def refuse(*args, **kwargs):
        raise AssertionError("network or space-weather access during density_table")

    monkeypatch.setattr(socket, "socket", refuse)
    monkeypatch.setattr(socket, "create_connection", refuse)
    monkeypatch.setattr(pymsis.utils, "get_f107_ap", refuse)
    monkeypatch.setattr(pymsis.msis, "get_f107_ap", refuse)
    table = atm.density_table(TetherParams(atmosphere="msis"))
    assert np.all(np.isfinite(table.log_rho))
    assert np.all(np.diff(table.log_rho) < 0.0)  # density falls with altitude


@pytest.mark.parametrize("rho", [1.2e-11, 3.0e-7, 1.225])
def test_constant(rho):
    table = atm.density_table(TetherParams(atmosphere="constant", air_density=rho))
    h = np.array([0.0, 80e3, 250.5e3, 400e3, 1499.5e3, 5e6])
    np.testing.assert_allclose(atm.density(table, h), rho, rtol=1e-14)


def test_constant_zero():
    table = atm.density_table(TetherParams(atmosphere="constant", air_density=0.0))
    assert np.all(np.isfinite(table.log_rho))
    assert atm.density(table, 400e3) < 1e-299


def test_check_range():
    atm.check_range(TetherParams())  # MAST, no air
    atm.check_range(TetherParams(atmosphere="exponential"))  # MAST at 400 km
    atm.check_range(TetherParams(altitude=81e3, atmosphere="msis"))  # lowest point at 80 km exactly
    atm.check_range(TetherParams(altitude=60e3))  # no air: no table
    with pytest.raises(ValueError, match=r"altitude=60000.0 m .*80 km"):
        atm.check_range(TetherParams(altitude=60e3, atmosphere="exponential"))
    with pytest.raises(ValueError, match="altitude="):
        atm.check_range(TetherParams(altitude=80.5e3, atmosphere="constant", air_density=1e-9))
    # apogee: a = (r + 400 km) / (1 - e), apogee altitude + 1 km > 1500 km for e = 0.1
    with pytest.raises(ValueError, match=r"eccentricity=0.1 .*1500 km"):
        atm.check_range(TetherParams(eccentricity=0.1, atmosphere="msis"))
    atm.check_range(TetherParams(eccentricity=0.05, atmosphere="msis"))  # apogee ~1114 km
    # a circular orbit too high: the altitude is named first (the CLI's flag is --altitude)
    with pytest.raises(ValueError, match=r"^altitude=2000000.0 m with eccentricity=0.0 .*1500 km"):
        atm.check_range(TetherParams(altitude=2000e3, atmosphere="msis"))


@pytest.mark.parametrize("model, changes", [("msis", {"f107": 70.0}), ("msis", {"f107a": 70.0}),
                                            ("msis", {"ap": 30.0}), ("constant", {"air_density": 2e-12})])
def test_band_fit_is_kept_per_density_parameter(model, changes):
    # the fit is kept between runs: the same parameters give the same fit, and every parameter
    # the density depends on gives another one (a key that left one out would hand back the old fit)
    base = TetherParams(atmosphere=model, **({"air_density": 1e-12} if model == "constant" else {}))
    fit = atm.fit_band(base)
    assert atm.fit_band(base.with_()) is fit
    other = atm.fit_band(base.with_(**changes))
    assert other is not fit and not np.array_equal(other.coef[:1], fit.coef[:1])
    # the same numbers as a fit computed afresh, and no run can change the kept one
    fresh = atm._fit_band.__wrapped__(*atm._density_key(base), *atm.band(base))
    assert np.array_equal(fresh.coef, fit.coef) and fresh.max_error == fit.max_error
    with pytest.raises(ValueError):
        fit.coef[0] = 0.0


def test_band_fit_is_kept_per_band():
    p = TetherParams(atmosphere="exponential")
    assert atm.fit_band(p.with_(altitude=500e3)) is not atm.fit_band(p)
    assert atm.fit_band(p.with_(eccentricity=0.01)).half_width > atm.fit_band(p).half_width


def test_series_reach_is_kept_per_band_and_length():
    from tetherlib.core import environment as env_core
    from tetherlib.model.system import build_system, series_reach

    p = TetherParams(atmosphere="msis", altitude=250e3)  # a steep band: the reach is short
    sy = build_system(p)
    air, coef = np.array(sy.air), np.array(sy.air_rho)
    reach = air[env_core.AIR_REACH]
    air[env_core.AIR_REACH] = 0.0  # as build_system asks, before it sets it
    fit = atm.fit_band(p)
    assert series_reach(air, coef, p.length, fit.max_error) == reach
    assert reach == series_reach.__globals__["_series_reach"].__wrapped__(
        air.tobytes(), coef.tobytes(), p.length, fit.max_error)
    # another length is another question: asked for 50 km of tether, the series holds less far
    assert series_reach(air, coef, 50e3, fit.max_error) != reach


def test_density_fields_come_from_the_declaration():
    # the fields declared for one atmosphere alone: what its density (and the fit's key) depends on
    assert atm.density_fields("constant") == ("air_density",)
    assert set(atm.density_fields("msis")) == {"f107", "f107a", "ap"}
    assert atm.density_fields("exponential") == () == atm.density_fields("none")
