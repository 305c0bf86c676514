"""Parameters: Table 1, derived quantities from first principles, validation of every field."""
import math

import numpy as np
import pytest

import tetherlib as tl
from tetherlib import MAST, TetherParams


def test_table1_values():
    p = MAST
    assert (p.altitude, p.length, p.line_density, p.m_mother, p.m_sub, p.m_crawler, p.n_particles) == (
        400e3, 1000.0, 0.0004, 0.6, 1.0, 1.0, 101)
    assert p.string_length == 10.0 and tl.MAST_6.string_length == 200.0
    assert p.orbit_radius == 6378137.0 + 400e3
    assert math.isclose(p.mean_motion, math.sqrt(3.986004418e14 / 6778137.0**3), rel_tol=1e-15)


@pytest.mark.parametrize("N", [2, 3, 6, 101, 1001])
def test_lumping_and_neutral_point_closed_form(N):
    L, rho, m0, m1 = 1000.0, 4e-4, 0.6, 1.0
    Lc = L / (N - 1)
    # paper lumping: interior particles rho*Lc at s = i*Lc, their arc-length sum is L (N-2)/2
    s_paper = (m1 * L + rho * Lc * L * (N - 2) / 2) / (m0 + m1 + rho * Lc * (N - 2))
    p = MAST.with_(n_particles=N)
    assert math.isclose(p.neutral_point, s_paper, rel_tol=1e-12)
    assert math.isclose(p.tether_masses.sum(), m0 + m1 + rho * Lc * (N - 2), rel_tol=1e-12)
    c = p.with_(lumping="conserve")
    assert math.isclose(c.tether_masses.sum(), m0 + m1 + rho * L, rel_tol=1e-12)
    # a uniform rho*L tether with point ends: (m1 L + rho L * L/2) / (m0 + m1 + rho L)
    assert math.isclose(c.neutral_point, (m1 * L + rho * L * L / 2) / (m0 + m1 + rho * L), rel_tol=1e-12)


def test_neutral_point_table1_vs_paper_text():
    # the paper says "approximately 620 m"; Table 1 gives 600.2 m (paper lumping, N = 101)
    assert abs(MAST.neutral_point - 600.2004) < 1e-3
    assert abs(MAST.neutral_point - 620.0) > 15.0


def test_frozen():
    with pytest.raises(Exception):
        MAST.length = 5.0


@pytest.mark.parametrize("field,value,fragment", [
    ("altitude", 0.0, "altitude=0.0"), ("altitude", -1.0, "allowed range 1000 <= altitude"), ("length", 0.0, "length"),
    ("line_density", -1e-4, "line_density"), ("m_mother", 0.0, "m_mother"), ("m_sub", -1.0, "m_sub"),
    ("m_crawler", 0.0, "m_crawler"), ("n_particles", 1, "n_particles=1"), ("n_particles", 2.5, "integer"),
    ("n_particles", True, "n_particles"), ("lumping", "even", "lumping='even'"),
    ("gravity", "J2", "gravity='J2'"), ("crossing", "sticky", "crossing='sticky'"),
    ("length", float("nan"), "not finite"), ("m_sub", float("inf"), "not finite"), ("mu", "x", "mu='x'"),
    ("line_density", 0.0, "interior particles of 0 kg"),
])
def test_bad_parameters_raise_naming_field(field, value, fragment):
    with pytest.raises(ValueError) as err:
        MAST.with_(**{field: value})
    assert field in str(err.value) and fragment in str(err.value)


def test_zero_density_dumbbell_is_allowed():
    p = MAST.with_(n_particles=2, line_density=0.0)
    assert np.allclose(p.tether_masses, [0.6, 1.0])
