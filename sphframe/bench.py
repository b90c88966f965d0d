"""``sphframe-bench``: particle-steps per second of the solver, compile time excluded.

Each case is built from the same Hydra configs as a run, warmed up (every kernel
compiled by one force evaluation) and then stepped a fixed number of steps
without output. particle-steps per second = (fluid + wall particles) x steps / seconds.
``--passes`` instead times each generated neighbour pass alone, interleaved on one state
(:func:`time_passes`): the profile to read before optimising.
"""
from __future__ import annotations

import argparse
import json
import time
from typing import Any

import numba

from sphframe.cli import compose_config
from sphframe.provenance import machine

DAM = ["scene=dam_break", "run.dx=0.01"]  # Martin & Moyce column a = 1 m: 100 x 200 = 20 000 fluid particles
TRAD = ["method=traditional"]
BENCH_CASES: dict[str, list[str]] = {
    "dam_break": DAM + TRAD,
    "dam_break+shepard": DAM + TRAD + ["correction=[shepard]"],
    "dam_break+mls": DAM + TRAD + ["correction=[mls]"],
    "dam_break+kgc": DAM + TRAD + ["correction=[kgc]"],
    # the force pass scanning the cells again instead of reading the KGC pass's list (before session 44)
    "dam_break+kgc+cell_scan": DAM + TRAD + ["correction=[kgc]", "run.neighbour_list=false"],
    "dam_break+cdsbt": DAM + TRAD + ["boundary=cdsbt"],
    "dam_break+shifting": DAM + TRAD + ["correction=[shifting]"],
    "dam_break+diffusion": DAM + TRAD + ["correction=[diffusion]"],
    "dam_break_improved": DAM + ["method=improved"],
    "dam_break_improved_shifting": DAM + ["method=improved_shifting"],
    "dam_break_improved_diffusion": DAM + ["method=improved", "correction=[kgc,mls,diffusion]"],
    "dam_break+both_sides": DAM + TRAD + ["run.pairs_once=false"],  # each pair from both sides (before session 29)
    "dam_break+symplectic": DAM + TRAD + ["integrator=symplectic"],  # a step is two force evaluations
    "dam_break_improved_symplectic": DAM + ["method=improved", "integrator=symplectic"],
    "still_tank": ["scene=still_tank"] + TRAD,
    "still_tank_improved": ["scene=still_tank", "method=improved"],
    "case1": ["scene=case1"] + TRAD,
    "case1_improved": ["scene=case1", "method=improved"],
}


def baseline(case: str) -> str:
    """The traditional case a variant is compared with."""
    return case.split("+")[0].split("_improved")[0]


def bench_config(overrides: list[str], steps: int, keep_probes: bool = False) -> dict[str, Any]:
    """The config of one case, stopped after ``steps`` steps, with no output (and no probes or gauges
    unless ``keep_probes``), on the bench's thread count (one thread compiles the passes serial:
    :mod:`sphframe.threads`)."""
    extra = [] if keep_probes else ["scene.probes=[]", "scene.gauges=[]"]
    return compose_config(overrides + extra + ["run.output=false", "run.progress=false", f"run.max_steps={steps}",
                                               "run.t_end=1000", f"run.threads={numba.get_num_threads()}"])


def bench_case(name: str, overrides: list[str], steps: int, keep_probes: bool = False) -> dict[str, Any]:
    """Build, compile and time ``steps`` steps of one case with the run's own loop (probes at their
    interval, the guard every N steps, no output); compile and set-up are timed apart."""
    from sphframe.simulation import Simulation

    cfg = bench_config(overrides, steps, keep_probes)
    t0 = time.perf_counter()
    sim = Simulation.build(cfg)
    build_s = time.perf_counter() - t0
    cost = sim.run(log=lambda s: None)
    st = sim.state
    seconds = cost["seconds"]
    return {
        "case": name,
        "particles": st.n,
        "fluid": st.n_fluid,
        "wall": st.n - st.n_fluid,
        "steps": cost["steps"],
        "seconds": seconds,
        "particle_steps_per_s": cost["particle_steps_per_s"],
        "threads": numba.get_num_threads(),
        **machine(),
        "compile_and_setup_s": build_s + cost["compile_seconds"],
        "stage_fraction": {k: v / seconds for k, v in cost["stage_seconds"].items() if k != "output"},
    }


PRUNING_BASE = ["scene=case1", "method=improved", "run.dx=0.004"]
PRUNING: dict[str, list[str]] = {
    "case1 full graph": PRUNING_BASE,
    "viscosity off": PRUNING_BASE + ["viscosity=none"],
    "no probes, no gauges": PRUNING_BASE + ["scene.probes=[]", "scene.gauges=[]"],
    "no excitation": PRUNING_BASE + ["excitation.theta0=0"],  # a zero amplitude drops the wall motion
}


def pruning(steps: int) -> list[dict[str, Any]]:
    """Each effect left out of case 1 against the full graph (roll, probes and gauges, viscosity)."""
    return [bench_case(name, ov, steps, keep_probes=True) for name, ov in PRUNING.items()]


def time_passes(sim: Any, rounds: int) -> dict[str, dict[str, float]]:
    """Each generated neighbour pass of ``sim`` called alone on its current state, round-robin
    ``rounds`` times: the minimum and median ms per call, how often the run calls it, and the minimum
    per step.

    A pass writes only its own outputs from the state it reads, so the calls repeat the same work
    (``tests/test_bench.py``); the recording pass comes before the passes that read its list in every
    round. Minima of interleaved calls are what survives another tenant on the cores (docs/speed.md),
    so two passes, or two versions of one, compare within one run."""
    import statistics

    calls = {name: (npass.func, npass._args) for name, npass in sim.passes.items()}
    seconds: dict[str, list[float]] = {name: [] for name in calls}
    for func, args in calls.values():
        func(*args)
    for _ in range(rounds):
        for name, (func, args) in calls.items():
            t0 = time.perf_counter()
            func(*args)
            seconds[name].append(time.perf_counter() - t0)
    out = {}
    for name, t in seconds.items():
        stage = sim.graph.get(name)
        every = stage.every if stage.schedule == "every" else 1
        out[name] = {"min_ms": 1e3 * min(t), "median_ms": 1e3 * statistics.median(t), "every": every,
                     "min_ms_per_step": 1e3 * min(t) / every}
    return out


def warmed_simulation(overrides: list[str], warm_steps: int) -> Any:
    """One case stepped ``warm_steps`` steps, then sorted again for its current positions: the state
    :func:`time_passes` times."""
    from sphframe.simulation import Simulation

    sim = Simulation.build(bench_config(overrides, warm_steps))
    sim.run(log=lambda s: None)
    sim.graph.get("neighbour_search").run()
    return sim


def pass_timings(name: str, overrides: list[str], warm_steps: int, rounds: int) -> dict[str, Any]:
    """:func:`time_passes` on one case after ``warm_steps`` steps and a fresh neighbour search."""
    sim = warmed_simulation(overrides, warm_steps)
    return {"case": name, "particles": sim.state.n, "steps_before": sim.state.step, "rounds": rounds,
            "threads": numba.get_num_threads(), "passes": time_passes(sim, rounds)}


def print_passes(row: dict[str, Any]) -> None:
    total = sum(v["min_ms_per_step"] for v in row["passes"].values())
    print(f"{row['case']} ({row['particles']} particles, after {row['steps_before']} steps, {row['rounds']} rounds, "
          f"{row['threads']} threads)")
    print(f"  {'pass':<18} {'min ms':>8} {'median ms':>10} {'runs every':>11} {'min ms per step':>16} {'share':>6}")
    for pname, v in row["passes"].items():
        print(f"  {pname:<18} {v['min_ms']:>8.3f} {v['median_ms']:>10.3f} {v['every']:>5} steps "
              f"{v['min_ms_per_step']:>16.3f} {v['min_ms_per_step'] / total:>6.0%}")


SCALING = {"10k": 0.01414, "100k": 0.004472, "1M": 0.001414}  # dam break, n_fluid = 2 a^2 / dx^2, a = 1 m


def scaling_member(label: str, steps: int) -> dict[str, Any]:
    """One size of the scaling series, measured in this process: speed, peak RSS and the memory the
    simulation itself holds (peak RSS less the RSS after imports and a tiny warm-up run)."""
    import resource

    bench_case("warm-up", DAM[:1] + TRAD + ["run.dx=0.1"], 5)
    base_kb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    row = bench_case(f"dam_break {label}", ["scene=dam_break", f"run.dx={SCALING[label]}"] + TRAD, steps)
    peak_kb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    row.update(peak_rss_mb=peak_kb / 1024, bytes_per_particle=(peak_kb - base_kb) * 1024 / row["particles"])
    return row


def scaling(steps: int, threads: int) -> list[dict[str, Any]]:
    """The scaling series, each size in its own process so that its peak RSS is its own."""
    import subprocess
    import sys

    rows = []
    for label in SCALING:
        n = max(20, steps * 10_000 // int(2 / SCALING[label] ** 2))
        out = subprocess.run([sys.executable, "-m", "sphframe.bench", "--scaling-member", label, "--steps", str(n),
                              "--threads", str(threads)], capture_output=True, text=True, check=True)
        rows.append(json.loads(out.stdout.strip().splitlines()[-1]))
    return rows


def overheads(rows: list[dict[str, Any]]) -> dict[str, list[float]]:
    """Per case, its time per particle-step over its traditional baseline's (``baseline``), one ratio
    per round (the rows' ``round``, 1 when absent), each taken within its round, so that a tenant
    slowing one round down does not mix into another's ratio. Cases without their baseline in the
    round are left out."""
    by_round: dict[int, dict[str, dict[str, Any]]] = {}
    for r in rows:
        by_round.setdefault(r.get("round", 1), {})[r["case"]] = r
    out: dict[str, list[float]] = {}
    for cases in by_round.values():
        for name, r in cases.items():
            base = cases.get(baseline(name))
            if base is not None and base is not r:
                out.setdefault(name, []).append(base["particle_steps_per_s"] / r["particle_steps_per_s"])
    return out


def print_table(rows: list[dict[str, Any]]) -> None:
    m = machine()
    print(f"machine: {m['cpu']}, {m['cores']} cores")
    print(f"{'case':<30} {'particles':>10} {'(fluid+wall)':>16} {'steps':>6} {'seconds':>8} "
          f"{'Mpart-steps/s':>14} {'threads':>7} {'compile+setup s':>16}")
    for r in rows:
        print(f"{r['case']:<30} {r['particles']:>10} {r['fluid']:>8}+{r['wall']:<7} {r['steps']:>6} "
              f"{r['seconds']:>8.2f} {r['particle_steps_per_s'] / 1e6:>14.2f} {r['threads']:>7} "
              f"{r['compile_and_setup_s']:>16.2f}")


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(prog="sphframe-bench", description=__doc__.splitlines()[0])
    ap.add_argument("--json", action="store_true", help="one JSON object per line")
    ap.add_argument("--steps", type=int, default=400, help="timed steps per case (default 400)")
    ap.add_argument("--cases", nargs="*", default=list(BENCH_CASES), choices=list(BENCH_CASES))
    ap.add_argument("--threads", type=int, default=0, help="numba threads (0: all cores)")
    ap.add_argument("--scaling", action="store_true", help="dam break at 10k, 100k and 1M fluid particles")
    ap.add_argument("--pruning", action="store_true", help="case 1 with each effect left out, against the full graph")
    ap.add_argument("--passes", action="store_true", help="each generated neighbour pass timed alone, "
                    "interleaved on one state after --steps steps: minimum and median ms per call")
    ap.add_argument("--rounds", type=int, default=40, help="with --passes: calls of each pass (default 40)")
    ap.add_argument("--repeat", type=int, default=1, help="run the cases this many times, round by round "
                    "(interleaved), and give each ratio's range over the rounds (default 1)")
    ap.add_argument("--scaling-member", choices=list(SCALING), help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    for flag, value, least in (("--steps", args.steps, 1), ("--threads", args.threads, 0),
                               ("--rounds", args.rounds, 1), ("--repeat", args.repeat, 1)):
        if value < least:
            ap.error(f"{flag} = {value}; allowed: {least} or more")
    if args.threads > numba.config.NUMBA_NUM_THREADS:
        ap.error(f"--threads = {args.threads}; allowed: 0 (all cores) to {numba.config.NUMBA_NUM_THREADS}, the cores numba has")
    if args.threads > 0:
        numba.set_num_threads(args.threads)
    if args.scaling_member:
        print(json.dumps(scaling_member(args.scaling_member, args.steps)))
        return
    if args.scaling:
        rows = scaling(args.steps, args.threads)
        print_table(rows)
        base = rows[0]["seconds"] / (rows[0]["particles"] * rows[0]["steps"])
        print("\ntime per particle-step against the smallest size, peak RSS, memory held per particle:")
        for r in rows:
            t = r["seconds"] / (r["particles"] * r["steps"])
            print(f"  {r['case']:<24} {t / base:5.2f} x   peak RSS {r['peak_rss_mb']:8.1f} MB   "
                  f"{r['bytes_per_particle']:6.0f} B/particle")
        return
    if args.pruning:
        rows = pruning(args.steps)
        print_table(rows)
        full = rows[0]
        print("\ntime per particle-step against the full graph (what leaving an effect out saves):")
        for r in rows[1:]:
            print(f"  {r['case']:<24} {r['particle_steps_per_s'] / full['particle_steps_per_s']:5.2f} x the speed")
        return
    if args.passes:
        for c in args.cases:
            row = pass_timings(c, BENCH_CASES[c], args.steps, args.rounds)
            if args.json:
                print(json.dumps(row))
            else:
                print_passes(row)
        return
    rows = []
    for k in range(max(args.repeat, 1)):
        for c in args.cases:
            row = bench_case(c, BENCH_CASES[c], args.steps)
            if args.repeat > 1:
                row["round"] = k + 1
            rows.append(row)
            if args.json:
                print(json.dumps(row), flush=True)
    if args.json:
        return
    print_table(rows)
    rounds = f", each in its round; range over {args.repeat} rounds" if args.repeat > 1 else ""
    print(f"\noverhead against traditional SPH on the same case and machine (time per particle-step{rounds}):")
    for name, ratios in overheads(rows).items():
        spread = f"{min(ratios):5.2f}-{max(ratios):.2f}" if len(ratios) > 1 else f"{ratios[0]:5.2f}"
        print(f"  {name:<30} {spread} x")
    for r in rows[:len(args.cases)]:
        parts = ", ".join(f"{k} {v:.0%}" for k, v in r["stage_fraction"].items())
        print(f"  {r['case']} time per stage: {parts}")


if __name__ == "__main__":
    main()
