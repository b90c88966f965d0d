"""From a resolved config to a run's plugins and derived quantities, checked before any compute.

:func:`configure` validates every block of the config against the parameters the plugins and the
schema declare, builds the plugins, and checks what the blocks must agree on, so that a wrong config
stops with the key, the value and what is allowed before any particle is laid. It then derives h,
the particle mass, c0 and B from the config for this run's dx (never from defaults of another
resolution: DESIGN.md, "derived quantities go stale").
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from collections.abc import Mapping
from typing import TYPE_CHECKING, Any, Callable

import numpy as np

from sphframe import registry
from sphframe.registry import ConfigError
from sphframe.relax import check_relaxable
from sphframe.schema import (FLUID_PARAMS, RUN_PARAMS, SCENE_PARAMS, WALL_LAYERS_BOUND, check_block, check_memory,
                             check_resolution)
from sphframe.threads import serial_loops

if TYPE_CHECKING:
    from sphframe.simulation import Simulation

PLUGIN_GROUPS = ("kernel", "eos", "viscosity", "integrator", "boundary", "excitation", "geometry")
ALLOWED_TOP = set(PLUGIN_GROUPS) | {"scene", "fluid", "run", "correction", "method", "explain", "resume", "hydra", "frame"}
FRAMES = ("inertial", "tank")


@dataclass
class Derived:
    """Quantities derived from the config for this run's dx."""

    dx: float
    h: float
    support: float
    mass: float
    rho0: float
    c0: float
    b: float
    nu: float
    nu_eff: float
    gravity: float
    fluid_depth: float
    v_ref: float
    diffusion_density: str = "rho"  # the density a diffusive term in drho/dt reads (Integrator.diffusion_density)
    c0_from: str = ""  # what set c0, for explain: 'eos.c0', or c0_factor x v_ref and where v_ref came from

    def as_attrs(self) -> dict[str, float]:
        return {f"derived_{k}": float(v) for k, v in self.__dict__.items() if not isinstance(v, str)}


def configure(sim: "Simulation") -> None:
    """Check every block of ``sim.cfg`` against its declared parameters, build the plugins, and check
    what the blocks must agree on (frame, column, resolution, memory, initial wave, periodicity,
    probes) before any particle is laid; then derive h, the particle mass, c0 and B for this dx."""
    cfg = sim.cfg
    for key in cfg:
        if key not in ALLOWED_TOP:
            raise ConfigError(f"{key} is not a known config key; allowed: {', '.join(sorted(ALLOWED_TOP))}")
    sim.scene = check_block(cfg.get("scene"), SCENE_PARAMS, "scene")
    sim.fluid = check_block(cfg.get("fluid"), FLUID_PARAMS, "fluid")
    sim.run_cfg = check_block(cfg.get("run"), RUN_PARAMS, "run")
    sim.serial_loops = serial_loops(sim.run_cfg["threads"])
    for group in PLUGIN_GROUPS:
        if group not in cfg or cfg[group] is None:
            raise ConfigError(f"{group} is missing; registered {group} plugins: {', '.join(registry.names(group))}")
        sim.plugins[group] = registry.build(group, cfg[group], key=group)
    sim.plugins["viscosity"].walls_in_viscous_sum = sim.plugins["boundary"].no_slip_kind() is not None
    for name, params in (cfg.get("correction") or {}).items():
        values = dict(params or {})
        values.setdefault("name", name)
        sim.corrections[name] = registry.build("correction", values, key=f"correction.{name}")
    geom = sim.plugins["geometry"]
    if geom.addon:
        raise ConfigError(f"geometry = {geom.name!r} is an add-on, not a tank; put it in scene.baffles and choose "
                          f"a tank: {', '.join(n for n in registry.names('geometry') if not registry.get('geometry', n).addon)}")
    sim.frame = str(cfg.get("frame", "inertial"))
    if sim.frame not in FRAMES:
        raise ConfigError(f"frame = {sim.frame!r} is not a frame; allowed: {', '.join(FRAMES)}")
    exc = sim.plugins["excitation"]
    if getattr(exc, "center_x", 0.0) < 0:  # roll axis on the tank centre line by default
        exc.center_x = geom.width / 2.0
    sim.dim = 2
    dx = sim.run_cfg["dx"]
    poly = geom.polygon()
    sim.plates = []
    for k, key, baffle in scene_list(sim, "baffles", "geometry", "baffle", lambda b: b.addon, "baffle"):
        plate = baffle.plate(poly, dx, key)
        plate.label = plate.label or f"baffle{k}"
        sim.plates.append(plate)
    depth = geom.height * sim.scene["fill_ratio"]
    width = sim.scene["column_width"] or geom.width
    if sim.scene["column_width"] > geom.width:
        raise ConfigError(f"scene.column_width = {sim.scene['column_width']} is wider than the tank; "
                          f"allowed: 0 <= scene.column_width <= geometry.width = {geom.width}")
    check_resolution(dx, depth, width)
    box = poly.max(axis=0) - poly.min(axis=0)
    particle_bytes = check_memory(dx, (depth + sim.scene["initial_wave_amplitude"] + dx) * width, float(box[0]),
                                  float(box[1]))
    check_initial_wave(sim, geom, dx, depth)
    kernel = sim.plugins["kernel"]
    h = kernel.h(dx)
    sim.period_x = float(geom.period_x)
    check_periodic(sim, dx, kernel.support * h)
    check_body_force(sim)
    check_relaxable(sim)
    check_full_supports(sim, geom)
    check_neighbour_grid(sim, poly, dx, kernel.support * h, particle_bytes)
    place_probes(sim, poly, h, depth)
    g = sim.scene["gravity"]
    wall_speed, moving = wall_peak_speed(sim, poly)
    v_gravity = math.sqrt(2.0 * max(g, 1e-12) * depth)
    v_ref = sim.fluid["v_max"] or max(v_gravity, wall_speed)
    c0 = sim.plugins["eos"].sound_speed(v_ref)
    set_by = c0_set_by(sim)
    if set_by == "eos.c0":
        c0_from = "eos.c0"
    else:
        if set_by == "fluid.v_max":
            where = "fluid.v_max"
        elif wall_speed > v_gravity:
            where = f"the walls' peak speed ({moving})"
        else:
            where = f"sqrt(2 g h), h = {depth:.4g} m"
            if wall_speed:
                where += f"; the walls' peak speed {wall_speed:.3g} m/s"
        c0_from = f"{c0 / v_ref:g} x v_ref = {v_ref:.4g} m/s, from {where}"
    check_sound_speed(sim, c0, wall_speed, moving)
    rho0 = sim.fluid["rho0"]
    nu = sim.fluid["nu"]
    visc = sim.plugins["viscosity"]
    sim.derived = Derived(
        dx=dx, h=h, support=kernel.support * h, mass=rho0 * dx**sim.dim, rho0=rho0, c0=c0,
        b=sim.plugins["eos"].stiffness(rho0, c0), nu=nu, nu_eff=visc.kinematic(nu, c0, h), gravity=g,
        fluid_depth=depth, v_ref=v_ref, diffusion_density=sim.plugins["integrator"].diffusion_density,
        c0_from=c0_from,
    )
    check_step_count(sim)
    check_start_in_band(sim)
    listed = [v for _, _, v in scene_list(sim, "validation", "validation", "", lambda v: True, "")]
    reasons = [(v, v.skip_reason(sim)) for v in listed]
    sim.validations = [v for v, why in reasons if not why]
    sim.validations_skipped = {v.name: why for v, why in reasons if why}


def wall_peak_speed(sim: "Simulation", poly: np.ndarray) -> tuple[float, str]:
    """The largest speed a wall reaches (m/s) and what moves it: the excitation's, |theta_dot|max R +
    |d_dot|max with R the largest distance from the roll axis to the tank's corners (every wall and
    baffle lies inside them), or a wall sliding along itself (geometry.lid_speed, a Couette wall)."""
    exc, geom = sim.plugins["excitation"], sim.plugins["geometry"]
    speeds = [(0.0, "")]
    if exc.moves:
        theta_rate, shift_rate = exc.peak_rates()
        reach = float(np.hypot(*(poly - np.asarray(exc.axis())).T).max())
        speeds.append((theta_rate * reach + shift_rate, f"excitation {exc.name!r} moves a wall"))
    if geom.sliding_wall_speed:
        speeds.append((abs(float(geom.sliding_wall_speed)), f"geometry {geom.name!r} slides a wall"))
    return max(speeds)


# c0 at least this many times the walls' peak speed (wall Mach number 1/3 at most): the bound that
# eos.c0_factor >= 3 sets between c0 and the scene's largest expected speed
MIN_SOUND_TO_WALL_SPEED = 3.0


def c0_set_by(sim: "Simulation") -> str:
    """Which key sets c0: 'eos.c0' (given), 'fluid.v_max' (c0_factor x the given largest speed) or
    'derived' (the eos's c0 from v_ref = max(sqrt(2 g h), the walls' peak speed)); the messages that
    name a key to raise (:func:`check_sound_speed`, :func:`check_start_in_band`) and explain's c0 read it."""
    if sim.plugins["eos"].p.get("c0", 0.0) > 0:
        return "eos.c0"
    return "fluid.v_max" if sim.fluid["v_max"] > 0 else "derived"


def check_sound_speed(sim: "Simulation", c0: float, wall_speed: float, moving: str) -> None:
    """c0 must be at least MIN_SOUND_TO_WALL_SPEED times the walls' peak speed: a wall near the sound
    speed compresses the weakly compressible fluid far beyond its 1 % (a density change of about Mach^2,
    Monaghan 1994). A derived c0 always is (v_ref is at least the walls' peak speed); an explicit
    ``eos.c0`` or ``fluid.v_max`` can fall short, e.g. when a sweep raises the excitation's frequency."""
    need = MIN_SOUND_TO_WALL_SPEED * wall_speed
    if c0 >= need:
        return
    eos = sim.plugins["eos"]
    why = (f"{moving} at up to {wall_speed:.4g} m/s, and c0 = {c0:.4g} m/s is less than "
           f"{MIN_SOUND_TO_WALL_SPEED:g} times that")
    set_by = c0_set_by(sim)
    if set_by == "eos.c0":
        raise ConfigError(f"eos.c0 = {eos.p['c0']} is too slow: {why}; allowed: eos.c0 >= {need:.4g}, "
                          f"or eos.c0 = 0 to derive it")
    if set_by == "derived":
        raise ConfigError(f"eos = {eos.name!r} gives too slow a sound speed: {why}; allowed: an eos whose c0 "
                          f"is at least {need:.4g} m/s here")
    factor = c0 / sim.fluid["v_max"]
    raise ConfigError(f"fluid.v_max = {sim.fluid['v_max']} is too slow: {why}; allowed: fluid.v_max >= "
                      f"{need / factor:.4g} (with eos.c0_factor = {factor:g}), or fluid.v_max = 0 to derive it")


def swept_box(sim: "Simulation", xy: np.ndarray, margin: float) -> tuple[np.ndarray, np.ndarray]:
    """(lo, hi) corners of the box that holds the points ``xy`` (tank coordinates) at every pose the
    excitation gives them (its angle range sampled at 9 angles, its largest translation along each axis), ``margin``
    round it, room above an open top, and exactly one period in x for a periodic geometry: the
    neighbour grid's domain."""
    exc, geom = sim.plugins["excitation"], sim.plugins["geometry"]
    pts = [xy]
    if exc.max_angle() > 0:
        ox, oy = exc.axis()
        for a in np.linspace(-exc.max_angle(), exc.max_angle(), 9):
            c, s = math.cos(a), math.sin(a)
            pts.append(np.stack([ox + c * (xy[:, 0] - ox) - s * (xy[:, 1] - oy),
                                 oy + s * (xy[:, 0] - ox) + c * (xy[:, 1] - oy)], axis=1))
    allp = np.concatenate(pts)
    reach = np.asarray(exc.reach())
    lo = allp.min(axis=0) - reach - margin
    hi = allp.max(axis=0) + reach + margin
    if geom.open_edges() and not sim.period_x > 0:  # a periodic geometry's open edges are its seams
        hi[1] += geom.height
    if sim.period_x > 0:  # the box spans exactly one period in x
        x0 = float(geom.polygon()[:, 0].min())
        lo[0], hi[0] = x0, x0 + sim.period_x
    return lo, hi


GRID_BYTES_PER_CELL = 8  # the neighbour grid's int32 counts and cell starts (sphframe/neighbours.py)


def check_neighbour_grid(sim: "Simulation", poly: np.ndarray, dx: float, support: float, particle_bytes: float,
                         available: float | None = None) -> None:
    """The neighbour grid covers every pose of the tank (:func:`swept_box`) in cells of support /
    CELL_REACH: a roll about a far axis or a large translation sweeps a box whose cells need not fit
    beside the particles (an axis 1e30 m away: a ValueError from numpy). Stop before any particle is
    laid, with the box, the cells and the memory."""
    from sphframe.neighbours import CELL_REACH
    from sphframe.schema import available_memory_bytes, gigabytes

    available = available_memory_bytes() if available is None else available
    if available is None:
        return
    cell = support / CELL_REACH
    with np.errstate(over="ignore"):  # a box of infinite side has inf cells
        lo, hi = swept_box(sim, poly, 2 * support + WALL_LAYERS_BOUND * dx)
        size = hi - lo
        cells = float(np.prod(np.ceil(size / cell)))
    room = available - particle_bytes  # the particles' estimate (schema.check_memory)
    need = cells * float(GRID_BYTES_PER_CELL)
    if need <= room:
        return
    exc = sim.plugins["excitation"]
    fits = max(room, 0.0) / GRID_BYTES_PER_CELL * cell * cell
    travel = max(exc.reach())
    motion = ([f"angles up to {exc.max_angle():g} rad about ({exc.axis()[0]:.4g}, {exc.axis()[1]:.4g}) m"]
              if exc.max_angle() > 0 else []) + ([f"translations up to {travel:.4g} m"] if travel > 0 else [])
    raise ConfigError(
        f"excitation {exc.name!r} sweeps the tank over a {size[0]:.4g} m x {size[1]:.4g} m box ({', '.join(motion)}), "
        f"and the neighbour grid over it needs {cells:.3g} cells of {cell:.3g} m, "
        f"{gigabytes(need)}, with {gigabytes(max(room, 0.0))} left beside the particles; allowed: a sweep whose box "
        f"is at most about {fits:.3g} m^2 at run.dx = {dx} (a roll axis nearer the tank, a smaller amplitude), "
        f"or a coarser run.dx"
    )


# the most steps a run may need: the clock t += dt then loses at most 1e12 x 2^-53 = 1.1e-4 of t_end to
# rounding, and 1e12 steps of 1 000 particles take 1e8 s at 10 million particle-steps per second
MAX_STEPS = 1e12


def check_step_count(sim: "Simulation") -> None:
    """The run must end in at most MAX_STEPS steps of the largest step it can take (the least of
    Integrator.step_limits, named in the message): a dt_max of 1e-30 s, or a c0 of 1e30 m/s set by a
    wall's speed, never ends, and the clock stops advancing once t + dt rounds to t."""
    d, t_end = sim.derived, sim.run_cfg["t_end"]
    limits = sim.plugins["integrator"].step_limits(d.h, d.c0, d.nu_eff)
    if not limits:
        return
    binding = min(limits, key=limits.get)
    step = limits[binding]
    if t_end / step <= MAX_STEPS:
        return
    raise ConfigError(
        f"run.t_end = {t_end} takes at least {t_end / step:.3g} steps of at most {step:.3g} s, set by {binding}; "
        f"allowed: at most {MAX_STEPS:.0e} steps, a largest step of at least {t_end / MAX_STEPS:.3g} s here"
    )


def check_start_in_band(sim: "Simulation") -> None:
    """The water at rest must start inside the stability guard's density band: the hydrostatic start
    (Simulation._hydrostatic) inverts the Tait EOS for p = rho0 g H at the deepest point, H the depth
    plus an initial wave's crest, so rho/rho0 = (1 + rho0 g H / B)^(1/gamma) there. A c0 too low for
    the depth (eos.c0 = 1 m/s for 0.2 m of water: 1.46 rho0) or a band too narrow for the c0 (a
    derived c0 at eos.c0_factor = 3 starts 4.8 % compressed) would stop the run in its initial state."""
    band, d = sim.run_cfg["guard_density_band"], sim.derived
    if sim.run_cfg["guard_every"] == 0 or d.gravity == 0:
        return
    gamma = float(sim.plugins["eos"].p.get("gamma", 7.0))
    head = d.fluid_depth + sim.scene["initial_wave_amplitude"]
    ratio = (1.0 + d.rho0 * d.gravity * head / d.b) ** (1.0 / gamma)
    if ratio - 1.0 <= band:
        return
    need = math.sqrt(gamma * d.gravity * head / math.expm1(gamma * math.log1p(band)))  # B = rho0 c0^2 / gamma
    eos = sim.plugins["eos"]
    set_by = c0_set_by(sim)
    if set_by == "eos.c0":
        source, key = f"eos.c0 = {eos.p['c0']}", "eos.c0"
    elif set_by == "fluid.v_max":
        source, key = f"fluid.v_max = {sim.fluid['v_max']} times eos.c0_factor", "fluid.v_max"
    else:
        source, key = f"eos.c0_factor = {eos.p.get('c0_factor')} times the largest expected speed", "eos.c0_factor"
    raise ConfigError(
        f"run.guard_density_band = {band}: the water at rest starts outside it. With c0 = {d.c0:.4g} m/s "
        f"({source}) the hydrostatic start compresses it to {ratio:.4g} rho0 under {head:.4g} m of water; "
        f"allowed: c0 >= {need:.4g} m/s here (raise {key}), or run.guard_density_band >= {ratio - 1.0:.3g}"
    )


def check_periodic(sim: "Simulation", dx: float, support: float) -> None:
    """A geometry periodic in x: dx divides the period, which holds 3 kernel supports; no excitation
    moves the walls (a wall may only slide along x) and no probe samples across the seam (the probes
    search is not periodic). A sliding wall whose particles travel needs the period to slide through (a
    lid that moves along itself in place, rectangular_tank's lid_speed, does not)."""
    geom = sim.plugins["geometry"]
    if sim.period_x <= 0:
        if geom.sliding_wall_speed > 0 and geom.sliding_walls_move:
            raise ConfigError(f"geometry {geom.name!r} has a wall sliding at {geom.sliding_wall_speed:g} m/s but is "
                              f"not periodic in x; allowed: a sliding wall in a geometry periodic in x "
                              f"(geometry=periodic_channel)")
        return
    if sim.scene["tank_loads"]:
        raise ConfigError(f"scene.tank_loads = true in geometry {geom.name!r}, which is periodic in x and has no "
                          f"tank to load; allowed: scene.tank_loads = false")
    geom.check_dx(dx)
    if sim.period_x < 3 * support * (1.0 - 1e-12):
        raise ConfigError(f"geometry.length = {sim.period_x:g} is shorter than 3 kernel supports "
                          f"(3 x {support:.4g} m) at run.dx = {dx:g}; allowed: geometry.length >= {3 * support:.4g} m "
                          f"or a smaller run.dx")
    exc = sim.plugins["excitation"]
    if exc.moves:
        raise ConfigError(f"excitation = {exc.name!r} moves the walls of geometry {geom.name!r}, which is periodic "
                          f"in x; allowed: excitation = none")
    for block in ("probes", "gauges", "baffles"):
        if sim.scene[block]:
            raise ConfigError(f"scene.{block} = {sim.scene[block]} in geometry {geom.name!r}, which is periodic "
                              f"in x; allowed: scene.{block} = []")


def free_surface(scene: dict[str, Any], geometry: dict[str, Any]) -> str:
    """Why the water of a config's ``scene`` and ``geometry`` blocks has a free surface ('' when it
    fills a closed tank). Reads the config alone, so the accuracy study asks it without a build."""
    reasons = [(f"scene.fill_ratio = {scene['fill_ratio']}", scene["fill_ratio"] < 1.0),
               (f"scene.column_width = {scene['column_width']}", scene["column_width"] > 0),
               (f"scene.initial_wave_amplitude = {scene['initial_wave_amplitude']}", scene["initial_wave_amplitude"] > 0),
               ("geometry.open_top = true", bool(geometry.get("open_top", False)))]
    return " and ".join(text for text, holds in reasons if holds)


def check_full_supports(sim: "Simulation", geom: registry.Plugin) -> None:
    """A correction that needs every support full (the summation density) is refused with a free surface."""
    for name, corr in sim.corrections.items():
        if getattr(corr, "needs_full_supports", False):
            surface = free_surface(sim.scene, geom.p)
            if surface:
                raise ConfigError(f"correction {name!r} with {surface}: the water has a free surface, where the "
                                  f"summation density reads low; allowed: {name!r} in a tank the water fills "
                                  f"(scene.fill_ratio = 1, no column or wave, a lid), or correction 'mls' or "
                                  f"'shepard' for a free surface")


def check_body_force(sim: "Simulation") -> None:
    """scene.body_force_x acts in a tank at rest only (the tank-frame stage carries no extra force)."""
    exc = sim.plugins["excitation"]
    if sim.scene["body_force_x"] != 0 and exc.moves:
        raise ConfigError(f"scene.body_force_x = {sim.scene['body_force_x']} with excitation {exc.name!r}, "
                          f"which moves the tank; allowed: scene.body_force_x = 0 when the tank moves")


def check_initial_wave(sim: "Simulation", geom: registry.Plugin, dx: float, depth: float) -> None:
    """The initial wave must leave water over the whole floor (trough >= MIN_CELLS_DEPTH dx deep) and
    stay below the lid (crest at least dx under a closed top); it needs the whole width filled."""
    from sphframe.schema import MIN_CELLS_DEPTH

    a = sim.scene["initial_wave_amplitude"]
    if a <= 0:
        return
    key = "scene.initial_wave_amplitude"
    if sim.scene["column_width"] > 0:
        raise ConfigError(f"{key} = {a} needs the whole tank filled, but scene.column_width = "
                          f"{sim.scene['column_width']}; allowed: scene.column_width = 0 with a wave")
    trough = depth - MIN_CELLS_DEPTH * dx
    if a > trough:
        raise ConfigError(f"{key} = {a} leaves the trough with less than {MIN_CELLS_DEPTH} particles of water "
                          f"(depth {depth:.4g} m, run.dx = {dx}); allowed: 0 <= {key} <= {trough:.4g} m")
    lid = geom.height - depth - dx
    if not geom.open_edges() and a > lid:
        raise ConfigError(f"{key} = {a} puts the crest within dx of the lid (tank height {geom.height:.4g} m, "
                          f"depth {depth:.4g} m); allowed: 0 <= {key} <= {lid:.4g} m")


def scene_list(sim: "Simulation", block: str, kind: str, default: str, accept: Callable[[Any], bool],
               allowed: str) -> list[tuple[int, str, registry.Plugin]]:
    """Build the plugins listed in ``scene.<block>`` (name defaults to ``default``), each checked by
    ``accept``; returns (index, config key, plugin)."""
    out = []
    for k, entry in enumerate(sim.scene[block]):
        key = f"scene.{block}[{k}]"
        if not isinstance(entry, (str, Mapping)):
            raise ConfigError(f"{key} = {entry!r} is not an entry of scene.{block}; allowed: a {kind} name, or a "
                              f"mapping of its parameters with its name (default {default!r})")
        entry = {"name": entry} if isinstance(entry, str) else dict(entry)
        entry.setdefault("name", default)
        plugin = registry.build(kind, entry, key=key)
        if not accept(plugin):
            raise ConfigError(f"{key}.name = {plugin.name!r} does not belong in scene.{block}; allowed: {allowed}")
        out.append((k, key, plugin))
    return out


def place_probes(sim: "Simulation", poly: np.ndarray, h: float, depth: float) -> None:
    """Pressure probes and wave gauges in tank coordinates, each checked to lie in the fluid domain."""
    from sphframe.lattice import inside_rectangles, signed_distance_inside

    lo, hi = poly.min(axis=0), poly.max(axis=0)
    sim.probe_cfgs, sim.probe_xy = [], []
    for _, key, probe in scene_list(sim, "probes", "probe", "pressure", lambda q: q.name == "pressure",
                                    "pressure (wave gauges go in scene.gauges)"):
        if probe.p["wall"] and not 0.0 < probe.p["height"] < hi[1] - lo[1]:
            raise ConfigError(f"{key}.height = {probe.p['height']} is not on the {probe.p['wall']} wall; "
                              f"allowed: 0 < {key}.height < {hi[1] - lo[1]:.4g} (the tank height)")
        xy = np.array(probe.point(poly, h))
        if signed_distance_inside(poly, xy[None, :])[0] < 0:
            raise ConfigError(f"{key} at ({xy[0]:.4g}, {xy[1]:.4g}) is outside the tank; "
                              f"allowed: points inside the tank, {lo[0]} <= x <= {hi[0]}, {lo[1]} <= y <= {hi[1]}")
        for plate in sim.plates:
            if inside_rectangles(xy[None, :], [plate.rect], 0.0)[0]:
                raise ConfigError(f"{key} at ({xy[0]:.4g}, {xy[1]:.4g}) is inside {plate.label}, "
                                  f"x {plate.rect[0]:.4g}..{plate.rect[2]:.4g}, y {plate.rect[1]:.4g}..{plate.rect[3]:.4g}; "
                                  f"allowed: points in the fluid region")
        sim.probe_cfgs.append(probe)
        sim.probe_xy.append(xy)
    sim.gauge_cfgs, sim.gauge_x = [], []
    for _, key, gauge in scene_list(sim, "gauges", "probe", "wave_gauge", lambda q: q.name == "wave_gauge",
                                    "wave_gauge"):
        gx = gauge.line_x(poly, depth)
        if not lo[0] < gx < hi[0]:
            raise ConfigError(f"{key}.distance = {gauge.p['distance']} puts the gauge outside the tank; "
                              f"allowed: 0 < {key}.distance < {hi[0] - lo[0]:.4g}")
        sim.gauge_cfgs.append(gauge)
        sim.gauge_x.append(gx)
