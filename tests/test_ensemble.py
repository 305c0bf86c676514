"""Ensembles of twin runs: members' perturbations, the summary, resuming, the pool, bad input, CLI."""
import json

import numpy as np
import pytest

from tetherlib import MAST_6, simulate
from tetherlib.analysis import ensemble as ens
from tetherlib.analysis.ensemble_summary import ENDS, QUANTILES, records, summarise
from tetherlib.analysis.sweeps import read_records
from tetherlib.apps.cli import main

SLACK_6 = MAST_6.with_(tether="slack")
NEUTRAL = MAST_6.neutral_point  # 604.17 m


def _serial(params=MAST_6, S0=600.0, members=3, perturb=1.0, kind="s0", **kw):
    kw.setdefault("t_end", 4000.0)
    return ens.ensemble(params, S0, members, perturb, kind, executor="serial", progress=False, **kw)


def test_members_do_not_depend_on_the_ensemble_size():
    small, big = _serial(members=2), _serial(members=3)
    assert np.array_equal(small["delta"], big["delta"][:2])
    assert np.array_equal(small["arrival_time"], big["arrival_time"][:2])
    assert list(big["member"]) == [0, 1, 2]
    assert np.all(np.abs(big["delta"]) <= 1.0) and len(set(big["delta"])) == 3
    other = _serial(members=2, seed=1)
    assert not np.any(other["delta"] == small["delta"])


def test_a_member_is_the_run_from_its_perturbed_start():
    tab = _serial(members=2)
    for row in tab:
        ref = simulate(MAST_6, 600.0 + row["delta"], t_end=4000.0, dt_out=50.0)
        assert row["end"] == ref.end and row["arrival_time"] == ref.arrival_time
        assert row["t_within_100m"] == ref.time_within(100.0)


def test_fractions_follow_the_side_of_the_neutral_point():
    # members straddle the neutral point: each goes to the end body on its side of it
    tab = _serial(S0=NEUTRAL, members=6, perturb=5.0, t_end=8000.0)
    s = summarise(tab)
    above = int(np.sum(tab["delta"] < 0.0))
    assert 0 < above < 6  # the seed gives both sides
    assert s["ends"]["mother"] == above and s["ends"]["subsatellite"] == 6 - above
    assert s["fractions"]["mother"] == pytest.approx(above / 6)
    assert sum(s["ends"][e] for e in ENDS) == 6
    mother = tab["arrival_time"][tab["end"] == "mother"]
    q = s["arrival_by_end"]["mother"]
    assert mother.min() <= q[5] <= q[50] <= q[95] <= mother.max()
    assert s["arrival"][50] == pytest.approx(np.median(tab["arrival_time"]))
    assert s["within_100m"]["spread"] == pytest.approx(np.ptp(tab["t_within_100m"]))


def test_members_that_do_not_arrive_are_none_and_have_no_arrival_quantiles():
    s = summarise(_serial(members=2, t_end=1000.0))
    assert s["ends"]["none"] == 2 and s["arrival"] is None and s["within_100m"] is None


def test_a_member_out_of_steps_is_failed_with_its_partial_run():
    tab = _serial(members=2, max_steps=20)
    s = summarise(tab)
    assert s["ends"]["failed"] == 2 and s["stalled"] == 2 and s["arrival"] is None
    assert np.all(tab["steps"] == 20) and np.all(tab["t_final"] < 4000.0) and np.all(np.isfinite(tab["s_final"]))
    assert np.all(np.char.find(tab["error"], "max_steps") >= 0)


def test_state_perturbation_keeps_every_string_and_the_centre_of_mass():
    rng = np.random.default_rng(3)
    offsets = rng.uniform(-0.5, 0.5, 6)
    Y, k = ens.perturbed_state(MAST_6, 650.0, offsets)
    P = Y[:6]
    lengths = np.linalg.norm(np.diff(P, axis=0), axis=1)
    assert np.allclose(lengths, MAST_6.string_length, rtol=0, atol=1e-10)
    m = np.append(MAST_6.tether_masses, MAST_6.m_crawler)
    assert np.allclose((m[:, None] * Y[:7]).sum(0), 0.0, atol=1e-9)
    assert np.allclose(np.diff(P[:, 1]), np.diff(offsets), atol=1e-12)  # the offsets, up to a shift
    a, b, c = P[k - 1], P[k], Y[6]
    assert abs((b - a)[0] * (c - a)[1] - (b - a)[1] * (c - a)[0]) < 1e-9 * np.linalg.norm(b - a)  # the crawler on its chord
    tab = _serial(S0=650.0, members=2, perturb=0.5, kind="state")
    assert list(tab["end"]) == ["subsatellite"] * 2 and np.all(np.isnan(tab["delta"]))
    assert tab["arrival_time"][0] != tab["arrival_time"][1]


def test_speed_perturbation_starts_the_crawler_moving_along_the_tether():
    case = ens.member_cases(MAST_6, 650.0, 1, 1e-3, "speed")[0]
    S0, (Y, k) = ens._start(MAST_6, case)
    assert S0 is None
    v = Y[7 + 6]
    assert np.hypot(*v) == pytest.approx(abs(case["delta"]), rel=1e-12)
    assert np.sign(-v[0]) == np.sign(case["delta"])  # > 0: toward the subsatellite, down (-X)
    assert np.all(Y[7:13] == 0.0)
    tab = _serial(S0=650.0, members=2, perturb=1e-3, kind="speed")
    early = tab["arrival_time"][tab["delta"] > 0].min() if np.any(tab["delta"] > 0) else None
    if early is not None and np.any(tab["delta"] < 0):
        assert early < tab["arrival_time"][tab["delta"] < 0].min()


def test_slack_members_book_their_impacts():
    tab = _serial(SLACK_6, members=2, perturb=1e-3, t_end=4000.0)
    assert list(tab["end"]) == ["mother"] * 2 and np.all(tab["error"] == "")
    assert np.all(tab["n_impacts"] >= 0) and np.all(tab["steps"] > 0)
    assert np.all(tab["restitution"] == pytest.approx(0.94))


def test_resume_keeps_finished_members(tmp_path):
    out = tmp_path / "e.jsonl"
    first = ens.ensemble(MAST_6, 600.0, 2, 1.0, t_end=4000.0, out=out, executor="serial", progress=False)
    with open(out, "a") as fh:
        fh.write('{"case_id": "torn')  # an interrupted write
    with pytest.warns(UserWarning, match="line skipped"):
        tab = ens.ensemble(MAST_6, 600.0, 3, 1.0, t_end=4000.0, out=out, executor="serial", progress=False)
    assert list(tab["reused"]) == [True, True, False]
    assert np.array_equal(tab["wall_time"][:2], first["wall_time"])  # not run again
    with pytest.warns(UserWarning):
        assert len(read_records(out)) == 3


def test_pool_gives_the_serial_members(tmp_path):
    serial = _serial(members=2)
    pooled = ens.ensemble(MAST_6, 600.0, 2, 1.0, t_end=4000.0, out=tmp_path / "p.jsonl", progress=False)
    assert np.array_equal(serial["arrival_time"], pooled["arrival_time"])


@pytest.mark.parametrize("kw, name", [
    ({"members": 0}, "members=0"), ({"members": 10**9}, "members="), ({"members": 2.5}, "members=2.5"),
    ({"perturb": -1e-6}, "perturb=-1e-06"), ({"perturb": float("nan")}, "perturb=nan"),
    ({"perturb": 100.0}, "perturb=100"), ({"kind": "velocity"}, "kind='velocity'"),
    ({"seed": -1}, "seed=-1"), ({"max_steps": 0}, "max_steps=0"), ({"S0": None}, "S0=None"), ({"perturb": 0.2, "kind": "speed"}, "perturb=0.2"),
    ({"perturb": 0.0}, "perturb=0 with members=2: every member would be the same run"),
    ({"perturb": 0.0, "kind": "speed"}, "perturb=0 with members=2"),
])
def test_bad_input_is_refused_before_anything_runs(kw, name, tmp_path):
    args = dict(params=MAST_6, S0=600.0, members=2, perturb=1e-6, kind="s0", out=tmp_path / "x.jsonl")
    args.update(kw)
    with pytest.raises(ValueError, match=name.replace("(", r"\(")) as err:
        ens.ensemble(**args, progress=False)
    assert "\n" not in str(err.value)
    assert not (tmp_path / "x.jsonl").exists()


def test_records_are_tidy():
    recs = records(_serial(members=2, t_end=1000.0))
    assert len(recs) == 2 and recs[0]["member_end"] == "none" and recs[0]["arrival_time"] is None
    assert json.dumps(recs)  # plain Python values only


def test_cli_summary_and_refusal(capsys, tmp_path):
    argv = ["ensemble", "--particles", "6", "--s0", "600", "--members", "2", "--perturb", "1", "--t-end", "4000",
            "--no-progress", "--json"]
    assert main(argv) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["summary"]["ends"]["mother"] == 2 and len(d["members"]) == 2
    assert set(d["summary"]["arrival"]) == {str(q) for q in QUANTILES}
    assert main(argv[:6] + ["0"] + argv[7:]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("tetherlib ensemble: error: --members: members=0") and "\n" not in err
    assert main(argv + ["--out", "/proc/no/such/e.jsonl"]) == 2
    assert "--out" in capsys.readouterr().err


def test_a_stored_ensemble_is_read_as_run_and_says_which_code_made_it(tmp_path):
    out = tmp_path / "e.jsonl"
    t = _serial(members=3, t_end=100.0, out=out)
    lines = out.read_text().splitlines()
    out.write_text("\n".join(reversed(lines)) + "\n")  # file order is not member order
    table, info = ens.stored(out)
    assert list(table["member"]) == [0, 1, 2] and np.array_equal(table["s_final"], t["s_final"])
    assert info["members"] == 3 and info["current"] and info["codes"] == [ens.code_fingerprint()]
    # records of other code are still read, and said to be other code's
    out.write_text(out.read_text().replace(ens.code_fingerprint(), "0123456789ab", 1))
    table, info = ens.stored(out)
    assert len(table) == 3 and not info["current"] and "0123456789ab" in info["codes"]
    with pytest.raises(FileNotFoundError, match="missing.jsonl"):
        ens.stored(tmp_path / "missing.jsonl")


def test_one_unperturbed_member_is_allowed():
    # perturb = 0 is refused only where it would make twins of one run
    S0, members, p, kind, seed = ens.check(MAST_6, 600.0, 1, 0.0, "s0", 0)
    assert (members, p) == (1, 0.0)
