"""``python -m tetherlib bench``: cost of the O(N) compiled path against the dense reference.

One run measures, on this machine and side by side: seconds per right-hand-side evaluation
(production kernel called from compiled code, and the dense KKT reference of
``tetherlib.dense``); whole runs of ``simulate``; the same run integrated by scipy's DOP853 with
the dense right-hand side (``tetherlib.events.scipy_simulate``: same method, tolerances, first
step and crossing maps, no projection); the compile cost with an empty numba cache, the
start-up of a second process, the ``import tetherlib`` time, and the peak memory of the
N = 1001 run (``resource.getrusage(RUSAGE_SELF).ru_maxrss`` of a child process, and
tracemalloc's peak during the run). Every timing is the median of ``--reps`` repetitions, with
min and max. Energy drift and constraint residual are printed for every run; targets are
printed, never asserted. The measurement primitives are in ``tetherlib.costs``.
"""
from __future__ import annotations

import argparse
import json
import os
import sys

FULL = {"ns": [6, 11, 21, 51, 101, 201, 501, 1001], "dense_max": 201, "t_short": 1000.0,
        "t_end": 20000.0, "n_big": 1001, "t_big": 1000.0, "t_start": 400.0,
        "EAs": [1e4, 5e4, 2e5, 1e6], "t_ea": 500.0}
QUICK = {"ns": [6, 11], "dense_max": 11, "t_short": 20.0, "t_end": 60.0, "n_big": 21,
         "t_big": 20.0, "t_start": 20.0, "EAs": [1e4, 5e4], "t_ea": 5.0}


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    parser.add_argument("--quick", action="store_true", help="few N, 1 repetition, short runs (for tests)")
    parser.add_argument("--reps", type=int, default=None, help="repetitions per timing (default 3; 1 with --quick)")
    parser.add_argument("--dense-reps", type=int, default=None, help="repetitions of the dense whole run (default: --reps)")
    parser.add_argument("--markdown", action="store_true", help="print the results as Markdown tables (for the README)")
    parser.add_argument("--from-json", default=None, metavar="PATH",
                        help="do not measure: format the results saved by an earlier --json run")
    parser.add_argument("--slack-only", action="store_true",
                        help="measure only the slack tether's rows (rigid beside it, the 64-member ensemble)")
    parser.add_argument("--elastic-only", action="store_true",
                        help="measure only the elastic tether's whole runs (N=101, S0=600 and 650 m, rigid beside)")
    parser.add_argument("--3d-only", dest="three_d_only", action="store_true",
                        help="measure only the three-component rows (RHS and whole runs, planar vs 3D, the driven RHS)")
    parser.add_argument("--no-fresh-compile", action="store_true", help="skip the empty-cache compile measurement")
    parser.add_argument("--elastic-big-t", type=float, default=None, metavar="S",
                        help="length of the elastic N=1001 run, s (default: that of the rigid one, 1000 s; "
                             "it takes ~20 min on 2 cores)")


def measure(quick: bool = False, reps: int | None = None, dense_reps: int | None = None,
            fresh: bool = True, elastic_big_t: float | None = None) -> dict:
    """Every measurement of the benchmark, as one dict (what ``--json`` prints)."""
    from .bench_slack import slack_costs
    from .costs import elastic_costs, env_runs, memory_cost, production_run, rhs_costs, scipy_run, startup_costs

    cfg = QUICK if quick else FULL
    reps = reps or (1 if quick else 3)
    dense_reps = dense_reps or reps
    load0 = os.getloadavg()
    cfg = dict(cfg, t_big_elastic=cfg["t_big"] if elastic_big_t is None else float(elastic_big_t))
    out = {"machine": {"cpu_count": os.cpu_count(), "usable_cores": len(os.sched_getaffinity(0)),
                       "python": sys.version.split()[0], "load_avg_start": load0},
           "config": dict(cfg, reps=reps, dense_reps=dense_reps, quick=quick)}
    out["rhs"] = rhs_costs(cfg["ns"], cfg["dense_max"], reps)
    ts, te, nb, tb = cfg["t_short"], cfg["t_end"], cfg["n_big"], cfg["t_big"]
    production_run(101, 650.0, 1.0, 1)  # load the cached kernels: start-up is measured apart
    short = f"N101_S650_t{ts:g}"
    out["runs"] = runs = {
        short: production_run(101, 650.0, ts, reps),
        "N101_S650_end": production_run(101, 650.0, te, reps),
        "N101_S600_end": production_run(101, 600.0, te, reps),
        f"N{nb}_S650_t{tb:g}": production_run(nb, 650.0, tb, reps),
        short + "_scipy_compiled_rhs": scipy_run(101, 650.0, ts, reps, dense_rhs=False),
        short + "_scipy_dense_rhs": scipy_run(101, 650.0, ts, dense_reps, dense_rhs=True),
        "N101_S650_end_scipy_compiled_rhs": scipy_run(101, 650.0, te, reps, dense_rhs=False),
    }
    rhs = {r["N"]: r["production_s"]["median"] for r in out["rhs"]}
    out["integrator_overhead"] = {  # share of a whole run's time not spent inside the RHS
        name: 1.0 - rhs[n] / runs[name]["s_per_rhs"]
        for name, n in (("N101_S650_end", 101), (f"N{nb}_S650_t{tb:g}", nb)) if n in rhs}
    prod, dns = runs[short], runs[short + "_scipy_dense_rhs"]
    out["ratio_dense_over_production_run"] = dns["wall_s"]["median"] / prod["wall_s"]["median"]
    n_common = min(len(prod["crossing_times"]), len(dns["crossing_times"]))
    out["dense_vs_production_crossing_dt_s"] = max(
        [abs(a - b) for a, b in zip(prod["crossing_times"][:n_common], dns["crossing_times"][:n_common])],
        default=0.0)
    out["env_runs"] = env_runs(650.0, ts, reps)
    out["elastic"] = elastic_costs(cfg, reps)
    out["slack_tether"] = slack_costs(quick, reps)
    out["startup"] = startup_costs(cfg, reps, fresh and not quick)
    out["memory"] = memory_cost(nb, tb)
    out["machine"]["load_avg_end"] = os.getloadavg()
    out["targets"] = targets(out)
    return out


def targets(m: dict) -> list[dict]:
    """The issue's targets with the measured values (met: True/False; None if not measured).

    A target is measured only at its own size (the ``FULL`` configuration) and, for a run "to
    the end", only if the run reached an end body; otherwise ``met`` is None and ``note`` says
    why (``--quick`` runs everything smaller, so its targets say "not measured in --quick").
    """
    rhs = {r["N"]: r for r in m["rhs"]}
    runs, st, cfg = m["runs"], m["startup"], m["config"]
    nb = cfg["n_big"]
    big = runs[f"N{nb}_S650_t{cfg['t_big']:g}"]
    small = [k for k in ("t_short", "t_end", "n_big", "t_big") if cfg.get(k) != FULL[k]]
    quick = "not measured in --quick" if cfg.get("quick") else "not measured at this size"

    def t(name, value, bound, ratio=False, needs=(), run=None):
        met, note = (None if value is None else (value >= bound if ratio else value <= bound)), None
        short = [k for k in needs if k in small]
        if short:
            met, note = None, f"{quick}: ran at {', '.join(f'{k}={cfg[k]:g}' for k in short)}"
        elif run is not None and run["end"] not in ("mother", "subsatellite"):
            met, note = None, f"not measured: the run ended at {run['end']} t={run['t_final']:g} s, not at an end body"
        elif value is None:
            note = quick if cfg.get("quick") else "not measured"
        return {"target": name, "value": value, "bound": bound, "met": met, "note": note}

    r101 = rhs.get(101, {})
    per = [rhs[n]["production_s"]["median"] for n in (101, 1001) if n in rhs]
    end650, end600 = runs["N101_S650_end"], runs["N101_S600_end"]
    return [
        t("RHS N=101 dense/production >= 100x", r101.get("ratio_dense_over_production"), 100.0, ratio=True),
        t("RHS N=1001 / N=101 <= 12x", per[1] / per[0] if len(per) == 2 else None, 12.0),
        t("N=101 S0=650 to the end < 1 s", end650["wall_s"]["median"], 1.0, needs=("t_end",), run=end650),
        t("N=101 S0=600 to the end < 3 s", end600["wall_s"]["median"], 3.0, needs=("t_end",), run=end600),
        t(f"N={FULL['n_big']} S0=650 to t={FULL['t_big']:g} s < 30 s", big["wall_s"]["median"], 30.0,
          needs=("n_big", "t_big")),
        t(f"N={FULL['n_big']} peak memory < 1 GB", m["memory"]["peak_rss_mb"], 1024.0, needs=("n_big", "t_big")),
        t("warm second process: first simulate start-up < 1 s", st["warm_startup_s"]["median"], 1.0),
        t("import tetherlib < 1 s", st["import_s"]["median"], 1.0),
        t("energy drift < 1e-6 and residual < 1e-6 m in every run",
          all(r["accurate"] for r in runs.values()), True, ratio=True),
        t("RHS N=101 eccentric orbit and drag (MSIS) <= 1.3x the circular orbit's",
          r101.get("ratio_eccentric_drag_over_circular"), 1.3),
        *_env_run_targets(m, t),
        *_elastic_targets(m, t),
    ]


def _env_run_targets(m: dict, t) -> list[dict]:
    """Issue 17's whole runs within 1.5x the circular run without air: the eccentric orbit's wall
    time; the drag's code (its kernel on air of zero density: the same motion); and the eccentric
    orbit with MSIS drag per RHS evaluation (its extra steps are the motion the air excites,
    reported beside it, not judged)."""
    er = m.get("env_runs")
    if not er:
        return []
    head = f"whole run N=101 S0={er['S0']:g} to {FULL['t_short']:g} s"
    return [t(f"{head}, eccentric orbit (e = 0.01) <= 1.5x the circular one's", er["ratio_eccentric_wall"], 1.5,
              needs=("t_short",)),
            t(f"{head}, the drag's code on air of zero density <= 1.5x", er["ratio_drag_code_wall"], 1.5,
              needs=("t_short",)),
            t(f"{head}, eccentric orbit with MSIS drag, per RHS evaluation <= 1.5x",
              er["ratio_eccentric_drag_per_rhs"], 1.5, needs=("t_short",))]


def _elastic_targets(m: dict, t) -> list[dict]:
    el = m.get("elastic")
    if not el:
        return []
    run = el["runs"]["elastic_EA5e4_N101_S600_end"]
    row = t("elastic tether (EA = 5e4 N) N=101 S0=600 full run < 60 s", run["wall_s"]["median"], 60.0,
            needs=("t_end",))
    if row["met"] is not None and run["end"] not in ("mother", "subsatellite", "stuck"):
        row.update(met=None, note=f"not measured: the run ended at {run['end']} t={run['t_final']:g} s")
    return [row]


def _elastic_lines(m: dict, markdown: bool = False) -> list[str]:
    """The elastic tether's rows: right-hand side against the rigid one, whole runs, cost against EA."""
    el = m.get("elastic")
    if not el:
        return []
    lines = ["", "elastic tether (default integrator: Verlet, h = 0.5 / omega_max taut, h/4 once slack):"]
    # the same column headers in text as in Markdown: a row of bare numbers says nothing
    lines += ["", "| N | rigid us/RHS | elastic us/RHS | elastic / rigid |", "|---:|---:|---:|---:|"] if markdown \
        else [f"  {'N':>5} | {'rigid us/RHS':>12} | {'elastic us/RHS':>14} | elastic / rigid"]
    for r in el["rhs"]:
        if markdown:
            lines.append(f"| {r['N']}| {r['rigid_s']['median'] * 1e6:.3g}| {r['elastic_s']['median'] * 1e6:.3g}| "
                         f"{r['ratio_elastic_over_rigid']:.2f}x |")
        else:
            lines.append(f"  {r['N']:>5} | {r['rigid_s']['median'] * 1e6:>12.3g} | "
                         f"{r['elastic_s']['median'] * 1e6:>14.3g} | {r['ratio_elastic_over_rigid']:.2f}x")
    lines += ["", "| run | wall s | end | steps | energy drift |", "|---|---:|---|---:|---:|"] if markdown \
        else ["", f"  {'run':<36} | {'wall s':>8} | {'end at t':>22} | {'steps':>10} | energy drift"]
    for name, r in el["runs"].items():
        if markdown:
            lines.append(f"| {name}| {r['wall_s']['median']:.4g}| {r['end']} at {r['t_final']:.1f} s| {r['steps']}| "
                         f"{r['energy_drift']:.1e} |")
        else:
            end = f"{r['end']} at {r['t_final']:.1f} s"
            lines.append(f"  {name:<36} | {r['wall_s']['median']:>8.4g} | {end:>22} | {r['steps']:>10} | "
                         f"{r['energy_drift']:.1e}")
    lines += ["", f"| EA (N), N=101 S0=650 to {m['config']['t_ea']:g} s | wall s | steps |", "|---:|---:|---:|"] \
        if markdown else ["", f"  cost against EA, N=101 S0=650 to {m['config']['t_ea']:g} s:",
                          f"  {'EA (N)':>8} | {'wall s':>8} | steps"]
    for r in el["vs_EA"]:
        lines.append(f"| {r['EA']:.0e}| {r['wall_s']:.3g}| {r['steps']} |" if markdown else
                     f"  {r['EA']:>8.0e} | {r['wall_s']:>8.3g} | {r['steps']}")
    return lines


def _slack_lines(m: dict, markdown: bool = False) -> list[str]:
    from .bench_slack import lines
    return lines(m["slack_tether"], markdown) if "slack_tether" in m else []


def _flag(t: dict, yes: str = "MET", no: str = "NOT MET") -> str:
    return {True: yes, False: no, None: "n/a"}[t["met"]]


def _fmt(s: dict | None, scale: float = 1.0, unit: str = "") -> str:
    if s is None:
        return "-"
    return f"{s['median'] * scale:.3g}{unit} [{s['min'] * scale:.3g}, {s['max'] * scale:.3g}]"


def _env_ratio(er: dict, name: str, what: str) -> float:
    """A whole run's ratio (``what``: wall, per_rhs, steps) to the circular run's; 1 for that run."""
    return 1.0 if name == "circular" else er[f"ratio_{name}_{what}"]


def _env_run_lines(m: dict) -> list[str]:
    er = m.get("env_runs")
    if not er:
        return []
    lines = ["", f"orbit and air (issue 17), whole runs N=101 S0={er['S0']:g} to {er['t_end']:g} s, interleaved "
                 f"(ratios to the circular run without air):",
             f"  {'case':<16} | {'wall s':>24} | {'steps':>6} | {'us/RHS':>7} | {'wall':>6} | {'per RHS':>7} | "
             f"{'steps':>6} | {'energy drift':>12}"]
    for name, r in er["cases"].items():
        w, q, n = (_env_ratio(er, name, what) for what in ("wall", "per_rhs", "steps"))
        lines.append(f"  {name:<16} | {_fmt(r['wall_s']):>24} | {r['steps']:>6} | {r['s_per_rhs'] * 1e6:>7.3g} | "
                     f"{w:>5.2f}x | {q:>6.2f}x | {n:>5.2f}x | {r['energy_drift']:>12.2e}")
    return lines


def report(m: dict) -> str:
    """The measurements as a readable table (median [min, max])."""
    mc = m["machine"]
    lines = [f"cores: {mc['cpu_count']} (usable {mc['usable_cores']}), load avg {mc['load_avg_start'][0]:.2f} "
             f"-> {mc['load_avg_end'][0]:.2f}; median [min, max] of {m['config']['reps']} repetitions", "",
             f"{'N':>5} | {'production us/RHS':>26} | {'from Python us':>12} | {'dense us/RHS':>26} | "
             f"{'LU only us':>10} | {'dense/prod':>10} | {'|da|/|a|':>8}"]
    for r in m["rhs"]:
        d = r.get("dense_s")
        lines.append(f"{r['N']:>5} | {_fmt(r['production_s'], 1e6):>26} | {r['production_pycall_s']['median'] * 1e6:>12.3g} | "
                     f"{_fmt(d, 1e6):>26} | {r['dense_lu_only_s']['median'] * 1e6 if d else float('nan'):>10.4g} | "
                     f"{r.get('ratio_dense_over_production', float('nan')):>10.4g} | {r.get('agreement_acc', float('nan')):>8.1e}")
    lines += ["", "orbit and air (issue 17), RHS / the circular orbit without air, timed interleaved:"]
    for r in m["rhs"]:
        if "ratio_eccentric_over_circular" in r:
            lines.append(f"  N={r['N']:>5}: circular {r['production_circular_s']['median'] * 1e6:.3g} us; eccentric "
                         f"(e = 0.01) {r['ratio_eccentric_over_circular']:.3f}x, drag (MSIS) "
                         f"{r['ratio_drag_over_circular']:.3f}x, both {r['ratio_eccentric_drag_over_circular']:.3f}x")
    lines += _env_run_lines(m)
    lines += ["", f"{'run':<36} | {'wall s':>24} | {'end':>12} | {'t_final':>8} | {'cross':>5} | {'RHS':>7} | "
              f"{'us/RHS':>7} | {'energy drift':>12} | {'residual m':>10}"]
    for name, r in m["runs"].items():
        lines.append(f"{name:<36} | {_fmt(r['wall_s']):>24} | {r['end']:>12} | {r['t_final']:>8.1f} | "
                     f"{r['crossings']:>5} | {r['rhs_evaluations']:>7} | {r['s_per_rhs'] * 1e6:>7.3g} | "
                     f"{r['energy_drift']:>12.2e} | {r['max_residual_m']:>10.1e}")
    lines += [f"share of whole-run time outside the RHS (stage sums, error norm, events, output, "
              f"diagnostics): {name} {share:.0%}" for name, share in m["integrator_overhead"].items()]
    st, mem = m["startup"], m["memory"]
    lines += ["", f"whole run N=101 S0=650 to {m['config']['t_short']:g} s, dense (scipy) / production: {m['ratio_dense_over_production_run']:.4g}x; "
              f"crossing times agree to {m['dense_vs_production_crossing_dt_s']:.1e} s",
              f"import tetherlib: {_fmt(st['import_s'])} s (fresh cache: {_fmt(st['fresh_import_s'])} s)",
              f"second process, warm cache: first simulate {_fmt(st['warm_first_simulate_s'])} s, start-up {_fmt(st['warm_startup_s'])} s",
              f"one-time compile (empty NUMBA_CACHE_DIR): {_fmt(st['fresh_compile_s'])} s",
              f"peak memory N={mem['N']} to {mem['t_end']:g} s: {mem['peak_rss_mb']:.0f} MB process peak (ru_maxrss; "
              f"{mem['rss_before_mb']:.0f} MB before the run), {mem['traced_peak_mb']:.1f} MB traced by tracemalloc during it",
              *_elastic_lines(m), "", "targets:"]
    for t in m["targets"]:
        v = t["value"]
        shown = t.get("note") or (f"{v:.4g}" if isinstance(v, float) else str(v))
        lines.append(f"  {_flag(t):<8} {t['target']}: {shown}")
    return "\n".join(lines + _slack_lines(m))


def run(args) -> int:
    for name in ("reps", "dense_reps"):
        v = getattr(args, name)
        if v is not None and v < 1:
            print(f"tetherlib bench: error: --{name.replace('_', '-')}={v} must be >= 1", file=sys.stderr)
            return 2
    if args.from_json:
        try:
            with open(args.from_json) as f:
                m = json.load(f)
        except (OSError, ValueError) as err:
            print(f"tetherlib bench: error: --from-json={args.from_json}: {err}", file=sys.stderr)
            return 2
        try:  # judged again: a file from an older version may claim targets it did not measure
            m["targets"] = targets(m)
        except (KeyError, TypeError):
            print(f"tetherlib bench: error: --from-json={args.from_json} is not the output of bench --json",
                  file=sys.stderr)
            return 2
    else:
        if args.elastic_big_t is not None and not args.elastic_big_t > 0:
            print(f"tetherlib bench: error: --elastic-big-t={args.elastic_big_t} must be > 0", file=sys.stderr)
            return 2
        if args.slack_only:
            from .bench_slack import lines, slack_costs
            m = {"slack_tether": slack_costs(args.quick, args.reps or (1 if args.quick else 3))}
            print(json.dumps(m) if args.json else "\n".join(lines(m["slack_tether"], markdown=args.markdown)))
            return 0
        if args.three_d_only:
            from .bench_3d import costs_3d, lines
            m = {"three_d": costs_3d(args.quick, args.reps or (1 if args.quick else 3))}
            print(json.dumps(m) if args.json else "\n".join(lines(m["three_d"], markdown=args.markdown)))
            return 0
        if args.elastic_only:
            from .bench_elastic import elastic_full_costs, lines
            m = {"elastic_tether": elastic_full_costs(args.quick)}
            print(json.dumps(m) if args.json else "\n".join(lines(m["elastic_tether"], markdown=args.markdown)))
            return 0
        m = measure(quick=args.quick, reps=args.reps, dense_reps=args.dense_reps,
                    fresh=not args.no_fresh_compile, elastic_big_t=args.elastic_big_t)
    print(json.dumps(m) if args.json else markdown(m) if args.markdown else report(m))
    return 0


def markdown(m: dict) -> str:
    """The headline numbers as Markdown tables: per-RHS cost by N, whole runs, start-up, targets."""
    def ms(s, scale=1e6):
        return "-" if s is None else f"{s['median'] * scale:.3g} ({s['min'] * scale:.3g}-{s['max'] * scale:.3g})"

    mc, st, mem = m["machine"], m["startup"], m["memory"]
    out = [f"Measured by `python -m tetherlib bench` on {mc['cpu_count']} cores (load average "
           f"{mc['load_avg_start'][0]:.1f} at the start, {mc['load_avg_end'][0]:.1f} at the end); median "
           f"(min-max) of {m['config']['reps']} repetitions.", "",
           "| N | production us/RHS | dense us/RHS | dense / production |", "|---:|---:|---:|---:|"]
    for r in m["rhs"]:
        ratio = r.get("ratio_dense_over_production")
        out.append(f"| {r['N']} | {ms(r['production_s'])} | {ms(r.get('dense_s'))} | "
                   f"{'-' if ratio is None else f'{ratio:.0f}x'} |")
    out += ["", "| run | wall s | end | crossings | us/RHS | energy drift | residual m |",
            "|---|---:|---|---:|---:|---:|---:|"]
    for name, r in m["runs"].items():
        out.append(f"| {name} | {ms(r['wall_s'], 1.0)} | {r['end']} at {r['t_final']:.1f} s | {r['crossings']} | "
                   f"{r['s_per_rhs'] * 1e6:.3g} | {r['energy_drift']:.1e} | {r['max_residual_m']:.1e} |")
    er = m.get("env_runs")
    if er:
        out += ["", f"| orbit and air, N=101 S0={er['S0']:g} m to {er['t_end']:g} s | wall s | steps | us/RHS | "
                    f"wall / circular | per RHS / circular | energy drift |", "|---|---:|---:|---:|---:|---:|---:|"]
        for name, r in er["cases"].items():
            w, q = (_env_ratio(er, name, what) for what in ("wall", "per_rhs"))
            out.append(f"| {name} | {ms(r['wall_s'], 1.0)} | {r['steps']} | {r['s_per_rhs'] * 1e6:.3g} | {w:.2f}x | "
                       f"{q:.2f}x | {r['energy_drift']:.1e} |")
    out += ["", f"Whole run N=101, S0=650 m to {m['config']['t_short']:g} s: dense / production "
                f"{m['ratio_dense_over_production_run']:.0f}x. `import tetherlib` {ms(st['import_s'], 1.0)} s; "
                f"second process (warm cache) start-up {ms(st['warm_startup_s'], 1.0)} s; one-time compile "
                f"(empty cache) {ms(st['fresh_compile_s'], 1.0)} s; peak memory N={mem['N']} "
                f"{mem['peak_rss_mb']:.0f} MB (process ru_maxrss).", *_elastic_lines(m, markdown=True),
            *_slack_lines(m, markdown=True), "",
            "| target | measured | met |", "|---|---:|---|"]
    for t in m["targets"]:
        v = t["value"]
        shown = t.get("note") or (f"{v:.3g}" if isinstance(v, float) else v)
        out.append(f"| {t['target']} | {shown} | {_flag(t, 'yes', 'NO')} |")
    return "\n".join(out)
