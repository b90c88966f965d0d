"""How long a step each scheme holds: the Courant number C = dt c0 / h up to which each integrator and
kernel holds water at rest and the paper's case 1, and the guard's hint when a run's step is above it.

Reference: the acoustic CFL condition dt <= C h / c0 of weakly compressible SPH (Monaghan 1992, Annu.
Rev. Astron. Astrophys. 30:543; REFERENCE.md section 2), whose bound C depends on the scheme: a leapfrog
is neutral for an undamped sound wave up to its stability limit, while the symplectic scheme's rho-v
coupling is the explicit midpoint rule, which amplifies an undamped mode by sqrt(1 + z^4 / 4) per step
(z = omega dt) and so holds a smaller C (plugins/integrators.py, Symplectic).

Measured in session 51 (``Integrator.held_courant``, docs/stability.md "How long a step each scheme
holds"), integrator.cfl = C in steps of 0.05 from 0.25; a scheme "holds" C when the guard (energy, density
band, containment) passes the whole run, and every scheme held its entry and was stopped 0.05 above it
(the still tank on the energy check; the paper's cases on the energy check with traditional SPH, mostly
on the density band with improved SPH). The still tank: scene=still_tank at dx = 10 mm (h = 1.2 dx, c0 =
19.81 m/s), 4 s; the paper's cases at dx = 10 mm (h = 1.3 dx), two roll periods, cubic spline only. Each
cell is traditional / improved SPH:

    integrator  kernel          still tank   case 1       case 2      case 1 baffle
    verlet      cubic_spline    0.55 / 0.7   0.65 / 0.45  0.7 / 0.55  - / 0.55
    verlet      wendland_c2     0.4 / 0.65
    verlet      quintic_spline  0.45 / 0.8 (the largest tried; it held)
    symplectic  cubic_spline    0.3 / 0.4    0.35 / 0.45  0.35 / 0.5  - / 0.5
    symplectic  wendland_c2     0.3 / 0.4
    symplectic  quintic_spline  0.35 / 0.5

The baffle with traditional SPH lets a particle into its dynamic-wall plate at every C tried, 0.1 and 0.2
included (the known failure of tests/test_stability.py), so it has no entry. Improved SPH holds more than
traditional SPH at rest and less in the paper's cases with Verlet, so the hint's bound is the least entry
for the run's scheme and kernel.

Neither side of the default suite's two checks is marginal: at its entry each scheme held the still tank
for 12 s (Verlet 0.55, symplectic 0.3), and 0.05 above it the guard stopped it at t = 1.2 s (Verlet) and
1.9 s (symplectic), well within the 4 s.

The default integrator.cfl = 0.2 is below every entry. The default suite checks the still tank with the
cubic spline and traditional SPH (the baseline); the whole table runs with
``python -m pytest -m slow tests/test_courant.py``.
"""
from __future__ import annotations

import pytest

from sphframe import registry
from sphframe.guard import SimulationError

SCHEMES = ("verlet", "symplectic")
KERNELS = ("cubic_spline", "wendland_c2", "quintic_spline")
METHODS = ("traditional", "improved")
HELD_TO_THE_LARGEST_TRIED = {("verlet", "quintic_spline", "still tank, improved")}
RUNS = {"still tank": ("scene=still_tank", "run.t_end=4"),  # 4 s of water at rest
        "case 1": ("scene=case1", "run.dx=0.01", "run.t_end=3.034"),  # two of the paper's roll periods
        "case 2": ("scene=case2", "run.dx=0.01", "run.t_end=2.224"),
        "case 1 baffle": ("scene=case1_baffle", "run.dx=0.01", "run.t_end=3.034")}


def table(scheme: str) -> dict[str, dict[str, float]]:
    return registry.get("integrator", scheme).held_courant


def run_at(config, scheme: str, kernel: str, run: str, courant: float):
    """The measured run ``run`` ('still tank, traditional', ...) at integrator.cfl = ``courant``."""
    from sphframe import runner

    scene, method = run.split(", ")
    cfg = config(*RUNS[scene], f"method={method}", f"kernel={kernel}", f"integrator={scheme}",
                 f"integrator.cfl={courant:g}", "run.output=false", "run.progress=false")
    return runner.run(cfg, "unused", log=lambda s: None)


def check_the_bound(config, scheme: str, kernel: str, run: str) -> None:
    """The scheme holds the measured run to its end at its entry's C, and 0.05 above it the guard stops the
    run with the integrator's hint naming the least entry for the kernel."""
    bound = table(scheme)[kernel][run]
    sim = run_at(config, scheme, kernel, run, bound)
    assert sim.state.t == pytest.approx(sim.run_cfg["t_end"])
    if (scheme, kernel, run) in HELD_TO_THE_LARGEST_TRIED:
        return
    with pytest.raises(SimulationError) as info:
        run_at(config, scheme, kernel, run, bound + 0.05)
    msg, least = str(info.value), min(table(scheme)[kernel].values())
    assert msg.startswith("stability guard: "), msg
    assert (f"Hint: the step's Courant number dt c0 / h is {bound + 0.05:.3g} (integrator.cfl = {bound + 0.05:g}, "
            f"h = {sim.derived.h:.4g} m, c0 = {sim.derived.c0:.4g} m/s), above {least:g}, the least that integrator "
            f"{scheme!r} with kernel {kernel!r} held in {len(table(scheme)[kernel])} measured runs (") in msg, msg
    assert f"integrator.cfl <= {least:g} stays within them all" in msg


@pytest.mark.parametrize("scheme", SCHEMES)
def test_each_scheme_holds_its_measured_courant_number_and_no_more(config, scheme: str) -> None:
    check_the_bound(config, scheme, "cubic_spline", "still tank, traditional")


@pytest.mark.slow
@pytest.mark.parametrize("scheme, kernel, run", [(scheme, kernel, run) for scheme in SCHEMES for kernel in KERNELS
                                                 for run in registry.get("integrator", scheme).held_courant[kernel]])
def test_the_whole_table_of_held_courant_numbers(config, scheme: str, kernel: str, run: str) -> None:
    check_the_bound(config, scheme, kernel, run)


def test_the_default_step_is_below_every_measured_bound() -> None:
    """integrator.cfl's default, 0.2, is below the least entry of the table (0.3): the margin every
    shipped scene runs with."""
    for scheme in SCHEMES:
        cls = registry.get("integrator", scheme)
        default = next(p.default for p in cls.params if p.name == "cfl")
        assert default < min(min(runs.values()) for runs in cls.held_courant.values())


def test_a_fixed_step_above_the_bound_is_named_with_one_that_fits(config, tmp_path) -> None:
    """dt = 2 ms in the still tank is C = 2e-3 x 19.81 / 0.012 = 3.3, seven times the least C Verlet held with
    the cubic spline (0.45, case 1 with improved SPH): the hint names the fixed step, the run that set the
    bound, the others' largest and the largest fixed step within them all, 0.45 h / c0 = 0.273 ms."""
    from sphframe import runner

    with pytest.raises(SimulationError) as info:
        runner.run(config("scene=still_tank", "integrator.dt_fixed=0.002", "run.t_end=1", "run.output=false",
                          "run.progress=false"), "unused", log=lambda s: None)
    assert str(info.value).endswith(
        "Hint: the step's Courant number dt c0 / h is 3.3 (integrator.dt_fixed = 0.002 s, h = 0.012 m, c0 = 19.81 "
        "m/s), above 0.45, the least that integrator 'verlet' with kernel 'cubic_spline' held in 7 measured runs "
        "(case 1, improved; the others held up to 0.7: docs/stability.md, explain=true); integrator.dt_fixed <= "
        "0.000273 s stays within them all")


def test_a_step_within_the_bound_gets_no_such_hint(config) -> None:
    """At C = 0.45 (Verlet, cubic spline: the least entry) the integrator has nothing to say, whatever
    stopped the run."""
    from sphframe.guard import Violation
    from sphframe.simulation import Simulation

    sim = Simulation.build(config("scene=still_tank", "integrator.cfl=0.45", "run.output=false"))
    sim.prepare()
    assert "Courant" not in sim.guard.describe(Violation("density out of band", -1, 0, 0.0), "sim.nc")


def test_explain_gives_the_step_s_courant_number_and_the_bounds(config) -> None:
    """explain=true tells how the step is set, its Courant number and the table's entries for the run's
    scheme and kernel: the adaptive step's C_cfl, and a fixed step's dt c0 / h (1e-4 s x 19.81 / 0.012)."""
    from sphframe.simulation import Simulation

    adaptive = Simulation.build(config("scene=still_tank", "run.output=false")).graph.explain()
    assert ("next adaptive dt, Courant number dt c0 / h <= 0.2 (integrator.cfl = 0.2); with kernel 'cubic_spline' "
            "this scheme held up to C = 0.55 (still tank, traditional), 0.7 (still tank, improved), 0.65 (case 1, "
            "traditional), 0.45 (case 1, improved), 0.7 (case 2, traditional), 0.55 (case 2, improved), 0.55 (case 1 "
            "baffle, improved) (docs/stability.md)") in adaptive
    fixed = Simulation.build(config("scene=still_tank", "integrator=symplectic", "integrator.dt_fixed=1e-4",
                                    "kernel=wendland_c2", "run.output=false")).graph.explain()
    assert ("fixed dt, Courant number dt c0 / h = 0.165 (integrator.dt_fixed = 0.0001 s); with kernel 'wendland_c2' "
            "this scheme held up to C = 0.3 (still tank, traditional), 0.4 (still tank, improved) "
            "(docs/stability.md)") in fixed
