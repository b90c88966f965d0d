"""``run.pairs_once``: the force pass evaluates each pair once and gives both particles their share
(sphframe/pairs_once.py).

Each pair term of the symmetric SPH forms (Monaghan 1992, Annu. Rev. Astron. Astrophys. 30:543, and
REFERENCE.md section 2) gives j a share that follows from i's by grad_j W_ji = -grad_i W_ij and
v_ji = -v_ij, so the pass must give the standard pass's sums, in another order: equal to rounding. Its
own order is fixed by the particles' order alone, so the thread count changes nothing, bit for bit.
It is the default wherever a pass allows it, so every traditional run of the suite (the still tank's
hydrostatics, the dam break against Martin & Moyce, the sloshing and stability cases) runs with it.
"""
from __future__ import annotations

import numpy as np
import pytest

from sphframe.codegen import build_pass
from sphframe.simulation import Simulation

SUMS = ("drho", "ax", "ay")
# summing the same pair terms in another order: measured 3e-16 - 1e-15 of the largest value
ROUNDING = 1e-12


def developed_state(config, *overrides: str) -> Simulation:
    """A traditional run stepped into a developed flow (particles off the lattice), then sorted again."""
    cfg = config("run.progress=false", "run.output=false", "scene.probes=[]", "run.pairs_once=false", *overrides)
    sim = Simulation.build(cfg)
    sim.run(log=lambda s: None)
    sim.graph.get("neighbour_search").run()
    sim.graph.get("eos").run()
    return sim


def pairs_once_pass(sim: Simulation):
    """The pairs-once build of ``sim``'s force pass, bound to its state with the same constants."""
    std = sim.passes["forces"]
    kernel = sim.plugins["kernel"]
    once = build_pass("forces", std.terms, kernel.w_func, kernel.dwdr_func, pairs_once=True)
    assert once.pairs_once and not std.pairs_once
    run = once.bind(sim.state.fields, sim.grid, std.cst[0], std.cst[2], std.cst[3])
    once.cst[:] = std.cst
    return std, run


def sums(sim: Simulation, call) -> dict[str, np.ndarray]:
    call()
    return {k: sim.state.fields[k].copy() for k in SUMS}


CASES = {
    # dam break: continuity on fluid and dynamic wall particles, pressure, artificial viscosity, gravity
    "dam_break_artificial": ("scene=dam_break", "run.dx=0.05", "run.t_end=0.3"),
    # the laminar term of eq. 2 over fluid neighbours only (free-slip walls), the standing wave's
    "standing_wave_laminar_free_slip": ("scene=standing_wave", "run.dx=0.01", "scene.initial_wave_amplitude=0.01",
                                        "run.t_end=0.2"),
    # the laminar term with no-slip walls at the wall's own velocity, beside the artificial viscosity
    "dam_break_laminar_no_slip": ("scene=dam_break", "run.dx=0.05", "run.t_end=0.3", "viscosity=laminar_artificial",
                                  "viscosity.wall_velocity=wall"),
}


@pytest.fixture(scope="module", params=list(CASES))
def developed(request):
    from conftest import make_config

    return developed_state(make_config, *CASES[request.param])


def test_pairs_once_gives_the_standard_sums_to_rounding(developed) -> None:
    sim = developed
    std, run_once = pairs_once_pass(sim)
    reference = sums(sim, lambda: std.func(*std._args))
    once = sums(sim, run_once)
    for k in SUMS:
        scale = np.abs(reference[k]).max()
        assert scale > 0, k
        assert np.abs(once[k] - reference[k]).max() <= ROUNDING * scale, k


THREADS = 4  # more threads than this sandbox's cores: 16 chunks over 4 threads, whatever the machine

THREAD_CHECK = """
import sys
sys.path.insert(0, {tests!r})
import numba
import numpy as np
from conftest import make_config
from test_pairs_once import CASES, SUMS, developed_state, pairs_once_pass, sums
assert numba.config.NUMBA_NUM_THREADS == {threads}
for case, overrides in CASES.items():
    sim = developed_state(make_config, *overrides)
    _, run_once = pairs_once_pass(sim)
    numba.set_num_threads(1)
    one = sums(sim, run_once)
    numba.set_num_threads({threads})
    many = sums(sim, run_once)
    print(case, [k for k in SUMS if not np.array_equal(one[k], many[k])])
"""


def test_pairs_once_sums_do_not_depend_on_the_thread_count() -> None:
    """One thread against THREADS on each case, in a child process started with NUMBA_NUM_THREADS =
    THREADS (a process cannot raise its own thread count past the NUMBA_NUM_THREADS it started with,
    by default its cores, so in-process this would compare 1 with 1 on a one-core machine): the same bits."""
    from pathlib import Path

    from conftest import run_python

    out = run_python(THREAD_CHECK.format(tests=str(Path(__file__).parent), threads=THREADS),
                     env={"NUMBA_NUM_THREADS": str(THREADS)})
    assert out.split() == [w for case in CASES for w in (case, "[]")], out


def test_only_eligible_passes_evaluate_pairs_once(config) -> None:
    """By default the traditional force pass takes it, and says so in the graph; the improved one (KGC
    gradients, the recorded neighbour list, the repulsive wall layer) and the periodic Couette channel
    keep the standard pass; run.pairs_once=false turns it off."""
    trad = Simulation.build(config("scene=dam_break", "run.dx=0.05", "scene.probes=[]"))
    assert trad.passes["forces"].pairs_once
    assert "each pair evaluated once" in trad.graph.get("forces").reason
    for overrides in (("scene=dam_break", "method=improved", "run.dx=0.05"), ("scene=couette",),
                      ("scene=dam_break", "run.dx=0.05", "run.pairs_once=false")):
        sim = Simulation.build(config(*overrides, "scene.probes=[]"))
        assert not sim.passes["forces"].pairs_once, overrides
        assert "each pair evaluated once" not in sim.graph.get("forces").reason


def test_a_term_with_a_sum_of_its_own_keeps_the_standard_pass() -> None:
    """A pair_j cannot reach a sum that a term keeps in a local of its own for its finish (the
    rate-limited density diffusion's ddt_sum, plugins/diffusion.py): such a pass is built as before."""
    from plugins.kernels import cubic_spline_dwdr, cubic_spline_w
    from sphframe.codegen import Term
    from sphframe.pairs_once import private_sums

    own_sum = Term(name="own_sum", doc="", reason="test", init="s_own = 0.0\n",
                   pair="s_own += m_j * fac\nacc_x += m_j * gx\n", pair_j="acc_x -= m_i * gx\n",
                   finish="acc_x *= s_own\n", accumulators={"acc_x": "ax"})
    assert private_sums(own_sum) == ["s_own"]
    npass = build_pass("test_own_sum", [own_sum], cubic_spline_w, cubic_spline_dwdr, pairs_once=True)
    assert not npass.pairs_once

