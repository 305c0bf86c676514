"""The climber's transit on a rolled tether (``tetherlib.analysis.climber3d``)."""
import math
import time

import numpy as np
import pytest

from tetherlib import MAST
from tetherlib.analysis import climber as cl
from tetherlib.analysis import climber3d as c3

P21 = MAST.with_(n_particles=21)


@pytest.fixture(scope="module")
def rows():
    t0 = time.perf_counter()
    out = {roll: c3.transit(P21, 600.0, roll) for roll in (0.0, 5.0, 20.0)}
    return out, (time.perf_counter() - t0) / 3.0


def test_transit_reports_a_tidy_row_in_good_time(rows):
    out, per_call = rows
    r = out[5.0]
    assert per_call < 20.0
    for key in ("roll_before", "pitch_before", "roll_after", "pitch_after", "roll_no_transit",
                "pitch_no_transit", "t_transit", "max_abs_z",
                "first_compression", "min_tension", "end", "energy_drift"):
        assert key in r
    p = P21.with_(drive_speed=0.3, drive_ramp=c3.RAMP, stop_at=P21.length)
    # the stop at the end body may end the run up to ~1 s early (docs/model.md 12.5)
    assert 0.0 <= cl.transit_time(p, 600.0) - r["t_transit"] < 1.0
    assert r["end"] == "subsatellite" and r["energy_drift"] < 1e-8
    assert r["roll_before"] == 5.0 and r["max_abs_z"] > 10.0


def test_a_planar_transit_leaves_no_roll_and_the_drive_moves_the_pitch(rows):
    out, _ = rows
    assert out[0.0]["roll_after"] == 0.0 and out[0.0]["max_abs_z"] == 0.0
    # (exact gravity: the straight vertical tether is an equilibrium only to first order, 1e-7 rad)
    assert out[0.0]["pitch_no_transit"] < 1e-4
    # the transit excites the pitch (the in-plane libration it has authority over) ...
    assert out[0.0]["pitch_after"] > 1.0
    # ... and leaves the roll libration, which it has almost no authority over, between its two
    # passive limits: a sudden change of the inertia I at the roll's turning point keeps the
    # amplitude, a slow one keeps the action I omega A^2 (omega = 2n whatever I): A sqrt(I) kept
    I = cl.inertia(P21, np.array([600.0, P21.length]))
    adiabatic = math.sqrt(I[0] / I[1])  # 0.89
    for roll in (5.0, 20.0):
        assert out[roll]["roll_no_transit"] == pytest.approx(roll, abs=1e-9)
        assert adiabatic * roll < out[roll]["roll_after"] < roll
