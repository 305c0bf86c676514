"""Ensembles of twin runs: one case, started many times with tiny perturbations of its start.

The late phase of every tether model is chaotic (twin runs 1e-9 m apart separate with e-folding
times of 30-130 s), so a single run's arrival is a sample; an ensemble turns samples into a
distribution. Member ``i`` of an ensemble of seed ``seed`` draws its perturbation from
``numpy.random.default_rng([seed, i])``: the same member is the same run whatever the ensemble's
size, and a larger ensemble only adds members. Perturbations (``kind``), sizes in physical units:

``s0``
    the crawler starts at S0 + delta, delta uniform in [-perturb, perturb] m;
``speed``
    the crawler starts with speed delta along the tether (m/s, > 0 toward the subsatellite),
    uniform in [-perturb, perturb], the tether at rest;
``state``
    every particle is moved along-track (perpendicular to the straight tether) by an offset
    uniform in [-perturb, perturb] m, each string keeping its length (the radial coordinates
    follow), the crawler on its chord, the centre of mass kept (``perturbed_state``).

Members run as the cases of a sweep (``tetherlib.analysis.sweep_run``: process pool or dask,
the resumable ``.jsonl`` file, the code fingerprint, progress); each record is a sweep record
(``sweeps.record_of``) plus the member's fields (``MEMBER_COLUMNS``). ``summarise`` gives the
ends, fractions and quantiles (``tetherlib.analysis.ensemble_summary``).
"""
from __future__ import annotations

import math
import time
from pathlib import Path

import numpy as np

from ..model import options as opt
from ..model.initial import check_s0, starting_string, straight_state
from ..model.params import MAST, TetherParams
from ..model.simulate import simulate
from . import stored_runs, sweeps
from .ensemble_summary import records, summarise  # noqa: F401 -- part of this module's API
from .sweep_files import read_records
from .sweep_run import run_records

KINDS = ("s0", "speed", "state")
#: largest perturbation of each kind (unit): beyond it the ensemble is no longer of twin runs
MAX_PERTURB = {"s0": (10.0, "m"), "speed": (0.1, "m/s"), "state": (1.0, "m")}
MAX_MEMBERS = 10_000  #: most members of one ensemble
#: default step budget of one member: whole N = 101 slack runs took 4e3 ... 4.6e4 steps (64-member
#: ensembles of S0 = 600 and 650 m); a member that runs out of it ends ``failed`` and is counted,
#: so that no single member can hold an ensemble for hours
MAX_STEPS = 200_000
#: (name, numpy dtype) of the member fields of an ensemble record, after the sweep's columns
MEMBER_COLUMNS = [("member", "i8"), ("kind", "U8"), ("perturb", "f8"), ("seed", "i8"), ("delta", "f8"),
                  ("t_first_slack", "f8"), ("n_impacts", "i8"), ("n_captures", "i8"), ("impact_loss", "f8"),
                  ("steps", "i8"), ("max_steps", "i8"), ("s_final", "f8")]


def columns() -> list[tuple[str, str]]:
    """(name, numpy dtype) of every column of an ensemble table: the sweep's, then the member's."""
    return sweeps.table_columns() + MEMBER_COLUMNS


def code_fingerprint() -> str:
    """Fingerprint of the code that makes a member's record (the sweep's, plus this module)."""
    return sweeps.code_fingerprint(extra=(__file__,))


def draws(seed: int, member: int, size: int | None = None) -> np.ndarray | float:
    """Member ``member``'s uniform draws in [-1, 1] (one, or ``size`` of them), from ``seed``."""
    rng = np.random.default_rng([seed, member])
    return float(rng.uniform(-1.0, 1.0)) if size is None else rng.uniform(-1.0, 1.0, size)


def check(params: TetherParams, S0, members, perturb, kind, seed) -> tuple[float, int, float, str, int]:
    """Validated (S0, members, perturb, kind, seed); ValueError naming the bad one, before any run."""
    if kind not in KINDS:
        raise ValueError(f"kind={kind!r} is not allowed; choose one of {', '.join(map(repr, KINDS))}")
    if isinstance(members, bool) or not isinstance(members, (int, np.integer)) or not 1 <= members <= MAX_MEMBERS:
        raise ValueError(f"members={members!r} must be an integer, 1 <= members <= {MAX_MEMBERS}")
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ValueError(f"seed={seed!r} must be an integer >= 0")
    hi, unit = MAX_PERTURB[kind]
    if kind == "state":
        hi = min(hi, 0.01 * params.string_length)
    try:
        p = float(perturb)
    except (TypeError, ValueError):
        raise ValueError(f"perturb={perturb!r} is not a number; give a size in {unit}") from None
    if not (math.isfinite(p) and 0.0 <= p <= hi):
        raise ValueError(f"perturb={perturb!r} is outside the allowed range 0 <= perturb <= {hi:g} {unit} "
                         f"(kind={kind!r})")
    if p == 0.0 and members > 1:
        raise ValueError(f"perturb=0 with members={int(members)}: every member would be the same run; give "
                         f"perturb > 0 ({unit}) or members=1 (the unperturbed run alone)")
    if S0 is None:
        raise ValueError("S0=None: an ensemble perturbs the crawler's start; give S0 in m")
    S0 = check_s0(params, S0)
    if kind == "s0" and not (0.0 <= S0 - p and S0 + p <= params.length):
        raise ValueError(f"perturb={perturb!r} m moves S0={S0:g} m off the tether (0 ... {params.length:g} m)")
    if kind == "speed" and params.drive == "speed":
        raise ValueError("kind='speed' with a speed drive: the drive prescribes the crawler's speed; "
                         "perturb 's0' or 'state' instead")
    return S0, int(members), p, kind, int(seed)


def member_cases(params: TetherParams = MAST, S0: float = 600.0, members: int = 64, perturb: float = 1e-6,
                 kind: str = "s0", seed: int = 0, t_end: float = opt.T_END, dt_out: float = 50.0,
                 rtol: float = opt.RTOL, atol: float = opt.ATOL, max_steps: int = MAX_STEPS) -> list[dict]:
    """The normalised case of every member (the base case plus member, kind, perturb, seed, delta,
    max_steps)."""
    if isinstance(max_steps, bool) or not isinstance(max_steps, (int, np.integer)) or max_steps < 1:
        raise ValueError(f"max_steps={max_steps!r} must be an integer >= 1")
    if not isinstance(params, TetherParams):
        raise ValueError(f"params={params!r} is not a TetherParams")
    S0, members, perturb, kind, seed = check(params, S0, members, perturb, kind, seed)
    if params.tether == "slack":  # the table names the e every member ran with
        params = params.with_(restitution=params.e)
    base = sweeps.normalise_case(dict(params.as_dict(), S0=S0, t_end=t_end, dt_out=dt_out, rtol=rtol, atol=atol))
    out = []
    for i in range(members):
        delta = None if kind == "state" else perturb * draws(seed, i)
        out.append(dict(base, member=i, kind=kind, perturb=perturb, seed=seed, delta=delta, max_steps=int(max_steps)))
    return out


def perturbed_state(params: TetherParams, S0: float, offsets: np.ndarray) -> tuple[np.ndarray, int]:
    """The straight start with particle ``i`` moved along-track by ``offsets[i]`` (m), and the
    crawler's string.

    Each string keeps its length (the particles' radial coordinates are rebuilt from the mother
    down), the crawler keeps its fraction of its chord, and the whole is shifted so that its
    centre of mass stays where the straight start has it. The tether is at rest.
    """
    N = params.n_particles
    Y = straight_state(params, S0)
    k, _ = starting_string(params, S0, Y)
    P, c = Y[:N].copy(), Y[N].copy()
    frac = np.linalg.norm(c - P[k - 1]) / np.linalg.norm(P[k] - P[k - 1])
    new = P.copy()
    new[:, 1] = offsets
    for i in range(1, N):
        length = np.linalg.norm(P[i] - P[i - 1])
        dy = offsets[i] - offsets[i - 1]
        new[i, 0] = new[i - 1, 0] - math.sqrt(length * length - dy * dy)
    crawler = new[k - 1] + frac * (new[k] - new[k - 1])
    m = np.append(params.tether_masses, params.m_crawler)
    shift = (m[:N, None] * (new - P)).sum(0) + m[N] * (crawler - c)
    shift /= m.sum()
    Y[:N] = new - shift
    Y[N] = crawler - shift
    return Y, int(k)


def _start(params: TetherParams, case: dict):
    """(S0, initial) of a member's simulate call."""
    S0, kind = case["S0"], case["kind"]
    if kind == "s0":
        return S0 + case["delta"], None
    if kind == "state":
        offsets = case["perturb"] * draws(case["seed"], case["member"], params.n_particles)
        return None, perturbed_state(params, S0, offsets)
    N, v = params.n_particles, case["delta"]
    Y = straight_state(params, S0)
    k, joined = starting_string(params, S0, Y)
    Lc = params.string_length
    j = round(S0 / Lc)
    if joined is not None or v == 0.0:
        return S0, None
    if abs(S0 - j * Lc) <= 1e-9 * Lc:  # on a joint: start on the string the speed points into
        k = min(max(j + 1 if v > 0.0 else j, 1), N - 1)
    direction = (Y[k] - Y[k - 1]) / np.linalg.norm(Y[k] - Y[k - 1])
    Y[2 * N + 1] = v * direction  # the crawler's velocity row (the particles stay at rest)
    return None, (Y, int(k))


def _member_fields(res) -> dict:
    slack = res.events["t"][res.events["kind"] == "first_slack"]
    return {"t_first_slack": float(slack[0]) if slack.size and np.isfinite(slack[0]) else None,
            "n_impacts": int(res.stats.get("snaps", 0)), "n_captures": int(res.captures.size),
            "impact_loss": float(res.impact_loss[-1]), "steps": int(res.stats.get("steps", 0)),
            "s_final": float(res.s[-1])}


def run_member(case: dict) -> dict:
    """Run one member (in a worker) and return its record; never raises."""
    def runner(params):
        S0, initial = _start(params, case)
        return simulate(params, S0, t_end=case["t_end"], dt_out=case["dt_out"], rtol=case["rtol"],
                        atol=case["atol"], initial=initial, max_steps=case["max_steps"])
    return sweeps.record_of(case, runner, code=code_fingerprint(), more=_member_fields)


def failed_member(case: dict, reason: str) -> dict:
    """The record of a member whose process died."""
    return dict(sweeps.failed_record(case, reason), code=code_fingerprint())


def ensemble(params: TetherParams = MAST, S0: float = 600.0, members: int = 64, perturb: float = 1e-6,
             kind: str = "s0", seed: int = 0, *, t_end: float = opt.T_END, dt_out: float = 50.0,
             rtol: float = opt.RTOL, atol: float = opt.ATOL, max_steps: int = MAX_STEPS, out=None, executor=None,
             max_workers: int = 2, progress: bool = True, resume: bool = True,
             retry_failed: bool = False, stored: bool = False) -> np.ndarray:
    """Run an ensemble of twin runs and return its table (one row per member, ``columns()``).

    Parameters
    ----------
    params : TetherParams
        The system every member shares.
    S0 : float
        The crawler's nominal start, m from the mother (the table's ``S0`` column).
    members : int
        Number of members, 1 ... ``MAX_MEMBERS``.
    perturb : float
        Size of the perturbation, in the unit of ``kind`` (m or m/s; 0 <= perturb <= ``MAX_PERTURB``;
        ``state``: also <= 1 % of a string's length; 0 only with ``members`` = 1).
    kind : {"s0", "speed", "state"}
        What is perturbed (module docstring); the table's ``delta`` column is each member's S0
        offset (m) or speed (m/s), null for ``state``.
    seed : int
        Seed of the members' draws (>= 0).
    t_end, dt_out, rtol, atol
        Of every member's run (s, s, -, m). Event times come from the dense output, not dt_out.
    max_steps : int
        Step budget of every member (``MAX_STEPS``); a member that uses it up is ``failed``, its
        partial run's fields kept (``t_final``, ``s_final``, ``n_impacts``).
    out, executor, max_workers, progress, resume, retry_failed
        As in :func:`tetherlib.analysis.sweeps.sweep`: ``out`` keeps finished members and a rerun
        resumes from it.
    stored : bool
        An ensemble too slow for every ``make reproduce``: its table is loaded from the repository's
        stored runs when they are on and hold it, and written there only when they are being
        recomputed (:mod:`tetherlib.analysis.stored_runs`; named by ``params``, ``S0`` and the
        arguments above from ``members`` to ``max_steps``).

    Returns
    -------
    numpy structured array
        One row per member, in member order; ``summarise(table)`` for the distribution.

    Raises
    ------
    ValueError
        A bad argument (named, with its value and what is allowed), before anything runs.
    """
    cases = member_cases(params, S0, members, perturb, kind, seed, t_end, dt_out, rtol, atol, max_steps)
    if isinstance(max_workers, bool) or not isinstance(max_workers, int) or max_workers < 1:
        raise ValueError(f"max_workers={max_workers!r} must be an integer >= 1")
    if executor is not None and executor != "serial" and not hasattr(executor, "submit"):
        raise ValueError(f"executor={executor!r} has no submit(); give an Executor, a dask Client, 'serial' or None")
    if stored and out is not None:
        raise ValueError(f"out={str(out)!r} with stored=True: a stored ensemble's file is the repository's "
                         f"(tetherlib.analysis.stored_runs); give one of them")
    path = _stored_path(params, S0, members, perturb, kind, seed, t_end, dt_out, rtol, atol, max_steps) if stored else None
    if path is not None and not stored_runs.recomputing():
        if path.is_file():
            return table(sorted(read_records(path, columns()), key=lambda r: r.get("member")))
        path = None  # not stored: made as usual, nothing written
    if path is not None:
        path.unlink(missing_ok=True)
        out, resume, t0 = path, False, time.perf_counter()
    ids = [sweeps.case_id(c) for c in cases]
    recs = run_records(cases, ids, out, executor, run=run_member, failed=failed_member, code=code_fingerprint(),
                       columns=columns(), max_workers=max_workers, progress=progress, resume=resume,
                       retry_failed=retry_failed, label="ensemble")
    if path is not None:
        spec = _stored_spec(members, perturb, kind, seed, t_end, dt_out, rtol, atol, max_steps)
        stored_runs.write_provenance(path.with_suffix(".json"),
                                     stored_runs.provenance(params, S0, spec, time.perf_counter() - t0))
    return table(recs)


def _stored_spec(members, perturb, kind, seed, t_end, dt_out, rtol, atol, max_steps) -> dict:
    return {"members": members, "perturb": perturb, "kind": kind, "seed": seed, "t_end": t_end, "dt_out": dt_out,
            "rtol": rtol, "atol": atol, "max_steps": max_steps}


def _stored_path(params, S0, *spec) -> Path | None:
    """Where the repository stores this ensemble's table (``NAME.jsonl``), None when stored runs are off."""
    where = stored_runs.folder()
    return None if where is None else where / f"{stored_runs.key(params, S0, _stored_spec(*spec))}.jsonl"


def table(recs: list[dict]) -> np.ndarray:
    """Member records as a structured array (``columns()``; NaN / -1 / "" for missing values)."""
    return sweeps.to_table(recs, columns())


def stored(path) -> tuple[np.ndarray, dict]:
    """An ensemble's table as its ``.jsonl`` file holds it, whatever code made it.

    For ensembles too slow to recompute where they are read (a notebook): the file is written by
    :func:`ensemble` or ``python -m tetherlib ensemble --out PATH``, and the same command with the
    same file resumes or, for records of other code, recomputes it.

    Returns
    -------
    (table, info)
        The members' table in member order (``columns()``) and a dict: ``members`` (rows),
        ``codes`` (the code fingerprints of the records, sorted) and ``current`` (True when every
        record was made by this code, :func:`code_fingerprint`).

    Raises
    ------
    FileNotFoundError
        No file at ``path``.
    """
    if not Path(path).is_file():
        raise FileNotFoundError(f"path={str(path)!r}: no stored ensemble there")
    recs = sorted(read_records(path, columns()), key=lambda r: (r.get("member") is None, r.get("member")))
    codes = sorted({str(r["code"]) for r in recs})
    return table(recs), {"members": len(recs), "codes": codes, "current": codes == [code_fingerprint()]}
