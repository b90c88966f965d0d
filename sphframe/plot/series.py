"""Time series: the wall probes' pressure, the fluid's loads on the tank, and one probe of several runs."""
from __future__ import annotations

from typing import TYPE_CHECKING, Sequence

import numpy as np
import xarray as xr

from sphframe.plot.run_data import probe_names

if TYPE_CHECKING:  # pragma: no cover
    from matplotlib.figure import Figure


def probes_figure(ds: xr.Dataset) -> "Figure | None":
    """One subplot per probe: ``probe_pressure`` (Pa) against ``probe_time`` (s); None without probes."""
    from matplotlib.figure import Figure

    names = probe_names(ds)
    if not names:
        return None
    t = np.asarray(ds["probe_time"].values, float) if "probe_time" in ds.variables else np.arange(ds.sizes["probe_time"])
    pp = np.asarray(ds["probe_pressure"].transpose("probe_time", "probe").values, float)
    fig = Figure(figsize=(8.0, 1.9 * len(names) + 0.6), layout="constrained")
    axs = fig.subplots(len(names), 1, sharex=True, squeeze=False)[:, 0]
    for k, (ax, name) in enumerate(zip(axs, names)):
        ax.plot(t, pp[:, k], lw=0.8, color="C0")
        ax.set_ylabel("p (Pa)")
        ax.set_title(name + _probe_where(ds, k), loc="left", fontsize="medium")
        ax.grid(alpha=0.3)
    axs[-1].set_xlabel("t (s)")
    return fig


def _probe_where(ds: xr.Dataset, k: int) -> str:
    if "probe_x" in ds.variables and "probe_y" in ds.variables:
        x, y = float(ds["probe_x"].values[k]), float(ds["probe_y"].values[k])
        return f"  (x = {x:.3g} m, y = {y:.3g} m, tank coordinates)"
    return ""


LOAD_PANELS = (("tank_force_x", "F_x (N/m)", "force on the tank along its x axis"),
               ("tank_force_y", "F_y (N/m)", "force on the tank along its y axis"),
               ("tank_moment", "M (N)", "moment about the excitation axis, counter-clockwise"))


def loads_figure(ds: xr.Dataset) -> "Figure | None":
    """One subplot each: the fluid's force on the tank in tank axes and its moment about the
    excitation axis against ``probe_time``, per unit depth; None for a run without the loads."""
    from matplotlib.figure import Figure

    if "tank_moment" not in ds.variables:
        return None
    t = np.asarray(ds["probe_time"].values, float)
    fig = Figure(figsize=(8.0, 6.3), layout="constrained")
    axs = fig.subplots(3, 1, sharex=True)
    for ax, (name, label, title) in zip(axs, LOAD_PANELS):
        ax.plot(t, np.asarray(ds[name].values, float), lw=0.8, color="C0", label=name)
        ax.set_ylabel(label)
        ax.set_title(title, loc="left", fontsize="medium")
        ax.grid(alpha=0.3)
    axs[-1].set_xlabel("t (s)")
    return fig


def compare_figure(runs: Sequence[xr.Dataset], probes: Sequence[str], labels: Sequence[str]) -> "Figure":
    """One probe's pressure history from several runs on one axis (e.g. P2 with and without baffle)."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(8.0, 3.6), layout="constrained")
    ax = fig.subplots()
    for k, (ds, name, label) in enumerate(zip(runs, probes, labels)):
        t = np.asarray(ds["probe_time"].values, float)
        p = np.asarray(ds["probe_pressure"].transpose("probe_time", "probe").values, float)[:, probe_names(ds).index(name)]
        ax.plot(t, p, lw=0.9, color=f"C{k}", label=label if name == probes[0] else f"{label} ({name})")
    ax.set_xlabel("t (s)")
    ax.set_ylabel("p (Pa)")
    ax.set_title(f"probe {probes[0]}", loc="left")
    ax.grid(alpha=0.3)
    ax.legend()
    return fig
