"""A Hydra multirun sweep: the resonance map over fill ratio and period, and the ablation table."""
from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
import xarray as xr

if TYPE_CHECKING:  # pragma: no cover
    from matplotlib.figure import Figure


RESONANCE_DIMS = ("fill_ratio", "period")


def resonance_figure(metrics: xr.Dataset, sweep: xr.Dataset) -> "Figure":
    """Peak and RMS pressure per probe (rows: probes; columns: peak, RMS) over period (x) and fill
    ratio (y), each member a cell, failed members blank; the white line is the linear first-mode
    period T1(fill ratio) of a rectangular tank as wide as the tank at the still water level
    (:func:`sphframe.analysis.first_mode_period`; an estimate for the prismatic tank)."""
    from matplotlib.figure import Figure

    from sphframe.analysis import first_mode_period

    probes = [str(p) for p in metrics["probe"].values]
    fig = Figure(figsize=(9.0, 2.9 * len(probes) + 0.6), layout="constrained")
    axs = fig.subplots(len(probes), 2, squeeze=False, sharex=True, sharey=True)
    periods, fills = np.asarray(sweep["period"].values, float), np.asarray(sweep["fill_ratio"].values, float)
    curve = None
    if "wall_x" in sweep and "wall_y" in sweep:
        f = np.linspace(max(fills.min() * 0.8, 0.02), min(fills.max() * 1.1, 0.98), 80)
        g = float(sweep.attrs.get("gravity", 9.81))
        curve = (np.array([first_mode_period(sweep["wall_x"].values, sweep["wall_y"].values, x, g) for x in f]), f)
    for row, probe in enumerate(probes):
        for col, (name, label) in enumerate((("peak_pressure", "peak p"), ("rms_pressure", "RMS p"))):
            ax = axs[row, col]
            z = np.asarray(metrics[name].sel(probe=probe).transpose("fill_ratio", "period").values, float)
            mesh = ax.pcolormesh(_edges(periods), _edges(fills), np.ma.masked_invalid(z), cmap="viridis", shading="flat")
            fig.colorbar(mesh, ax=ax, label=f"{label} (Pa)")
            if curve is not None:
                ax.plot(*curve, color="w", lw=1.5, label="linear first mode T1")
                ax.set_xlim(_edges(periods)[0], _edges(periods)[-1])
                ax.set_ylim(_edges(fills)[0], _edges(fills)[-1])
            ax.set_title(f"{probe}: {label}", loc="left", fontsize="medium")
            ax.set_xlabel("excitation period (s)")
            ax.set_ylabel("fill ratio h/H")
            ax.label_outer()
    if curve is not None:
        axs[0, 0].legend(loc="upper right", fontsize="small")
    return fig


def _edges(centres: np.ndarray) -> np.ndarray:
    """Cell edges around sorted centres (midpoints; the outer cells as wide as their neighbour)."""
    c = np.asarray(centres, float)
    if c.size == 1:
        return np.array([c[0] * 0.95, c[0] * 1.05]) if c[0] else np.array([-0.5, 0.5])
    mid = 0.5 * (c[1:] + c[:-1])
    return np.concatenate([[c[0] - (mid[0] - c[0])], mid, [c[-1] + (c[-1] - mid[-1])]])


def ablation_table(metrics: xr.Dataset, sweep: xr.Dataset) -> str:
    """One row per member: its swept values, status, peak and RMS pressure per probe (Pa) and run time."""
    from sphframe.analysis import grid_points

    dims = [d for d in str(sweep.attrs.get("swept_dims", "")).split() if d]
    probes = [str(p) for p in metrics["probe"].values] if "probe" in metrics.dims else []
    head = dims + ["status"] + [f"peak {p}" for p in probes] + [f"RMS {p}" for p in probes] + ["time (s)"]
    rows = []
    for point in grid_points(sweep):
        status = str(sweep["status"].sel(point).values)
        row = [str(v) for v in point.values()] + [status if len(status) <= 40 else status[:37] + "..."]
        for name in ("peak_pressure", "rms_pressure"):
            row += [f"{float(metrics[name].sel(point).sel(probe=p)):.1f}" for p in probes]
        row.append(f"{float(sweep['cost_total_seconds'].sel(point)):.1f}")
        rows.append(row)
    widths = [max(len(r[i]) for r in [head] + rows) for i in range(len(head))]
    line = lambda r: " | ".join(c.ljust(w) for c, w in zip(r, widths))  # noqa: E731
    return "\n".join([line(head), "-+-".join("-" * w for w in widths)] + [line(r) for r in rows])
