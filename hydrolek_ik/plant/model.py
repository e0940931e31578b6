"""The hydraulic joint plant: commanded joints in, measured joints out, one tick at a time.

Each joint ``i`` is a valve-controlled actuator under its own position loop, stepped over
a tick of length ``dt`` (pure numpy, vectorised over the joints, deterministic for a
seed). With ``t`` the plant's clock and ``y`` the true joint positions:

1. transport delay: the valve sees ``u_i = c_i(t - d_i)``, the latest command issued at
   or before ``t - d_i`` (before any command: the start position ``q0``);
2. valve deadband: ``e = u - y``, ``e_db = sign(e) max(|e| - delta, 0)``;
3. first-order lag: ``s = (1 - exp(-dt / tau)) e_db`` (``tau = 0``: ``s = e_db``), the
   exact step of ``tau y' = e_db`` over a tick with ``u`` held;
4. flow saturation, direction-dependent: ``s`` clipped to
   ``[-v_neg dt, v_pos dt]``, the top speeds towards smaller and larger angles (the
   extend and retract speeds, by ``extend_direction``);
5. ``y <- y + s``, ``t <- t + dt``; measured ``m = y + sigma n``, ``n`` standard normal
   from the seeded generator, clipped to the joint limits when given.

The step is exact (equal to the continuous model at the tick times) when the saturation
binds for the whole tick or not at all. ``y`` never overshoots the delayed command
(steps 2-4 only move it towards ``u`` and stop ``delta`` short of it).
"""

from __future__ import annotations

import math
from collections import deque
from typing import Any

import numpy as np
import numpy.typing as npt

from hydrolek_ik.exceptions import InvalidConfiguration, InvalidOption
from hydrolek_ik.model import FloatArray
from hydrolek_ik.plant.parameters import PlantParameters

#: Slack [s] of the delay's look-up (the clock is a sum of ticks, rounded).
CLOCK_SLACK_S = 1e-9


class HydraulicPlant:
    """The plant of the module docstring, started at rest at ``q0``.

    Args:
        params: The joints' parameters.
        q0: Start position ``(n,)`` [rad]: the true and measured position at time 0.
        seed: Seed of the sensor noise (numpy ``default_rng``).
        noise: Add the sensor noise (``noise_std_rad``); False: noiseless.
        lower, upper: Joint limits the measured position is clipped to (None: not clipped).
    """

    def __init__(
        self,
        params: PlantParameters,
        q0: npt.ArrayLike,
        *,
        seed: int = 0,
        noise: bool = True,
        lower: npt.ArrayLike | None = None,
        upper: npt.ArrayLike | None = None,
    ) -> None:
        self.params = params
        self._y = self._vector(q0, "q0")
        self._lower = None if lower is None else self._vector(lower, "lower")
        self._upper = None if upper is None else self._vector(upper, "upper")
        self._rng = np.random.default_rng(seed)
        self._sigma = params.noise_std_rad if noise else np.zeros(params.n)
        self._up = params.positive_speed()
        self._down = params.negative_speed()
        self._longest = float(params.delay_s.max()) if params.n else 0.0
        self._t = 0.0
        self._before = self._y.copy()  # the command in force before the kept history
        self._times: deque[float] = deque()
        self._commands: deque[FloatArray] = deque()
        self._measured = self._y.copy()

    def _vector(self, value: npt.ArrayLike, name: str) -> FloatArray:
        v = np.array(value, dtype=float).reshape(-1)
        if v.shape != (self.params.n,) or not np.all(np.isfinite(v)):
            raise InvalidConfiguration(
                f"{name} must be {self.params.n} finite joint values; got shape {v.shape}"
            )
        return v

    @property
    def time(self) -> float:
        """The plant's clock [s] (the sum of the ticks stepped)."""
        return self._t

    @property
    def position(self) -> FloatArray:
        """The true joint positions ``y`` [rad] (a copy)."""
        return self._y.copy()

    @property
    def measured(self) -> FloatArray:
        """The last measured joint positions [rad] (a copy)."""
        return self._measured.copy()

    def valve_command(self) -> FloatArray:
        """What each valve sees now: the command delayed by the joint's transport delay."""
        times = np.fromiter(self._times, dtype=float, count=len(self._times))
        index = np.searchsorted(times, self._t - self.params.delay_s + CLOCK_SLACK_S, "right")
        history = np.vstack([self._before[None, :], *self._commands]) if self._commands else None
        if history is None:
            return self._before.copy()
        return np.asarray(history[index, np.arange(self.params.n)], dtype=float)

    def step(self, command: npt.ArrayLike, dt: float) -> FloatArray:
        """Issue ``command`` [rad] now and advance one tick of ``dt`` [s]; the measured
        positions at the end of the tick (module docstring)."""
        if isinstance(dt, bool) or not isinstance(dt, (int, float)) or not math.isfinite(dt):
            raise InvalidOption(f"dt must be a finite number of seconds; got {dt!r}")
        if dt <= 0:
            raise InvalidOption(f"dt must be > 0 s; got {dt!r}")
        self._times.append(self._t)
        self._commands.append(self._vector(command, "command"))
        p = self.params
        e = self.valve_command() - self._y
        e_db = np.sign(e) * np.maximum(np.abs(e) - p.deadband_rad, 0.0)
        gain = np.ones(p.n)
        lagged = p.time_constant_s > 0
        with np.errstate(over="ignore"):  # a lag far below dt: exp(-inf) = 0, a gain of 1
            gain[lagged] = -np.expm1(-dt / p.time_constant_s[lagged])
        move = np.clip(gain * e_db, -self._down * dt, self._up * dt)
        self._y = self._y + move
        self._t += dt
        self._prune()
        measured = self._y + self._sigma * self._rng.standard_normal(p.n)
        if self._lower is not None and self._upper is not None:
            np.clip(measured, self._lower, self._upper, out=measured)
        self._measured = measured
        return measured.copy()

    def _prune(self) -> None:
        """Drop commands no valve can see again (each later look-up is at ``t - d`` or
        after), keeping the one in force at the earliest such time."""
        horizon = self._t - self._longest + CLOCK_SLACK_S
        while len(self._times) > 1 and self._times[1] <= horizon:
            self._times.popleft()
            self._before = self._commands.popleft()


def command_lag(
    times: npt.ArrayLike, commanded: npt.ArrayLike, measured: npt.ArrayLike, max_lag_s: float = 2.0
) -> dict[str, Any]:
    """How far the measured joints trail the commanded ones.

    ``lag_s``: the time shift ``s`` (a whole number of median ticks, up to ``max_lag_s``)
    that minimises the mean of ``|measured(t) - commanded(t - s)|^2`` over every joint;
    ``max_abs_rad`` / ``rms_rad``: the largest and the RMS of ``|commanded - measured|``
    over waypoints and joints, unshifted.
    """
    t = np.asarray(times, dtype=float)
    c = np.asarray(commanded, dtype=float)
    m = np.asarray(measured, dtype=float)
    diff = c - m
    out: dict[str, Any] = {
        "lag_s": 0.0,
        "max_abs_rad": float(np.abs(diff).max()) if diff.size else 0.0,
        "rms_rad": float(np.sqrt(np.mean(diff * diff))) if diff.size else 0.0,
    }
    if t.shape[0] < 3:
        return out
    dt = float(np.median(np.diff(t)))
    shifts = min(round(max_lag_s / dt), t.shape[0] // 2)
    costs = [float(np.mean((m[s:] - c[: c.shape[0] - s]) ** 2)) for s in range(shifts + 1)]
    out["lag_s"] = int(np.argmin(costs)) * dt
    return out


__all__ = ["CLOCK_SLACK_S", "HydraulicPlant", "command_lag"]
