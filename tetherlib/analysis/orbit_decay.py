"""The orbit's decay under drag (notebook 16, ``docs/model.md`` 16).

**Decay** (:func:`decay`): the osculating semi-major axis of the centre of mass against the
textbook da/dt = -rho (C_d A / m) sqrt(mu a), A the bodies' areas plus the line's d L cos^3(theta)
(the along-track part of its cross-flow load, the line straight at theta).

"""
from __future__ import annotations

import math

from typing import NamedTuple

import numpy as np

from ..model.params import TetherParams
from ..model.result import SimulationResult
from . import orbit_closed_forms as ocf
from .drag_tilt import density_at


def com_state(result: SimulationResult) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Every body's inertial positions (n, M, D) (m) and the centre of mass's inertial position
    and velocity (n, D) (m, m/s) at every sample."""
    pos, vel = result.inertial()
    m = result.masses
    return pos, np.einsum("nic,i->nc", pos, m) / m.sum(), np.einsum("nic,i->nc", vel, m) / m.sum()


def com_semi_major_axis(result: SimulationResult) -> np.ndarray:
    """Osculating semi-major axis (m) of the system's centre of mass at every sample, from its
    inertial position and velocity (``orbit_closed_forms.osculating_semi_major_axis``)."""
    _, cr, cv = com_state(result)
    return ocf.osculating_semi_major_axis(cr, cv, result.params.mu)


def ballistic_coefficient(params: TetherParams, crawler: bool = True, tilt: float = 0.0) -> float:
    """C_d A / M of the system, m^2/kg: A the frontal areas of the end bodies (and the crawler)
    plus the line's cross-flow area d L cos^3(tilt) (the along-track part of its normal load
    q cos^2(tilt), the tether straight at ``tilt`` rad from the local vertical)."""
    d = params.drag
    A = d["area_mother"] + d["area_sub"] + d["tether_diameter"] * params.length * math.cos(tilt) ** 3
    M = float(np.sum(params.tether_masses))
    if crawler:
        A += d["area_crawler"]
        M += params.m_crawler
    return d["drag_coefficient"] * A / M


class Decay(NamedTuple):
    """The centre of mass's decay over a run against the textbook rate.

    Attributes
    ----------
    t : ndarray
        Sample times, s.
    a : ndarray
        Osculating semi-major axis of the centre of mass, m.
    rate : float
        Least-squares slope of a(t), m/s.
    textbook : float
        -rho (C_d A / M) sqrt(mu a) at the mean a, with the density at its altitude, m/s.
    density : float
        That density, kg/m^3.
    ballistic : float
        C_d A / M, m^2/kg.
    per_day : float
        ``rate`` times one day, m.
    """

    t: np.ndarray
    a: np.ndarray
    rate: float
    textbook: float
    density: float
    ballistic: float
    per_day: float


def decay(result: SimulationResult, t_max: float | None = None, tilt: float = 0.0) -> Decay:
    """The osculating semi-major axis of the centre of mass over ``result`` (circular reference
    orbit; without air the textbook rate is 0), its rate fitted over the samples up to ``t_max`` (s;
    None: the whole run) and the textbook rate at the mean a of those samples, the line taken
    straight at ``tilt`` (rad, :func:`ballistic_coefficient`)."""
    p = result.params
    a = com_semi_major_axis(result)
    t = result.t
    fit = np.ones(t.size, bool) if t_max is None else t <= t_max
    rate = float(np.polyfit(t[fit], a[fit], 1)[0])
    a_mean = float(np.mean(a[fit]))
    if p.atmosphere == "none":  # no air: a is constant but for the tidal terms (~1e-2 m)
        rho, bc = 0.0, 0.0
    else:
        rho = float(density_at(p, a_mean - p.r_earth)[0])
        bc = ballistic_coefficient(p, crawler=result.S0 is not None, tilt=tilt)
    textbook = -rho * bc * math.sqrt(p.mu * a_mean)
    return Decay(t, a, rate, textbook, rho, bc, rate * 86400.0)
