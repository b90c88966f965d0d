"""The graph holds only the stages a scene needs, and explains itself (DESIGN.md)."""
from __future__ import annotations

import subprocess
import sys

import pytest

from sphframe.graph import Graph, GraphError, Stage
from sphframe.simulation import Simulation


def stage_names(cfg) -> list[str]:
    return Simulation.build(cfg).graph.names()


def force_terms(cfg) -> list[str]:
    return [t.name for t in Simulation.build(cfg).graph.get("forces").terms]


def test_still_tank_has_no_wall_motion_stage(config) -> None:
    names = stage_names(config("scene=still_tank"))
    assert "wall_motion" not in names
    assert names[:4] == ["neighbour_search", "eos", "forces", "integrate"]


def test_an_excitation_adds_the_wall_motion_stage(config) -> None:
    assert "wall_motion" in stage_names(config("scene=still_tank", "excitation=roll"))
    assert "wall_motion" in stage_names(config("scene=still_tank", "excitation=sway"))


def test_zero_viscosity_removes_the_viscous_term(config) -> None:
    assert "artificial_viscosity" in force_terms(config("scene=still_tank"))
    assert "artificial_viscosity" not in force_terms(config("scene=still_tank", "viscosity.alpha=0"))
    assert force_terms(config("scene=still_tank", "viscosity=none")) == ["continuity", "pressure_gradient", "gravity"]
    assert "laminar_viscosity" in force_terms(config("scene=still_tank", "viscosity=laminar"))
    assert "laminar_viscosity" not in force_terms(config("scene=still_tank", "viscosity=laminar", "fluid.nu=0"))


def test_the_compiled_loop_is_specialised_to_the_terms(config) -> None:
    """A term left out is absent from the generated source, so it costs nothing at run time."""
    sim = Simulation.build(config("scene=still_tank", "viscosity=none"))
    src = sim.passes["forces"].source
    assert "av_alpha_c0_h" not in src and "visc_mu2" not in src
    full = Simulation.build(config("scene=still_tank")).passes["forces"].source
    assert "av_alpha_c0_h" in full


def test_a_one_thread_run_compiles_its_passes_serial(config, monkeypatch) -> None:
    """run.threads = 1 (or 0 with $SPHFRAME_THREADS = 1, as in the suite's workers) compiles the generated
    passes without numba's parallel transform, a shorter first compile (sphframe/threads.py); any other
    count, and the pairs-once force pass on one thread, keep it. The numbers are the same either way
    (tests/test_output.py::test_thread_count_does_not_change_the_numbers)."""
    import numba

    def decorators(*overrides: str) -> dict[str, bool]:
        sim = Simulation.build(config("scene=dam_break", *overrides))
        return {name: "@njit(parallel=True," in p.source for name, p in sim.passes.items()}

    monkeypatch.setenv("SPHFRAME_THREADS", "1")
    assert decorators("method=improved") == {"mls_matrix": False, "mls_density": False, "boundary_update": False,
                                             "kgc_matrix": False, "forces": False}
    assert decorators("method=traditional") == {"forces": True}  # each pair once
    assert decorators("method=traditional", "run.pairs_once=false") == {"forces": False}
    if numba.config.NUMBA_NUM_THREADS > 1:
        assert set(decorators("method=improved", "run.threads=2").values()) == {True}
        monkeypatch.delenv("SPHFRAME_THREADS")
        assert set(decorators("method=improved").values()) == {True}


def test_no_probes_means_no_probe_stage(config) -> None:
    assert "probes" in stage_names(config("scene=still_tank"))
    assert "probes" not in stage_names(config("scene=still_tank", "scene.probes=[]"))


def test_zero_gravity_removes_the_body_force(config) -> None:
    assert "gravity" not in force_terms(config("scene=still_tank", "scene.gravity=0"))


def test_builder_rejects_a_read_without_a_writer() -> None:
    g = Graph(initial_fields=("x", "y"))
    g.add(Stage("a", lambda: None, ("x",), ("p",), "test"))
    g.add(Stage("b", lambda: None, ("p", "vorticity"), ("q",), "test"))
    with pytest.raises(GraphError, match="stage 'b' reads vorticity, which no stage writes"):
        g.check()


def test_every_stage_states_why_it_is_there(config) -> None:
    graph = Simulation.build(config("scene=dam_break")).graph
    graph.check()
    for s in graph.stages:
        assert s.reason
    text = graph.explain()
    for name in graph.names():
        assert name in text
    assert "+ term continuity" in text


def test_explain_prints_the_graph_without_running(tmp_path) -> None:
    out = tmp_path / "run"
    res = subprocess.run([sys.executable, "-m", "sphframe", "scene=still_tank", "explain=true",
                          f"hydra.run.dir={out}"], capture_output=True, text=True, timeout=120)
    assert res.returncode == 0, res.stderr
    assert "simulation graph" in res.stdout
    assert "neighbour_search" in res.stdout and "why:" in res.stdout
    assert "wall_motion" not in res.stdout
    # what sets c0: 10 x sqrt(2 g h) for the still tank's 0.2 m of water at rest
    assert "c0 = 19.8 m/s (10 x v_ref = 1.981 m/s, from sqrt(2 g h), h = 0.2 m)" in res.stdout
    assert not (out / "sim.nc").exists()


def test_method_presets_and_single_component_switches(config) -> None:
    """method=improved is kgc + mls + cdsbt; each component can be switched on its own."""
    improved = Simulation.build(config("scene=still_tank", "method=improved"))
    assert sorted(improved.corrections) == ["kgc", "mls"]
    assert improved.plugins["boundary"].name == "cdsbt"
    assert "pressure_gradient_kgc" in [t.name for t in improved.graph.get("forces").terms]
    traditional = Simulation.build(config("scene=still_tank", "method=traditional"))
    assert traditional.corrections == {} and traditional.plugins["boundary"].name == "dynamic"
    assert not traditional.graph.has("kgc_matrix") and not traditional.graph.has("mls_density")
    no_corr = Simulation.build(config("scene=still_tank", "method=improved", "correction=[]"))
    assert no_corr.corrections == {} and no_corr.plugins["boundary"].name == "cdsbt"
    dyn = Simulation.build(config("scene=still_tank", "method=improved", "boundary=dynamic"))
    assert sorted(dyn.corrections) == ["kgc", "mls"] and dyn.plugins["boundary"].name == "dynamic"
    only_kgc = Simulation.build(config("scene=still_tank", "correction=[kgc]"))
    assert list(only_kgc.corrections) == ["kgc"] and only_kgc.graph.has("kgc_matrix")
    shifted = Simulation.build(config("scene=still_tank", "method=improved_shifting"))
    assert list(shifted.corrections) == ["kgc", "mls", "shifting", "spray"] and shifted.plugins["boundary"].name == "cdsbt"
    assert shifted.graph.has("shifting_step") and not improved.graph.has("shifting_step")
    assert shifted.graph.has("spray_step") and not improved.graph.has("spray_step")
