"""Streamed netCDF output, readable with ``xarray.open_dataset(DIR/sim.nc)``.

xarray cannot append along a dimension of an existing file, so the file is
written through netCDF4 with unlimited ``time`` and ``probe_time`` dimensions
in the layout xarray reads (CF-style units and long names). Each frame is
written and the file synced to disk at once, so memory does not grow with the
number of frames and every written frame survives a crash of the process.

Probe samples (pressure probes, wave gauges, tank loads) are gathered in a block of
SAMPLE_BLOCK rows and written one slice per variable when the block fills, before each
frame and before each checkpoint, so every sample taken before a frame is synced with it,
as before, at one netCDF call per variable and block instead of per sample (a sample
written alone cost 2.7 ms on case 2 with its tank loads, 9 % of the run, session 28).
"""
from __future__ import annotations

import math
import os
import resource
from typing import Any

import netCDF4
import numpy as np

from sphframe.state import KIND_NAMES

FRAME_VARS = {
    "x": ("m", "x position (inertial frame)"),
    "y": ("m", "y position (inertial frame), up"),
    "u": ("m s-1", "x velocity"),
    "v": ("m s-1", "y velocity"),
    "p": ("Pa", "pressure"),
    "rho": ("kg m-3", "density"),
}
FRAME_BYTES_PER_PARTICLE = 4 * len(FRAME_VARS)  # each frame variable is float32 ("f4")


ENERGY_SERIES = {
    "energy_kinetic": ("J m-1", "fluid kinetic energy in the tank frame, K_rel (per unit depth)"),
    "energy_work": ("J m-1", "work of gravity and the excitation on the fluid since t = 0, W (sphframe/energy.py)"),
}

LOAD_SERIES = {"tank_force_x": ("N/m", "force of the fluid on the tank along the tank's x axis (per unit depth)"),
               "tank_force_y": ("N/m", "force of the fluid on the tank along the tank's y axis (per unit depth)"),
               "tank_moment": ("N", "moment of the fluid's force on the tank about the excitation axis, "
                               "counter-clockwise (per unit depth)")}


SAMPLE_BLOCK = 512  # probe samples held in memory between writes (a few kB per probe)


class OutputError(RuntimeError):
    """Writing the output failed (disk full, permissions); what was written stays readable."""


def disk_room(folder: str, file_size: float = 0.0) -> tuple[float, str]:
    """(bytes, what bounds them) a file of ``file_size`` bytes in ``folder`` (or its nearest existing
    parent) may still grow by: the disk's free space, or this process's file-size limit where smaller;
    the free space is inf where the disk cannot be asked."""
    probe = os.path.abspath(folder)
    while not os.path.exists(probe):
        probe = os.path.dirname(probe)
    try:
        st = os.statvfs(probe)
        free = float(st.f_bavail * st.f_frsize)
    except OSError:
        free = math.inf
    limit = resource.getrlimit(resource.RLIMIT_FSIZE)[0]
    if limit == resource.RLIM_INFINITY or limit - file_size >= free:
        return free, "the disk"
    return float(limit - file_size), "the file-size limit of this process"


class NetCDFWriter:
    """Append-only writer of ``sim.nc``: frames on ``time``, probes on ``probe_time``."""

    def __init__(self, path: str, kind: np.ndarray, probe_names: list[str], attrs: dict[str, Any],
                 gauge_names: list[str] | None = None,
                 frame_series: dict[str, tuple[str, str]] | None = None,
                 sample_series: dict[str, tuple[str, str]] | None = None) -> None:
        self.path = path
        os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
        try:
            self.ds = netCDF4.Dataset(path, "w", format="NETCDF4")
        except OSError as err:
            raise OutputError(f"cannot create {path}: {err}") from err
        ds = self.ds
        n = len(kind)
        ds.createDimension("time", None)
        ds.createDimension("particle", n)
        t = ds.createVariable("time", "f8", ("time",))
        t.units = "s"
        t.long_name = "simulated time"
        st = ds.createVariable("step", "i8", ("time",))
        st.long_name = "time step number"
        pv = ds.createVariable("particle", "i8", ("particle",))
        pv.long_name = "particle id"
        pv[:] = np.arange(n)
        kv = ds.createVariable("kind", "i1", ("particle",))
        kv.long_name = "particle kind"
        kv.flag_values = np.array(sorted(KIND_NAMES), dtype=np.int8)
        kv.flag_meanings = " ".join(KIND_NAMES[k] for k in sorted(KIND_NAMES))
        kv[:] = kind.astype(np.int8)
        for name, long_name in (("tank_angle", "tank roll angle theta (counter-clockwise)"),
                                ("tank_shift_x", "tank translation d_x"), ("tank_shift_y", "tank translation d_y")):
            var = ds.createVariable(name, "f8", ("time",))
            var.units = "rad" if name == "tank_angle" else "m"
            var.long_name = long_name + "; tank point r is at O + d + R(theta) (r - O), O = (axis_x, axis_y)"
        self.series_vars = {}
        for name, (units, long_name) in (frame_series or {}).items():
            var = ds.createVariable(name, "f8", ("time",))
            var.units = units
            var.long_name = long_name
            self.series_vars[name] = var
        self.frame_vars = {}
        for name, (units, long_name) in FRAME_VARS.items():
            var = ds.createVariable(name, "f4", ("time", "particle"), zlib=False, chunksizes=(1, n))
            var.units = units
            var.long_name = long_name
            self.frame_vars[name] = var
        self.n_probe = len(probe_names)
        gauge_names = gauge_names or []
        self.n_gauge = len(gauge_names)
        if probe_names or gauge_names or sample_series:
            ds.createDimension("probe_time", None)
            pt = ds.createVariable("probe_time", "f8", ("probe_time",))
            pt.units = "s"
            pt.long_name = "probe sample time"
        if gauge_names:
            self._series("gauge", gauge_names, "gauge_elevation", "m",
                         "free-surface elevation above the still water level at the wave gauge (tank coordinates)")
        if probe_names:
            self._series("probe", probe_names, "probe_pressure", "Pa",
                         "wall-probe pressure (Shepard-normalised fluid pressure; NaN while dry)")
        self.sample_vars = {}
        for name, (units, long_name) in (sample_series or {}).items():  # scalars on probe_time (the tank loads)
            var = ds.createVariable(name, "f8", ("probe_time",), fill_value=np.nan)
            var.units = units
            var.long_name = long_name
            self.sample_vars[name] = var
        for key, value in attrs.items():
            ds.setncattr(key, value)
        self.frames = 0
        self.samples = 0
        self.broken = False
        self._allocate_sample_block()
        self._sync()

    @classmethod
    def reopen(cls, path: str, frames: int, samples: int) -> "NetCDFWriter":
        """Continue writing an existing ``sim.nc`` after its first ``frames`` frames and ``samples``
        probe samples (a resumed run rewrites what followed with the same numbers)."""
        self = cls.__new__(cls)
        self.path = path
        try:
            self.ds = netCDF4.Dataset(path, "a")
        except OSError as err:
            raise OutputError(f"cannot reopen {path} to resume: {err}") from err
        self.frame_vars = {name: self.ds[name] for name in FRAME_VARS}
        self.series_vars = {name: self.ds[name] for name in ENERGY_SERIES if name in self.ds.variables}
        self.sample_vars = {name: self.ds[name] for name in LOAD_SERIES if name in self.ds.variables}
        self.n_probe = len(self.ds.dimensions["probe"]) if "probe" in self.ds.dimensions else 0
        self.n_gauge = len(self.ds.dimensions["gauge"]) if "gauge" in self.ds.dimensions else 0
        self.frames = frames
        self.samples = samples
        self.broken = False
        self._allocate_sample_block()
        return self

    def _allocate_sample_block(self) -> None:
        """The in-memory block of probe samples not yet written (``pending`` rows of it filled)."""
        self.pending = 0
        self.block_time = np.zeros(SAMPLE_BLOCK)
        self.block_probe = np.zeros((SAMPLE_BLOCK, self.n_probe))
        self.block_gauge = np.full((SAMPLE_BLOCK, self.n_gauge), np.nan)
        self.block_series = {name: np.full(SAMPLE_BLOCK, np.nan) for name in self.sample_vars}

    def _series(self, dim: str, labels: list[str], name: str, units: str, long_name: str) -> None:
        """A labelled dimension and the variable sampled on (probe_time, dim)."""
        ds = self.ds
        ds.createDimension(dim, len(labels))
        lab = ds.createVariable(dim, str, (dim,))
        for k, label in enumerate(labels):
            lab[k] = label
        var = ds.createVariable(name, "f8", ("probe_time", dim), fill_value=np.nan)
        var.units = units
        var.long_name = long_name

    def _sync(self) -> None:
        try:
            self.ds.sync()
        except (OSError, RuntimeError) as err:
            self.broken = True
            raise OutputError(f"writing {self.path} failed: {err}; frames written so far: {self.frames}") from err

    def write_geometry(self, name: str, dims: tuple[str, ...], values: np.ndarray, units: str, long_name: str) -> None:
        """A fixed array (tank outline, probe positions), creating its dimensions as needed."""
        ds = self.ds
        for dim, size in zip(dims, values.shape):
            if dim not in ds.dimensions:
                ds.createDimension(dim, size)
        var = ds.createVariable(name, "f8", dims)
        var[:] = values
        var.units = units
        var.long_name = long_name

    def ensure_room(self, nbytes: int) -> None:
        """Stop before a write that the disk (or the process's file-size limit) cannot take: HDF5 leaves
        a file it could not finish writing unreadable, so a frame is only written when its bytes, twice
        over, plus 1 MiB for the file's own bookkeeping, fit."""
        need = 2 * nbytes + (1 << 20)
        room, where = disk_room(os.path.dirname(os.path.abspath(self.path)), os.path.getsize(self.path))
        if room < need:
            raise OutputError(f"no room for frame {self.frames} in {self.path}: {room / 1e6:.2f} MB left on {where}, "
                              f"a frame needs about {nbytes / 1e6:.2f} MB; the {self.frames} frames written so far "
                              f"are kept and readable")

    def write_frame(self, t: float, step: int, fields: dict[str, np.ndarray],
                    pose: tuple[float, float, float] = (0.0, 0.0, 0.0), series: dict[str, float] | None = None) -> None:
        self.flush_samples()
        k = self.frames
        self.ensure_room(sum(var.shape[1] * var.dtype.itemsize for var in self.frame_vars.values()))
        try:
            self.ds["time"][k] = t
            self.ds["step"][k] = step
            self.ds["tank_angle"][k] = pose[0]
            self.ds["tank_shift_x"][k] = pose[1]
            self.ds["tank_shift_y"][k] = pose[2]
            for name, var in self.frame_vars.items():
                var[k, :] = fields[name]
            for name, value in (series or {}).items():
                self.series_vars[name][k] = value
        except (OSError, RuntimeError) as err:
            self.broken = True
            raise OutputError(f"writing frame {k} (t = {t:.6g} s) to {self.path} failed: {err}") from err
        self.frames += 1
        self._sync()

    def write_probe(self, t: float, values: np.ndarray, gauges: np.ndarray | None = None,
                    samples: dict[str, float] | None = None) -> None:
        """Sample number ``samples`` at time ``t``: held in the block, written when the block fills or
        at the next frame, checkpoint or close (:meth:`flush_samples`)."""
        r = self.pending
        self.block_time[r] = t
        if self.n_probe:
            self.block_probe[r] = values
        if self.n_gauge:
            self.block_gauge[r] = gauges if gauges is not None else np.nan
        for name, value in (samples or {}).items():
            self.block_series[name][r] = value
        self.pending += 1
        self.samples += 1
        if self.pending == SAMPLE_BLOCK:
            self.flush_samples()

    def flush_samples(self) -> None:
        """Write the held probe samples, rows samples - pending ... samples - 1 (not synced: the next
        frame or close syncs them)."""
        n = self.pending
        if n == 0 or self.broken:
            return
        k = self.samples - n
        try:
            self.ds["probe_time"][k:k + n] = self.block_time[:n]
            if self.n_probe:
                self.ds["probe_pressure"][k:k + n, :] = self.block_probe[:n]
            if self.n_gauge:
                self.ds["gauge_elevation"][k:k + n, :] = self.block_gauge[:n]
            for name, var in self.sample_vars.items():
                var[k:k + n] = self.block_series[name][:n]
        except (OSError, RuntimeError) as err:
            self.broken = True
            raise OutputError(f"writing probe samples {k}-{k + n - 1} (t = {self.block_time[0]:.6g}-"
                              f"{self.block_time[n - 1]:.6g} s) to {self.path} failed: {err}") from err
        self.pending = 0
        self.block_gauge[:n] = np.nan
        for column in self.block_series.values():
            column[:n] = np.nan

    def write_summary(self, name: str, dim: str, labels: list[str], values: list[float], units: str,
                      long_name: str) -> None:
        """A small labelled 1-D variable, e.g. the wall time per stage."""
        ds = self.ds
        if self.broken:
            return
        if name in ds.variables:  # a resumed run replaces the summary of the stopped one
            ds[name][:] = np.asarray(values, dtype=np.float64)
            return
        if dim not in ds.dimensions:
            ds.createDimension(dim, len(labels))
            lab = ds.createVariable(dim, str, (dim,))
            for k, v in enumerate(labels):
                lab[k] = v
        var = ds.createVariable(name, "f8", (dim,))
        var[:] = np.asarray(values, dtype=np.float64)
        var.units = units
        var.long_name = long_name

    def set_attrs(self, attrs: dict[str, Any]) -> None:
        if self.broken:
            return
        for key, value in attrs.items():
            self.ds.setncattr(key, value)

    def close(self) -> None:
        if self.ds.isopen():
            try:
                self.flush_samples()
            finally:
                self._sync()
                self.ds.close()


def append_attrs(path: str, attrs: dict[str, Any]) -> None:
    """Add global attributes to a closed ``sim.nc``."""
    try:
        with netCDF4.Dataset(path, "a") as ds:
            for key, value in attrs.items():
                ds.setncattr(key, value)
    except OSError as err:
        raise OutputError(f"adding attributes to {path} failed: {err}") from err
