"""The force pass of the improved method reuses the pairs that the KGC matrix pass found earlier in the
same step (sphframe/codegen.py, ``record_neighbours`` / ``use_neighbours``). It visits the same pairs in
the same order as the cell scan, so the numbers must be bit-identical, also where a particle has more
neighbours than a row of the list holds (the list then grows and the recording pass runs again,
sphframe/neighbours.py ``NeighbourList``)."""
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
    counts = sim.neighbour_list.counts[sim.state.fields["kind"] == 0]
    assert counts.mean() > 15 and sim.neighbour_list.grown == 0  # the default rows were wide enough
    for k in FIELDS:
        assert np.array_equal(listed[k], cell_scan[1][k]), k


def test_overfull_list_grows_and_keeps_every_pair(config, cell_scan, monkeypatch) -> None:
    """Rows of 18 entries, where about 20 neighbours lie in the support: the first step finds more, the
    list widens to the largest count plus a quarter, and the run gives the cell scan's numbers."""
    import sphframe.simulation as simulation

    monkeypatch.setattr(simulation, "neighbour_list_size", lambda support_over_dx: 18)
    sim, listed = final_state(config)
    nlist = sim.neighbour_list
    counts = nlist.counts[sim.state.fields["kind"] == 0]
    assert nlist.grown >= 1 and nlist.stride > 18 and (counts > 18).sum() > 100
    assert counts.max() <= nlist.stride
    assert nlist.arrays["nbr_list"].shape == (sim.state.n * nlist.stride,)
    for k in FIELDS:
        assert np.array_equal(listed[k], cell_scan[1][k]), k


def test_no_list_where_the_force_pass_visits_wall_particles(config) -> None:
    """Traditional SPH: dynamic wall particles integrate continuity, the list (fluid only) is not used."""
    sim = Simulation.build(config("scene=dam_break", "run.dx=0.05", "scene.probes=[]"))
    assert sim.neighbour_list is None and "neighbour_list" not in sim.graph.get("forces").reads
