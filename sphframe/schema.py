"""Validation of the composed configuration before any compute.

The plugin groups are checked against their plugins' declared parameters
(:mod:`sphframe.registry`); the scene, fluid and run blocks against the
declarations below. Every error names the key, the value and what is allowed.
"""
from __future__ import annotations

import math
import os
from typing import Any

from sphframe.registry import ConfigError, Param

SCENE_PARAMS = (
    Param("name", str, "scene", "scene name"),
    Param("dx", float, 0.02, "default particle spacing of the scene (m)", low=0.0, low_open=True),
    Param("t_end", float, 1.0, "default end time of the scene (s)", low=0.0, low_open=True),
    Param("fill_ratio", float, 0.5, "water depth h over tank height H", low=0.0, high=1.0, low_open=True),
    Param("column_width", float, 0.0, "width of a water column at the left wall (m); 0 fills the whole width", low=0.0),
    Param("initial_wave_amplitude", float, 0.0, "amplitude a (m) of the initial free surface d + a cos(k x), "
          "k = n pi / W (n = scene.initial_wave_mode, W the tank width), the water at rest; 0 starts flat", low=0.0),
    Param("initial_wave_mode", int, 1, "sloshing mode n of the initial surface: k = n pi / W (n = 1: the first "
          "mode, a crest at the left wall, a trough at the right)", low=1, high=16),
    Param("gravity", float, 9.81, "gravitational acceleration g (m/s^2), pointing down", low=0.0),
    Param("body_force_x", float, 0.0, "uniform body force per unit mass along x (m/s^2) on the fluid, e.g. the "
          "driving force of a periodic channel flow; 0 adds no term", low=-1e3, high=1e3),
    Param("output_dt", float, 0.05, "interval between output frames (s)", low=0.0, low_open=True),
    Param("probe_dt", float, 0.005, "interval between probe samples (s)", low=0.0, low_open=True),
    Param("probes", list, [], "pressure probes: list of {label, wall: left|right, height} or {label, x, y}"),
    Param("gauges", list, [], "wave gauges: list of {label, wall: left|right, distance}"),
    Param("tank_loads", bool, False, "sample the fluid's force and moment on the tank at the probe times "
          "(tank_force_x, tank_force_y, tank_moment)"),
    Param("baffles", list, [], "baffles: list of {x, height, thickness, mount: bottom|top, label}"),
    Param("validation", list, [], "error metrics computed after the run: list of {name: hydrostatic|surge_front|...}"),
    Param("description", str, "", "one line about the scene"),
)

FLUID_PARAMS = (
    Param("rho0", float, 1000.0, "reference density rho0 (kg/m^3)", low=0.0, low_open=True),
    Param("nu", float, 1e-6, "kinematic viscosity nu (m^2/s)", low=0.0),
    Param("v_max", float, 0.0, "largest expected speed (m/s) for c0; 0 derives the larger of sqrt(2 g h_fluid) and the walls' peak speed", low=0.0),
)

RUN_PARAMS = (
    Param("dx", float, 0.02, "particle spacing of this run (m)", low=0.0, low_open=True),
    Param("t_end", float, 1.0, "end time of this run (s)", low=0.0, low_open=True),
    Param("output_dt", float, 0.05, "interval between output frames (s)", low=0.0, low_open=True),
    Param("probe_dt", float, 0.005, "interval between probe samples (s)", low=0.0, low_open=True),
    Param("threads", int, 0, "numba threads; 0 uses $SPHFRAME_THREADS if set, else every core", low=0),
    Param("progress", bool, True, "print progress (simulated time, steps/s, time left)"),
    Param("progress_every", float, 5.0, "seconds of wall time between progress lines", low=0.0, low_open=True),
    Param("max_steps", int, 0, "stop after this many steps; 0 means no limit", low=0),
    Param("output", bool, True, "write DIR/sim.nc"),
    Param("overwrite", bool, False, "replace a result already in DIR/sim.nc (without it such a folder is "
          "refused before any compute)"),
    Param("checkpoint_every", int, 10, "write DIR/checkpoint.npz every N output frames (0: never); "
          "sphframe resume DIR continues from it", low=0),
    Param("neighbour_list", bool, True, "reuse the pairs found by a fluid-only pass earlier in the step "
          "(the KGC matrix) in the force pass instead of scanning the cells again"),
    Param("pairs_once", bool, True, "the force pass evaluates each pair once, for both particles, where "
          "every term allows it (sphframe/pairs_once.py); false: each pair from both sides, equal to rounding"),
    Param("relax_time", float, 0.0, "relaxed start: before t = 0, run the step this long (s) with the tank held "
          "still and the fluid's velocity damped (e-folding time run.relax_time / 5), then start the clock from "
          "the settled particles at the start's velocity (sphframe/relax.py); 0: start from the lattice", low=0.0),
    Param("guard_every", int, 20, "stability guard: check the fluid every N steps; 0 turns it off", low=0),
    Param("guard_density_band", float, 0.3, "stability guard: largest allowed |rho/rho0 - 1|",
          low=0.0, high=1.0, low_open=True),
    Param("guard_energy_tolerance", float, 0.001, "stability guard: largest allowed growth of the fluid's energy "
          "beyond its initial value plus the work of gravity and the excitation plus the energy its start "
          "stored (elastic, a repulsive wall's potential), over M (g d + v_ref^2), on top of the allowances of the "
          "plugins that act outside that balance (each plugin's is listed by `sphframe plugins`) (0: not checked)", low=0.0),
)

MIN_CELLS_DEPTH = 4
MIN_CELLS_WIDTH = 8


def check_block(values: dict[str, Any] | None, params: tuple[Param, ...], prefix: str) -> dict[str, Any]:
    """Validate one block of plain parameters; unknown keys are errors."""
    values = dict(values or {})
    declared = {p.name for p in params}
    for key in values:
        if key not in declared:
            raise ConfigError(f"{prefix}.{key} is not a known key; allowed: {', '.join(sorted(declared))}")
    out = {}
    for p in params:
        v = values.get(p.name, p.default)
        out[p.name] = p.check(v, f"{prefix}.{p.name}")
    return out


def check_resolution(dx: float, depth: float, width: float) -> None:
    """dx must resolve the water depth and the tank width by a few particles."""
    if depth / dx < MIN_CELLS_DEPTH - 1e-9:
        raise ConfigError(
            f"run.dx = {dx} is too coarse: the water depth {depth:.4g} m gives {depth / dx:.1f} particles; "
            f"allowed: run.dx <= {depth / MIN_CELLS_DEPTH:.4g} m (at least {MIN_CELLS_DEPTH} particles over the depth)"
        )
    if width / dx < MIN_CELLS_WIDTH - 1e-9:
        raise ConfigError(
            f"run.dx = {dx} is too coarse: the tank width {width:.4g} m gives {width / dx:.1f} particles; "
            f"allowed: run.dx <= {width / MIN_CELLS_WIDTH:.4g} m"
        )


# Memory a run needs, from sphframe-bench --scaling (docs/speed.md: 806-934 B held per particle from 10k to
# 1M particles) and the set-up's lattice over the tank's bounding box (57-131 B per lattice point, measured
# in session 31 on case 1 and the dam break); each rounded up.
BYTES_PER_PARTICLE = 1000.0
BYTES_PER_LATTICE_POINT = 150.0
WALL_LAYERS_BOUND = 4


def available_memory_bytes() -> float | None:
    """Memory a run may take: MemAvailable of /proc/meminfo, or a cgroup (v2) memory limit where that is
    smaller (the limit itself, not the limit less what the group holds now, part of which is page cache
    the kernel gives back); None where neither can be read (no check then)."""
    found = []
    try:
        with open("/proc/meminfo") as f:
            for line in f:
                if line.startswith("MemAvailable:"):
                    found.append(float(line.split()[1]) * 1024.0)
    except OSError:
        pass
    try:
        with open("/sys/fs/cgroup/memory.max") as f:
            limit = f.read().strip()
        if limit.isdigit():
            found.append(float(limit))
    except OSError:
        pass
    return min(found) if found else None


def memory_estimate(dx: float, fluid_area: float, box_width: float, box_height: float) -> tuple[float, float]:
    """(particles, bytes) a run at spacing ``dx`` needs, from above: the fluid region fluid_area / dx^2
    plus WALL_LAYERS_BOUND wall layers round the tank's bounding box, at BYTES_PER_PARTICLE each, plus the
    set-up's lattice of (box_width / dx) x (box_height / dx) points at BYTES_PER_LATTICE_POINT."""
    particles = fluid_area / dx / dx + WALL_LAYERS_BOUND * 2.0 * (box_width + box_height) / dx  # dx**2 underflows below 1e-162
    return particles, particles * BYTES_PER_PARTICLE + box_width * box_height / dx / dx * BYTES_PER_LATTICE_POINT


def gigabytes(n: float) -> str:
    """``n`` bytes as '24.8 GB', '1 460 GB' or, from a million GB, '4.6e+34 GB'."""
    gb = n / 1e9
    if 1000 <= gb < 1e6:
        return f"{gb:,.0f} GB".replace(",", " ")
    return f"{gb:.3g} GB"


def two_digits_up(x: float) -> float:
    """``x`` > 0 rounded up to two significant digits (a bound a message allows: 7.63e-05 -> 7.7e-05)."""
    scale = 10.0 ** (1 - math.floor(math.log10(x)))
    return math.ceil(x * scale) / scale


def check_memory(dx: float, fluid_area: float, box_width: float, box_height: float,
                 available: float | None = None) -> float:
    """dx must not be so fine that the run cannot fit in memory: stop before any particle is laid, with
    the estimate, the memory available and the finest dx that fits (memory_estimate). Returns the
    estimate's bytes (0 where the memory available cannot be read: no check)."""
    available = available_memory_bytes() if available is None else available
    if available is None:
        return 0.0
    particles, need = memory_estimate(dx, fluid_area, box_width, box_height)
    if need <= available:
        return need
    # finest dx that fits: a / dx^2 + b / dx = available, a quadratic in 1/dx, solved in the form that
    # neither cancels (-b + sqrt(b^2 + 4 a c) is 0 in floating point for a tank 1e30 m wide) nor overflows
    a = fluid_area * BYTES_PER_PARTICLE + box_width * box_height * BYTES_PER_LATTICE_POINT
    b = WALL_LAYERS_BOUND * 2.0 * (box_width + box_height) * BYTES_PER_PARTICLE
    finest = (b + math.hypot(b, 2.0 * math.sqrt(a) * math.sqrt(available))) / (2.0 * available)
    finest = two_digits_up(finest)
    raise ConfigError(
        f"run.dx = {dx} is too fine for this machine's memory: a {box_width:.4g} m x {box_height:.4g} m tank at "
        f"this dx needs about {particles:.2g} particles and {gigabytes(need)}, with {gigabytes(available)} "
        f"available; allowed: run.dx >= {finest:.2g} m here"
    )


def check_output_dir(path: str, key: str = "hydra.run.dir") -> None:
    """The run folder (or the sweep folder, ``key``) must be writable before any compute."""
    probe = path
    while probe and not os.path.exists(probe):
        probe = os.path.dirname(probe)
    if probe and not os.path.isdir(probe):
        raise ConfigError(f"{key} = {path!r} lies under the file {probe!r}, not a folder; "
                          f"allowed: a folder you can write to")
    if probe and not os.access(probe, os.W_OK):
        raise ConfigError(f"{key} = {path!r} is not writable; allowed: a folder you can write to")


def least_frames(t_end: float, output_dt: float, largest_step: float) -> int:
    """The fewest frames a run writes: one at t = 0 and one at the first step at or past each output time
    k output_dt <= t_end, N = floor(t_end / output_dt) of them; a step no longer than ``largest_step``
    spans at most floor(largest_step / output_dt) + 1 of those times and writes one frame for them."""
    times = math.floor(t_end / output_dt)
    per_step = math.floor(largest_step / output_dt) + 1 if math.isfinite(largest_step) else times
    return 1 + math.ceil(times / max(per_step, 1))


def check_output_fits(t_end: float, output_dt: float, largest_step: float, particles: int, frame_bytes: int,
                      path: str, room: float) -> None:
    """The frames a run writes at the least (:func:`least_frames`, ``frame_bytes`` each) must fit the
    ``room`` on the output's disk (sphframe.output.disk_room): a run.output_dt far too fine stops before
    any compute, not when the disk is full hours in (the writer's own check then keeps what was
    written, sphframe/output.py)."""
    frames = least_frames(t_end, output_dt, largest_step)
    need = frames * float(frame_bytes)
    if need <= room:
        return
    fit = math.floor(room / frame_bytes) - 1  # output times that fit beside the frame at t = 0
    if fit < 1 or least_frames(t_end, t_end / fit, largest_step) * frame_bytes > room:
        allowed = "free space for at least two frames on that disk, or run.output=false"
    else:
        allowed = f"run.output_dt >= {two_digits_up(t_end / fit):.2g} s here, or run.output=false"
    counts = f"{frames:,} frames of {particles:,} particles".replace(",", " ")
    raise ConfigError(
        f"run.output_dt = {output_dt} writes at least {counts} to {t_end:g} s, {gigabytes(need)} in sim.nc, "
        f"with {gigabytes(room)} free for it in {path}; allowed: {allowed}"
    )
