"""Analysis of a whole sweep: :func:`open_sweep` combines every member's ``sim.nc`` into one Dataset.

The swept parameters (the overrides whose values differ between members, read from each member's
``override_*`` attributes) become dimensions named by the last part of their key
(``scene.fill_ratio`` -> ``fill_ratio``, ``excitation.period`` -> ``period``, ``method``), with
numeric coordinates where every value is a number. The probe series keep their ``probe`` (and
``gauge``) dimension; ``probe_time`` is the sample index's nominal time (the longest member's sample
times), and ``sample_time`` holds each member's own sample times (members are aligned by sample
index and padded with NaN, so shorter runs and stopped members fit). Members that failed, or
combinations that were never run, are NaN with their ``status``. The arrays are dask arrays, so that
metrics over the sweep compose lazily; each member's probe series (kilobytes to a few MB) is read when
the sweep is opened and its file closed at once, so that no netCDF handle outlives the call. A handle
left open for dask to read later is shared with any other open of the same file in the process
(xarray's file cache), and closing one of them could leave the other dangling: a segfault in a later
open of the same sweep (seen once in session 43's clean-clone test run). Particle frames are left out
(open ``member_dir``'s ``sim.nc`` for them).

:func:`probe_metrics` gives the peak and RMS pressure per probe and member; :func:`first_mode_period`
the linear first sloshing mode of the tank at a fill ratio.
"""
from __future__ import annotations

import itertools
import json
import math
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Iterable

import numpy as np
import xarray as xr

from sphframe.sweep import FAILED_FILE, MEMBER_FILE, NEUTRAL_KEYS

SERIES_DIM = "probe_time"
SCALAR_ATTRS = ("cost_total_seconds", "particles_fluid", "derived_fluid_depth", "excitation_period")


class SweepError(Exception):
    """A sweep folder that holds no members."""


@dataclass
class Member:
    """One sweep member's folder: its overrides, how it ended, its sim.nc (None when it wrote none)."""

    dir: str
    overrides: dict[str, str] = field(default_factory=dict)
    status: str = "missing"
    nc: str | None = None
    attrs: dict[str, Any] = field(default_factory=dict)


def _read_overrides_yaml(folder: Path) -> dict[str, str]:
    import yaml

    path = folder / ".hydra" / "overrides.yaml"
    try:
        items = yaml.safe_load(path.read_text()) or []
    except (OSError, ValueError):
        return {}
    return _split(items)


def _split(items: Iterable[str]) -> dict[str, str]:
    out = {}
    for o in items:
        o = str(o)
        if "=" in o:
            key, value = o.split("=", 1)
            out[key.lstrip("+~")] = value
    return out


def _member(folder: Path) -> Member:
    m = Member(dir=str(folder))
    record: dict[str, Any] = {}
    for name in (FAILED_FILE, MEMBER_FILE):
        try:
            record = json.loads((folder / name).read_text())
            break
        except (OSError, ValueError):
            continue
    nc = folder / "sim.nc"
    if nc.is_file():
        try:
            # through xarray, whose file cache shares the handle: a second raw netCDF4 open of a file
            # xarray holds open, once closed, can leave xarray's handle dangling (a segfault)
            with xr.open_dataset(nc) as ds:
                attrs = dict(ds.attrs)
            m.nc, m.attrs = str(nc), attrs
            m.status = str(attrs.get("status", "unknown"))
            m.overrides = {k[len("override_"):]: str(v) for k, v in attrs.items() if k.startswith("override_")}
        except (OSError, ValueError) as err:
            m.status = f"unreadable sim.nc: {err}"
    if record.get("status") == "failed":
        m.status = f"failed: {record.get('error', '')}: {record.get('reason', '')}"
    if not m.overrides:
        m.overrides = _split(record.get("overrides", [])) or _read_overrides_yaml(folder)
    return m


def find_members(path: str | os.PathLike) -> list[Member]:
    """Every member folder under ``path``: a folder holding sim.nc, member.json or failed.json
    (launcher bookkeeping such as ``.submitit`` is left out)."""
    root = Path(path)
    if not root.is_dir():
        raise SweepError(f"no such sweep folder: {path}; allowed: a sweep folder (hydra.sweep.dir) "
                         f"whose member folders hold sim.nc, {MEMBER_FILE} or {FAILED_FILE}")
    folders = set()
    for name in ("sim.nc", MEMBER_FILE, FAILED_FILE):
        folders.update(p.parent for p in root.rglob(name) if not any(s.startswith(".") for s in p.relative_to(root).parts))
    if not folders:
        raise SweepError(f"{path} holds no sweep members (no sim.nc, {MEMBER_FILE} or {FAILED_FILE} below it)")
    return [_member(f) for f in sorted(folders)]


def swept_keys(members: list[Member]) -> list[str]:
    """Override keys whose value differs between members (missing counts as a value), in key order."""
    keys = sorted({k for m in members for k in m.overrides if k not in NEUTRAL_KEYS})
    return [k for k in keys if len({m.overrides.get(k) for m in members}) > 1]


def dim_names(keys: list[str]) -> dict[str, str]:
    """Dimension name per key: its last part, or the whole key with '.' as '_' where two would clash."""
    last = [k.split(".")[-1] for k in keys]
    return {k: (s if last.count(s) == 1 else k.replace(".", "_")) for k, s in zip(keys, last)}


def _coordinate(values: list[str | None]) -> tuple[list[Any], dict[str | None, Any]]:
    """Sorted coordinate values and the map from override text to value (numeric where all are)."""
    try:
        as_num = {v: float(v) for v in values if v is not None}
        if None in values:
            raise ValueError
        coord = sorted(set(as_num.values()))
        return coord, as_num
    except (TypeError, ValueError):
        as_str = {v: ("" if v is None else str(v)) for v in values}
        return sorted(set(as_str.values())), as_str


def _series(m: Member, n: int | None = None) -> xr.Dataset | None:
    """The member's probe_time series, read and its file closed, as one dask chunk per member, with
    ``sample_time`` as a variable; None without."""
    if m.nc is None:
        return None
    try:
        with xr.open_dataset(m.nc) as ds:
            names = [v for v, da in ds.data_vars.items() if SERIES_DIM in da.dims]
            if not names or SERIES_DIM not in ds.dims:
                return None
            out = ds[names].load()
    except (OSError, ValueError):
        return None
    out = out.assign(sample_time=out[SERIES_DIM].reset_coords(drop=True).variable).drop_vars(SERIES_DIM)
    out = out.drop_vars([c for c in out.coords if c not in ("probe", "gauge")])
    return out.chunk({SERIES_DIM: -1})


def _pad(ds: xr.Dataset, n: int) -> xr.Dataset:
    short = n - ds.sizes[SERIES_DIM]
    return ds.pad({SERIES_DIM: (0, short)}, constant_values=np.nan) if short > 0 else ds


def _placeholder(template: xr.Dataset) -> xr.Dataset:
    """NaN series shaped like ``template`` (for a failed or missing member)."""
    import dask.array as da

    return xr.Dataset({name: (v.dims, da.full(v.shape, np.nan, chunks=v.shape)) for name, v in template.data_vars.items()},
                      coords={c: template[c] for c in template.coords})


def _scalars(m: Member | None) -> dict[str, Any]:
    out: dict[str, Any] = {k: np.nan for k in SCALAR_ATTRS}
    out["status"] = m.status if m is not None else "missing"
    out["member_dir"] = m.dir if m is not None else ""
    for k in SCALAR_ATTRS:
        try:
            out[k] = float(m.attrs[k]) if m is not None and k in m.attrs else np.nan
        except (TypeError, ValueError):
            pass
    return out


def _layout(members: list[Member]) -> dict[str, xr.DataArray]:
    """Tank wall line and probe positions from the first readable member."""
    for m in members:
        if m.nc is None:
            continue
        try:
            with xr.open_dataset(m.nc) as ds:
                keep = [v for v in ("wall_x", "wall_y", "probe_x", "probe_y") if v in ds.variables]
                return {v: ds[v].load().reset_coords(drop=True) for v in keep}
        except (OSError, ValueError):
            continue
    return {}


def open_sweep(path: str | os.PathLike, keep_partial: bool = False) -> xr.Dataset:
    """One lazy Dataset of the sweep under ``path`` (see the module docstring for its layout).
    ``keep_partial``: keep the series a stopped member wrote before it stopped (default: NaN, as for
    every member that is not ``complete``)."""
    members = find_members(path)
    keys = swept_keys(members)
    names = dim_names(keys)
    coords, maps = {}, {}
    for k in keys:
        coords[names[k]], maps[k] = _coordinate([m.overrides.get(k) for m in members])
    grid: dict[tuple, Member] = {}
    for m in members:
        point = tuple(maps[k][m.overrides.get(k)] for k in keys)
        if point not in grid or not grid[point].status == "complete":
            grid[point] = m
    series = {p: _series(m) if keep_partial or m.status == "complete" else None for p, m in grid.items()}
    good = [s for s in series.values() if s is not None]
    if not good:  # no complete member: take the layout of the series from any that wrote some
        good = [s for s in (_series(m) for m in grid.values()) if s is not None][:1]
    n = max((s.sizes[SERIES_DIM] for s in good), default=0)
    template = _pad(good[int(np.argmax([s.sizes[SERIES_DIM] for s in good]))], n) if good else None
    dims = [names[k] for k in keys]

    def cell(point: tuple) -> xr.Dataset:
        m = grid.get(point)
        s = series.get(point)
        ds = _pad(s, n) if s is not None else _placeholder(template) if template is not None else xr.Dataset()
        ds = ds.assign({k: ((), v) for k, v in _scalars(m).items()})
        return ds.expand_dims({d: [v] for d, v in zip(dims, point)})  # each cell carries its own labels

    def nest(level: int, prefix: tuple) -> Any:
        if level == len(dims):
            return cell(prefix)
        return [nest(level + 1, prefix + (v,)) for v in coords[dims[level]]]

    if dims:
        out = xr.combine_nested(nest(0, ()), concat_dim=dims, join="outer", combine_attrs="drop")
        out = out.transpose(*dims, ...)
    else:
        out = cell(())
    if template is not None:
        out = out.assign_coords({SERIES_DIM: template["sample_time"].compute().values})
        out[SERIES_DIM].attrs.update(units="s", long_name="nominal sample time (the longest member's)")
    out = out.assign(_layout(members))
    out.attrs.update(sweep_dir=str(path), swept_keys=" ".join(keys),
                     swept_dims=" ".join(dims), members=len(members))
    for k in keys:
        out[names[k]].attrs["override_key"] = k
    return out


def probe_metrics(ds: xr.Dataset, t_min: float | None = None) -> xr.Dataset:
    """Peak (max p) and RMS (of p minus its mean) pressure per probe and member, over the samples with
    ``sample_time >= t_min``; ``t_min`` defaults to a quarter of the longest run, which leaves out
    the start-up (the impulsive start's acoustic spike). Dry samples (NaN) are skipped."""
    times = ds["sample_time"]
    if t_min is None:
        t_min = 0.25 * float(times.max())
    p = ds["probe_pressure"].where(times >= t_min)
    fluct = p - p.mean(SERIES_DIM)
    out = xr.Dataset({"peak_pressure": p.max(SERIES_DIM), "rms_pressure": np.sqrt((fluct ** 2).mean(SERIES_DIM))})
    out["peak_pressure"].attrs.update(units="Pa", long_name=f"peak probe pressure for t >= {t_min:g} s")
    out["rms_pressure"].attrs.update(units="Pa", long_name=f"RMS of probe pressure minus its mean, t >= {t_min:g} s")
    out.attrs["t_min"] = t_min
    return out


def width_at(wall_x: np.ndarray, wall_y: np.ndarray, y: float) -> float:
    """Width of the closed wall line (tank coordinates) at height ``y``: the span of its crossings."""
    xs = []
    n = len(wall_x)
    for i in range(n):
        x0, y0, x1, y1 = wall_x[i], wall_y[i], wall_x[(i + 1) % n], wall_y[(i + 1) % n]
        if (y0 - y) * (y1 - y) <= 0 and y0 != y1:
            xs.append(x0 + (y - y0) * (x1 - x0) / (y1 - y0))
    return float(max(xs) - min(xs)) if len(xs) >= 2 else float("nan")


def first_mode_period(wall_x: np.ndarray, wall_y: np.ndarray, fill_ratio: float, g: float = 9.81) -> float:
    """Linear first-mode sloshing period T1 = 2 pi / sqrt(g k tanh(k h)), k = pi / W, of a rectangular
    tank whose width W is the tank's width at the still water level and whose depth is
    h = fill_ratio x H (H the height of the wall line). For the prismatic tank this is an estimate: its
    chamfers make the exact first mode differ."""
    wall_x, wall_y = np.asarray(wall_x, float), np.asarray(wall_y, float)
    bottom, top = float(wall_y.min()), float(wall_y.max())
    h = fill_ratio * (top - bottom)
    w = width_at(wall_x, wall_y, bottom + h)
    if not (h > 0 and w > 0):
        return float("nan")
    k = math.pi / w
    return 2 * math.pi / math.sqrt(g * k * math.tanh(k * h))


def grid_points(ds: xr.Dataset) -> Iterable[dict[str, Any]]:
    """Every combination of the swept dimensions' values, as ``{dim: value}``."""
    dims = [d for d in str(ds.attrs.get("swept_dims", "")).split() if d]
    for values in itertools.product(*(ds[d].values.tolist() for d in dims)):
        yield dict(zip(dims, values))
