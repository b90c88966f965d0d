"""Run one simulation from a resolved config into a folder: build, stream sim.nc, save the costs."""
from __future__ import annotations

import json
import os
import sys
from typing import Any, Callable

import numpy as np
import yaml

from sphframe import checkpoint, provenance
from sphframe.output import (ENERGY_SERIES, FRAME_BYTES_PER_PARTICLE, LOAD_SERIES, NetCDFWriter, append_attrs,
                              disk_room)
from sphframe.relax import RELAX_E_FOLDS
from sphframe.run_folder import SIM_FILE, FolderLock, check_no_result
from sphframe.schema import check_output_dir, check_output_fits
from sphframe.simulation import Simulation
from sphframe.threads import set_threads


def layout_attrs(sim: Simulation) -> dict[str, Any]:
    """Attributes describing the frame and the motion, for analysis and plotting."""
    exc = sim.plugins["excitation"]
    ox, oy = exc.axis()
    return {"frame": sim.frame, "axis_x": float(ox), "axis_y": float(oy), "excitation": exc.name,
            "excitation_period": float(exc.p.get("period", 0.0)) if exc.moves else 0.0,
            "geometry": sim.plugins["geometry"].name,
            "geometry_label": str(sim.plugins["geometry"].p.get("label", ""))}


def write_layout(writer: NetCDFWriter, sim: Simulation) -> None:
    """Tank outline, baffles, probe and gauge positions (tank coordinates)."""
    poly = sim.plugins["geometry"].polygon()
    writer.write_geometry("wall_x", ("wall_vertex",), poly[:, 0], "m", "inner wall line x (tank coordinates)")
    writer.write_geometry("wall_y", ("wall_vertex",), poly[:, 1], "m", "inner wall line y (tank coordinates)")
    if sim.plates:
        bx = np.array([[r[0], r[2], r[2], r[0]] for r in (pl.rect for pl in sim.plates)])
        by = np.array([[r[1], r[1], r[3], r[3]] for r in (pl.rect for pl in sim.plates)])
        writer.write_geometry("baffle_x", ("baffle", "corner"), bx, "m", "baffle corners x (tank coordinates)")
        writer.write_geometry("baffle_y", ("baffle", "corner"), by, "m", "baffle corners y (tank coordinates)")
    pr = sim.probes
    if pr is not None and pr.names:
        writer.write_geometry("probe_x", ("probe",), pr.x_tank, "m", "probe sampling point x (tank coordinates)")
        writer.write_geometry("probe_y", ("probe",), pr.y_tank, "m", "probe sampling point y (tank coordinates)")
    if pr is not None and pr.gauge_names:
        writer.write_geometry("gauge_x", ("gauge",), pr.gauge_x, "m", "wave gauge line x (tank coordinates)")


def finish_output(writer: NetCDFWriter, sim: Simulation, status: str, log: Callable[[str], None]) -> None:
    """Status, stage times and costs into sim.nc, then close it; a failure here is reported, not raised
    over the error that ended the run."""
    try:
        writer.set_attrs({"status": status})
        c = getattr(sim, "cost", None)
        if c is not None:
            stages = list(c["stage_seconds"])
            writer.write_summary("stage_seconds", "stage", stages, [c["stage_seconds"][s] for s in stages],
                                 "s", "wall time spent in each graph stage")
            writer.set_attrs({
                "cost_steps": int(c["steps"]), "cost_seconds": float(c["seconds"]),
                "cost_compile_seconds": float(c["compile_seconds"]),
                "cost_particle_steps_per_s": float(c["particle_steps_per_s"]),
                "cost_total_seconds": float(c["seconds"] + c["compile_seconds"]),
            })
    except (OSError, RuntimeError) as err:
        log(f"sphframe: could not record the status and costs in {writer.path}: {err}")
    finally:
        try:
            writer.close()
        except (OSError, RuntimeError) as err:
            log(f"sphframe: closing {writer.path} failed: {err}")


def run(cfg: dict[str, Any], out_dir: str, log: Callable[[str], None] | None = None,
        resume: bool = False, attrs: dict[str, Any] | None = None, replace_unfinished: bool = False) -> Simulation:
    """Build and run ``cfg``, writing ``out_dir/sim.nc``. Config errors are raised before any compute,
    among them a folder that another run is writing or whose sim.nc holds a result
    (:mod:`sphframe.run_folder`; ``run.overwrite=true`` replaces it).
    ``resume``: continue the run in ``out_dir`` from its checkpoint instead of starting afresh.
    ``attrs``: extra global attributes of sim.nc (the command line's overrides, for a sweep member).
    ``replace_unfinished``: replace a sim.nc that is not complete (sweep and study members)."""
    log = log or (lambda s: print(s, file=sys.stderr, flush=True))
    check_output_dir(out_dir)
    sim = Simulation.build(cfg)
    if sim.run_cfg["output"] and not resume:
        d = sim.derived
        check_output_fits(sim.run_cfg["t_end"], sim.run_cfg["output_dt"],
                          sim.plugins["integrator"].largest_step(d.h, d.c0, d.nu_eff), sim.state.n,
                          sim.state.n * FRAME_BYTES_PER_PARTICLE, out_dir, disk_room(out_dir)[0])
    if not (sim.run_cfg["output"] or resume):
        return _run_built(sim, cfg, out_dir, log, resume, attrs)
    with FolderLock(out_dir):
        if not resume:
            check_no_result(out_dir, sim.run_cfg["overwrite"], replace_unfinished)
        return _run_built(sim, cfg, out_dir, log, resume, attrs)


def _run_built(sim: Simulation, cfg: dict[str, Any], out_dir: str, log: Callable[[str], None], resume: bool,
               attrs: dict[str, Any] | None) -> Simulation:
    """:func:`run` once ``cfg`` is built into ``sim`` and the folder is this run's."""
    threads = set_threads(sim.run_cfg["threads"])
    ckpt = os.path.join(out_dir, checkpoint.CHECKPOINT_FILE)
    writer = None
    if resume:
        frames, samples = checkpoint.counters(ckpt)
        writer = NetCDFWriter.reopen(os.path.join(out_dir, SIM_FILE), frames, samples)
        writer.set_attrs({"status": "running", "resumed_at_frame": frames})
        sim.output_path = writer.path
    elif sim.run_cfg["output"]:
        os.makedirs(out_dir, exist_ok=True)
        extra = attrs or {}
        attrs = {
            "title": f"sphframe run of scene {sim.scene['name']}",
            "config": yaml.safe_dump(cfg, sort_keys=False),
            "scene": sim.scene["name"],
            "method": str((cfg.get("method") or {}).get("name", "")),
            "particles_fluid": sim.state.n_fluid,
            "particles_wall": sim.n_wall,
            "numba_threads": threads,
            "Conventions": "CF-1.8",
            "status": "running",
            "validation_left_out": "; ".join(f"{k}: {v}" for k, v in sim.validations_skipped.items()),
        }
        attrs.update(provenance.attrs())
        attrs.update(sim.derived.as_attrs())
        attrs.update(layout_attrs(sim))
        attrs.update(extra)
        names = sim.probes.names if sim.probes is not None else []
        gauges = sim.probes.gauge_names if sim.probes is not None else []
        energy = sim.guard is not None and sim.guard.energy is not None
        writer = NetCDFWriter(os.path.join(out_dir, SIM_FILE), sim.state.by_pid("kind"), names, attrs, gauges,
                              ENERGY_SERIES if energy else None, LOAD_SERIES if sim.loads is not None else None)
        sim.output_path = writer.path
        write_layout(writer, sim)
    if writer is not None:
        def write_frame(s: Simulation) -> None:
            st = s.state
            th, _, ddx, ddy, _, _ = s.pose(st.t)
            budget = s.guard.energy if s.guard is not None else None
            series = None
            if budget is not None and writer.series_vars:
                budget.update()
                series = {"energy_kinetic": budget.kinetic, "energy_work": budget.work}
                if writer.frames == 0:  # the budget's constants, for K - K(0) - W - E_el(0) - E_wall(0)
                    writer.set_attrs({"energy_elastic_initial": budget.elastic0, "energy_wall_initial": budget.wall0,
                                      "energy_scale": budget.scale, "energy_tolerance": s.guard.energy_tolerance})
                    if s.guard.relaxed:
                        writer.set_attrs({"energy_wall_laid": budget.laid_wall})
            if writer.frames == 0 and s.relaxation:  # what the relaxed start did, kept when the run resumes
                writer.set_attrs({"cost_relax_steps": int(s.relaxation["relax_steps"]),
                                  "cost_relax_seconds": float(s.relaxation["relax_seconds"]),
                                  "relax_largest_displacement": float(s.relaxation["relax_moved"])})
            writer.write_frame(st.t, st.step, {k: st.by_pid(k) for k in ("x", "y", "u", "v", "p", "rho")},
                               (th, ddx, ddy), series)

        def write_probe(s: Simulation) -> None:
            loads = dict(zip(LOAD_SERIES, s.loads.values)) if s.loads is not None else None
            writer.write_probe(s.state.t, s.probes.out, s.probes.gauge_out, loads)

        def write_checkpoint(s: Simulation) -> None:
            writer.flush_samples()  # the file holds every sample the checkpoint counts
            checkpoint.save(s, ckpt, writer.frames, writer.samples)

        sim.on_output.append(write_frame)
        sim.on_probe.append(write_probe)
        sim.on_checkpoint.append(write_checkpoint)
    log(f"sphframe: scene {sim.scene['name']}, {sim.state.n_fluid} fluid + {sim.n_wall} wall particles, "
        f"dx = {sim.derived.dx:g} m, h = {sim.derived.h:.4g} m, c0 = {sim.derived.c0:.3g} m/s, "
        f"t_end = {sim.run_cfg['t_end']:g} s, {threads} threads")
    status = "running"
    try:
        cost = sim.run(log=log, resume=(lambda s: checkpoint.load(s, ckpt)) if resume else None)
        status = "complete"
    except Exception as err:
        status = f"stopped: {err}"
        raise
    finally:
        if writer is not None:
            finish_output(writer, sim, status, log)
    if status == "complete" and os.path.exists(ckpt):
        os.remove(ckpt)  # a complete run needs no checkpoint
    for name, why in sim.validations_skipped.items():
        log(f"sphframe: validation {name} left out: {why}")
    if writer is not None and sim.validations:
        sim.metrics = record_metrics(sim, writer.path, log)
        cost["errors"] = {m.name: m.value for m in sim.metrics}
    log(f"sphframe: done, {cost['steps']} steps in {cost['seconds']:.2f} s "
        f"({cost['particle_steps_per_s'] / 1e6:.2f} M particle-steps/s), first compile and set-up "
        f"{cost['compile_seconds']:.2f} s"
        + (f", relaxed start {cost['relax_steps']} steps in {cost['relax_seconds']:.2f} s (particles moved up to "
           f"{cost['relax_moved'] * 1e3:.3g} mm)" if "relax_steps" in cost else "")
        + f"; wrote {os.path.join(out_dir, SIM_FILE) if writer else 'nothing'}")
    if writer is not None or os.path.isdir(out_dir):  # run.output = false creates no folder of its own
        with open(os.path.join(out_dir, "cost.json"), "w") as fh:
            json.dump({k: v for k, v in cost.items()}, fh, indent=1, default=float)
    return sim


def record_metrics(sim: Simulation, path: str, log: Callable[[str], None]) -> list:
    """Evaluate the scene's validations on the finished ``path`` and store them as ``error_*`` attributes."""
    from plugins.validations import evaluate_all

    metrics = evaluate_all(sim.validations, path, sim)
    attrs: dict[str, Any] = {"error_metrics": " ".join(m.name for m in metrics)}
    for m in metrics:
        attrs[f"error_{m.name}"] = float(m.value)
        attrs[f"error_{m.name}_definition"] = m.definition
        attrs[f"error_{m.name}_reference"] = m.reference
        log(f"sphframe: error_{m.name} = {m.value:.4g} ({m.definition})")
    append_attrs(path, attrs)
    return metrics


def resume_run(out_dir: str, log: Callable[[str], None] | None = None) -> Simulation | None:
    """Continue the run in ``out_dir`` from its last checkpoint, with the config stored in its sim.nc.
    Returns None (and says so) when that run is already complete."""
    import netCDF4

    from sphframe.registry import ConfigError

    log = log or (lambda s: print(s, file=sys.stderr, flush=True))
    path = os.path.join(out_dir, SIM_FILE)
    try:
        with netCDF4.Dataset(path) as ds:
            cfg, status = yaml.safe_load(ds.getncattr("config")), str(ds.getncattr("status"))
    except (OSError, AttributeError) as err:
        raise ConfigError(f"resume: {path} is not a readable sphframe run ({err}); allowed: a run folder "
                          f"holding sim.nc and {checkpoint.CHECKPOINT_FILE}") from err
    if status == "complete":
        log(f"sphframe: {path} is already complete; nothing to resume")
        return None
    return run(cfg, out_dir, log=log, resume=True)


def explain(cfg: dict[str, Any]) -> str:
    """The graph of ``cfg`` as text, without running."""
    sim = Simulation.build(cfg)
    head = (f"scene {sim.scene['name']}: {sim.state.n_fluid} fluid + {sim.n_wall} wall particles, "
            f"dx = {sim.derived.dx:g} m, h = {sim.derived.h:.4g} m, c0 = {sim.derived.c0:.3g} m/s "
            f"({sim.derived.c0_from})\n")
    if sim.serial_loops:
        parallel = [p.name for p in sim.passes.values() if not p.serial]
        head += ("one thread (run.threads, $SPHFRAME_THREADS): neighbour passes compiled serial"
                 + (f" except {', '.join(parallel)} (each pair once: parallel, for the same numbers on any thread "
                    "count)" if parallel else "") + " (sphframe/threads.py)\n")
    if sim.run_cfg["relax_time"] > 0:
        head += (f"relaxed start: before t = 0 the step below runs for run.relax_time = {sim.run_cfg['relax_time']:g} s "
                 f"with the tank held still at its pose at t = 0 and the fluid's velocity damped (e-folding time "
                 f"{sim.run_cfg['relax_time'] / RELAX_E_FOLDS:g} s), then the clock starts at the settled state "
                 "(sphframe/relax.py)\n")
    return head + sim.graph.explain()


