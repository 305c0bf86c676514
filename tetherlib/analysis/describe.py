"""A run in a reader's words: which model ran, how the run ended, and why.

One wording for every place a person reads a run: the command line's text and JSON
(``tetherlib.apps.cli``, ``sweep_cli``) and the explorers' status line (``tetherlib.views``).
Nothing here names the API (no ``.result``, no exception types): a reader of a terminal or of a
web page has no Python object to look at.
"""
from __future__ import annotations

import math

from ..model.outputs import plain_message
from ..model.params import TetherParams
from ..model.result import ARRIVALS, SimulationResult


def plural(n: int, singular: str, plural_form: str | None = None) -> str:
    """``n`` and the noun in the right number: ``1 joint crossing``, ``2 joint crossings``."""
    word = singular if n == 1 else (plural_form or singular + "s")
    return f"{n} {word}"


def tether_model(params: TetherParams) -> dict:
    """The tether model and the values it runs with (defaults resolved), for JSON.

    Returns
    -------
    dict
        ``tether`` (``rigid``, ``elastic`` or ``slack``), ``EA`` (N) and ``zeta`` (None but for the
        elastic tether), ``restitution`` (None but for the slack tether), ``crossing``, ``gravity``,
        ``lumping`` and ``n_particles``.
    """
    return {"tether": params.tether, "EA": params.EA, "zeta": params.zeta, "restitution": params.e,
            "crossing": params.crossing,
            "gravity": params.gravity, "lumping": params.lumping, "n_particles": params.n_particles}


def drive_model(params: TetherParams) -> dict:
    """The crawler's drive and only the fields that apply to it, for JSON.

    ``{"drive": "none"}`` for the paper's free crawler; a speed drive adds ``speed`` (m/s),
    ``ramp`` (s) and ``stop_at`` (m or None), a force drive ``force`` (N), ``friction`` and
    ``friction_viscous`` (N s/m).
    """
    if params.drive == "speed":
        return {"drive": "speed", "speed": params.drive_speed, "ramp": params.drive_ramp,
                "stop_at": params.stop_at}
    if params.drive == "force":
        return {"drive": "force", "force": params.drive_force, "friction": params.friction,
                "friction_viscous": params.friction_viscous}
    return {"drive": "none"}


def model_text(params: TetherParams) -> str:
    """One line naming the whole model: tether (with EA and zeta), N, options and the drive.

    >>> model_text(TetherParams(tether="elastic"))  # doctest: +SKIP
    'elastic tether (EA = 5e+04 N, zeta = 0.02), N = 101, crossing elastic, gravity exact, lumping paper; free crawler'
    """
    tether = "rigid tether"
    if params.tether == "elastic":
        tether = f"elastic tether (EA = {params.EA:.3g} N, zeta = {params.zeta:g})"
    elif params.tether == "slack":
        tether = f"slack tether (e = {params.e:g})"
    return (f"{tether}, N = {params.n_particles}, crossing {params.crossing}, gravity {params.gravity}, "
            f"lumping {params.lumping}{orbit_text(params)}; {drive_text(params)}")


def environment_model(params: TetherParams) -> dict:
    """The reference orbit and the air, for JSON: ``eccentricity``, ``true_anomaly`` (rad),
    ``atmosphere`` and, with air, the drag settings in use (``TetherParams.drag``)."""
    return {"eccentricity": params.eccentricity, "true_anomaly": params.true_anomaly,
            "atmosphere": params.atmosphere, "drag": params.drag}


def orbit_text(params: TetherParams) -> str:
    """'' on the paper's circular orbit without air; else ', orbit e = ..., air ...'."""
    out = ""
    if params.eccentricity > 0.0:
        out += f", orbit e = {params.eccentricity:g} (perigee {params.altitude / 1e3:g} km)"
    if params.j2:
        out += f", J2 (inclination {params.inclination:g} deg)"
    if params.atmosphere != "none":
        d = params.drag
        if params.atmosphere == "constant":
            air = f"{d['air_density']:g} kg/m^3"
        elif params.atmosphere == "msis":
            air = f"MSIS, F10.7 {d['f107']:g} (81-day {d['f107a']:g}), ap {d['ap']:g}"
        else:
            air = "exponential (Vallado)"
        out += f", air {air}, Cd {d['drag_coefficient']:g}"
    return out


def drive_text(params: TetherParams) -> str:
    """The drive in words: ``free crawler``, ``speed drive 0.2 m/s toward the mother ...``."""
    if params.drive == "speed":
        v = params.drive_speed
        toward = "holding the crawler" if v == 0 else f"toward the {'subsatellite' if v > 0 else 'mother'}"
        ramp = f", ramps {params.drive_ramp:g} s" if params.drive_ramp > 0 else ""
        stop = f", stop at {params.stop_at:g} m from the mother" if params.stop_at is not None else ""
        return f"speed drive {abs(v):g} m/s {toward}{ramp}{stop}"
    if params.drive == "force":
        f = params.drive_force
        return (f"force drive {abs(f):g} N toward the {'subsatellite' if f >= 0 else 'mother'}, friction "
                f"{params.friction:g} (Coulomb) and {params.friction_viscous:g} N s/m (viscous)")
    return "free crawler"


def end_detail(result: SimulationResult) -> dict | None:
    """Where and why the run ended when it ended at a joint (``stuck``, or any end whose record the
    run keeps under its own name in ``stats``): ``joint``, ``string``, ``bend_deg``, ``reason``."""
    detail = result.stats.get(result.end) if isinstance(result.stats, dict) else None
    return dict(detail) if isinstance(detail, dict) else None


def _at_joint(detail: dict, t: str) -> str:
    bend = detail.get("bend_deg")
    where = f"joint {detail.get('joint')} at {t}"
    if bend is not None and math.isfinite(bend):
        where += f" (the tether bends {abs(bend):.0f} deg there)"
    reason = detail.get("reason")
    return f"{where}: {reason}" if reason else where


def ending_text(result: SimulationResult, error: str | None = None) -> str:
    """How the run ended, in one line: reached, stopped, stuck (the joint and the reason),
    still on its way at the end time, or failed (``error``: the reason, in plain words)."""
    t = f"t = {result.t_final:.1f} s"
    detail = end_detail(result)
    if error:
        error = plain_message(error)
        return f"the run failed: {error}" if "t = " in error else f"the run failed at {t}: {error}"
    if result.end in ARRIVALS:
        if result.end == "stop":
            return f"the crawler stopped at {result.params.stop_at:g} m from the mother at {t}"
        return f"the crawler reached the {result.end} at {t}"
    if detail is not None:
        return f"the crawler is {result.end} at {_at_joint(detail, t)}"
    if result.end == "t_end":
        if result.S0 is None:
            return f"the run reached its end time, {t}"
        return (f"the crawler had not reached an end body by the end time, {t} "
                f"(it is {result.s[-1]:.1f} m from the mother, heading for the {result.heading})")
    return f"the run ended ({result.end}) at {t}"


def status_text(result: SimulationResult | None, error: str | None = None) -> str:
    """The explorers' status line: how the run ended and its joint crossings, or what went wrong."""
    if result is None:
        return error or ""
    line = ending_text(result, error)
    caps = captures_text(result)
    if caps:
        line += f"; {caps}"
    if error is None:
        line += f"; {plural(result.n_crossings, 'joint crossing')}"
    else:
        line += " (what was computed up to then is drawn)"
    return line


def captures_text(result: SimulationResult) -> str:
    """The crawler's captures at joints in a few words (``""`` if none): how many, the first's
    joint, time and reason."""
    caps = result.captures
    if len(caps) == 0:
        return ""
    c = caps[0]
    more = f" (first at joint {c['joint']}, t = {c['t']:.1f} s: {c['reason']})" if len(caps) > 1 else (
        f" at joint {c['joint']}, t = {c['t']:.1f} s: {c['reason']}")
    held = "held" if len(caps) == 1 else "held " + plural(len(caps), "time")
    return f"{held} by a fold of the tether{more}"
