"""``sphframe-bench --passes`` (sphframe/bench.py ``time_passes``) times each generated neighbour pass
alone by calling it again and again on one state. Its figures are the run's own costs only if every call
repeats the same work: a pass must write only its own outputs from what it reads, and the recording
pass must leave the list the passes after it read. Checked on the improved still tank (KGC with the
recorded list, MLS every 20 steps, dummy particles): after the timing rounds every field and the list
are bit for bit what one call of each pass gives."""
from __future__ import annotations

import numpy as np
import pytest

from sphframe.bench import BENCH_CASES, time_passes, warmed_simulation


def test_timed_passes_repeat_the_same_work() -> None:
    sim = warmed_simulation(BENCH_CASES["still_tank_improved"], 30)
    for npass in sim.passes.values():
        npass.func(*npass._args)
    fields = {k: v.copy() for k, v in sim.state.fields.items()}
    listed = {k: v.copy() for k, v in sim.neighbour_list.arrays.items()}

    timings = time_passes(sim, rounds=3)

    assert list(timings) == ["kgc_matrix", "mls_matrix", "mls_density", "boundary_update", "forces"]
    assert timings["mls_matrix"]["every"] == timings["mls_density"]["every"] == 20
    assert timings["forces"]["every"] == 1
    for k, v in fields.items():
        assert np.array_equal(sim.state.fields[k], v), k
    for k, v in listed.items():
        assert np.array_equal(sim.neighbour_list.arrays[k], v), k


def test_json_rows_carry_the_issue_keys_and_the_machine(capsys) -> None:
    """``sphframe-bench --json``: one object per line with the core issue's keys (case, particles, steps,
    seconds, particle_steps_per_s, threads) and the machine the seconds were measured on; particle-steps
    per second is (fluid + wall) x steps / seconds."""
    import json
    import os

    from sphframe.bench import main

    main(["--json", "--cases", "still_tank", "--steps", "5"])
    rows = [json.loads(line) for line in capsys.readouterr().out.splitlines()]
    assert len(rows) == 1
    row = rows[0]
    for key in ("case", "particles", "steps", "seconds", "particle_steps_per_s", "threads", "cpu", "cores"):
        assert key in row, key
    assert row["case"] == "still_tank" and row["steps"] == 5 and row["cores"] == os.cpu_count()
    assert row["particles"] == row["fluid"] + row["wall"]
    assert row["particle_steps_per_s"] == pytest.approx(row["particles"] * row["steps"] / row["seconds"], rel=1e-9)


def test_overheads_pair_each_case_with_its_baseline_in_the_same_round() -> None:
    """``sphframe-bench --repeat N`` gives each ratio's range over rounds: a case's time per particle-step
    over its traditional baseline's, both from one round, so that a round slowed by another tenant on the
    cores (here round 2, everything 2x slower) still gives the same ratio."""
    from sphframe.bench import overheads

    def row(case: str, rate: float, k: int) -> dict:
        return {"case": case, "particle_steps_per_s": rate, "round": k}

    rows = [row("dam_break", 3.0, 1), row("dam_break_improved", 1.5, 1), row("dam_break+kgc", 1.2, 1),
            row("dam_break", 1.5, 2), row("dam_break_improved", 0.75, 2), row("dam_break+kgc", 0.5, 2),
            row("case1_improved", 1.0, 2)]  # no case1 in the round: left out
    assert overheads(rows) == {"dam_break_improved": [2.0, 2.0], "dam_break+kgc": [2.5, 3.0]}


def test_repeat_runs_the_cases_round_by_round(capsys) -> None:
    import json

    from sphframe.bench import main

    main(["--json", "--cases", "still_tank", "still_tank_improved", "--steps", "3", "--repeat", "2"])
    rows = [json.loads(line) for line in capsys.readouterr().out.splitlines()]
    assert [(r["case"], r["round"]) for r in rows] == [("still_tank", 1), ("still_tank_improved", 1),
                                                         ("still_tank", 2), ("still_tank_improved", 2)]


@pytest.mark.parametrize("flags,message", [
    (["--steps", "-5"], "--steps = -5; allowed: 1 or more"),  # went on to a ConfigError traceback (run.max_steps)
    (["--steps", "0"], "--steps = 0; allowed: 1 or more"),  # printed nothing
    (["--repeat", "0"], "--repeat = 0; allowed: 1 or more"),
    (["--threads", "-3"], "--threads = -3; allowed: 0 or more"),
    (["--threads", "99999"], "--threads = 99999; allowed: 0 (all cores) to "),  # numba's ValueError before
])
def test_bad_flags_stop_before_any_case_with_what_is_allowed(capsys, flags, message) -> None:
    from sphframe import bench

    with pytest.raises(SystemExit) as info:
        bench.main([*flags, "--cases", "still_tank"])
    assert info.value.code == 2 and message in capsys.readouterr().err
