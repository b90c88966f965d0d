"""Tank excitations: rigid motions of the tank.

A motion is r(t) = O + d(t) + R(theta(t)) (r0 - O), v = d'(t) + theta'(t) e_z x (r - O - d(t)),
with O the rotation axis in tank coordinates (REFERENCE.md section 5). With ``frame=inertial`` the
wall particles follow it; with ``frame=tank`` the walls stay put and the fluid feels the fictitious
forces of the same motion (:class:`sphframe.physics.TankFrameForces`).
"""
from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from numba import njit, prange

from sphframe.registry import Param, Plugin, register


@njit(cache=True, inline="always")
def to_tank(x, y, ox, oy, sx, sy, c, s):
    """Tank coordinates of the inertial point (x, y), inverting the pose x = O + d + R(theta)(r - O):
    r = O + R^T (x - O - d), O = (ox, oy), d = (sx, sy), R's cos = c and sin = s."""
    rx = x - ox - sx
    ry = y - oy - sy
    return ox + c * rx + s * ry, oy - s * rx + c * ry


@njit(cache=True, inline="always")
def to_inertial(xt, yt, ox, oy, sx, sy, c, s):
    """The inertial point of the tank point (xt, yt): O + d + R(theta)(r - O), as :func:`to_tank`."""
    rx = xt - ox
    ry = yt - oy
    return ox + sx + c * rx - s * ry, oy + sy + s * rx + c * ry


@njit(cache=True, parallel=True)
def move_walls(x, y, u, v, x_ref, y_ref, kind, ox, oy, theta, omega, dx, dy, vx, vy):
    """Place every wall particle at its rigidly moved reference position, with the rigid velocity."""
    c = math.cos(theta)
    s = math.sin(theta)
    for i in prange(x.shape[0]):
        if kind[i] != 0:
            rx = x_ref[i] - ox
            ry = y_ref[i] - oy
            qx = c * rx - s * ry
            qy = s * rx + c * ry
            x[i] = ox + dx + qx
            y[i] = oy + dy + qy
            u[i] = vx - omega * qy
            v[i] = vy + omega * qx


class Excitation(Plugin):
    kind = "excitation"
    moves = True

    def motion(self, t: float) -> tuple[float, float, float, float, float, float]:
        """(theta, theta_dot, dx, dy, dx_dot, dy_dot) at time t."""
        return (0.0, 0.0, 0.0, 0.0, 0.0, 0.0)

    def acceleration(self, t: float) -> tuple[float, float, float]:
        """(theta_ddot, dx_ddot, dy_ddot) at time t: central difference of the velocities of ``motion``
        (exact to O(eps^2) for the smooth motions; for a table, the slope between its samples)."""
        eps = 1e-6
        a = self.motion(t + eps)
        b = self.motion(max(t - eps, 0.0))
        span = t + eps - max(t - eps, 0.0)
        return ((a[1] - b[1]) / span, (a[4] - b[4]) / span, (a[5] - b[5]) / span)

    def axis(self) -> tuple[float, float]:
        return (0.0, 0.0)

    def reach(self) -> tuple[float, float]:
        """Largest translation along x and along y (m), for sizing the domain."""
        return (0.0, 0.0)

    def max_angle(self) -> float:
        return 0.0

    def peak_rates(self) -> tuple[float, float]:
        """(largest |theta_dot| in rad/s, largest translation speed in m/s) the motion reaches; a wall
        point at distance R from the roll axis moves at most |theta_dot| R + |d_dot| (configure's c0)."""
        return (0.0, 0.0)


def _peak_rate(amp: float, period: float, ramp: float) -> float:
    """Largest |q_dot| of :func:`_ramped_sine`: A w once ramped up, and during a (1 - cos) ramp the
    largest of its rate sampled at 2001 instants over the ramp (f' A sin + f A w cos can exceed A w
    for a ramp shorter than about a period)."""
    peak = amp * 2 * math.pi / period
    if ramp > 0:
        peak = max(peak, max(abs(_ramped_sine(t, amp, period, ramp)[1]) for t in np.linspace(0.0, ramp, 2001)))
    return peak


@register
class NoExcitation(Excitation):
    """The tank stays at rest: no wall-motion stage."""

    name = "none"
    moves = False
    unknown_key_hint = ("or keep the scene's excitation and hold the tank still in one override, "
                        "excitation.theta0=0 (roll) or excitation.amplitude=0 (sway, heave): no wall-motion stage either")


PERIOD = Param("period", float, 1.517, "excitation period T (s)", low=0.0, low_open=True)
OMEGA = Param("omega", float, 0.0, "angular frequency (rad/s); 0 takes it from the period, > 0 overrides the period",
              low=0.0)
RAMP = Param("ramp_time", float, 0.0, "duration of a smooth (1 - cos) ramp-up of the amplitude (s)", low=0.0)


def impulsive_start_hint(exc: "Excitation", check: str, rate: str) -> str:
    """An energy stop of a periodic excitation with no ramp: q = A sin(w t) starts at its full rate A w
    against water at rest, an impulsive start. A roll about an axis 2.5 m from case 1's tank (its floor
    falls away at 0.87 m/s) stopped on the energy check at step 11 with the improved preset, and ran 1 s
    with excitation.ramp_time = one period (session 50). The energy comes from boundary=cdsbt's
    non-attractive clamp (session 51, docs/stability.md "The impulsive start's energy"): the falling
    floor stretches the bottom rows into tension, and on a pair that opens the clamp makes the dummy
    push the leaving particle off as hard as its tension pulls, so the stretch is never paid for
    (+1.9 of the +1.94 J/m the dummies' force put in over 1.8 ms came from clamped pairs). A clamp on
    closing pairs only removed the gain but stopped the low fill's improved hard case (0.66 rho0), so
    the clamp stays and the hint names the ramp."""
    if not check.startswith("energy grew") or exc.p["ramp_time"] > 0 or not exc.moves:
        return ""
    return (f"excitation {exc.name!r} starts at its full {rate} against water at rest (excitation.ramp_time = 0), "
            f"an impulsive start: where the stop came within its first period, excitation.ramp_time = "
            f"{exc.p['period']:g} (one period) starts it from rest")


def _ramped_sine(t: float, amp: float, period: float, ramp: float) -> tuple[float, float, float]:
    """q = f(t) A sin(w t) with the ramp f, and its first and second time derivatives (product rule)."""
    w = 2 * math.pi / period
    s, ds, dds = amp * math.sin(w * t), amp * w * math.cos(w * t), -amp * w * w * math.sin(w * t)
    if ramp <= 0 or t >= ramp:
        return s, ds, dds
    k = math.pi / ramp
    f, df, ddf = 0.5 * (1 - math.cos(k * t)), 0.5 * k * math.sin(k * t), 0.5 * k * k * math.cos(k * t)
    return f * s, df * s + f * ds, ddf * s + 2 * df * ds + f * dds


@register
class Roll(Excitation):
    """Roll about a horizontal axis: theta(t) = theta0 sin(2 pi t / T) (eq. 5 of Liu, Zhou & Shao 2014)."""

    name = "roll"
    params = (
        Param("theta0", float, 0.1, "roll amplitude theta0 (rad)", low=0.0, high=1.0),
        PERIOD,
        Param("axis_x", float, -1.0, "roll axis x in tank coordinates (m); negative means the tank centre line", ),
        Param("axis_y", float, 0.194, "roll axis height above the tank bottom (m)"),
        RAMP,
        OMEGA,
    )

    def setup(self) -> None:
        self.center_x = self.p["axis_x"]
        if self.p["omega"] > 0:
            self.p["period"] = 2 * math.pi / self.p["omega"]
        self.moves = self.p["theta0"] > 0  # theta0 = 0: the tank rests, no wall-motion stage

    def axis(self) -> tuple[float, float]:
        return (self.center_x, self.p["axis_y"])

    def motion(self, t: float) -> tuple[float, float, float, float, float, float]:
        th, dth, _ = _ramped_sine(t, self.p["theta0"], self.p["period"], self.p["ramp_time"])
        return (th, dth, 0.0, 0.0, 0.0, 0.0)

    def acceleration(self, t: float) -> tuple[float, float, float]:
        return (_ramped_sine(t, self.p["theta0"], self.p["period"], self.p["ramp_time"])[2], 0.0, 0.0)

    def max_angle(self) -> float:
        return self.p["theta0"]

    def stability_hint(self, check: str, selected: Sequence[str] = ()) -> str:
        return impulsive_start_hint(self, check, f"angular speed theta0 omega = {self.peak_rates()[0]:.4g} rad/s")

    def peak_rates(self) -> tuple[float, float]:
        return (_peak_rate(self.p["theta0"], self.p["period"], self.p["ramp_time"]), 0.0)


class Translation(Excitation):
    """Sinusoidal translation along one axis: d(t) = A sin(2 pi t / T), with an optional ramp."""

    direction = (1.0, 0.0)
    params = (
        Param("amplitude", float, 0.01, "amplitude A (m)", low=0.0),
        PERIOD,
        RAMP,
        OMEGA,
    )

    def setup(self) -> None:
        if self.p["omega"] > 0:
            self.p["period"] = 2 * math.pi / self.p["omega"]
        self.moves = self.p["amplitude"] > 0

    def motion(self, t: float) -> tuple[float, float, float, float, float, float]:
        d, dd, _ = _ramped_sine(t, self.p["amplitude"], self.p["period"], self.p["ramp_time"])
        ex, ey = self.direction
        return (0.0, 0.0, ex * d, ey * d, ex * dd, ey * dd)

    def acceleration(self, t: float) -> tuple[float, float, float]:
        ddd = _ramped_sine(t, self.p["amplitude"], self.p["period"], self.p["ramp_time"])[2]
        return (0.0, self.direction[0] * ddd, self.direction[1] * ddd)

    def reach(self) -> tuple[float, float]:
        """A |e_x| and A |e_y| of the direction e: a sway widens the domain in x only."""
        return (self.p["amplitude"] * abs(self.direction[0]), self.p["amplitude"] * abs(self.direction[1]))

    def stability_hint(self, check: str, selected: Sequence[str] = ()) -> str:
        return impulsive_start_hint(self, check, f"speed A omega = {self.peak_rates()[1]:.4g} m/s")

    def peak_rates(self) -> tuple[float, float]:
        return (0.0, _peak_rate(self.p["amplitude"], self.p["period"], self.p["ramp_time"]))


@register
class Sway(Translation):
    """Horizontal sinusoidal translation (sway): x(t) = A sin(2 pi t / T)."""

    name = "sway"
    direction = (1.0, 0.0)


@register
class Heave(Translation):
    """Vertical sinusoidal translation (heave): y(t) = A sin(2 pi t / T)."""

    name = "heave"
    direction = (0.0, 1.0)


@register
class Table(Excitation):
    """Measured motion from a CSV file: a roll angle (rad) or a displacement (m) against time (s),
    linearly interpolated. Velocity and acceleration are the second-order finite differences of the
    samples (numpy.gradient), interpolated the same way. Outside the table the tank rests at the
    first or last value.
    """

    name = "table"
    params = (
        Param("file", str, "", "CSV with a header row and the columns time (s) and value"),
        Param("quantity", str, "angle", "what the value is", choices=("angle", "x", "y")),
        Param("time_column", int, 0, "column holding the time", low=0),
        Param("value_column", int, 1, "column holding the value", low=0),
        Param("scale", float, 1.0, "factor applied to the value (e.g. 0.017453 for degrees)"),
        Param("axis_x", float, -1.0, "roll axis x in tank coordinates (m); negative means the tank centre line"),
        Param("axis_y", float, 0.194, "roll axis height above the tank bottom (m)"),
    )

    def setup(self) -> None:
        from sphframe.registry import ConfigError

        path = Path(self.p["file"]).expanduser()
        if not self.p["file"] or not path.is_file():
            raise ConfigError(f"excitation.file = {self.p['file']!r} is not a readable file; "
                              f"allowed: a CSV with columns time (s) and value")
        try:
            data = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
            self.times = np.ascontiguousarray(data[:, self.p["time_column"]], dtype=np.float64)
            self.values = np.ascontiguousarray(data[:, self.p["value_column"]], dtype=np.float64) * self.p["scale"]
        except (ValueError, IndexError) as err:
            raise ConfigError(f"excitation.file = {self.p['file']!r} could not be read as numbers ({err}); "
                              f"allowed: a CSV with a header row and numeric columns") from err
        if len(self.times) < 2 or np.any(np.diff(self.times) <= 0):
            what = "has fewer than two rows" if len(self.times) < 2 else "does not strictly increase"
            raise ConfigError(f"excitation.file = {self.p['file']!r}: the time column "
                              f"(excitation.time_column = {self.p['time_column']}) {what}; "
                              f"allowed: a CSV whose time column strictly increases over at least two rows")
        self.rates = np.gradient(self.values, self.times)
        self.accels = np.gradient(self.rates, self.times)
        self.center_x = self.p["axis_x"]

    def axis(self) -> tuple[float, float]:
        return (self.center_x, self.p["axis_y"])

    def _value(self, t: float) -> tuple[float, float, float]:
        ts = self.times
        if t < ts[0] or t > ts[-1]:
            return float(np.interp(t, ts, self.values)), 0.0, 0.0
        return (float(np.interp(t, ts, self.values)), float(np.interp(t, ts, self.rates)),
                float(np.interp(t, ts, self.accels)))

    def motion(self, t: float) -> tuple[float, float, float, float, float, float]:
        val, rate, _ = self._value(t)
        q = self.p["quantity"]
        if q == "angle":
            return (val, rate, 0.0, 0.0, 0.0, 0.0)
        if q == "x":
            return (0.0, 0.0, val, 0.0, rate, 0.0)
        return (0.0, 0.0, 0.0, val, 0.0, rate)

    def acceleration(self, t: float) -> tuple[float, float, float]:
        acc = self._value(t)[2]
        q = self.p["quantity"]
        return (acc if q == "angle" else 0.0, acc if q == "x" else 0.0, acc if q == "y" else 0.0)

    def max_angle(self) -> float:
        return float(np.abs(self.values).max()) if self.p["quantity"] == "angle" else 0.0

    def reach(self) -> tuple[float, float]:
        q, largest = self.p["quantity"], float(np.abs(self.values).max())
        return (largest if q == "x" else 0.0, largest if q == "y" else 0.0)

    def peak_rates(self) -> tuple[float, float]:
        rate = float(np.abs(self.rates).max())
        return (rate, 0.0) if self.p["quantity"] == "angle" else (0.0, rate)
