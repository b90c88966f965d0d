"""Checkpoints: the whole solver state, written atomically to ``DIR/checkpoint.npz``.

Every ``run.checkpoint_every`` output frames the runner saves every particle field (in the current
cell-sorted order, with the particle ids), the time, step and time step, the integrator's state, the
output and probe schedules and how many frames and probe samples ``sim.nc`` held. The file is written
to a temporary name and renamed, so a kill leaves either the previous or the new checkpoint, never a
torn one. ``sphframe resume DIR`` rebuilds the run from the config stored in ``DIR/sim.nc``, loads the
checkpoint and continues; since a run is deterministic, the resumed run rewrites the frames after the
checkpoint with the same numbers and ends in the same state as an uninterrupted run.
"""
from __future__ import annotations

import os
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from sphframe.simulation import Simulation

CHECKPOINT_FILE = "checkpoint.npz"
LOOP_KEYS = ("next_out", "next_probe", "last_out_step")


def save(sim: "Simulation", path: str, frames: int, samples: int) -> None:
    """Write the state of ``sim`` (and the output counters) to ``path`` atomically."""
    st = sim.state
    data: dict[str, Any] = {f"field_{k}": v for k, v in st.fields.items()}
    for k, v in sim.plugins["integrator"].checkpoint_arrays().items():
        data[f"integrator_{k}"] = v
    if sim.guard is not None and sim.guard.energy is not None:
        e = sim.guard.energy
        data["energy"] = np.array([e.kinetic0, *e.snapshot(), e.elastic0, e.wall0])
    data.update(t=st.t, step=st.step, dt=st.dt, frames=frames, samples=samples,
                **{k: sim.loop[k] for k in LOOP_KEYS})
    tmp = path + ".tmp.npz"
    try:
        np.savez(tmp, **data)
        os.replace(tmp, path)
    except OSError as err:
        from sphframe.output import OutputError

        raise OutputError(f"writing the checkpoint {path} at t = {st.t:.6g} s failed: {err}; the previous "
                          f"checkpoint and the {frames} frames of sim.nc are kept") from err


def counters(path: str) -> tuple[int, int]:
    """(frames, probe samples) that sim.nc held when the checkpoint at ``path`` was written."""
    from sphframe.registry import ConfigError

    if not os.path.exists(path):
        raise ConfigError(f"resume: no checkpoint {path}; allowed: a run folder written with "
                          f"run.checkpoint_every > 0 that has reached its first checkpoint")
    with np.load(path) as data:
        return int(data["frames"]), int(data["samples"])


def load(sim: "Simulation", path: str) -> tuple[int, int]:
    """Put the checkpointed state into ``sim`` (already built and prepared); returns (frames, samples)."""
    st = sim.state
    with np.load(path) as data:
        for key in data.files:
            if key.startswith("field_"):
                name = key[len("field_"):]
                if name not in st.fields or st.fields[name].shape != data[key].shape:
                    raise ValueError(f"{path} does not match this run: field {name!r}")
                st.fields[name][:] = data[key]
            elif key.startswith("integrator_"):
                sim.plugins["integrator"].checkpoint_arrays()[key[len("integrator_"):]][:] = data[key]
        st.t, st.step, st.dt = float(data["t"]), int(data["step"]), float(data["dt"])
        sim.loop = {"next_out": float(data["next_out"]), "next_probe": float(data["next_probe"]),
                    "last_out_step": int(data["last_out_step"])}
        frames, samples = int(data["frames"]), int(data["samples"])
        if "energy" in data.files and sim.guard is not None and sim.guard.energy is not None:
            e = sim.guard.energy
            saved = [float(v) for v in data["energy"]]
            e.kinetic0 = saved[0]
            e.restore(tuple(saved[1:5]))
            # a checkpoint from before session 35 kept no stores: the restored state's stand in
            e.elastic0 = saved[5] if len(saved) > 5 else e.elastic()
            e.wall0 = saved[6] if len(saved) > 6 else e.wall_potential()
    if sim.guard is not None:
        sim.guard.save()
    return frames, samples
