"""Particle snapshots: the free surface coloured by pressure, velocity vectors, and the GIF of every
frame."""
from __future__ import annotations

from typing import TYPE_CHECKING, Sequence

import numpy as np
import xarray as xr

from sphframe.plot.canvas import (dot_size, draw_tank, extent, frame_title, nice_step, panel_size, pressure_limits,
                                  snapshot_canvas, style_panel)
from sphframe.plot.run_data import fluid_mask, frame_field

if TYPE_CHECKING:  # pragma: no cover
    from matplotlib.figure import Figure


ARROW_CELLS = 40  # velocity panels: at most one arrow per cell of width / ARROW_CELLS


def surface_figure(ds: xr.Dataset, frames: Sequence[int]) -> "Figure":
    """Free-surface snapshots: fluid particles coloured by pressure, tank at its pose, one colour bar."""
    frames = list(frames)
    fig, axs, bounds = snapshot_canvas(ds, frames, extra_width=1.2)
    vmin, vmax = pressure_limits(ds, frames)
    fluid = fluid_mask(ds)
    size = dot_size(int(fluid.sum()))
    sc = None
    for ax, i in zip(axs, frames):
        draw_tank(ax, ds, i)
        sc = ax.scatter(frame_field(ds, "x", i)[fluid], frame_field(ds, "y", i)[fluid], c=frame_field(ds, "p", i)[fluid],
                        s=size, cmap="viridis", vmin=vmin, vmax=vmax, linewidths=0)
        style_panel(ax, bounds, frame_title(ds, i))
    fig.colorbar(sc, ax=axs, label="p (Pa)", extend="both", shrink=0.9)
    return fig


def velocity_figure(ds: xr.Dataset, frames: Sequence[int]) -> "Figure":
    """Velocity vectors of the fluid with the tank outline; one arrow scale and a reference key (m/s).

    Where the fluid is denser than the arrow grid (``ARROW_CELLS`` cells across the
    panel) one particle per cell is drawn, so the arrows stay readable.
    """
    frames = list(frames)
    fig, axs, bounds = snapshot_canvas(ds, frames, extra_width=0.4)
    fluid = np.flatnonzero(fluid_mask(ds))
    cell = (bounds[1] - bounds[0]) / ARROW_CELLS
    picks = {i: _thin(frame_field(ds, "x", i)[fluid], frame_field(ds, "y", i)[fluid], cell) for i in frames}
    ref, scale = _arrow_scale(ds, picks, fluid, cell)
    for ax, i in zip(axs, frames):
        draw_tank(ax, ds, i)
        pick = fluid[picks[i]]
        q = ax.quiver(frame_field(ds, "x", i)[pick], frame_field(ds, "y", i)[pick],
                      frame_field(ds, "u", i)[pick], frame_field(ds, "v", i)[pick],
                      angles="xy", scale_units="xy", scale=scale, width=0.004, color="C0")
        style_panel(ax, bounds, "")
        ax.set_title(frame_title(ds, i), loc="left")  # the key sits at the right above the panel
        ax.quiverkey(q, 0.9, 1.04, ref, f"{ref:g} m/s", labelpos="W", coordinates="axes")
    return fig


def _thin(x: np.ndarray, y: np.ndarray, cell: float) -> np.ndarray:
    """Indices of one point per occupied square cell of side ``cell`` (the first in index order)."""
    ok = np.flatnonzero(np.isfinite(x) & np.isfinite(y))
    if ok.size == 0 or cell <= 0:
        return ok
    ix = np.floor((x[ok] - x[ok].min()) / cell).astype(np.int64)
    iy = np.floor((y[ok] - y[ok].min()) / cell).astype(np.int64)
    _, first = np.unique(ix * (iy.max() + 1) + iy, return_index=True)
    return ok[np.sort(first)]


def _arrow_scale(ds: xr.Dataset, picks: dict[int, np.ndarray], fluid: np.ndarray,
                 cell: float) -> tuple[float, float]:
    """``(reference speed, quiver scale)``: the 95th-percentile speed over all panels is drawn
    1.5 arrow cells long; the key shows that speed rounded down to 1, 2 or 5 x 10^k m/s."""
    speeds = [np.hypot(frame_field(ds, "u", i)[fluid][k], frame_field(ds, "v", i)[fluid][k]) for i, k in picks.items()]
    speed = np.concatenate(speeds) if speeds else np.zeros(0)
    speed = speed[np.isfinite(speed)]
    top = float(np.percentile(speed, 95)) if speed.size else 0.0
    if top <= 0:
        return 1.0, 1.0 / (1.5 * cell)
    return nice_step(top), top / (1.5 * cell)


def write_animation(ds: xr.Dataset, path: str, fps: int = 10, dpi: int = 80) -> str:
    """Every frame as a GIF (PillowWriter): fluid particles coloured by pressure, tank outline at its pose."""
    from matplotlib.animation import PillowWriter
    from matplotlib.figure import Figure

    n = ds.sizes["time"]
    sample = sorted(set(np.linspace(0, n - 1, min(n, 20)).astype(int).tolist()))
    frames = list(range(n))
    bounds = extent(ds, sample)
    w, h = panel_size(bounds, width=6.0)
    fig = Figure(figsize=(w + 1.2, h + 0.6), layout="constrained")
    ax = fig.subplots()
    vmin, vmax = pressure_limits(ds, sample)
    fluid = fluid_mask(ds)
    sc = ax.scatter([], [], c=[], s=dot_size(int(fluid.sum())), cmap="viridis", vmin=vmin, vmax=vmax, linewidths=0)
    fig.colorbar(sc, ax=ax, label="p (Pa)", extend="both")
    style_panel(ax, bounds, frame_title(ds, 0))
    writer = PillowWriter(fps=fps)
    tank: list = []
    with writer.saving(fig, path, dpi):
        for i in frames:
            for artist in tank:
                artist.remove()
            tank = draw_tank(ax, ds, i)
            sc.set_offsets(np.column_stack([frame_field(ds, "x", i)[fluid], frame_field(ds, "y", i)[fluid]]))
            sc.set_array(frame_field(ds, "p", i)[fluid])
            ax.set_title(frame_title(ds, i))
            writer.grab_frame()
    return path
