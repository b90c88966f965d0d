"""The stages of one time step, assembled into a simulation's graph.

:func:`build_graph` adds them in execution order. Each ``add_*`` function adds one stage, or none
where the scene does not call for its effect (no excitation, no wall motion; no probes, no probe
stage), with the fields it reads and writes and the reason it is there, which ``explain=true``
prints. The neighbour passes are generated for the terms a stage carries, so a scene compiles only
what it uses (:mod:`sphframe.codegen`).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Callable, Sequence

from sphframe.codegen import NEIGHBOUR_MAX_CONSTANT, NeighbourPass, Term, build_pass
from sphframe.graph import Graph, Stage
from sphframe.neighbours import CELL_REACH, NeighbourList, neighbour_list_size, slide_walls, wrap_x
from sphframe.physics import TankFrameForces
from sphframe.state import WALL_DUMMY

if TYPE_CHECKING:
    from sphframe.simulation import Simulation

# stages a two-evaluation integrator does not repeat at the half step: the loads are sampled once a step
ONCE_PER_STEP = ("tank_loads",)
# what every neighbour pass reads besides its terms' own fields
PASS_READS = ("x", "y", "u", "v", "rho", "m", "kind", "cells")


def repeated_at_half_step(stages: list[Stage]) -> list[Stage]:
    """Of the stages before the predictor, those a two-evaluation integrator runs again at t + dt/2:
    every-step ones (not the every-N density re-initialisation), all but ONCE_PER_STEP."""
    return [s for s in stages if s.schedule == "step" and s.name not in ONCE_PER_STEP]


@dataclass
class Passes:
    """Generates a run's neighbour passes with its kernel, wall and periodicity, keeps each in
    ``sim.passes`` under its name, and binds it to the run's fields and grid."""

    sim: "Simulation"
    skip_repulsive: bool
    sigma: float
    support2: float

    def make(self, name: str, terms: Sequence[Term], only_kind: int | None = None, **options: Any) -> NeighbourPass:
        kernel = self.sim.plugins["kernel"]
        npass = build_pass(name, terms, kernel.w_func, kernel.dwdr_func, self.skip_repulsive, only_kind,
                           self.sim.period_x, serial=self.sim.serial_loops, **options)
        self.sim.passes[name] = npass
        return npass

    def bind(self, npass: NeighbourPass, extra: dict[str, Any] | None = None) -> Callable[[], Any]:
        fields = {**self.sim.state.fields, **(extra or {})}
        return npass.bind(fields, self.sim.grid, self.sim.derived.h, self.sigma, self.support2)


def build_graph(sim: "Simulation") -> Graph:
    """The graph of ``sim``'s time step, checked (every field a stage reads is written before it)."""
    st, f = sim.state, sim.state.fields
    for name in sim.plugins["integrator"].fields:
        st.add(name, persistent=True)
    sim.plugins["integrator"].start_levels(f)
    for corr in sim.corrections.values():
        for name, fill in corr.persistent_fields.items():
            st.add(name, persistent=True, fill=fill)
    g = sim.graph = Graph(initial_fields=tuple(sorted(f)) + ("t",))
    d = sim.derived
    passes = Passes(sim, bool(sim.plugins["boundary"].has_repulsive),
                    sim.plugins["kernel"].sigma(d.h, sim.dim), d.support**2)
    add_wall_motion(sim, g)
    add_wall_slide(sim, g)
    add_neighbour_search(sim, g)
    terms = sim.force_terms()
    for field_name in sorted({w for t in terms for w in t.writes}):
        st.add(field_name)
    step_passes, nlist, recorder = add_correction_passes(sim, g, passes, terms)
    add_eos(sim, g)
    add_boundary_update(sim, g, passes)
    add_wall_velocity(sim, g, passes, terms)
    for stage in step_passes:
        g.add(stage)
    nlist, recorder = add_viscous_stress(sim, g, passes, terms, nlist, recorder)
    sim.neighbour_list = nlist
    add_forces(sim, g, passes, terms, nlist, recorder)
    add_tank_loads(sim, g, passes, terms)
    add_tank_frame_forces(sim, g)
    add_integrator(sim, g)
    add_correction_steps(sim, g)
    add_periodic_wrap(sim, g)
    add_probes(sim, g)
    add_guard(sim, g)
    add_output(sim, g)
    g.check()
    return g


def add_wall_motion(sim: "Simulation", g: Graph) -> None:
    """The excitation moves the tank's walls (in the inertial frame; the tank frame moves gravity)."""
    exc, st, f = sim.plugins["excitation"], sim.state, sim.state.fields
    if not (exc.moves and sim.frame == "inertial"):
        return

    def wall_motion() -> None:
        th, om, ddx, ddy, vx, vy = exc.motion(st.t)
        ox, oy = exc.axis()
        from plugins.excitations import move_walls
        move_walls(f["x"], f["y"], f["u"], f["v"], f["x_ref"], f["y_ref"], f["kind"], ox, oy, th, om, ddx, ddy, vx, vy)

    g.add(Stage("wall_motion", wall_motion, ("x_ref", "y_ref", "t"), ("x", "y", "u", "v"),
                f"excitation {exc.name!r} moves the tank", doc=type(exc).__doc__ or ""))


def add_wall_slide(sim: "Simulation", g: Graph) -> None:
    """A geometry's wall that slides along x (Couette), wrapped into the period."""
    geom = sim.plugins["geometry"]
    if geom.sliding_wall_speed <= 0 or not geom.sliding_walls_move:
        return
    st, f = sim.state, sim.state.fields
    xmin, period = sim.grid.xmin, sim.period_x

    def wall_slide() -> None:
        slide_walls(f["x"], f["x_ref"], f["u"], f["kind"], st.t, xmin, period)

    g.add(Stage("wall_slide", wall_slide, ("x_ref", "u", "kind", "t"), ("x",),
                f"geometry {geom.name!r}: a wall slides along x at {geom.sliding_wall_speed:g} m/s "
                f"(geometry.top_wall_speed), wrapped into the period", doc=slide_walls.__doc__ or ""))


def add_neighbour_search(sim: "Simulation", g: Graph) -> None:
    """The cell-linked list: particles sorted by cell, for memory locality and the passes' scans."""
    grid, st, f = sim.grid, sim.state, sim.state.fields

    def neighbour_search() -> None:
        grid.sort(f, st.persistent)

    g.add(Stage("neighbour_search", neighbour_search, ("x", "y"), ("cells",),
                f"cell-linked list, cells of {grid.cell_size:.4g} m (kernel support / {CELL_REACH}), "
                f"{2 * CELL_REACH + 1} x {2 * CELL_REACH + 1} cells scanned, particles sorted by cell"
                if sim.period_x <= 0 else
                f"cell-linked list, periodic in x: {grid.ncx} cells of {grid.cell_size:.4g} m >= the kernel support "
                f"{sim.derived.support:.4g} m tile the period, particles sorted by cell"))


@dataclass(frozen=True)
class ListRows:
    """Which rows a recording pass writes for the force pass to read: the fluid particles' always; the
    wall particles' too where a force term runs for them (``walls``: dynamic walls integrate
    continuity), holding their wall neighbours as well where a term sums wall-wall pairs
    (``wall_pairs``)."""

    walls: bool
    wall_pairs: bool

    @property
    def options(self) -> dict[str, bool]:
        """The recording pass's options (:func:`sphframe.codegen.build_pass`)."""
        return {"record_walls": self.walls, "wall_pairs": self.wall_pairs}


def shared_list_rows(sim: "Simulation", terms: Sequence[Term]) -> ListRows | None:
    """The rows a recorded list needs for the force pass of ``terms`` to read it; None where it may
    not (a periodic geometry, whose passes have no list, or ``run.neighbour_list=false``)."""
    if sim.period_x > 0 or not bool(sim.run_cfg["neighbour_list"]):
        return None
    walls = not all(t.fluid_only for t in terms)
    return ListRows(walls, walls and any(t.wall_wall for t in terms))


def add_correction_passes(sim: "Simulation", g: Graph, passes: Passes, terms: list[Term]
                          ) -> tuple[list[Stage], NeighbourList | None, str | None]:
    """The corrections' own neighbour passes (KGC and MLS matrices, the MLS density, ...). Those
    scheduled every N steps (density re-initialisation) go right after the neighbour search; those of
    every step are returned, to run after the wall updates and before the forces. The first fluid-only
    pass of every step records each particle's neighbours for the force pass where the geometry is not
    periodic, the wall particles' too where a force term runs for them (:func:`shared_list_rows`);
    returns (step passes, the list, the recorder)."""
    st, f, d = sim.state, sim.state.fields, sim.derived
    step_passes: list[Stage] = []
    recorder = None
    rows = shared_list_rows(sim, terms)
    nlist: NeighbourList | None = None
    for corr in sim.corrections.values():
        for cp in corr.passes():
            for name, fill in cp.fields.items():
                st.add(name, fill=fill)
            recorded: NeighbourList | None = None  # the list this pass records, if it is the recorder
            if (rows and recorder is None and cp.schedule == "step" and cp.every == 1 and cp.only_kind == 0
                    and cp.after is None):
                recorder = cp.name
                recorded = nlist = NeighbourList(st.n, neighbour_list_size(d.support / d.dx))
            npass = passes.make(cp.name, cp.terms, cp.only_kind, record_neighbours=recorded is not None,
                                neighbour_max=recorded.stride if recorded else 0,
                                **(rows.options if rows and recorded else {}))
            run = passes.bind(npass, recorded.arrays if recorded else None)
            if recorded:
                recorded.readers = [cp.name, "forces"]
                run = recording(sim, run, recorded)
            if cp.after is not None:
                run = followed_by(run, cp.after, f)
            stage = Stage(cp.name, run, PASS_READS + tuple(r for t in cp.terms for r in t.reads),
                          tuple(sorted({w for t in cp.terms for w in t.writes}))
                          + (("rho",) if cp.after is not None else ())
                          + (("neighbour_list",) if recorded else ()),
                          cp.reason + (f"; records {recorded_rows(rows)} and their kernel factors (dW/dr)/r "
                                       f"(rows of {recorded.stride}, widened when a particle has more) for the force pass"
                                       if rows and recorded else ""),
                          schedule=cp.schedule, every=cp.every, terms=cp.terms)
            if cp.schedule == "every":
                g.add(stage)
            else:
                step_passes.append(stage)
    return step_passes, nlist, recorder


def recorded_rows(rows: ListRows) -> str:
    """The rows a recording pass writes, in words."""
    if not rows.walls:
        return "each fluid particle's neighbours"
    return "each particle's neighbours" + ("" if rows.wall_pairs else " (a wall particle's fluid ones)")


def followed_by(run: Callable[[], Any], after: Callable[[dict[str, Any]], None],
                fields: dict[str, Any]) -> Callable[[], None]:
    """A pass followed by its correction's update of the fields (the MLS density written into rho)."""
    def run_then_update() -> None:
        run()
        after(fields)
    return run_then_update


def recording(sim: "Simulation", record: Callable[[], int], nlist: NeighbourList) -> Callable[[], None]:
    """The recording pass as a stage: when a particle found more neighbours than a row holds, the
    list grows, the passes in ``nlist.readers`` (the recorder, the force pass and any other reader) are
    bound to it, and the recording pass runs again (its sums depend on positions only, so it may)."""
    def run() -> None:
        if record():
            stride = nlist.grow()
            for name in nlist.readers:
                npass = sim.passes[name]
                npass.set_constant(NEIGHBOUR_MAX_CONSTANT, float(stride))
                npass.rebind({**sim.state.fields, **nlist.arrays})
            record()
    return run


def add_eos(sim: "Simulation", g: Graph) -> None:
    """Pressure from density by the equation of state."""
    eos, f, d = sim.plugins["eos"], sim.state.fields, sim.derived

    def eos_stage() -> None:
        eos.apply(f["rho"], f["p"], d.rho0, d.c0)

    g.add(Stage("eos", eos_stage, ("rho",), ("p",), f"eos {eos.name!r}: weakly compressible pressure",
                doc=type(eos).__doc__ or ""))


def add_boundary_update(sim: "Simulation", g: Graph, passes: Passes) -> None:
    """A wall scheme whose dummy particles take their pressure from the fluid (CDSBT): the
    interpolation pass, then each dummy's density from that pressure by the inverted EOS."""
    bnd, exc, eos = sim.plugins["boundary"], sim.plugins["excitation"], sim.plugins["eos"]
    interp = bnd.interpolation()
    if interp is None:
        return
    st, f, d = sim.state, sim.state.fields, sim.derived
    st.add("p_interp")
    ipass = passes.make("boundary_update", [interp], WALL_DUMMY)
    run = passes.bind(ipass)
    from plugins.boundaries import set_dummy_state
    gamma = float(eos.p.get("gamma", 7.0))
    p_min = float(bnd.dummy_p_min())
    names = ("bi_gx", "bi_gy", "bi_c", "bi_s", "bi_ox", "bi_oy", "bi_al", "bi_w2")
    if not exc.moves:
        for name, value in zip(names, sim.body_force(0.0)):
            ipass.set_constant(name, value)

    def boundary_update() -> None:
        if exc.moves:
            for name, value in zip(names, sim.body_force(st.t)):
                ipass.set_constant(name, value)
        run()
        set_dummy_state(f["p"], f["rho"], f["p_interp"], f["kind"], WALL_DUMMY, d.rho0, d.b, gamma, p_min)

    g.add(Stage("boundary_update", boundary_update, ("x", "y", "p", "rho", "m", "kind", "cells") + interp.reads,
                ("p", "rho"), f"boundary {bnd.name!r}: dummy pressure interpolated from the fluid", terms=[interp]))


def add_wall_velocity(sim: "Simulation", g: Graph, passes: Passes, terms: list[Term]) -> None:
    """When a viscous term reads the wall particles' image velocity (u_visc, v_visc: the laminar term
    with ``viscosity.wall_velocity = extrapolated``, or viscosity 'stress'), the pass that sets it from
    the fluid around them, before the forces; its wall normals turned with the tank."""
    visc, d = sim.plugins["viscosity"], sim.derived
    term = visc.wall_velocity_pass()
    readers = list(terms) + [t for t in [visc.stress_pass(d.rho0, d.nu)] if t is not None]
    if not any(set(term.writes) & set(t.reads) for t in readers):
        return
    for name in term.writes:
        sim.state.add(name)
    wpass = passes.make("wall_velocity", [term], sim.plugins["boundary"].no_slip_kind())
    g.add(Stage("wall_velocity", turned(sim, wpass, passes.bind(wpass)), PASS_READS + term.reads, term.writes,
                term.reason, terms=[term]))


def set_wall_rotation(sim: "Simulation", npass: NeighbourPass, prefix: str) -> None:
    """Set the pass's wall-normal rotation, the constants ``<prefix>_c`` and ``<prefix>_s`` (cos and sin
    of the turn from the walls' reference normals nx_ref, ny_ref to their direction now), from the
    tank's pose at the current time (``Simulation.body_force``)."""
    _, _, c, s, *_ = sim.body_force(sim.state.t)
    npass.set_constant(f"{prefix}_c", c)
    npass.set_constant(f"{prefix}_s", s)


def turned(sim: "Simulation", npass: NeighbourPass, run: Callable[[], Any]) -> Callable[[], Any]:
    """``run``, with the pass's wall-normal rotation (constants wn_c, wn_s) set to the tank's angle
    before each call where the walls turn; ``run`` itself where they do not or the pass has none."""
    if not (sim.plugins["excitation"].moves and "wn_c" in npass.consts):
        return run

    def run_turned() -> Any:
        set_wall_rotation(sim, npass, "wn")
        return run()
    return run_turned


def add_viscous_stress(sim: "Simulation", g: Graph, passes: Passes, terms: list[Term],
                       nlist: NeighbourList | None, recorder: str | None
                       ) -> tuple[NeighbourList | None, str | None]:
    """viscosity = stress: the pass that sets each fluid particle's velocity gradient (dudx, dudy, dvdx,
    dvdy), after the wall particles' image velocity and gradient and before the forces. It reads the
    neighbour list an earlier pass of the step recorded, or records it for the force pass where none
    did and the force pass may read one; returns (the list, its recorder)."""
    visc, st, d = sim.plugins["viscosity"], sim.state, sim.derived
    term = visc.stress_pass(d.rho0, d.nu)
    if term is None:
        return nlist, recorder
    for name in term.writes:
        st.add(name)
    reads = PASS_READS + term.reads
    if nlist is not None:
        spass = passes.make("viscous_stress", [term], 0, use_neighbours=True, neighbour_max=nlist.stride)
        nlist.readers.append("viscous_stress")
        run = passes.bind(spass, nlist.arrays)
        reason = term.reason + f", over the neighbour list recorded by {recorder!r}"
        reads += ("neighbour_list",)
    elif (rows := shared_list_rows(sim, terms)) is not None:
        nlist = NeighbourList(st.n, neighbour_list_size(d.support / d.dx))
        nlist.readers = ["viscous_stress", "forces"]
        spass = passes.make("viscous_stress", [term], 0, record_neighbours=True, neighbour_max=nlist.stride,
                            **rows.options)
        run = recording(sim, passes.bind(spass, nlist.arrays), nlist)
        recorder = "viscous_stress"
        reason = term.reason + f"; records {recorded_rows(rows)} for the force pass"
    else:
        spass = passes.make("viscous_stress", [term], 0)
        run = passes.bind(spass)
        reason = term.reason
    writes = term.writes + (("neighbour_list",) if recorder == "viscous_stress" else ())
    g.add(Stage("viscous_stress", run, reads, writes, reason, terms=[term]))
    return nlist, recorder


def add_forces(sim: "Simulation", g: Graph, passes: Passes, terms: list[Term], nlist: NeighbourList | None,
               recorder: str | None) -> None:
    """The one fused pass of every force term (over the recorded neighbour list where there is one),
    with the constants that change in time set before each call: the wall normals' rotation for the
    approach contact term, gravity in tank axes, the step the rates are integrated over."""
    st, exc, kernel = sim.state, sim.plugins["excitation"], sim.plugins["kernel"]
    npass = passes.make("forces", terms, use_neighbours=nlist is not None,
                        neighbour_max=nlist.stride if nlist else 0, pairs_once=bool(sim.run_cfg["pairs_once"]))
    forces = passes.bind(npass, nlist.arrays if nlist else None)
    turning = exc.moves and "rep_c" in npass.consts  # the approach contact term's wall normals turn as the dummies' do
    along_g = [t.gravity_vector for t in terms if t.gravity_vector] if sim.tank_frame_moving else []
    dt_constants = [t.time_step_constant for t in terms if t.time_step_constant]
    if turning or along_g or dt_constants:
        run_forces = forces
        inertial = [tuple(npass.constant(c) for c in names) for names in along_g]

        def forces() -> None:
            if turning:
                set_wall_rotation(sim, npass, "rep")
            if along_g:  # gravity in tank axes: R(theta)^T g
                th = exc.motion(st.t)[0]
                c, s = math.cos(th), math.sin(th)
                for (nx, ny), (vx, vy) in zip(along_g, inertial):
                    npass.set_constant(nx, c * vx + s * vy)
                    npass.set_constant(ny, -s * vx + c * vy)
            for name in dt_constants:  # the step this pass's rates will be integrated over
                npass.set_constant(name, st.dt)
            run_forces()
    reads = sorted({"x", "y", "u", "v", "rho", "p", "m", "kind", "cells"} | {r for t in terms for r in t.reads}
                   | ({"neighbour_list"} if recorder else set()) | ({"dt"} if dt_constants else set()))
    g.add(Stage("forces", forces, tuple(reads), tuple(sorted({w for t in terms for w in t.writes})),
                f"one fused neighbour pass with {len(terms)} terms, kernel {kernel.name!r}"
                + (f", over the neighbour list recorded by {recorder!r}" if recorder else "")
                + (", each pair evaluated once for both particles (run.pairs_once)" if npass.pairs_once else ""),
                terms=terms))


def add_tank_loads(sim: "Simulation", g: Graph, passes: Passes, terms: list[Term]) -> None:
    """scene.tank_loads: the fluid's force and moment on the tank, in the steps that end on a probe time."""
    if not sim.scene["tank_loads"]:
        return
    from sphframe.loads import TankLoads

    st = sim.state
    loads = sim.loads = TankLoads(sim, terms, passes.skip_repulsive, passes.sigma, passes.support2)

    def tank_loads() -> None:
        # the state the force pass just saw, in a step that ends on a probe time (every call
        # before the run loop starts, e.g. the first sample)
        next_probe = sim.loop.get("next_probe")
        if next_probe is None or st.t + st.dt >= next_probe - 1e-12:
            loads.sample()

    g.add(Stage("tank_loads", tank_loads, ("x", "y", "u", "v", "rho", "p", "m", "kind", "cells")
                + tuple(r for t in loads.terms for r in t.reads), ("tank_loads",),
                "scene.tank_loads = true: the fluid's force and moment on the tank, by the force terms "
                "summed over wall neighbours (sphframe/loads.py), in the steps that end on a probe time",
                doc=(loads.__doc__ or ""), terms=loads.terms))


def add_tank_frame_forces(sim: "Simulation", g: Graph) -> None:
    """In the frame of a moving tank: gravity in tank axes and the fictitious forces."""
    if not sim.tank_frame_moving:
        return
    exc, st, f, d = sim.plugins["excitation"], sim.state, sim.state.fields, sim.derived

    def tank_frame_forces() -> None:
        th, om, _, _, _, _ = exc.motion(st.t)
        al, adx, ady = exc.acceleration(st.t)
        ox, oy = exc.axis()
        TankFrameForces.run(f["ax"], f["ay"], f["x"], f["y"], f["u"], f["v"], f["kind"], ox, oy,
                            math.cos(th), math.sin(th), 0.0, -d.gravity, adx, ady, om, al)

    g.add(Stage("tank_frame_forces", tank_frame_forces, ("x", "y", "u", "v", "kind", "ax", "ay", "t"),
                ("ax", "ay"), f"frame = tank and excitation {exc.name!r}: gravity in tank axes, centrifugal, "
                "Euler and Coriolis forces", doc=TankFrameForces.__doc__ or ""))


def add_integrator(sim: "Simulation", g: Graph) -> None:
    """The time integration: with a two-evaluation integrator a predictor to t + dt/2 first (the
    stages before it then run again at the predicted state, :meth:`Simulation.step_plan`), then the
    update to t + dt and the next adaptive dt."""
    integ, st, f, d = sim.plugins["integrator"], sim.state, sim.state.fields, sim.derived
    wall_rho_min = float(sim.plugins["boundary"].wall_rho_min(d.rho0))
    levels = tuple(integ.fields)
    step_start = [0.0]  # t^n while a two-evaluation step is at its half

    if integ.evaluations == 2:
        def predict() -> None:
            integ.predict(f, st.dt, wall_rho_min)
            step_start[0] = st.t
            st.t += 0.5 * st.dt

        again = [s.name for s in repeated_at_half_step(g.stages)]
        g.add(Stage("predict", predict, ("x", "y", "u", "v", "rho", "ax", "ay", "drho", "dt"),
                    ("x", "y", "u", "v", "rho", "t") + levels,
                    f"integrator {integ.name!r} takes two force evaluations per step: half step to "
                    f"t + dt/2, then {', '.join(again)} run again at the predicted state",
                    doc=type(integ).__doc__ or ""))

    def integrate() -> None:
        integ.update(f, st.step, st.dt, wall_rho_min)
        st.t = step_start[0] + st.dt if integ.evaluations == 2 else st.t + st.dt
        st.dt_taken = st.dt
        st.dt = integ.next_dt(d.h, d.c0, d.nu_eff)

    g.add(Stage("integrate", integrate, ("x", "y", "u", "v", "rho", "ax", "ay", "drho", "dt") + levels,
                ("x", "y", "u", "v", "rho", "t", "dt") + (levels if integ.evaluations == 1 else ()),
                f"integrator {integ.name!r}: advance x, v, rho by dt; "
                f"{integ.step_note(d.h, d.c0, sim.plugins['kernel'].name)}",
                doc=type(integ).__doc__ or ""))


def add_correction_steps(sim: "Simulation", g: Graph) -> None:
    """The corrections that act after the integration (particle shifting, the spray density floor)."""
    st, f, d = sim.state, sim.state.fields, sim.derived
    for corr in sim.corrections.values():
        after_step = corr.after_integrate(d.dx, d.h, d.rho0)
        if after_step is None:
            continue
        term_fields = sorted({w for t in corr.force_terms(d) for w in t.writes})
        writes = tuple(w for w in corr.after_step_writes if w in f)  # rho_old only where the integrator keeps it
        reads = tuple(dict.fromkeys(("x", "y", "u", "v", "kind", "dt", *term_fields, *writes)))

        def corrected_step(after_step: Callable[[dict[str, Any], float], None] = after_step) -> None:
            after_step(f, st.dt_taken)

        g.add(Stage(f"{corr.name}_step", corrected_step, reads, writes + tuple(corr.persistent_fields),
                    f"correction {corr.name!r}: {corr.after_step_reason}", doc=type(corr).__doc__ or ""))


def add_periodic_wrap(sim: "Simulation", g: Graph) -> None:
    """A geometry periodic in x: the fluid wrapped back into the period after each move."""
    if sim.period_x <= 0:
        return
    geom, f = sim.plugins["geometry"], sim.state.fields
    xmin, period = sim.grid.xmin, sim.period_x

    def periodic_wrap() -> None:
        wrap_x(f["x"], f["kind"], xmin, period)

    g.add(Stage("periodic_wrap", periodic_wrap, ("x", "kind"), ("x",),
                f"geometry {geom.name!r} is periodic in x: fluid x wrapped into [{xmin:g}, {xmin + period:g}) m",
                doc=wrap_x.__doc__ or ""))


def add_probes(sim: "Simulation", g: Graph) -> None:
    """The scene's pressure probes and wave gauges (fixed in the tank, moved with it), sampled at the
    probe times, and the callbacks that write the samples."""
    if sim.probes is None:
        return
    from plugins.kernels import CubicSpline
    from plugins.probes import sample_elevation, sample_elevation_kernel, sample_pressure

    pr, st, f, d, grid = sim.probes, sim.state, sim.state.fields, sim.derived, sim.grid
    exc = sim.plugins["excitation"]
    ph = d.h
    psig = CubicSpline.norm[2] / ph**2
    preach = int(math.ceil(2.0 * ph * grid.cell_inv * (1.0 - 1e-12)))  # cells scanned each way
    tank = sim.plugins["geometry"].polygon()
    y_bottom, y_top = float(tank[:, 1].min()), float(tank[:, 1].max()) + d.support
    surface = y_bottom + d.fluid_depth

    def probe_stage() -> None:
        th, _, ddx, ddy, _, _ = sim.pose(st.t)
        ox, oy = exc.axis()
        c, s = math.cos(th), math.sin(th)
        if len(pr.names):
            rx, ry = pr.x_tank - ox, pr.y_tank - oy
            pr.px[:] = ox + ddx + c * rx - s * ry
            pr.py[:] = oy + ddy + s * rx + c * ry
            sample_pressure(pr.px, pr.py, f["x"], f["y"], f["p"], f["rho"], f["m"], f["kind"], *grid.args,
                            ph, psig, (2.0 * ph) ** 2, pr.dry_limit, preach, pr.out)
        if len(pr.gauge_names):
            if pr.gauge_kernel.any():
                sample_elevation_kernel(pr.gauge_kernel, pr.gauge_x, y_bottom, y_top, 0.5 * d.dx,
                                        pr.gauge_level, f["x"], f["y"], f["m"], f["rho"], f["kind"],
                                        *grid.args, ph, psig, (2.0 * ph) ** 2, preach, ox, oy, ddx, ddy,
                                        c, s, pr.gauge_out)
            if pr.gauge_particle.any():
                sample_elevation(pr.gauge_particle, pr.gauge_x, f["x"], f["y"], f["kind"], ox, oy, ddx, ddy,
                                 c, s, 0.5 * d.dx, pr.gauge_out)
            pr.gauge_out -= surface
        for cb in sim.on_probe:
            cb(sim)

    what = [f"{len(pr.names)} pressure probes ({', '.join(pr.names)})"] if pr.names else []
    what += [f"{len(pr.gauge_names)} wave gauges ({', '.join(pr.gauge_names)})"] if pr.gauge_names else []
    what += ["scene.tank_loads = true (written with the samples)"] if sim.loads is not None else []
    g.add(Stage("probes", probe_stage, ("x", "y", "p", "rho", "m", "kind", "cells")
                + (("tank_loads",) if sim.loads is not None else ()),
                ("probe_pressure", "gauge_elevation"), f"scene has {' and '.join(what)}", schedule="probe"))


def add_guard(sim: "Simulation", g: Graph) -> None:
    """The stability guard every run.guard_every steps (0: none): on a blow-up it locates the stage,
    restores the last good state, writes it and stops the run (:mod:`sphframe.guard`)."""
    rc = sim.run_cfg
    if rc["guard_every"] <= 0:
        return
    from sphframe.guard import Guard

    sim.guard = Guard(sim, rc["guard_every"], rc["guard_density_band"], rc["guard_energy_tolerance"])

    def guard_stage() -> None:
        found = sim.guard.find()
        if found is None:
            sim.guard.save()
        else:
            sim.stop_on_blow_up(found)

    g.add(Stage("guard", guard_stage, ("x", "y", "u", "v", "rho", "p", "kind", "m"), (),
                f"stability guard every {rc['guard_every']} steps: finite, inside the tank, "
                f"|rho/rho0 - 1| <= {rc['guard_density_band']}, mass"
                + (f", energy gained beyond what the start stored at most {sim.guard.energy_allowed()} "
                   "(fractions of M (g d + v_ref^2))" if sim.guard.energy is not None else ""),
                schedule="every", every=rc["guard_every"]))


def add_output(sim: "Simulation", g: Graph) -> None:
    """The output callbacks (the netCDF writer, checkpoints), at the output times."""
    def output_stage() -> None:
        for cb in sim.on_output:
            cb(sim)

    g.add(Stage("output", output_stage, ("x", "y", "u", "v", "p", "rho", "pid"), ("sim.nc",),
              "frames streamed to DIR/sim.nc", schedule="output"))
