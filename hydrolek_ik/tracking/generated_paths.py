"""Generated paths: a straight line, a circle, and the forward kinematics of a joint motion.

Lines and circles are traversed at constant speed, sampled at ``rate`` waypoints per
second over ``duration`` seconds (``round(duration * rate) + 1`` waypoints, the first at
t = 0 on the start point), position only unless a fixed orientation or a fixed tool axis
(the tip's z axis along one direction, the spin free: cutting along a seam with the tool
normal to the surface) is given.

:func:`joint_motion_path` is the hard case of tracking: every joint sweeps between
``margin`` (a fraction of its range) from its lower and upper limits at ``speed_fraction``
of its velocity limit, turning round at the ends with a constant deceleration (a
trapezoidal velocity profile), each joint with its own seeded phase and direction. Its
targets are the forward kinematics of that motion, so a continuous in-limit answer within
the speed limits exists at every waypoint (the motion itself, kept in
``targets.configurations``), while the joints run close to their limits, where a clamped
solver step escapes to another IK branch. Units: s, m, rad.
"""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt

from hydrolek_ik.exceptions import InvalidTarget, PathError
from hydrolek_ik.model import Chain, FloatArray
from hydrolek_ik.targets import TargetSet, unit_direction
from hydrolek_ik.tracking.limits import JointSpeedLimits
from hydrolek_ik.tracking.target_path import TargetPath

#: Speed profiles of :func:`joint_motion_path`.
PROFILES = ("smooth", "cruise")
#: Turn-round acceleration of :func:`joint_motion_path` for joints without an acceleration
#: limit, as multiples of the sweep speed per second (a reversal then takes 0.5 s).
DEFAULT_REVERSAL_RATE = 4.0


def sample_times(duration: float, rate: float) -> FloatArray:
    """``round(duration * rate) + 1`` times from 0 to ``duration`` [s] (at least 2).

    Raises:
        PathError: ``duration`` or ``rate`` not finite and > 0.
    """
    for name, value in (("duration", duration), ("rate", rate)):
        if isinstance(value, bool) or not isinstance(value, (int, float, np.floating, np.integer)):
            raise PathError(f"{name} must be a number; got {value!r}")
        if not math.isfinite(value) or value <= 0:
            raise PathError(f"{name} must be finite and > 0; got {value!r}")
    count = max(2, round(float(duration) * float(rate)) + 1)
    if count > 10_000_000:
        raise PathError(f"duration * rate gives {count} waypoints; at most 10,000,000")
    return np.linspace(0.0, float(duration), count)


def _vector(value: npt.ArrayLike, what: str) -> FloatArray:
    try:
        v = np.asarray(value, dtype=float).reshape(-1)
    except (TypeError, ValueError) as exc:
        raise PathError(f"{what} must be 3 numbers: {exc}") from exc
    if v.shape != (3,) or not np.all(np.isfinite(v)):
        raise PathError(f"{what} must be 3 finite numbers; got {np.asarray(value).tolist()}")
    return v


def line_path(
    start: npt.ArrayLike,
    end: npt.ArrayLike,
    duration: float,
    rate: float,
    rotation: npt.ArrayLike | None = None,
    axis: npt.ArrayLike | None = None,
) -> TargetPath:
    """From ``start`` to ``end`` [m] at constant speed in ``duration`` [s], ``rate`` [Hz].

    ``rotation`` ``(3, 3)``: a fixed tip orientation for every waypoint (None: position);
    or ``axis`` ``(3,)``: a fixed tool axis, the direction of the tip's z axis in the base
    frame (normalised), the spin free.
    """
    a, b = _vector(start, "line start"), _vector(end, "line end")
    times = sample_times(duration, rate)
    s = times / times[-1]
    positions = a[None, :] + s[:, None] * (b - a)[None, :]
    meta = {
        "kind": "line", "start_m": a.tolist(), "end_m": b.tolist(), "duration_s": float(duration),
        "rate_hz": float(rate), "speed_m_s": float(np.linalg.norm(b - a) / times[-1]),
    }  # fmt: skip
    return _generated(times, positions, rotation, axis, meta)


def circle_path(
    center: npt.ArrayLike,
    radius: float,
    duration: float,
    rate: float,
    normal: npt.ArrayLike = (0.0, 0.0, 1.0),
    rotation: npt.ArrayLike | None = None,
    axis: npt.ArrayLike | None = None,
) -> TargetPath:
    """One turn of a circle at constant speed in ``duration`` [s], ``rate`` [Hz].

    The circle lies in the plane through ``center`` [m] perpendicular to ``normal``
    (default: the base frame's z) and is run counter-clockwise about it, starting at
    ``center + radius * u`` with ``u`` the base x axis projected into the plane (y if
    ``normal`` is along x). ``rotation``, ``axis``: as for :func:`line_path`.
    """
    c = _vector(center, "circle centre")
    n = _vector(normal, "circle normal")
    if isinstance(radius, bool) or not isinstance(radius, (int, float, np.floating, np.integer)):
        raise PathError(f"circle radius must be a number [m]; got {radius!r}")
    if not math.isfinite(radius) or radius <= 0:
        raise PathError(f"circle radius must be finite and > 0 [m]; got {radius!r}")
    norm = float(np.linalg.norm(n))
    if norm < 1e-12:
        raise PathError("circle normal must not be zero")
    n = n / norm
    u = np.array([1.0, 0.0, 0.0]) - n[0] * n
    if np.linalg.norm(u) < 1e-6:
        u = np.array([0.0, 1.0, 0.0]) - n[1] * n
    u /= np.linalg.norm(u)
    w = np.cross(n, u)
    times = sample_times(duration, rate)
    angle = 2.0 * math.pi * times / times[-1]
    positions = c + radius * (np.cos(angle)[:, None] * u + np.sin(angle)[:, None] * w)
    meta = {
        "kind": "circle", "center_m": c.tolist(), "radius_m": float(radius),
        "normal": n.tolist(), "duration_s": float(duration), "rate_hz": float(rate),
        "speed_m_s": float(2.0 * math.pi * radius / times[-1]),
    }  # fmt: skip
    return _generated(times, positions, rotation, axis, meta)


def _generated(
    times: FloatArray,
    positions: FloatArray,
    rotation: npt.ArrayLike | None,
    axis: npt.ArrayLike | None,
    meta: dict[str, object],
) -> TargetPath:
    """The path of a line or circle, with its fixed orientation or tool axis (not both)."""
    if axis is None:
        return TargetPath.from_arrays(times, positions, _fixed(rotation, len(times)), meta)
    if rotation is not None:
        raise PathError("a path has a fixed orientation or a fixed tool axis, not both")
    try:
        direction = unit_direction(_vector(axis, "tool axis"), "tool axis")
    except InvalidTarget as exc:
        raise PathError(str(exc)) from exc
    meta = {**meta, "axis": direction.tolist()}
    directions = np.broadcast_to(direction, (len(times), 3)).copy()
    return TargetPath.from_arrays(times, positions, None, meta, directions)


def _fixed(rotation: npt.ArrayLike | None, count: int) -> FloatArray | None:
    if rotation is None:
        return None
    r = np.asarray(rotation, dtype=float)
    if r.shape != (3, 3):
        raise PathError(f"a fixed orientation must be a (3, 3) rotation; got shape {r.shape}")
    return np.broadcast_to(r, (count, 3, 3)).copy()


def joint_space_path(
    chain: Chain,
    times: npt.ArrayLike,
    q: npt.ArrayLike,
    orientation: bool = False,
    axis: bool = False,
) -> TargetPath:
    """The forward kinematics of joint positions ``q`` ``(N, n)`` at ``times`` ``(N,)`` [s]:
    tip positions, with their orientations (``orientation``) or their z axes as tool axes
    (``axis``; not both).

    The targets keep ``q`` as their ``configurations`` (a known continuous answer).
    """
    if orientation and axis:
        raise PathError("a path has orientations or tool axes, not both")
    qs = np.array(q, dtype=float)
    poses = chain.fk_batch(qs)  # checks the shape (N, n) and finiteness
    targets = TargetSet(
        poses[:, :3, 3].copy(),
        poses[:, :3, :3].copy() if orientation else None,
        qs,
        directions=poses[:, :3, 2].copy() if axis else None,
    )
    return TargetPath(np.asarray(times, dtype=float), targets, {"kind": "joint-space"})


def joint_motion_path(
    chain: Chain,
    limits: JointSpeedLimits,
    seed: int = 0,
    waypoints: int = 1201,
    rate: float = 100.0,
    speed_fraction: float = 0.85,
    margin: float = 0.01,
    orientation: bool = False,
    profile: str = "smooth",
    axis: bool = False,
) -> TargetPath:
    """The hard tracking case (see the module docstring): FK of joints sweeping their
    ranges to within ``margin`` of their limits at ``speed_fraction`` of their speed.
    ``orientation``/``axis``: the tip's orientations or z axes too (see
    :func:`joint_space_path`).

    Profiles:

    * ``"smooth"``: each joint a seeded sum of three sines, scaled so that over the path
      it spans its range less ``margin`` at each end and its fastest speed is
      ``speed_fraction`` of its velocity limit;
    * ``"cruise"``: each joint sweeps at a constant ``speed_fraction`` of its velocity
      limit and turns round at the ends with ``speed_fraction`` times its acceleration
      limit (or :data:`DEFAULT_REVERSAL_RATE` times its speed per second without one):
      nearly all the time every joint runs at that speed.
    """
    if not (0 < speed_fraction <= 1) or not (0 <= margin < 0.5):
        raise PathError(
            f"speed_fraction must be in (0, 1] and margin in [0, 0.5); got {speed_fraction}, "
            f"{margin}"
        )
    if isinstance(waypoints, bool) or not isinstance(waypoints, int) or waypoints < 2:
        raise PathError(f"waypoints must be an integer >= 2; got {waypoints!r}")
    if profile not in PROFILES:
        raise PathError(f"unknown profile {profile!r}; use one of {', '.join(PROFILES)}")
    rng = np.random.default_rng(seed)
    times = np.arange(waypoints) / float(rate)
    q = np.empty((waypoints, chain.n))
    for i in range(chain.n):
        span = float(chain.upper[i] - chain.lower[i])
        lo, hi = chain.lower[i] + margin * span, chain.upper[i] - margin * span
        speed = speed_fraction * float(limits.velocity[i])
        if profile == "smooth":
            q[:, i] = _smooth(times, lo, hi, speed, rng)
            continue
        acc = limits.acceleration
        decel = (
            speed_fraction * float(acc[i])
            if acc is not None and math.isfinite(acc[i])
            else DEFAULT_REVERSAL_RATE * speed
        )
        q[:, i] = _sweep(times, lo, hi, speed, decel, rng)
    path = joint_space_path(chain, times, q, orientation, axis)
    meta = {
        "kind": "joint-motion", "profile": profile, "seed": int(seed),
        "waypoints": int(waypoints), "rate_hz": float(rate),
        "speed_fraction": float(speed_fraction), "margin": float(margin),
        "orientation": bool(orientation), **({"axis": True} if axis else {}),
    }  # fmt: skip
    return TargetPath(path.times, path.targets, meta)


def _smooth(
    times: FloatArray, lo: float, hi: float, speed: float, rng: np.random.Generator
) -> FloatArray:
    """A seeded sum of three sines spanning ``[lo, hi]`` over ``times``, fastest at ``speed``.

    The time scale ``alpha`` is found by fixed-point iteration (the span of the samples
    depends on it, the peak speed on a 20x finer grid scales with it); if it ends above
    ``speed``, the motion is shrunk about the middle of the range to that speed.
    """
    omega = rng.uniform(0.5, 2.0, 3)
    phase = rng.uniform(0.0, 2.0 * math.pi, 3)
    amp = rng.uniform(0.3, 1.0, 3)
    fine = np.linspace(times[0], times[-1], 20 * times.shape[0])

    def shape(t: FloatArray) -> tuple[FloatArray, FloatArray]:
        arg = omega[None, :] * t[:, None] + phase[None, :]
        return (amp * np.sin(arg)).sum(axis=1), (amp * omega * np.cos(arg)).sum(axis=1)

    alpha = 1.0
    for _ in range(50):
        value, rate = shape(alpha * fine)
        scale = (hi - lo) / max(float(value.max() - value.min()), 1e-12)
        peak = float(np.abs(rate).max()) * scale * alpha
        if peak <= 0 or abs(peak - speed) <= 1e-9 * speed:
            break
        # Damped (the span moves with alpha too) and bounded: on a path too short to sweep
        # the range at that speed, alpha grows to its bound and the shrink below applies.
        alpha = min(max(alpha * math.sqrt(speed / peak), 1e-3), 1e3)
    value, _ = shape(alpha * fine)
    low, scale = float(value.min()), (hi - lo) / max(float(value.max() - value.min()), 1e-12)
    dense = lo + scale * (value - low)
    peak = float(np.abs(np.diff(dense)).max() / (fine[1] - fine[0]))
    shrink = min(1.0, speed / peak) if peak > 0 else 1.0  # the iteration may end above it
    mid = 0.5 * (lo + hi)
    q = mid + shrink * (lo + scale * (shape(alpha * times)[0] - low) - mid)
    return np.asarray(np.clip(q, lo, hi))


def _sweep(
    times: FloatArray, lo: float, hi: float, speed: float, decel: float, rng: np.random.Generator
) -> FloatArray:
    """A periodic sweep between ``lo`` and ``hi``: cruise at ``speed``, turn at ``decel``.

    The turn from ``+speed`` to ``-speed`` overshoots the cruise segment by
    ``speed^2 / (2 decel)``, so the cruise runs between ``lo`` and ``hi`` shrunk by that;
    when the range is too short for a cruise the speed is lowered until it fits.
    """
    length = hi - lo
    speed = min(speed, 0.999 * math.sqrt(decel * length)) if length > 0 else 0.0
    if speed <= 0:
        return np.full(times.shape, lo)
    over = speed * speed / (2.0 * decel)
    cruise = (length - 2.0 * over) / speed
    turn = 2.0 * speed / decel
    period = 2.0 * (cruise + turn)
    tau = (times + rng.uniform(0.0, period)) % period
    c_lo, c_hi = lo + over, hi - over
    s1 = tau - cruise
    s2 = tau - cruise - turn
    s3 = tau - 2.0 * cruise - turn
    x = np.select(
        [tau < cruise, tau < cruise + turn, tau < 2.0 * cruise + turn],
        [
            c_lo + speed * tau,
            c_hi + speed * s1 - 0.5 * decel * s1 * s1,
            c_hi - speed * s2,
        ],
        c_lo - speed * s3 + 0.5 * decel * s3 * s3,
    )
    return x if rng.random() < 0.5 else lo + hi - x


__all__ = [
    "DEFAULT_REVERSAL_RATE",
    "PROFILES",
    "circle_path",
    "joint_motion_path",
    "joint_space_path",
    "line_path",
    "sample_times",
]
