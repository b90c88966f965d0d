"""Reading a run for the figures: open ``sim.nc``, the tank's pose and outline per frame, the probes,
and which frames to draw.

Layout read (see :mod:`sphframe.output`): ``x, y, u, v, p`` on (time, particle), ``kind`` on particle;
optional ``probe_pressure`` (probe_time, probe), ``tank_angle``/``tank_shift_x``/``tank_shift_y``
(time), ``wall_x``/``wall_y`` (wall_vertex), ``baffle_x``/``baffle_y`` (baffle, corner) and the
attributes ``frame``, ``axis_x``, ``axis_y``, ``excitation_period``, ``config``. Missing optional
parts mean: no outline (wall particles are drawn instead), angle and shift 0, no probes.
"""
from __future__ import annotations

import math
import os
from typing import Any

import numpy as np
import xarray as xr


FLUID = 0


class PlotError(Exception):
    """A user-facing problem (missing file, no frames, unknown probe): one line, exit status 2."""


def resolve(path: str) -> tuple[str, str]:
    """``(nc_file, run_dir)`` for a run folder holding ``sim.nc`` or a path to a ``.nc`` file."""
    if os.path.isdir(path):
        nc = os.path.join(path, "sim.nc")
        if not os.path.isfile(nc):
            raise PlotError(f"no sim.nc in folder {path}: give a run folder holding sim.nc or a .nc file")
        return nc, path
    if os.path.isfile(path):
        return path, os.path.dirname(os.path.abspath(path))
    raise PlotError(f"no such file or folder: {path} (give a run folder holding sim.nc or a .nc file)")


def load(path: str) -> xr.Dataset:
    """Open a run (folder with ``sim.nc`` or a ``.nc`` file) lazily; it must hold at least one frame."""
    nc, _ = resolve(path)
    try:
        ds = xr.open_dataset(nc)
    except Exception as err:  # netCDF4/h5 errors come in several types
        first = str(err).strip().splitlines()[0] if str(err).strip() else type(err).__name__
        raise PlotError(f"cannot read {nc} as netCDF: {first}") from err
    missing = [v for v in ("x", "y", "u", "v", "p", "kind") if v not in ds.variables]
    if missing:
        ds.close()
        raise PlotError(f"{nc} is not a sphframe run: variables {', '.join(missing)} missing")
    if ds.sizes.get("time", 0) == 0:
        ds.close()
        raise PlotError(f"{nc} has no frames (time dimension is empty); allowed: a run that wrote at least "
                         f"one frame (one stopped before its first output frame has none)")
    return ds


def frame_times(ds: xr.Dataset) -> np.ndarray:
    return np.asarray(ds["time"].values, dtype=float)


def frame_field(ds: xr.Dataset, name: str, i: int) -> np.ndarray:
    return np.asarray(ds[name].isel(time=i).values, dtype=float)


def fluid_mask(ds: xr.Dataset) -> np.ndarray:
    return np.asarray(ds["kind"].values) == FLUID


def tank_pose(ds: xr.Dataset, frame_index: int) -> tuple[float, float, float]:
    """``(angle, shift_x, shift_y)`` of the tank at a frame, in the frame the particles are stored in.

    With ``frame = "tank"`` the particles are in tank coordinates, so the tank is at
    rest: ``(0, 0, 0)``. Missing variables count as 0.
    """
    if str(ds.attrs.get("frame", "inertial")).lower() == "tank":
        return 0.0, 0.0, 0.0

    def value(name: str) -> float:
        if name not in ds.variables:
            return 0.0
        v = float(ds[name].isel(time=frame_index).values)
        return v if math.isfinite(v) else 0.0

    return value("tank_angle"), value("tank_shift_x"), value("tank_shift_y")


def to_inertial(ds: xr.Dataset, frame_index: int, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Tank-coordinate points ``(x, y)`` at a frame as an ``(N, 2)`` array: ``O + shift + R(angle)(r - O)``."""
    angle, sx, sy = tank_pose(ds, frame_index)
    ox, oy = float(ds.attrs.get("axis_x", 0.0)), float(ds.attrs.get("axis_y", 0.0))
    c, s = math.cos(angle), math.sin(angle)
    dx, dy = np.asarray(x, dtype=float) - ox, np.asarray(y, dtype=float) - oy
    return np.column_stack([ox + sx + c * dx - s * dy, oy + sy + s * dx + c * dy])


def outline_parts(ds: xr.Dataset, frame_index: int) -> tuple[list[np.ndarray], list[np.ndarray]]:
    """Closed wall polylines and closed baffle rectangles at a frame (inertial frame)."""
    walls: list[np.ndarray] = []
    baffles: list[np.ndarray] = []
    if "wall_x" in ds.variables and "wall_y" in ds.variables:
        wx, wy = np.asarray(ds["wall_x"].values, float), np.asarray(ds["wall_y"].values, float)
        if wx.size >= 2:
            walls.append(to_inertial(ds, frame_index, np.append(wx, wx[0]), np.append(wy, wy[0])))
    if "baffle_x" in ds.variables and "baffle_y" in ds.variables:
        bx = np.atleast_2d(np.asarray(ds["baffle_x"].values, float))
        by = np.atleast_2d(np.asarray(ds["baffle_y"].values, float))
        for rx, ry in zip(bx, by):
            keep = np.isfinite(rx) & np.isfinite(ry)
            rx, ry = rx[keep], ry[keep]
            if rx.size >= 2:
                baffles.append(to_inertial(ds, frame_index, np.append(rx, rx[0]), np.append(ry, ry[0])))
    return walls, baffles


def tank_outline(ds: xr.Dataset, frame_index: int) -> list[np.ndarray]:
    """The tank's wall line and baffles at a frame: closed ``(N, 2)`` polylines in the inertial frame.

    The first point of each polyline is repeated at its end. With ``frame = "tank"``
    the tank is drawn at rest (tank coordinates). Empty when the file has no
    ``wall_x``/``baffle_x`` variables.
    """
    walls, baffles = outline_parts(ds, frame_index)
    return walls + baffles


def probe_names(ds: xr.Dataset) -> list[str]:
    """Names of the wall probes (empty when the file has none)."""
    if "probe_pressure" not in ds.variables or ds.sizes.get("probe", 0) == 0:
        return []
    if "probe" in ds.variables:
        return [str(n) for n in ds["probe"].values]
    return [f"probe {k}" for k in range(ds.sizes["probe"])]


def choose_probe(ds: xr.Dataset, requested: str | None, default: str = "P2") -> str:
    """The probe to compare: ``requested`` (must exist), else ``default``, else the second, else the first."""
    names = probe_names(ds)
    if not names:
        raise PlotError(f"{ds.encoding.get('source', 'run')} has no probes (no probe_pressure variable)")
    if requested is not None:
        if requested not in names:
            raise PlotError(f"unknown probe {requested!r}: the run has {', '.join(names)}")
        return requested
    if default in names:
        return default
    return names[1] if len(names) > 1 else names[0]


def nearest_frame(ds: xr.Dataset, t: float) -> int:
    """Index of the frame nearest time ``t``; ``t`` must lie within the run's time range."""
    times = frame_times(ds)
    tol = 1e-9 * max(1.0, abs(times[-1]))
    if t < times[0] - tol or t > times[-1] + tol:
        raise PlotError(f"time {t:g} s is outside the run: allowed {times[0]:g} .. {times[-1]:g} s")
    return int(np.argmin(np.abs(times - t)))


def excitation_period(ds: xr.Dataset, period: float | None = None) -> float:
    """``period`` if given, else the ``excitation_period`` attribute; 0 when there is none."""
    if period is not None:
        return float(period)
    try:
        value = float(ds.attrs.get("excitation_period", 0.0))
    except (TypeError, ValueError):
        return 0.0
    return value if math.isfinite(value) and value > 0 else 0.0


def snapshot_frames(ds: xr.Dataset, n: int = 6, t0: float | None = None, period: float | None = None) -> list[int]:
    """Frames for ``n`` snapshots spread over one excitation period starting at ``t0``.

    Target times are ``t0 + k T / n`` for ``k = 0 .. n-1`` (``n`` distinct phases);
    ``t0`` defaults to the start of the last full period (``t_end - T``, or the first
    frame when the run is shorter than ``T``). Without a period the snapshots are
    spread evenly from ``t0`` (default: the first frame) to the last frame. Each target
    maps to the nearest frame; repeated frames are dropped.
    """
    times = frame_times(ds)
    T = excitation_period(ds, period)
    if t0 is not None:
        nearest_frame(ds, t0)  # range check
    if T > 0:
        start = t0 if t0 is not None else max(times[0], times[-1] - T)
        targets = start + T * np.arange(n) / n
        targets = targets[targets <= times[-1] + 0.5 * median_spacing(times)]
    else:
        start = t0 if t0 is not None else times[0]
        targets = np.linspace(start, times[-1], n)
    frames: list[int] = []
    for t in targets:
        i = int(np.argmin(np.abs(times - t)))
        if i not in frames:
            frames.append(i)
    return frames


def median_spacing(times: np.ndarray) -> float:
    return float(np.median(np.diff(times))) if times.size > 1 else 0.0


def stored_config(ds: xr.Dataset) -> dict[str, Any]:
    """The run's resolved config, read from its ``config`` attribute; {} when it is missing or unreadable."""
    import yaml

    try:
        cfg = yaml.safe_load(str(ds.attrs.get("config", ""))) or {}
    except yaml.YAMLError:
        return {}
    return cfg if isinstance(cfg, dict) else {}
