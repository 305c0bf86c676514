"""The result of a simulation: arrays on the output grid, the crossing log, how the run ended."""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from . import drive
from . import invariants as inv
from .options import WITHIN
from .params import TetherParams

CROSSING_DTYPE = np.dtype([
    ("t", "f8"),  # s
    ("joint", "i8"),  # particle index J the crawler passed
    ("direction", "i8"),  # +1 toward the subsatellite, -1 toward the mother
    ("bend_angle", "f8"),  # rad, from the old string to the new one
    ("sdot_before", "f8"),  # m/s, crawler speed along the tether relative to particle J
    ("sdot_after", "f8"),  # m/s
    ("d_kinetic_energy", "f8"),  # J
    ("d_momentum", "f8"),  # kg m/s, norm of the change of linear momentum
    ("d_angular_momentum", "f8"),  # kg m^2/s: along Z (planar), the norm of the vector's change (3D)
])

#: a run's located events (``SimulationResult.events``), one row each, in the order found
EVENT_DTYPE = np.dtype([
    ("kind", "U16"),  # first_slack, mark, ...
    ("t", "f8"),  # s; NaN for a mark that was never reached
    ("index", "i8"),  # first_slack: the string (1..N-1); mark: its number
    ("value", "f8"),  # mark: its arc length from the mother, m
])

#: one row per capture of the crawler at a joint (``SimulationResult.captures``)
CAPTURE_DTYPE = np.dtype([
    ("t", "f8"),  # s, when it was captured
    ("joint", "i8"),  # particle index J
    ("duration", "f8"),  # s, until it was let go (or the run ended)
    ("energy_lost", "f8"),  # J, the kinetic energy of the capture's plastic impact
    ("reason", "U64"),  # why it could not pass the joint
])

END_BODIES = ("mother", "subsatellite")
#: how a run ends when the crawler arrives: at an end body, or (speed drive) at its stop position
ARRIVALS = END_BODIES + ("stop",)


@dataclass
class SimulationResult:
    """Everything one run computed. Arrays are indexed by output sample first.

    Attributes
    ----------
    params : TetherParams
    S0 : float or None
        Initial arc length of the crawler from the mother, m (None: no crawler).
    t : ndarray (n,)
        Output times, s: the uniform grid, every crossing time (state just after the
        crossing) and the final time.
    Y : ndarray (n, 2M, D)
        States in the Hill frame of the reference orbit (X radial out, Y along-track, and for a
        3D run, D = 3, Z along the orbit normal; ``docs/model.md`` 15.1), m, m/s. D = 2 for a
        planar run.
    k : ndarray (n,)
        String carrying the crawler (1..N-1; 0 without a crawler).
    sigma : ndarray (n,)
        Crawler arc length along string k from particle k-1, m.
    s : ndarray (n,)
        Crawler arc length from the mother, m.
    tension : ndarray (n, N-1)
        String tensions, N (negative: the string pushes; a real tether would go slack).
    energy : ndarray (n,)
        Total mechanical energy (kinetic, gravitational and any strain energy), J, relative to
        the reference orbit's constant (see ``tetherlib.model.invariants``).
    angular_momentum : ndarray (n,)
        Angular momentum about the Earth's centre, kg m^2/s, relative to the reference orbit's
        constant.
    jacobi : ndarray (n,)
        Jacobi integral of the Hill frame (the invariant for ``gravity="linear"``), J.
    residual : ndarray (n,)
        Constraint residual of the stored states, m.
    strain_energy : ndarray (n,)
        Elastic energy stored in the stretched strings, J (zeros for the rigid tether); it is
        part of ``energy`` and ``jacobi``.
    dissipated : ndarray (n,)
        Energy dissipated inside the tether since t = 0, J (zeros for a model without it). The
        energy balance is E - E0 = drive_work - friction_loss - dissipated - impact_loss.
    drive_work : ndarray (n,)
        Work done by the crawler's drive on the system since t = 0, J (zeros without a drive).
    friction_loss : ndarray (n,)
        Energy lost to friction between crawler and tether since t = 0, J (zeros without).
    impact_loss : ndarray (n,)
        Since t = 0, J: kinetic energy lost in impacts, at instants: the slack tether's strings
        snapping taut (restitution e < 1) and the crawler's captures at joints (zeros without).
    taut : ndarray (n, N-1) bool, or (n, 0)
        The slack tether's mode of every string at every sample (True: taut; (n, 0) for the
        other tethers: see :attr:`slack_flags`).
    captured : ndarray (n,) int
        The joint the crawler is captured at (-1: not captured); ``k`` is then J and ``sigma`` Lc.
    drive_force : ndarray (n,)
        Force of the crawler's drive on the crawler along its string, N (> 0 toward the
        subsatellite; the reaction acts on the tether): the speed drive's multiplier or the
        force drive's thrust; zeros without a drive.
    is_event : ndarray (n,) bool
        True for samples taken at a crossing or at the arrival.
    crossings : structured ndarray
        One row per joint crossing, fields of ``CROSSING_DTYPE``.
    end : str
        ``mother`` or ``subsatellite`` (the crawler reached that end body) or ``t_end``.
    t_final : float
        Time the run ended, s.
    max_residual : float
        Largest constraint residual met during integration, before any projection, m.
    stats : dict
        Steps, right-hand-side evaluations, projections and wall time (s).
    captures : structured ndarray
        One row per capture of the crawler at a joint (fields of ``CAPTURE_DTYPE``).
    events : structured ndarray
        Events located on the integrator's dense output (fields of ``EVENT_DTYPE``): the first
        slack string (``first_slack``) and the arc marks timed (``mark``; ``simulate(marks=...)``).
    drag_work : ndarray (n,)
        Work done by air drag since t = 0, J (<= 0; zeros without air): in the inertial frame
        with exact gravity, in the rotating frame with linear gravity (``docs/model.md`` 16).
    frame_work : ndarray (n,)
        Linear gravity on an eccentric orbit: the change of the frame's Jacobi function through
        the frame's time dependence since t = 0, J (zeros otherwise).
    """

    params: TetherParams
    S0: float | None
    t: np.ndarray
    Y: np.ndarray
    k: np.ndarray
    sigma: np.ndarray
    s: np.ndarray
    tension: np.ndarray
    energy: np.ndarray
    angular_momentum: np.ndarray
    jacobi: np.ndarray
    residual: np.ndarray
    strain_energy: np.ndarray
    dissipated: np.ndarray
    drive_work: np.ndarray
    friction_loss: np.ndarray
    drive_force: np.ndarray
    impact_loss: np.ndarray
    taut: np.ndarray
    captured: np.ndarray
    is_event: np.ndarray
    crossings: np.ndarray
    end: str
    t_final: float
    max_residual: float
    stats: dict = field(default_factory=dict)
    events: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=EVENT_DTYPE))
    captures: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=CAPTURE_DTYPE))
    drag_work: np.ndarray = field(default_factory=lambda: np.zeros(0))
    frame_work: np.ndarray = field(default_factory=lambda: np.zeros(0))

    # -- derived -----------------------------------------------------------------------
    @property
    def masses(self) -> np.ndarray:
        """Masses of the M = N+1 bodies, crawler last (0 without a crawler), kg."""
        m = np.append(self.params.tether_masses, 0.0 if self.S0 is None else self.params.m_crawler)
        return m

    @property
    def arrival_time(self) -> float | None:
        """Time the crawler reached an end body or (speed drive) its stop position, s (None if
        it did not)."""
        return self.t_final if self.end in ARRIVALS else None

    @property
    def prescribed_s(self) -> np.ndarray | None:
        """The speed drive's prescribed arc length from the mother at the sample times (n,), m;
        None for a run without it."""
        if self.params.drive != "speed":
            return None
        return drive.prescribed(drive.parameters(self.params, self.S0), self.t)[0]

    @property
    def max_drive_force(self) -> float:
        """Largest magnitude of the drive's force over the stored samples, N (0 without a drive)."""
        return float(np.max(np.abs(self.drive_force))) if self.drive_force.size else 0.0

    @property
    def neutral_point(self) -> float:
        """Arc length of the tether particles' centre of mass from the mother, m."""
        return self.params.neutral_point

    @property
    def n_crossings(self) -> int:
        return int(self.crossings.shape[0])

    @property
    def dims(self) -> int:
        """Components of the states: 2 (a planar run) or 3 (a 3D run, Z the orbit normal)."""
        return int(self.Y.shape[2])

    @property
    def positions(self) -> np.ndarray:
        """Hill-frame positions (n, M, D), m (X radial out, Y along-track, Z orbit normal in 3D)."""
        return self.Y[:, : self.Y.shape[1] // 2]

    @property
    def cross_track(self) -> np.ndarray:
        """Hill-frame Z (n, M) of every body, m: the offset along the orbit normal (zeros for a
        planar run)."""
        if self.dims == 3:
            return self.positions[..., 2]
        return np.zeros(self.positions.shape[:2])

    @property
    def orbiting(self) -> np.ndarray:
        """Positions in the paper's orbiting frame (n, M, D): [..., 0] = x flight, [..., 1] = z nadir,
        and for a 3D run [..., 2] the cross-track offset (orbit normal) from the centre of mass, m."""
        return inv.to_orbiting_frame(self.Y, self.masses, self.params.orbit_radius)

    def inertial(self) -> tuple[np.ndarray, np.ndarray]:
        """Earth-centred inertial positions and velocities (n, M, D), m and m/s: the Earth's pole
        the z axis, the reference orbit's ascending node on the x axis at t = 0 (its perigee there;
        an inclined orbit's plane turned about x by the inclination, a 3D state then), the J2
        orbit's as it moves (``tetherlib.model.j2_orbit``)."""
        p = self.params
        if getattr(p, "j2", False):
            return inv.to_inertial_j2(self.Y, self.masses, self.j2_frames())
        inc = math.radians(getattr(p, "inclination", 0.0))
        if p.eccentricity > 0.0:
            return inv.to_inertial_orbit(self.Y, self.masses, self.reference_orbit(), inc)
        return inv.to_inertial(self.Y, self.t, self.masses, p.mean_motion, p.orbit_radius, inc)

    def j2_frames(self) -> np.ndarray:
        """With j2: the J2 reference orbit's frame at the sample times (n, WS_ROWS, 3): its origin's
        inertial R (m), V (m/s), the LVLH axes, omega (rad/s) (``tetherlib.core.j2.frame``)."""
        from ..core import j2 as cj2
        from .j2_orbit import reference_table
        coef, par = reference_table(self.params, float(self.t[-1]))
        out = np.zeros((self.t.size, cj2.WS_ROWS, 3))
        cj2.frames(np.ascontiguousarray(self.t, dtype=float), coef, par, float(self.params.mu), out)
        return out

    def reference_orbit(self) -> np.ndarray:
        """The reference orbit at the sample times (n, 5): radius r (m), r' (m/s), true anomaly
        rate nu' (rad/s), nu'' (rad/s^2) and true anomaly nu (rad) (``docs/model.md`` 16)."""
        from ..core.environment import reference_states
        from .system import orbit_elements
        out = np.zeros((self.t.size, 5))
        reference_states(np.ascontiguousarray(self.t, dtype=float), orbit_elements(self.params),
                         float(self.params.mu), out)
        return out

    @property
    def energy_scale(self) -> float:
        """M n^2 L^2, J: the scale of energy drifts."""
        p = self.params
        return float(self.masses.sum() * p.mean_motion**2 * p.length**2)

    @property
    def angular_momentum_scale(self) -> float:
        """M n L^2, kg m^2/s: the scale of angular momentum drifts."""
        p = self.params
        return float(self.masses.sum() * p.mean_motion * p.length**2)

    @property
    def energy_balance(self) -> np.ndarray:
        """E + dissipated + friction_loss + impact_loss - drive_work (n,), J: constant for an
        exact integration.

        E is the energy (the Jacobi integral with gravity='linear'). The work terms are those of
        internal forces along the tether, the same in the inertial and the rotating frame; with
        air or an eccentric orbit, ``- drag_work - frame_work`` too.
        """
        q = self.jacobi if self.params.gravity == "linear" else self.energy
        q = q + self.dissipated + self.friction_loss + self.impact_loss - self.drive_work
        if self.drag_work.size:
            q = q - self.drag_work - self.frame_work
        return q

    @property
    def energy_drift(self) -> float:
        """``max abs(balance - balance0) / (M n^2 L^2)`` (see :attr:`energy_balance`); without dissipation
        or drive, the drift of the energy (the Jacobi integral with gravity='linear')."""
        q = self.energy_balance
        return float(np.max(np.abs(q - q[0])) / self.energy_scale)

    @property
    def angular_momentum_drift(self) -> float:
        """``max abs(H - H0) / (M n L^2)`` (not an invariant with gravity='linear')."""
        return float(np.max(np.abs(self.angular_momentum - self.angular_momentum[0]))
                     / self.angular_momentum_scale)

    @property
    def min_tension(self) -> float:
        """Smallest string tension over the run, N (negative: some string pushed)."""
        return float(self.tension.min()) if self.tension.size else float("nan")

    @property
    def marks(self) -> dict:
        """The arc marks this run timed: {arc length from the mother (m): first time it was
        reached (s) or None}."""
        ev = self.events[self.events["kind"] == "mark"]
        return {float(v): (None if not np.isfinite(t) else float(t)) for v, t in zip(ev["value"], ev["t"])}

    def time_to_reach(self, s_target: float) -> float | None:
        """First time the crawler's arc length s reaches ``s_target`` (m from the mother), s;
        None if it never does; 0.0 if it starts there.

        Located by the integrator on its dense output, never interpolated on the output grid:
        an arc length on a joint is timed by the crossing of that joint (or the arrival, or the
        joint the crawler is stuck at), any other by the marks of the run (``simulate(...,
        marks=...)``; by default 100 m from either end body, ``options.WITHIN``).

        Raises
        ------
        ValueError
            No crawler, or ``s_target`` is neither on a joint nor a mark of this run (the message
            says how to time it).
        """
        if self.S0 is None:
            raise ValueError("time_to_reach needs a run with a crawler (S0 is None)")
        target = float(s_target)
        if self.S0 == target:
            return float(self.t[0])
        Lc, L = self.params.string_length, self.params.length
        J = round(target / Lc)
        if 0 <= J <= self.params.n_particles - 1 and abs(target - J * Lc) <= 1e-9 * Lc:
            return self._time_at_joint(J)
        marks = self.marks
        for value, t in marks.items():
            if abs(value - target) <= 1e-9 * L:
                return t
        have = ", ".join(f"{v:g}" for v in marks) or "none"
        raise ValueError(f"s_target={s_target!r} m is neither on a joint (every {Lc:g} m) nor a mark this run "
                         f"timed (marks: {have} m); rerun with simulate(..., marks=({target:g},)) to time it")

    def _time_at_joint(self, J: int) -> float | None:
        """First time the crawler reached joint J: crossing it, arriving there, or stuck there."""
        hits = self.crossings["t"][self.crossings["joint"] == J]
        if hits.size:
            return float(hits.min())
        N = self.params.n_particles
        if (J == 0 and self.end == "mother") or (J == N - 1 and self.end == "subsatellite"):
            return self.t_final
        stuck = self.stats.get("stuck")
        if self.end == "stuck" and stuck is not None and stuck.get("joint") == J:
            return self.t_final
        return None

    @property
    def heading(self) -> str | None:
        """The end body the crawler heads for: ``mother`` or ``subsatellite``; None without a crawler.

        The one it reached; otherwise the one it has moved toward (its last arc length against
        S0); if it has not moved at all, the one on its side of the neutral point (the mother at
        the neutral point itself).
        """
        if self.S0 is None:
            return None
        if self.end in END_BODIES:
            return self.end
        last = self.s[-1]
        if np.isfinite(last) and last != self.S0:
            return "mother" if last < self.S0 else "subsatellite"
        return "mother" if self.S0 <= self.neutral_point else "subsatellite"

    def time_within(self, distance: float = WITHIN) -> float | None:
        """First time (s) the crawler is within ``distance`` m (along the tether) of the end body it
        heads for (:attr:`heading`): 0.0 if it starts there, None if it never gets there.

        Located on the integrator's dense output (see :meth:`time_to_reach`; the default
        distance is timed by every run). Unlike the arrival, this first approach is
        well-conditioned: the late phase next to an end body, where the tether buckles, comes
        after it.
        """
        d = float(distance)
        if not (d > 0.0 and np.isfinite(d)):
            raise ValueError(f"distance={distance!r} must be a finite length > 0 m")
        if self.S0 is None:
            raise ValueError("time_within needs a run with a crawler (S0 is None)")
        mother = self.heading == "mother"
        target = d if mother else self.params.length - d
        if (self.S0 <= target) if mother else (self.S0 >= target):
            return float(self.t[0])
        return self.time_to_reach(target)

    @property
    def string_lengths(self) -> np.ndarray:
        """Length of every string at every sample (n, N-1), m."""
        return inv.string_lengths(self.Y, self.params.n_particles)

    @property
    def slack_flags(self) -> np.ndarray:
        """(n, N-1) bool: the string is slack. Slack tether: its mode; elastic tether: not
        stretched (l <= Lc, no tension); rigid tether: its tension is negative (it pushes, where a
        real tether would go slack)."""
        if self.params.tether == "slack":
            return ~self.taut
        if self.params.tether == "elastic":
            return self.string_lengths <= self.params.string_length
        return self.tension < 0.0

    def slack(self) -> dict:
        """Where strings went slack (:attr:`slack_flags`): for the rigid tether where a string had
        to push (negative tension), for the elastic one where a string was not stretched.

        Returns a dict with ``first_time`` (s or None) and ``first_string`` (1..N-1 or None), the
        first such instant and string located by the integrator on its dense output (not on the
        output grid), ``fraction`` (share of output samples with some string slack) and
        ``min_tension`` (N, over the output samples).
        """
        ev = self.events[self.events["kind"] == "first_slack"]
        rows = np.nonzero(self.slack_flags.any(axis=1))[0]
        first = (float(ev["t"][0]), int(ev["index"][0])) if ev.size else (None, None)
        return {"first_time": first[0], "first_string": first[1],
                "fraction": float(rows.size / self.t.size), "min_tension": self.min_tension}

    def body(self, name: str, frame: str = "orbiting") -> np.ndarray:
        """Track (n, 2) of ``mother``, ``subsatellite`` or ``crawler`` in ``orbiting`` or ``hill`` frame, m."""
        idx = {"mother": 0, "subsatellite": self.params.n_particles - 1, "crawler": self.params.n_particles}
        if name not in idx:
            raise ValueError(f"name={name!r}: choose one of {', '.join(map(repr, idx))}")
        if frame == "orbiting":
            return self.orbiting[:, idx[name]]
        if frame == "hill":
            return self.positions[:, idx[name]]
        raise ValueError(f"frame={frame!r}: choose 'orbiting' or 'hill'")

    def summary(self) -> str:
        """A few lines for a person: how the run ended, crossings, invariants, slack."""
        arr = "did not reach an end body" if self.arrival_time is None else (
            f"reached the {self.end} at t = {self.t_final:.1f} s")
        n = self.n_crossings
        lines = [
            f"N = {self.params.n_particles}, S0 = {self.S0} m, tether = {self._model_label()}, "
            f"crossing = {self.params.crossing}, gravity = {self.params.gravity}, lumping = {self.params.lumping}",
            f"crawler {arr}; {n} joint crossing{'' if n == 1 else 's'}; run ended at {self.t_final:.1f} s",
            f"neutral point {self.neutral_point:.3f} m from the mother",
            f"energy drift {self.energy_drift:.2e} of M n^2 L^2; angular momentum drift "
            f"{self.angular_momentum_drift:.2e} of M n L^2; max constraint residual {self.max_residual:.1e} m",
        ]
        if self.min_tension < 0.0:
            lines.append(f"some string pushed (min tension {self.min_tension:.3e} N): a real tether would go slack")
        nc = len(self.captures)
        if self.params.tether != "rigid" or nc:
            slack = self.slack_flags.any(axis=1).mean() if self.t.size else 0.0
            lines.append(f"some string slack at {100 * slack:.0f} % of the samples; {nc} capture{'' if nc == 1 else 's'} "
                         f"at a joint; impacts and captures took {self.impact_loss[-1]:.2e} J")
        return "\n".join(lines)

    def _model_label(self) -> str:
        p = self.params
        if p.tether == "elastic":
            return f"elastic EA={p.EA:g} N"
        if p.tether == "slack":
            return f"slack e={p.e:g}"
        return p.tether

    def __repr__(self) -> str:
        # short on purpose: the dataclass's own repr prints every array (~60 kB for one run);
        # summary() is the long readable form
        p = self.params
        model = self._model_label()
        drive = "" if p.drive == "none" else f", {p.drive} drive"
        n = self.n_crossings
        return (f"<SimulationResult N={p.n_particles} S0={self.S0} m, {model}, crossing={p.crossing}{drive}: "
                f"end={self.end!r} at t={self.t_final:.1f} s, {n} crossing{'' if n == 1 else 's'}, "
                f"{self.t.size} samples>")

    # -- persistence ---------------------------------------------------------------------
    _ARRAYS = ("t", "Y", "k", "sigma", "s", "tension", "energy", "angular_momentum", "jacobi",
               "residual", "strain_energy", "dissipated", "drive_work", "friction_loss", "drive_force", "impact_loss",
               "taut", "captured", "is_event", "crossings", "events", "captures", "drag_work", "frame_work")

    def save(self, path) -> Path:
        """Write every array and the metadata to a file, losslessly; returns the path written.

        Parameters
        ----------
        path : str or os.PathLike
            A name ending in ``.nc`` writes a netCDF-4 file through h5netcdf (the layout of
            :meth:`to_xarray`, readable by xarray, netCDF4 and any HDF5 tool); any other name a
            ``.npz`` file (``.npz`` appended if missing). Missing folders are created.

        Raises
        ------
        ValueError
            A path that cannot be written (a folder, below a file, empty), checked before
            anything is written (``tetherlib.model.outputs.check_output_file``).
        """
        import os

        if os.fspath(path).endswith(".nc"):
            from .result_netcdf import write as write_nc

            return write_nc(self, path)
        from .result_file import write

        return write(self, path)

    def to_xarray(self):
        """The result as an ``xarray.Dataset``: what :meth:`save` writes to a ``.nc`` file.

        Returns
        -------
        xarray.Dataset
            Dimensions ``time`` (s), ``body`` (the particles, mother first, then the crawler;
            coordinate ``body_name``), ``component`` (``X`` radial out, ``Y`` along-track, the
            Hill frame) and ``string`` (1..N-1); ``position`` (m) and ``velocity`` (m/s) on
            (time, body, component), every per-sample array on ``time`` (``tension``, N, on
            (time, string)), the crossings, events and captures as tables on dimensions
            ``crossing``, ``event`` and ``capture`` (``crossing_t``, ``crossing_joint``, ...).
            Every variable has ``units``; every model parameter is an attribute
            (``param_<name>``, with ``param_<name>_units``), and ``tetherlib_meta`` holds the
            metadata as JSON. See ``tetherlib.model.result_netcdf``.
        """
        from .result_netcdf import to_dataset

        return to_dataset(self)

    @classmethod
    def load(cls, path, max_bytes: float | None = None) -> "SimulationResult":
        """Read a result written by :meth:`save` (``.npz`` or ``.nc``), checked before its arrays
        are loaded.

        The kind of file is told by its first bytes, not its name. Both kinds get the same
        checks: the metadata (parameters, end, times), every array's shape and kind against the
        shapes the parameters imply, and the memory the arrays would take. Files of older
        versions, without the arrays added since (``dissipated``, ``drive_work``,
        ``friction_loss``, ...), read those as zeros.

        Parameters
        ----------
        path : str or os.PathLike
            A ``.npz`` or netCDF-4 ``.nc`` file written by :meth:`save`.
        max_bytes : float, optional
            Refuse files whose arrays would take more memory, bytes (default
            ``result_file.MAX_LOAD_BYTES``, 2 GiB).

        Raises
        ------
        FileNotFoundError
            No such file.
        ValueError
            Not a result file (a foreign ``.npz`` or ``.nc``, a ``.npy``), bad metadata, shapes
            that disagree with the metadata, or arrays larger than ``max_bytes``; the message
            says which.
        """
        from .result_file import MAX_LOAD_BYTES, read

        return read(cls, path, MAX_LOAD_BYTES if max_bytes is None else max_bytes)


class SimulationError(RuntimeError):
    """A run that failed numerically. ``.result`` holds everything computed up to the failure."""

    def __init__(self, message: str, result: SimulationResult | None):
        super().__init__(message)
        self.result = result

    def __reduce__(self):  # picklable across processes (sweep workers), result included
        return type(self), (str(self), self.result)


class SimulationInterrupted(KeyboardInterrupt):
    """A run stopped by Ctrl-C (SIGINT). ``.result`` holds everything computed up to then."""

    def __init__(self, message: str, result: SimulationResult | None):
        super().__init__(message)
        self.result = result

    def __reduce__(self):
        return type(self), (str(self), self.result)
