"""The force pass of the improved method reuses the pairs that the KGC matrix pass found earlier in the
same step, with each pair's kernel factor (dW/dr) / r (sphframe/codegen.py, ``record_neighbours`` /
``use_neighbours``). It visits the same pairs in the same order as the cell scan, so the numbers must be
bit-identical, also where a particle has more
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
    import sphframe.stages as stages

    monkeypatch.setattr(stages, "neighbour_list_size", lambda support_over_dx: 18)
    sim, listed = final_state(config)
    nlist = sim.neighbour_list
    counts = nlist.counts[sim.state.fields["kind"] == 0]
    assert nlist.grown >= 1 and nlist.stride > 18 and (counts > 18).sum() > 100
    assert counts.max() <= nlist.stride
    assert nlist.arrays["nbr_list"].shape == nlist.arrays["nbr_fac"].shape == (sim.state.n * nlist.stride,)
    for k in FIELDS:
        assert np.array_equal(listed[k], cell_scan[1][k]), k


def test_no_list_where_no_pass_scans_the_cells_before_the_forces(config) -> None:
    """Traditional SPH has no correction pass: nothing records a list, and the force pass scans the
    cells itself (each pair once, sphframe/pairs_once.py)."""
    sim = Simulation.build(config("scene=dam_break", "run.dx=0.05", "scene.probes=[]"))
    assert sim.neighbour_list is None and "neighbour_list" not in sim.graph.get("forces").reads


def test_kgc_with_dynamic_walls_records_the_wall_rows_and_gives_the_cell_scan_numbers(config) -> None:
    """Traditional SPH + KGC: the dynamic wall particles integrate continuity in the force pass, so the
    KGC matrix pass, whose terms run for the fluid only, records the wall particles' rows too (their
    fluid neighbours, the only pairs the force pass sums for them: no term is wall-wall). The run then
    gives the numbers of the force pass that scans the cells, bit for bit (the same pairs in the same
    order, the same kernel factors)."""
    overrides = ("method=traditional", "correction=[kgc]")
    sim, listed = final_state(config, *overrides)
    scan_sim, scanned = final_state(config, *overrides, "run.neighbour_list=false")
    assert sim.neighbour_list is not None and "neighbour_list" in sim.graph.get("forces").reads
    assert scan_sim.neighbour_list is None
    assert "records each particle's neighbours (a wall particle's fluid ones)" in sim.graph.get("kgc_matrix").reason
    for k in FIELDS:
        assert np.array_equal(listed[k], scanned[k]), k
    f, nlist = sim.state.fields, sim.neighbour_list
    wall = f["kind"] != 0
    rows = nlist.arrays["nbr_list"]
    near_fluid = 0
    for i in np.flatnonzero(wall):
        listed_j = rows[i * nlist.stride:i * nlist.stride + nlist.counts[i]]
        assert np.all(f["kind"][listed_j] == 0), i
        near_fluid += listed_j.size > 0
    assert near_fluid > 50  # the inner wall layers see the water (the positions are those recorded last)


def cubic_spline_dwdr_over_r(r: np.ndarray, h: float) -> np.ndarray:
    """(dW/dr) / r of the 2D cubic spline, sigma = 10 / (7 pi h^2) (Monaghan 1992, Annu. Rev. Astron.
    Astrophys. 30:543, eq. 2.6): W = sigma (1 - 1.5 q^2 + 0.75 q^3) for q < 1 and sigma / 4 (2 - q)^3
    for 1 <= q < 2, q = r / h, differentiated by hand."""
    q = r / h
    sigma = 10.0 / (7.0 * np.pi * h * h)
    dwdr = np.where(q < 1.0, sigma / h * (-3.0 * q + 2.25 * q * q), -0.75 * sigma / h * (2.0 - q) ** 2)
    return dwdr / r


def test_the_list_holds_every_pair_in_the_support_with_its_kernel_factor(config) -> None:
    """After the first evaluation (positions as recorded), each fluid particle's row holds exactly the
    particles within the support 2h (a brute-force search over all particles) and, beside each
    non-repulsive one, the cubic spline's (dW/dr) / r at that distance, which the force pass reads
    instead of evaluating the kernel."""
    cfg = config("scene=dam_break", "method=improved", "run.dx=0.05", "scene.probes=[]", "run.output=false")
    sim = Simulation.build(cfg)
    sim.prepare()
    f, nlist, h = sim.state.fields, sim.neighbour_list, sim.derived.h
    x, y, kind = f["x"], f["y"], f["kind"]
    rows, facs = nlist.arrays["nbr_list"], nlist.arrays["nbr_fac"]
    checked = 0
    for i in np.flatnonzero(kind == 0):
        start = i * nlist.stride
        listed = rows[start:start + nlist.counts[i]]
        r_all = np.hypot(x[i] - x, y[i] - y)
        inside = np.flatnonzero((r_all < 2.0 * h) & (np.arange(x.size) != i))
        assert np.array_equal(np.sort(listed), inside), i
        kernel_pairs = kind[listed] != 2
        r = np.hypot(x[i] - x[listed], y[i] - y[listed])[kernel_pairs]
        fac = facs[start:start + nlist.counts[i]][kernel_pairs]
        np.testing.assert_allclose(fac, cubic_spline_dwdr_over_r(r, h), rtol=1e-12, atol=0.0)
        checked += fac.size
    assert checked > 15 * int((kind == 0).sum())


def test_stress_form_with_dynamic_walls_reads_the_wall_rows_and_agrees_to_rounding(config) -> None:
    """Traditional SPH with the stress form (viscosity=stress): the velocity-gradient pass records the
    rows, the dynamic wall particles' too, and the force pass reads them. On the standing wave the fused
    force pass over the list rounds one sum differently from the cell scan (each term alone is
    bit-identical; measured: 2.8e-14 m/s^2 in one fluid particle's a_y after 26 steps, session 44),
    which LLVM's fused multiply-adds (sphframe/codegen.py, FASTMATH) place by the shape of the code
    around them. A pair left out would move the fields by orders of magnitude more than the rounding
    bound asserted here, 1e-12 of each field's largest value."""
    base = ("scene=standing_wave", "method=traditional", "viscosity=stress", "run.dx=0.005", "run.t_end=0.05",
            "scene.probes=[]", "run.progress=false", "run.output=false")
    runs = {}
    for share in (True, False):
        sim = Simulation.build(config(*base, f"run.neighbour_list={str(share).lower()}"))
        sim.run(log=lambda s: None)
        runs[share] = (sim, {k: sim.state.by_pid(k) for k in FIELDS})
    sim = runs[True][0]
    assert "neighbour_list" in sim.graph.get("forces").reads and "neighbour_list" in sim.graph.get("viscous_stress").writes
    assert runs[False][0].neighbour_list is None
    kind = sim.state.fields["kind"]
    assert sim.neighbour_list.counts[kind != 0].max() > 0  # the walls' rows were recorded
    for k in FIELDS:
        listed, scanned = runs[True][1][k], runs[False][1][k]
        scale = np.abs(scanned).max()
        assert np.abs(listed - scanned).max() <= 1e-12 * scale, k


def test_wall_rows_are_only_recorded_by_a_fluid_only_recording_pass() -> None:
    """``record_walls`` adds the wall particles' rows to a pass that records the fluid's (only_kind 0);
    asked of a pass that records nothing, or of one whose terms run for every kind, it is refused
    before any source is written."""
    from plugins.kernels import CubicSpline
    from sphframe.codegen import pass_source
    from sphframe.physics import Continuity

    kernel = CubicSpline
    term = Continuity.term("test")
    for options in ({"record_neighbours": False, "only_kind": 0}, {"record_neighbours": True, "only_kind": None}):
        with pytest.raises(ValueError, match="record_walls records the wall rows of a fluid-only recording pass"):
            pass_source("p", [term], kernel.w_func, kernel.dwdr_func, record_walls=True, **options)
    source, _, _ = pass_source("p", [term], kernel.w_func, kernel.dwdr_func, only_kind=0, record_neighbours=True,
                               record_walls=True)
    assert "if kind[i] != 0:" not in source and "if is_fluid_i:\n            drho[i] = drho_acc" in source
    # a wall particle's row: its fluid neighbours only, unless a reading term is wall-wall (wall_pairs)
    skip_wall_pairs = "if not is_fluid_i and kind_j != 0:\n"
    assert skip_wall_pairs in source
    both, _, _ = pass_source("p", [term], kernel.w_func, kernel.dwdr_func, only_kind=0, record_neighbours=True,
                             record_walls=True, wall_pairs=True)
    assert skip_wall_pairs not in both and "if is_fluid_i:\n            drho[i] = drho_acc" in both
