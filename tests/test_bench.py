"""``sphframe-bench --passes`` (sphframe/bench.py ``time_passes``) times each generated neighbour pass
alone by calling it again and again on one state. Its figures are the run's own costs only if every call
repeats the same work: a pass must write only its own outputs from what it reads, and the recording
pass must leave the list the passes after it read. Checked on the improved still tank (KGC with the
recorded list, MLS every 20 steps, dummy particles): after the timing rounds every field and the list
are bit for bit what one call of each pass gives."""
from __future__ import annotations

import numpy as np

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
