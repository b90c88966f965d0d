"""The force pass of the improved method reuses the pairs that the KGC matrix pass found earlier in the
same step (sphframe/codegen.py, ``record_neighbours`` / ``use_neighbours``). It visits the same pairs in
the same order as the cell scan, so the numbers must be bit-identical, also where a particle has more
neighbours than the list holds (it then scans the cells)."""
from __future__ import annotations

import numpy as np
import pytest

from sphframe.simulation import Simulation

FIELDS = ("x", "y", "u", "v", "rho", "p")


def final_state(config, *overrides: str) -> tuple[Simulation, dict[str, np.ndarray]]:
    cfg = config("scene=dam_break", "method=improved", "run.dx=0.05", "run.t_end=0.4", "scene.probes=[]",
                 "run.progress=false", "run.output=false", *overrides)
    sim = Simulation.build(cfg)
    sim.run(log=lambda s: None)
    return sim, {k: sim.state.by_pid(k) for k in FIELDS}


@pytest.fixture(scope="module")
def cell_scan():
    from conftest import make_config

    return final_state(make_config, "run.neighbour_list=false")


def test_list_gives_the_cell_scan_numbers_bit_for_bit(config, cell_scan) -> None:
    sim, listed = final_state(config)
    assert sim.neighbour_list is not None and "neighbour_list" in sim.graph.get("forces").reads
    counts = sim.neighbour_list["nbr_count"][sim.state.fields["kind"] == 0]
    assert counts.min() >= 0 and counts.mean() > 15  # every fluid particle used its list
    for k in FIELDS:
        assert np.array_equal(listed[k], cell_scan[1][k]), k


def test_overfull_list_falls_back_to_the_cell_scan(config, cell_scan, monkeypatch) -> None:
    import sphframe.simulation as simulation

    monkeypatch.setattr(simulation, "neighbour_list_size", lambda support_over_dx: 18)
    sim, listed = final_state(config)
    counts = sim.neighbour_list["nbr_count"][sim.state.fields["kind"] == 0]
    assert (counts < 0).sum() > 100 and (counts >= 0).sum() > 100  # both paths taken
    for k in FIELDS:
        assert np.array_equal(listed[k], cell_scan[1][k]), k


def test_no_list_where_the_force_pass_visits_wall_particles(config) -> None:
    """Traditional SPH: dynamic wall particles integrate continuity, the list (fluid only) is not used."""
    sim = Simulation.build(config("scene=dam_break", "run.dx=0.05", "scene.probes=[]"))
    assert sim.neighbour_list is None and "neighbour_list" not in sim.graph.get("forces").reads
