"""Build a simulation from a resolved config, then run it.

``build(cfg)`` checks the config and builds the plugins (:mod:`sphframe.configure`), lays the
particles on the dx lattice with their walls and hydrostatic start, and assembles the graph of
stages with only the effects the scene needs (:mod:`sphframe.stages`); ``run`` steps it to
run.t_end.
"""
from __future__ import annotations

import math
import sys
import time
from dataclasses import dataclass, field
from typing import Any, Callable

import numpy as np

from sphframe import registry
from sphframe.codegen import NeighbourPass, Term
from sphframe.configure import configure, swept_box
from sphframe.graph import Graph, Stage
from sphframe.lattice import NEAR_MISS_BAND, NEAR_MISS_LINE, fit_columns_to_surface, lay_fluid_lattice
from sphframe.neighbours import CellGrid
from sphframe.physics import BodyForce, Continuity, Gravity, PressureGradient
from sphframe.registry import ConfigError
from sphframe.stages import build_graph, repeated_at_half_step
from sphframe.state import ParticleState, make_state


def rate_text(steps_per_s: float) -> str:
    """The progress line's step rate: whole steps per second from 10 up, two significant digits below,
    so a slow interval (one step in over 2 s, as a first compile can make) never prints as 0."""
    return f"{steps_per_s:.0f}" if steps_per_s >= 10 else f"{steps_per_s:.2g}"


@dataclass
class ProbeSet:
    names: list[str]
    x_tank: np.ndarray
    y_tank: np.ndarray
    dry_limit: float
    gauge_names: list[str] = field(default_factory=list)
    gauge_x: np.ndarray = field(default_factory=lambda: np.zeros(0))
    gauge_out: np.ndarray = field(default_factory=lambda: np.zeros(0))
    gauge_kernel: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=np.bool_))  # else highest particle
    gauge_level: np.ndarray = field(default_factory=lambda: np.zeros(0))  # kernel gauges' surface level
    px: np.ndarray = field(init=False)
    py: np.ndarray = field(init=False)
    out: np.ndarray = field(init=False)
    gauge_particle: np.ndarray = field(init=False)

    def __post_init__(self) -> None:
        self.gauge_particle = ~self.gauge_kernel
        self.px = self.x_tank.copy()
        self.py = self.y_tank.copy()
        self.out = np.full(len(self.names), np.nan)


class Simulation:
    """Everything one run needs: validated config, plugins, state, grid and graph."""

    def __init__(self, cfg: dict[str, Any]) -> None:
        self.cfg = cfg
        self.plugins: dict[str, registry.Plugin] = {}
        self.corrections: dict[str, registry.Plugin] = {}
        self.graph = Graph()
        self.passes: dict[str, NeighbourPass] = {}
        self.serial_loops = False  # one thread: the neighbour passes compiled serial (sphframe.threads)
        self.probes: ProbeSet | None = None
        self.loads: Any = None  # sphframe.loads.TankLoads with scene.tank_loads
        self.compile_seconds = 0.0
        self.on_output: list[Callable[["Simulation"], None]] = []
        self.on_probe: list[Callable[["Simulation"], None]] = []
        self.on_checkpoint: list[Callable[["Simulation"], None]] = []
        self.loop: dict[str, float] = {}
        self.guard: Any = None
        self.validations: list[registry.Plugin] = []
        self.validations_skipped: dict[str, str] = {}
        self.metrics: list[Any] = []
        self.output_path = "the output (none written)"
        self.relaxation: dict[str, float] = {}  # the relaxed start's steps, seconds and largest displacement

    # ----------------------------------------------------------------- build
    @classmethod
    def build(cls, cfg: dict[str, Any]) -> "Simulation":
        sim = cls(cfg)
        configure(sim)
        sim._lay_particles()
        sim._make_graph()
        return sim

    @property
    def wave_number(self) -> float:
        """k = n pi / W of the initial surface (n = scene.initial_wave_mode, W = the tank width): the n-th
        sloshing mode of a rectangular tank with walls at x = 0 and x = W (antinodes of cos(k x))."""
        return self.scene["initial_wave_mode"] * math.pi / self.plugins["geometry"].width

    def initial_elevation(self, x: np.ndarray) -> np.ndarray:
        """eta(x) = a cos(k (x - x_left)): the initial free surface above the still level (m)."""
        x0 = float(self.plugins["geometry"].polygon()[:, 0].min())
        return self.scene["initial_wave_amplitude"] * np.cos(self.wave_number * (np.asarray(x) - x0))

    def pose(self, t: float) -> tuple[float, float, float, float, float, float]:
        """The walls' (theta, theta_dot, dx, dy, dx_dot, dy_dot) at t: the excitation's motion in the
        inertial frame, rest in the tank frame."""
        if self.frame == "tank":
            return (0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
        return self.plugins["excitation"].motion(t)

    def _lay_particles(self) -> None:
        geom = self.plugins["geometry"]
        d = self.derived
        poly = geom.polygon()
        x_max = poly[:, 0].min() + self.scene["column_width"] if self.scene["column_width"] > 0 else None
        solids = [pl.rect for pl in self.plates]
        wave = self.initial_elevation if self.scene["initial_wave_amplitude"] > 0 else None
        fluid, near_misses = lay_fluid_lattice(poly, d.dx, d.fluid_depth, x_max=x_max, solids=solids, surface=wave)
        check_lattice_fits(poly, d.dx, near_misses)
        volume = np.ones(len(fluid))
        if wave is not None:
            still = poly[:, 1].min() + d.fluid_depth
            fluid, volume = fit_columns_to_surface(fluid, d.dx, lambda x: still + wave(x))
        periodic = {"period_x": self.period_x} if self.period_x > 0 else {}
        try:
            wall_xy, wall_kind, wall_n = self.plugins["boundary"].wall_particles(poly, d.dx, geom.open_edges(),
                                                                                self.plates, **periodic)
        except ValueError as err:
            if not periodic:
                raise
            raise ConfigError(f"boundary = {self.plugins['boundary'].name!r} in geometry {geom.name!r}: {err}; "
                              f"allowed: a boundary.spacing that divides geometry.length") from err

        self.state: ParticleState = make_state(fluid, wall_xy, wall_kind, d.rho0, d.mass)
        self.state.fields["m"][:len(fluid)] *= volume
        if len(wall_xy):
            sliding = geom.wall_velocity(wall_xy)
            self.state.fields["u"][len(fluid):] = sliding[:, 0]
            self.state.fields["v"][len(fluid):] = sliding[:, 1]
        if self.plugins["boundary"].interpolation() is not None or self.plugins["viscosity"].needs_wall_normals:
            for c, name in enumerate(("nx_ref", "ny_ref")):
                arr = self.state.add(name, persistent=True)
                arr[len(fluid):] = wall_n[:, c]
        self._hydrostatic(poly[:, 1].min() + d.fluid_depth)
        if self.tank_frame_moving:
            self._rest_in_inertial_frame()
        self.n_wall = len(wall_xy)
        for name in ("ax", "ay", "drho"):
            self.state.add(name)
        # domain: every position the walls can take, plus room above an open top
        xy = np.concatenate([fluid, wall_xy]) if len(wall_xy) else fluid
        lo, hi = swept_box(self, xy, 2 * d.support)
        self.domain = (float(lo[0]), float(lo[1]), float(hi[0]), float(hi[1]))
        self.grid = CellGrid(lo[0], lo[1], hi[0], hi[1], d.support, self.state.n, period_x=self.period_x)
        if self.probe_cfgs or self.gauge_cfgs or self.scene["tank_loads"]:
            self.probes = ProbeSet(
                names=[pc.p["label"] or f"probe{k}" for k, pc in enumerate(self.probe_cfgs)],
                x_tank=np.array([xy[0] for xy in self.probe_xy], dtype=np.float64),
                y_tank=np.array([xy[1] for xy in self.probe_xy], dtype=np.float64),
                dry_limit=float(self.probe_cfgs[0].p["dry_limit"]) if self.probe_cfgs else 0.5,
                gauge_names=[gc.p["label"] or f"gauge{k}" for k, gc in enumerate(self.gauge_cfgs)],
                gauge_x=np.array(self.gauge_x, dtype=np.float64),
                gauge_out=np.full(len(self.gauge_cfgs), np.nan),
                gauge_kernel=np.array([gc.p["method"] == "kernel" for gc in self.gauge_cfgs], dtype=np.bool_),
                gauge_level=np.array([gc.p["level"] for gc in self.gauge_cfgs], dtype=np.float64),
            )

    def _rest_in_inertial_frame(self) -> None:
        """In the tank frame, water at rest in the inertial frame moves relative to a tank that starts with a
        velocity: v_rel = -(d'(0) + theta'(0) e_z x (r - O)). The inertial run starts the same way."""
        f = self.state.fields
        exc = self.plugins["excitation"]
        _, om, _, _, vx, vy = exc.motion(0.0)
        ox, oy = exc.axis()
        fluid = f["kind"] == 0
        f["u"][fluid] = om * (f["y"][fluid] - oy) - vx
        f["v"][fluid] = -om * (f["x"][fluid] - ox) - vy

    def _hydrostatic(self, surface: float) -> None:
        """Start at hydrostatic equilibrium: invert the EOS for p = rho0 g (surface - y), p >= 0.

        With an initial wave eta(x) = a cos(k x) (scene.initial_wave_amplitude > 0) the water starts at
        rest and the pressure is the linear standing-wave pressure at that instant (velocity potential
        phi = (g a / omega) cos(k x) cosh(k z) / cosh(k d) sin(omega t), z above the floor, linearised
        Bernoulli p = -rho0 phi_t - rho0 g (y - surface); e.g. Dean & Dalrymple 1991, ch. 3):
            p = rho0 g (surface - y) + rho0 g eta(x) cosh(k z') / cosh(k d),
        with z' = z d / (d + eta) (Wheeler stretching, so the cosh factor is 1 at the displaced surface and
        p = 0 there): near the surface this is rho0 g (surface + eta - y), the hydrostatic pressure of the
        local surface height, and below it the incompressible pressure of water at rest with that surface
        to first order in k a. The purely local hydrostatic rho0 g (surface + eta - y) would carry the
        surface's horizontal gradient to the floor (1/cosh(k d) = 0.086 of it at k d = pi) and start an
        acoustic transient."""
        f = self.state.fields
        d = self.derived
        gamma = float(self.plugins["eos"].p.get("gamma", 7.0))
        head = surface - f["y"]
        if self.scene["initial_wave_amplitude"] > 0:
            k, depth = self.wave_number, d.fluid_depth
            eta = self.initial_elevation(f["x"])
            z = np.clip(f["y"] - (surface - depth), 0.0, None) * depth / (depth + eta)  # Wheeler stretching
            head = head + eta * np.cosh(k * z) / math.cosh(k * depth)
        p = d.rho0 * d.gravity * np.clip(head, 0.0, None)
        f["rho"][:] = d.rho0 * (1.0 + p / d.b) ** (1.0 / gamma)

    # ----------------------------------------------------------------- graph
    def force_terms(self) -> list[Term]:
        """The terms of the fused force pass, each with the reason it is there."""
        d = self.derived
        bnd = self.plugins["boundary"]
        kgc_p = [n for n, c in self.corrections.items() if getattr(c, "corrects_pressure_gradient", False)]
        kgc_c = [n for n, c in self.corrections.items() if getattr(c, "corrects_continuity", False)]
        forms = {str(self.corrections[n].p.get("momentum", "conservative")) for n in kgc_p}
        if len(forms) > 1:
            raise ConfigError(f"corrections {', '.join(kgc_p)} ask for different pressure-gradient forms "
                              f"({', '.join(sorted(forms))}); allowed: one form")
        form = forms.pop() if forms else "conservative"
        surface_det = max([float(self.corrections[n].p.get("surface_det", 0.0)) for n in kgc_p + kgc_c] or [0.0])
        suction = bnd.no_suction_kind()
        terms = [
            Continuity.term("density evolves by the continuity equation (eq. 1)"
                            + (f"; gradient corrected by {', '.join(kgc_c)}" if kgc_c else "")
                            + ("" if bnd.walls_continuity else f"; fluid only (boundary {bnd.name!r})"),
                            walls=bnd.walls_continuity, corrected=bool(kgc_c), surface_det=surface_det),
            PressureGradient.term("momentum equation (eq. 2), pressure part"
                                  + (f"; gradient corrected by {', '.join(kgc_p)} ({form} form)" if kgc_p else "")
                                  + (f"; fluid-dummy pairs never attract (boundary {bnd.name!r} clamp)"
                                     if suction is not None else ""),
                                  corrected=bool(kgc_p), form=form, no_suction_kind=suction,
                                  surface_det=surface_det),
        ]
        terms += self.plugins["viscosity"].terms(d.rho0, d.nu, d.c0, d.h)
        terms += bnd.terms(d.c0, d.dx, d.h)
        if d.gravity > 0 and not self.tank_frame_moving:
            terms.append(Gravity.term(0.0, -d.gravity, f"scene.gravity = {d.gravity} > 0"))
        if self.scene["body_force_x"] != 0:
            terms.append(BodyForce.term(self.scene["body_force_x"], 0.0,
                                        f"scene.body_force_x = {self.scene['body_force_x']} != 0"))
        for corr in self.corrections.values():
            terms += corr.force_terms(d)
        return terms

    @property
    def tank_frame_moving(self) -> bool:
        """The tank moves and the run is in its frame: gravity and the fictitious forces come from one stage."""
        return self.frame == "tank" and self.plugins["excitation"].moves

    def body_force(self, t: float) -> tuple[float, float, float, float, float, float, float, float]:
        """What the wall terms need at t, in the run's frame: the uniform part of g - a_wall,
        cos and sin of the wall normals' rotation, the current axis position, theta'' and theta'^2."""
        exc = self.plugins["excitation"]
        g = self.derived.gravity
        if not exc.moves:  # scene.body_force_x is only allowed here
            return (float(self.scene["body_force_x"]), -g, 1.0, 0.0) + tuple(exc.axis()) + (0.0, 0.0)
        th, om, ddx, ddy, _, _ = exc.motion(t)
        al, adx, ady = exc.acceleration(t)
        ox, oy = exc.axis()
        if self.frame == "tank":
            c, s = math.cos(th), math.sin(th)
            bx, by = -adx, -g - ady
            return (c * bx + s * by, -s * bx + c * by, 1.0, 0.0, ox, oy, al, om * om)
        return (-adx, -g - ady, math.cos(th), math.sin(th), ox + ddx, oy + ddy, al, om * om)

    def _make_graph(self) -> None:
        self.graph = build_graph(self)

    # ----------------------------------------------------------------- run
    def selected_plugins(self) -> list[registry.Plugin]:
        """Every plugin this run was built from: one per group, then the corrections in order."""
        return list(self.plugins.values()) + list(self.corrections.values())

    def step_plan(self) -> list[Stage]:
        """The stages of one time step in the order they run (each still checks ``due``): the graph's
        step and every-N stages; with a two-evaluation integrator, the stages before ``predict`` that run
        every step (all but stages.ONCE_PER_STEP) run again after it, at the predicted state, followed by the
        periodic wrap if there is one, then the integrator and what follows it."""
        stages = self.graph.by_schedule("step", "every")
        names = [s.name for s in stages]
        if "predict" not in names:
            return stages
        k = names.index("predict")
        wrap = [s for s in stages if s.name == "periodic_wrap"]
        return stages[:k + 1] + wrap + repeated_at_half_step(stages[:k]) + stages[k + 1:]

    def stop_on_blow_up(self, found: Any) -> None:
        """Find the stage that went wrong, put back the last good state, write it, stop."""
        from sphframe.guard import SimulationError

        replay = [s for s in self.step_plan() if s.name != "guard"]
        located = self.guard.locate(replay) or found
        message = self.guard.describe(located, self.output_path)
        self.guard.restore()
        for name in ("eos", "boundary_update"):
            if self.graph.has(name):
                self.graph.get(name).run()
        self.graph.get("output")()
        raise SimulationError(message)

    def prepare(self, first_sample: bool = True) -> None:
        """First neighbour search, pressure and forces (compiling every kernel), and the first dt;
        ``first_sample``: the probes take their t = 0 sample (not when a run resumes)."""
        t0 = time.perf_counter()
        st = self.state
        f = st.fields
        g = self.graph
        if g.has("wall_motion"):
            g.get("wall_motion").run()
        for s in g.by_schedule("step"):
            if s.name in ("integrate", "predict", "wall_motion"):
                continue
            s.run()
        for s in g.by_schedule("every"):
            if s.name != "guard":  # checked below, once the state is complete: a stop from here would
                s.run()            # restore a last good state that was never saved
        integ = self.plugins["integrator"]
        # a zero step on copies compiles the update (and predict) kernels and fills the |v|, |a| maxima
        # for the first dt (a zero half step leaves the copies' state as it is)
        scratch = {k: v.copy() for k, v in f.items()}
        if integ.evaluations == 2:
            integ.predict(scratch, 0.0, 0.0)
        integ.update(scratch, 1, 0.0, 0.0)
        st.dt = integ.next_dt(self.derived.h, self.derived.c0, self.derived.nu_eff)
        if g.has("probes") and first_sample:
            g.get("probes").run()
        if self.guard is not None:
            found = self.guard.find()
            if found is not None:
                from sphframe.guard import SimulationError
                raise SimulationError(self.guard.describe(found, self.output_path, initial=True))
            self.guard.save()
        self.compile_seconds = time.perf_counter() - t0

    def relax_start(self) -> None:
        """run.relax_time > 0: settle the lattice with the tank held still (:func:`sphframe.relax.relax`),
        then start the clock there: t = 0, step 0, the fluid at the start's velocity, a new energy
        baseline, and the first neighbour search, forces, dt and probe sample of the settled state."""
        from sphframe.guard import SimulationError
        from sphframe.relax import relax, stop_fluid

        compile_seconds = self.compile_seconds
        laid_wall = self.guard.energy.wall0 if self.guard is not None and self.guard.energy is not None else math.nan
        try:
            self.relaxation = relax(self)
        except SimulationError as err:
            raise SimulationError(f"during the relaxed start (run.relax_time = {self.run_cfg['relax_time']} s, "
                                  f"the tank held still, t counting the relaxation): {err}") from None
        st, f = self.state, self.state.fields
        stop_fluid(self)
        if self.tank_frame_moving:
            self._rest_in_inertial_frame()
        self.plugins["integrator"].start_levels(f)
        st.t, st.step = 0.0, 0
        for stage in self.graph.stages:  # the stage times are the run's (the relaxation has its own)
            stage.seconds, stage.calls = 0.0, 0
        if self.guard is not None and self.guard.energy is not None:
            from sphframe.energy import EnergyBudget
            self.guard.energy = EnergyBudget(self)
            self.guard.energy.laid_wall = laid_wall
        self.prepare(first_sample=True)
        self.compile_seconds += compile_seconds

    def run(self, log: Callable[[str], None] | None = None,
            resume: Callable[["Simulation"], None] | None = None) -> dict[str, Any]:
        """Step to run.t_end; returns the cost summary (steps, seconds, particle-steps per second).
        ``resume`` (after the build and the first compile) puts a checkpointed state in place of the
        initial one; the run then continues from there."""
        log = log or (lambda s: print(s, file=sys.stderr, flush=True))
        rc = self.run_cfg
        st = self.state
        g = self.graph
        relaxing = resume is None and rc["relax_time"] > 0
        self.prepare(first_sample=resume is None and not relaxing)
        if relaxing:
            self.relax_start()
        step_stages = self.step_plan()
        probe_stage = g.get("probes") if g.has("probes") else None
        output_stage = g.get("output")
        guard_stage = g.get("guard") if g.has("guard") else None

        def check_before_writing() -> None:
            """No frame or checkpoint holds a state the guard has not passed: a blow-up between two of
            its checks, or in a run shorter than run.guard_every steps, would be written (and marked
            complete) otherwise."""
            if guard_stage is not None and not guard_stage.due(st.step):
                guard_stage()
        t_end = rc["t_end"]
        if resume is None:
            output_stage()
            self.loop = {"next_out": rc["output_dt"], "next_probe": rc["probe_dt"], "last_out_step": st.step}
        else:
            resume(self)
        loop = self.loop
        first_step = st.step
        frames_out = 0
        t_start = time.perf_counter()
        last_log, log_step, log_t = t_start, st.step, st.t  # the last progress line's wall time, step, time
        max_steps = rc["max_steps"]
        eps = 1e-12
        while st.t < t_end - eps and (max_steps == 0 or st.step < max_steps):
            st.dt = min(st.dt, max(t_end - st.t, eps))
            st.step += 1
            for s in step_stages:
                if s.due(st.step):
                    s()
            if probe_stage is not None and st.t >= loop["next_probe"] - eps:
                probe_stage()
                loop["next_probe"] += rc["probe_dt"]
            if st.t >= loop["next_out"] - eps:
                check_before_writing()
                output_stage()
                loop["last_out_step"] = st.step
                loop["next_out"] += rc["output_dt"]
                frames_out += 1
                if rc["checkpoint_every"] and frames_out % rc["checkpoint_every"] == 0:
                    for cb in self.on_checkpoint:
                        cb(self)
            now = time.perf_counter()
            if rc["progress"] and now - last_log > rc["progress_every"]:
                # rate and time left from the interval since the last line: dt shrinks and the step rate
                # falls as a sloshing run goes on, which an average since the start hides
                rate = (st.step - log_step) / (now - last_log)
                left = (t_end - st.t) / max(st.t - log_t, 1e-12) * (now - last_log)
                last_log, log_step, log_t = now, st.step, st.t
                log(f"t = {st.t:.4f} / {t_end:g} s   step {st.step}   dt = {st.dt:.2e} s   "
                    f"{rate_text(rate)} steps/s   about {left:.0f} s left")
        wall = time.perf_counter() - t_start
        if loop["last_out_step"] != st.step:
            check_before_writing()
            output_stage()
        steps = st.step - first_step
        self.cost = {
            **self.relaxation,
            "steps": steps,
            "seconds": wall,
            "compile_seconds": self.compile_seconds,
            "particles": st.n,
            "fluid_particles": st.n_fluid,
            "particle_steps_per_s": st.n * steps / wall if wall > 0 else 0.0,
            "stage_seconds": g.timings(),
        }
        return self.cost


def check_lattice_fits(poly: np.ndarray, dx: float, near_misses: np.ndarray) -> None:
    """Refuse a dx whose last digits decide whether a whole line of the water's lattice is laid
    (the near misses of ``sphframe.lattice.lay_fluid_lattice``: ``NEAR_MISS_LINE`` points or more dropped within
    ``NEAR_MISS_BAND`` dx of the dx/2 gap to a wall), naming the dx that fits the tank's box exactly."""
    if len(near_misses) < NEAR_MISS_LINE:
        return
    extent = poly.max(axis=0) - poly.min(axis=0)
    fits: dict[float, str] = {}  # the dx that fits a side of the box, once per value
    for side in map(float, extent):
        n = round(side / dx)
        if n > 0 and abs(side / dx - n) < 2 * NEAR_MISS_BAND:
            fits.setdefault(side / n, f"{side!r} / {n} = {side / n!r}")
    x, y = near_misses[0]
    raise ConfigError(
        f"run.dx = {dx}: {len(near_misses)} points of the water's lattice, the first at ({x:.6g}, {y:.6g}) m, lie "
        f"less than {NEAR_MISS_BAND:.0%} of dx closer than dx/2 to a wall, so dx's last digits drop them, a whole "
        f"line, and the water would start 1.5 dx from that wall; allowed: a dx that fits the tank to full "
        f"precision" + (f" (run.dx = {' or '.join(fits.values())})" if fits else "") + f", or one more than "
        f"{NEAR_MISS_BAND:.0%} of dx off it")
