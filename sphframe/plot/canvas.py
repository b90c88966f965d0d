"""Drawing helpers shared by the snapshot figures: panel grid and extent, the pressure colour scale,
the tank at its pose, and panel styling. matplotlib is imported only inside the functions."""
from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any, Sequence

import numpy as np
import xarray as xr

from sphframe.plot.run_data import fluid_mask, frame_field, frame_times, outline_parts, tank_outline

if TYPE_CHECKING:  # pragma: no cover
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure


def panel_grid(n: int) -> tuple[int, int]:
    cols = min(n, 3) if n <= 9 else math.ceil(math.sqrt(n))
    return math.ceil(n / cols), cols


def extent(ds: xr.Dataset, frames: Sequence[int]) -> tuple[float, float, float, float]:
    """Axis limits covering the outline and all particles over ``frames``, with a small margin."""
    xs, ys = [], []
    for i in frames:
        for line in tank_outline(ds, i):
            xs.append(line[:, 0])
            ys.append(line[:, 1])
        xs.append(frame_field(ds, "x", i))
        ys.append(frame_field(ds, "y", i))
    x, y = np.concatenate(xs), np.concatenate(ys)
    x, y = x[np.isfinite(x)], y[np.isfinite(y)]
    if x.size == 0:
        return 0.0, 1.0, 0.0, 1.0
    x0, x1, y0, y1 = x.min(), x.max(), y.min(), y.max()
    pad = 0.03 * max(x1 - x0, y1 - y0, 1e-9)
    return x0 - pad, x1 + pad, y0 - pad, y1 + pad


def panel_size(bounds: tuple[float, float, float, float], width: float = 4.0) -> tuple[float, float]:
    x0, x1, y0, y1 = bounds
    ratio = (y1 - y0) / max(x1 - x0, 1e-9)
    return width, float(np.clip(width * ratio, 1.5, 6.0))


def pressure_limits(ds: xr.Dataset, frames: Sequence[int]) -> tuple[float, float]:
    """Shared colour scale: 1st to 99th percentile of fluid pressure over ``frames`` (robust to spikes)."""
    fluid = fluid_mask(ds)
    p = np.concatenate([frame_field(ds, "p", i)[fluid] for i in frames]) if fluid.any() else np.zeros(1)
    p = p[np.isfinite(p)]
    if p.size == 0:
        return 0.0, 1.0
    lo, hi = np.percentile(p, [1, 99])
    if hi <= lo:
        lo, hi = lo - 0.5, hi + 0.5
    return float(lo), float(hi)


def dot_size(n_fluid: int) -> float:
    return float(np.clip(3000.0 / max(n_fluid, 1), 0.3, 8.0))


def draw_tank(ax: "Axes", ds: xr.Dataset, frame_index: int) -> list:
    """Tank wall line and filled baffles at a frame; wall particles instead when there is no outline."""
    walls, baffles = outline_parts(ds, frame_index)
    artists = []
    for line in walls:
        artists += ax.plot(line[:, 0], line[:, 1], color="k", lw=1.0)
    for rect in baffles:
        artists += ax.fill(rect[:, 0], rect[:, 1], facecolor="0.4", edgecolor="k", lw=0.8)
    if not walls and not baffles:
        wall = ~fluid_mask(ds)
        if wall.any():
            artists.append(ax.scatter(frame_field(ds, "x", frame_index)[wall],
                                      frame_field(ds, "y", frame_index)[wall],
                                      s=1.0, color="0.6", linewidths=0))
    return artists


def frame_title(ds: xr.Dataset, i: int) -> str:
    return f"t = {frame_times(ds)[i]:.3f} s"


def snapshot_canvas(ds: xr.Dataset, frames: list[int], extra_width: float) -> tuple["Figure", list["Axes"], Any]:
    """A figure with one equal-sized panel per frame (the tank's extent over those frames), plus
    ``extra_width`` inches for a colour bar or key; returns (figure, axes, bounds)."""
    from matplotlib.figure import Figure

    bounds = extent(ds, frames)
    rows, cols = panel_grid(len(frames))
    w, h = panel_size(bounds)
    fig = Figure(figsize=(w * cols + extra_width, h * rows + 0.6), layout="constrained")
    return fig, axes_grid(fig, len(frames)), bounds


def axes_grid(fig: "Figure", n: int) -> list["Axes"]:
    rows, cols = panel_grid(n)
    axs = fig.subplots(rows, cols, sharex=True, sharey=True, squeeze=False).ravel()
    for ax in axs[n:]:
        ax.set_visible(False)
    return list(axs[:n])


def style_panel(ax: "Axes", bounds: tuple[float, float, float, float], title: str) -> None:
    ax.set_xlim(bounds[0], bounds[1])
    ax.set_ylim(bounds[2], bounds[3])
    ax.set_aspect("equal")
    ax.set_title(title)
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.label_outer()


def nice_step(value: float) -> float:
    """The largest of 1, 2, 5 x 10^k not above ``value`` (``value`` > 0)."""
    k = math.floor(math.log10(value))
    for m in (5, 2, 1):
        if m * 10**k <= value * (1 + 1e-12):
            return m * 10.0**k
    return 10.0**k
