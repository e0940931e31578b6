"""State-space IK: the paper's Algorithm II, a constant linear controller in the loop.

Each iteration ``k`` evaluates the task error ``e(k)`` of the current joints ``theta``
and runs the discrete-time system ``G(z)`` of eq. (14)-(15)::

    dtheta(k)  = C x(k)                   (output, from the state before the update)
    x(k+1)     = A x(k) + B e(k)
    theta(k+1) = sat(theta(k) + dtheta(k))

**Order of the state update.** By default (``state_update = "after-output"``) the output
is computed from the current state and the state is updated afterwards, exactly as
eq. (14) is written: ``x(0) = 0`` so the first iteration does not move, and the joints
respond to an error one iteration later. ``"before-output"`` updates first and outputs
``C x(k+1)`` (no delay). The two give practically the same results (measured: within a
few targets in 1000 on the HydroLek).

**Units and frames.** ``B`` and ``C`` are numbers in the solver's units: ``e`` is taken
in ``length_unit`` metres (orientation rows in ``angle_unit`` radians) after the
``error_frame`` map (``3 x 3``, applied to the position error in the chain's base axes)
and the ``orientation_frame`` map (applied to the rotation-vector error), and ``dtheta``
is in ``angle_unit`` radians (``length_unit`` metres for prismatic joints). Only the
ratio ``s = angle_unit / length_unit`` [rad/m] matters for the closed loop. ``error_rows``
optionally selects which of the (mapped) error components feed ``B``, e.g. ``[0, 1]`` for
a planar arm whose ``B`` is ``n x 2``; without it ``B`` is ``n x 3`` (position targets)
or ``n x 6`` (pose targets).

**Closed loop.** With ``J`` the Jacobian in solver units and ``e(k+1) ~ e(k) - J dtheta``,
a fixed point needs ``x = 0`` (for an invertible ``C``), hence ``B e = 0``: the loop stops
only at zero error (or with joints saturated, or an error in the null space of ``B``).
The joint angles are the integrator; ``x`` is a first-order filter with poles at the
eigenvalues of ``A`` whose steady gain is ``(I - A)^-1``. Near a quasi-steady state the
step is ``dtheta ~ K e`` with ``K = C (I - A)^-1 B``, a Jacobian-free constant gain that
descends while ``J K`` has eigenvalues with positive real part; the paper's
``A = -0.5 I, C = -0.05 I`` give ``K = -B / 30`` (hence its negative-looking ``B``).
Being constant, it fails where the arm's geometry rotates ``J`` too far from what ``B``
assumes; those failures end with joints pinned at a limit (reported ``STALLED``).

**Stall detection.** An iteration is *idle* when the best error so far did not improve
and either no joint moved (``max |dtheta| < 1e-12`` after saturation) or at least one
joint was commanded past a limit and held there. ``stall_iterations`` consecutive idle
iterations end the attempt with ``STALLED``; so do ``patience`` iterations in a row
without any improvement of the best error (a limit cycle away from the target).

**Gain scheduling (optional, beyond the paper).** ``schedule`` replaces the single ``B``
by a small table of ``B`` matrices, one per cell of a grid over some joints: each
iteration picks the cell that the *current* configuration lies in (a few comparisons of
joint values with the cell edges; no Jacobian at solve time). ``hydrolek-ik tune
--strategy scheduled`` builds such tables on uniform bins, ``--strategy scheduled-limits``
on searched, non-uniform bins with limit-aware joint weights per cell (the shipped
HydroLek ``tuned`` preset; see :mod:`hydrolek_ik.tuning`). Without ``schedule`` (the
default) the solver is exactly the constant-``B`` Algorithm II.
"""

from __future__ import annotations

import bisect
import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from hydrolek_ik.exceptions import InvalidOption
from hydrolek_ik.model import Chain, FloatArray
from hydrolek_ik.results import Status
from hydrolek_ik.solvers.base import (
    Problem,
    Solver,
    check_integer,
    check_positive,
)
from hydrolek_ik.solvers.ik_pid import joint_unit_scales

#: The paper's y-up error frame: paper axes = (x, z, -y) of the HydroLek DH base frame.
PAPER_ERROR_FRAME: list[list[float]] = [[1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, -1.0, 0.0]]

#: Section 6.2's hand-tuned ``B`` (6 x 3, position error in the paper's frame).
PAPER_B: list[list[float]] = [
    [0.0, 0.0, 1.0],
    [0.0, -1.0, 0.0],
    [-1.0, -1.0, 0.0],
    [0.0, 0.0, 1.0],
    [0.0, 1.0, 0.0],
    [0.0, 0.0, 0.0],
]

#: Section 6.4's planar-arm ``B`` (3 x 2, error (x, y), angles in radians).
PAPER_PLANAR_B: list[list[float]] = [[0.0, -1.0], [-1.0, 0.0], [-1.0, -1.0]]

#: Length unit of the ``paper`` preset [m] (dm) and its angle unit [rad] (radians):
#: ``s = 10 rad/m``, measured best (see the class docstring).
PAPER_LENGTH_UNIT = 0.1
PAPER_ANGLE_UNIT = 1.0

#: Joints of the bundled HydroLek arms and the DH base frames the paper's frame refers to.
_HYDROLEK_ARMS = {
    "right_base": [f"right_joint_{i}" for i in range(1, 7)],
    "left_base": [f"left_joint_{i}" for i in range(1, 7)],
}

_STATE_UPDATES = ("after-output", "before-output")


@dataclass
class StateSpaceParams:
    """Parameters of :class:`StateSpaceSolver` (JSON-friendly: nested lists and floats).

    Attributes:
        A: State matrix ``(n, n)``.
        B: Input matrix ``(n, m)``: ``m = 3`` (position), ``6`` (pose: position rows, then
            orientation rows), or ``len(error_rows)``. [angle units per length unit]
        C: Output matrix ``(n, n)``.
        length_unit: Metres per solver length unit of the error (default
            :data:`PAPER_LENGTH_UNIT` = 0.1: decimetres).
        angle_unit: Radians per solver angle unit of ``dtheta`` (default
            :data:`PAPER_ANGLE_UNIT` = 1.0: radians). With the default length unit the
            scale is ``s = angle_unit / length_unit = 10 rad/m``, the unit the ``paper``
            preset was measured to work best in (see :class:`StateSpaceSolver`).
        error_frame: ``(3, 3)`` map applied to the position error (base axes) before
            ``B``; None = identity. The ``paper`` preset uses the paper's y-up axes
            ``(x, z, -y)`` of the DH base frame.
        orientation_frame: ``(3, 3)`` map applied to the rotation-vector error (pose
            targets) before ``B``; None = identity.
        error_rows: Indices of the mapped error components fed to ``B`` (e.g. ``[0, 1]``
            for a planar arm); None = all (3 for position, 6 for pose targets).
        state_update: ``"after-output"`` (eq. 14 as printed: ``dtheta = C x(k)``, then
            ``x(k+1) = A x(k) + B e(k)``) or ``"before-output"`` (``dtheta = C x(k+1)``).
        stall_iterations: Consecutive idle iterations (no improvement of the best error
            while nothing moves or a joint is held at a limit) that count as a stall.
        patience: Iterations without any improvement of the best error (e.g. a limit
            cycle) that also count as a stall.
        schedule: Optional gain schedule ``{"joints": [j1, ...], "edges": [[...], ...],
            "B": [B_0, ..., B_{K-1}]}``: ``edges[i]`` are increasing joint values [rad or
            m] splitting joint ``joints[i]`` into ``len(edges[i]) + 1`` bins; the cell of
            a configuration is ``sum_i bin_i * stride_i`` (C order: the last listed
            joint varies fastest) and ``B_cell`` (same shape, units and frame as ``B``)
            is used in place of ``B`` while the configuration is in that cell. None =
            constant ``B`` (the paper's algorithm).
    """

    A: Any = None
    B: Any = None
    C: Any = None
    length_unit: float = PAPER_LENGTH_UNIT
    angle_unit: float = PAPER_ANGLE_UNIT
    error_frame: Any = None
    orientation_frame: Any = None
    error_rows: Any = None
    state_update: str = "after-output"
    stall_iterations: int = 25
    patience: int = 200
    schedule: Any = None


def _matrix(name: str, value: Any, shape: tuple[int | None, int | None], hint: str) -> FloatArray:
    """``value`` as a finite float matrix of ``shape`` (None = any size), else InvalidOption."""
    expected = "(" + ", ".join("m" if s is None else str(s) for s in shape) + ")"
    if value is None:
        raise InvalidOption(
            f"state-space: {name} is required, shape {expected} ({hint}); "
            f"use a preset (paper, jacobian, ...) or pass it as a nested list"
        )
    try:
        arr = np.array(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InvalidOption(
            f"state-space: {name} must be a numeric matrix {expected}: {exc}"
        ) from exc
    ok = arr.ndim == 2 and all(s is None or a == s for a, s in zip(arr.shape, shape, strict=True))
    if not ok:
        raise InvalidOption(
            f"state-space: {name} must have shape {expected} ({hint}); got shape {arr.shape}"
        )
    if not np.all(np.isfinite(arr)):
        raise InvalidOption(f"state-space: {name} has non-finite entries")
    return arr


def _check_schedule(value: Any, n: int, b_shape: tuple[int, ...]) -> dict[str, Any]:
    """Validate a gain schedule (see :class:`StateSpaceParams`); returns it normalised."""
    if not isinstance(value, dict) or set(value) != {"joints", "edges", "B"}:
        raise InvalidOption(
            "state-space: schedule must be a mapping with keys 'joints', 'edges' and 'B'"
        )
    joints = value["joints"]
    edges = value["edges"]
    if (
        not isinstance(joints, (list, tuple))
        or not joints
        or any(isinstance(j, bool) or not isinstance(j, (int, np.integer)) for j in joints)
        or any(not 0 <= int(j) < n for j in joints)
        or len(set(int(j) for j in joints)) != len(joints)
    ):
        raise InvalidOption(
            f"state-space: schedule joints must be distinct joint indices in 0..{n - 1}; "
            f"got {joints!r}"
        )
    if not isinstance(edges, (list, tuple)) or len(edges) != len(joints):
        raise InvalidOption("state-space: schedule edges must give one list per scheduled joint")
    clean_edges: list[list[float]] = []
    cells = 1
    for e in edges:
        try:
            arr = np.asarray(e, dtype=float)
        except (TypeError, ValueError) as exc:
            raise InvalidOption(f"state-space: schedule edges must be numbers: {exc}") from exc
        if arr.ndim != 1 or not np.all(np.isfinite(arr)) or np.any(np.diff(arr) <= 0):
            raise InvalidOption(
                "state-space: each schedule edge list must be finite and strictly increasing"
            )
        clean_edges.append(arr.tolist())
        cells *= arr.size + 1
    try:
        table = np.asarray(value["B"], dtype=float)
    except (TypeError, ValueError) as exc:
        raise InvalidOption(f"state-space: schedule B must be numeric matrices: {exc}") from exc
    if table.shape != (cells, *b_shape):
        raise InvalidOption(
            f"state-space: schedule B must hold {cells} matrices of shape {tuple(b_shape)} "
            f"(one per cell); got shape {table.shape} (pass schedule=None for a constant B)"
        )
    if not np.all(np.isfinite(table)):
        raise InvalidOption("state-space: schedule B has non-finite entries")
    return {"joints": [int(j) for j in joints], "edges": clean_edges, "B": table}


def is_hydrolek_arm(chain: Chain) -> bool:
    """True for a bundled HydroLek arm chain: DH base frame to tip, joints ``*_joint_1..6``."""
    joints = _HYDROLEK_ARMS.get(chain.base_frame)
    return joints is not None and list(chain.joint_names) == joints


def is_planar_3dof(chain: Chain) -> bool:
    """True for the bundled 3-DOF planar arm of Table III."""
    return chain.robot.name == "planar_3dof" and chain.n == 3


#: Loop gain of the ``jacobian`` preset (measured best of 0.3 to 1.0 on the HydroLek).
JACOBIAN_GAIN = 0.7


def _inverse_condition(jac: FloatArray, rank: int) -> float:
    sv = np.linalg.svd(jac, compute_uv=False)
    return float(sv[rank - 1] / sv[0]) if sv[0] > 0 else 0.0


def reference_configuration(chain: Chain, min_inverse_condition: float = 0.1) -> FloatArray:
    """Configuration at which the ``jacobian`` preset linearises the chain, shape ``(n,)``.

    The mid-range of the limits, unless the position Jacobian there is (nearly) singular
    (``sigma_r / sigma_1 < min_inverse_condition``, ``r`` its generic rank, e.g. 2 for a
    planar arm): then the nearest (in range-normalised distance) of 256 seeded
    configurations within the middle half of the limits that is well conditioned, or the
    best conditioned of them when none is.
    """
    mid = chain.mid_configuration
    span = chain.upper - chain.lower
    rng = np.random.default_rng(0)
    candidates = mid + 0.5 * span * (rng.random((256, chain.n)) - 0.5)
    jacs = chain.jacobian_batch(candidates)[:, :3, :]
    rank = max(1, max(int(np.linalg.matrix_rank(j, tol=1e-9)) for j in jacs[:16]))
    if _inverse_condition(chain.jacobian(mid)[:3], rank) >= min_inverse_condition:
        return mid
    conds = np.array([_inverse_condition(j, rank) for j in jacs])
    good = np.flatnonzero(conds >= min_inverse_condition)
    if good.size == 0:
        return np.asarray(candidates[int(np.argmax(conds))])
    dist = np.linalg.norm((candidates[good] - mid) / np.where(span > 0, span, 1.0), axis=1)
    return np.asarray(candidates[good[int(np.argmin(dist))]])


def jacobian_preset(
    chain: Chain, gain: float = JACOBIAN_GAIN, pose: bool = False
) -> dict[str, Any]:
    """The ``jacobian`` preset: a constant pseudo-inverse gain from the model, SI units.

    ``A = 0``, ``C = I``, ``B = gain * pinv(J_ref)`` with ``J_ref`` the position rows of
    the Jacobian at :func:`reference_configuration` (the mid-range when well
    conditioned), in metres and radians, and ``state_update = "before-output"``. Then
    ``x(k+1) = B e(k)`` and ``dtheta(k) = C x(k+1) = gain * pinv(J_ref) e(k)``: the state
    is just the scaled error and the joint angles are the integrator, a chord
    (fixed-Jacobian Newton) iteration. Linearised at ``q_ref``, the error obeys
    ``e(k+1) = (I - gain J J_ref^+) e(k) = (1 - gain) e(k)`` in the range of ``J_ref``:
    a stable first-order loop for ``0 < gain < 2`` (0.7 leaves margin for ``J(q)``
    drifting away from ``J_ref``; measured best of 0.3 to 1.0). It stays convergent while
    ``J(q) J_ref^+`` keeps eigenvalues with positive real part, i.e. while the arm is not
    rotated too far from ``q_ref``. (With the delayed ``"after-output"`` order the same
    ``B`` gives ``z^2 - z + gain = 0``, poorly damped for gain > 0.5.) A leaky integrator
    in ``x`` (``A = a I``, ``0 < a < 1``, ``B`` scaled by ``1 - a`` for the same steady
    gain) only slowed convergence and lost targets on the HydroLek.

    With ``pose=True`` (the ``jacobian-pose`` preset) ``B`` is ``gain * pinv`` of the full
    ``6 x n`` Jacobian, for targets with an orientation (error in m, then rad). A constant
    gain covers far less of the workspace for poses than for positions (measured: 65 % of
    HydroLek pose targets, 9 % on the Panda); use ``lm`` when poses matter.

    Args:
        chain: The chain.
        gain: Loop gain, ``0 < gain < 2``.
        pose: Build the ``n x 6`` gain for pose targets instead of ``n x 3``.
    """
    jac = chain.jacobian(reference_configuration(chain))
    if not pose:
        jac = jac[:3]
    return model_gain_params(gain * np.linalg.pinv(jac, rcond=1e-6), leak=0.0)


def model_gain_params(b: Any, leak: float = 0.0) -> dict[str, Any]:
    """Parameters of a model-derived gain ``B`` in SI units on the base-frame error.

    ``A = leak * I``, ``C = I``, ``state_update = "before-output"``: the state is the
    (leaky) scaled error and the joints integrate it (see :func:`jacobian_preset`).
    Shared by the ``jacobian`` presets and the tuner's Jacobian-based strategies.

    Args:
        b: Gain matrix ``(n, 3)`` or ``(n, 6)`` [rad or m per m / rad].
        leak: Diagonal of ``A``.
    """
    b_arr = np.asarray(b, dtype=float)
    n = b_arr.shape[0]
    return {
        "A": (leak * np.eye(n)).tolist(),
        "B": b_arr.tolist(),
        "C": np.eye(n).tolist(),
        "length_unit": 1.0,
        "angle_unit": 1.0,
        "error_frame": None,
        "orientation_frame": None,
        "error_rows": None,
        "state_update": "before-output",
    }


class StateSpaceSolver(Solver):
    """The paper's state-space solver (Algorithm II): ``x+ = A x + B e``, ``dtheta = C x``.

    Presets:

    * ``paper`` (bundled HydroLek arms only, ``right_base``/``left_base`` -> tip with
      joints ``*_joint_1..6``): section 6.2's hand-tuned ``A = -0.5 I``, ``B`` as printed,
      ``C = -0.05 I``, with the error in the paper's y-up frame (``(x, z, -y)`` of the DH
      base frame), lengths in decimetres and angles in radians
      (:data:`PAPER_LENGTH_UNIT` = 0.1 m, :data:`PAPER_ANGLE_UNIT` = 1.0 rad, so
      ``s = 10 rad/m``). The paper does not state its units; NOTES (``shared/paper/
      NOTES.md``, "Units and frames") says the hand-tuned matrices work for ``s`` between
      about 1 and 10 rad/m and collapse at mm/deg. The unit was chosen by measurement
      (300 seeded targets from the clipped zero start): cm/deg (``s = 1.745 rad/m``)
      reaches the same success count with about 6x more iterations (median 303 against
      49), and mm/deg (``s = 17.45 rad/m``), though fine with the printed order, is at the
      edge of stability: it collapses with the ``"before-output"`` order (82 of 300
      against about 210), whereas dm/rad gives the same count with either order.
    * ``paper-planar`` (bundled ``planar_3dof`` only): section 6.4's ``A = -0.5 I3``,
      ``C = -0.05 I3``, ``B = [[0,-1],[-1,0],[-1,-1]]`` on the planar error ``(x, y)``
      (``error_rows = [0, 1]``), lengths in the model's units (m), angles in radians.
    * ``jacobian`` (any chain): ``A = 0``, ``C = I``, ``B = 0.7 pinv(J(q_ref))`` (``q_ref`` =
      mid-range unless singular there), no output delay, SI units (see
      :func:`jacobian_preset`).

    The default is ``paper`` when available, else ``jacobian`` (``paper-planar`` is never
    the default: on uniformly sampled planar targets ``jacobian`` reaches more).
    """

    name = "state-space"
    description = "state-space IK (Algorithm II): constant linear controller x+ = Ax + Be, dq = Cx"
    Params = StateSpaceParams
    default_max_iterations = 2000

    def presets(self) -> dict[str, dict[str, Any]]:
        """Presets available on this chain (see the class docstring)."""
        cached = getattr(self, "_presets_cache", None)
        if cached is not None:
            return dict(cached)
        chain = self.chain
        out: dict[str, dict[str, Any]] = {}
        n = chain.n
        if is_hydrolek_arm(chain):
            out["paper"] = {
                "A": (-0.5 * np.eye(n)).tolist(),
                "B": [row[:] for row in PAPER_B],
                "C": (-0.05 * np.eye(n)).tolist(),
                "length_unit": PAPER_LENGTH_UNIT,
                "angle_unit": PAPER_ANGLE_UNIT,
                "error_frame": [row[:] for row in PAPER_ERROR_FRAME],
                "orientation_frame": None,
                "error_rows": None,
                "state_update": "after-output",
            }
        if is_planar_3dof(chain):
            out["paper-planar"] = {
                "A": (-0.5 * np.eye(3)).tolist(),
                "B": [row[:] for row in PAPER_PLANAR_B],
                "C": (-0.05 * np.eye(3)).tolist(),
                "length_unit": 1.0,
                "angle_unit": 1.0,
                "error_frame": None,
                "orientation_frame": None,
                "error_rows": [0, 1],
                "state_update": "after-output",
            }
        out["jacobian"] = jacobian_preset(chain)
        out["jacobian-pose"] = jacobian_preset(chain, pose=True)
        self._presets_cache = out
        return dict(out)

    def default_preset(self) -> str:
        """``paper`` on a HydroLek arm, else ``jacobian`` (also on the planar arm)."""
        return "paper" if is_hydrolek_arm(self.chain) else "jacobian"

    def validate_params(self, params: StateSpaceParams) -> StateSpaceParams:
        n = self.chain.n
        params.A = _matrix("A", params.A, (n, n), f"n x n, n = {n} joints")
        params.C = _matrix("C", params.C, (n, n), f"n x n, n = {n} joints")
        rows = params.error_rows
        if rows is not None:
            if isinstance(rows, (str, bytes)) or not hasattr(rows, "__iter__"):
                raise InvalidOption(
                    f"state-space: error_rows must be a list of indices; got {rows!r}"
                )
            rows = list(rows)
            if (
                not rows
                or any(isinstance(r, bool) or not isinstance(r, (int, np.integer)) for r in rows)
                or any(not 0 <= int(r) < 6 for r in rows)
                or len(set(int(r) for r in rows)) != len(rows)
            ):
                raise InvalidOption(
                    f"state-space: error_rows must be distinct indices in 0..5 (0-2 position, "
                    f"3-5 orientation); got {params.error_rows!r}"
                )
            params.error_rows = [int(r) for r in rows]
            params.B = _matrix(
                "B", params.B, (n, len(rows)), f"n x len(error_rows) = {n} x {len(rows)}"
            )
        else:
            params.B = _matrix(
                "B", params.B, (n, None), f"n x 3 (position) or n x 6 (pose), n = {n}"
            )
            if params.B.shape[1] not in (3, 6):
                raise InvalidOption(
                    f"state-space: B must have shape ({n}, 3) for position or ({n}, 6) for pose "
                    f"targets (or give error_rows); got shape {params.B.shape}"
                )
        for name in ("error_frame", "orientation_frame"):
            value = getattr(params, name)
            if value is not None:
                setattr(params, name, _matrix(name, value, (3, 3), "3 x 3 axis map"))
        params.length_unit = check_positive(self.name, "length_unit", params.length_unit)
        params.angle_unit = check_positive(self.name, "angle_unit", params.angle_unit)
        if params.state_update not in _STATE_UPDATES:
            raise InvalidOption(
                f"state-space: state_update must be one of {', '.join(_STATE_UPDATES)}; "
                f"got {params.state_update!r}"
            )
        params.stall_iterations = check_integer(
            self.name, "stall_iterations", params.stall_iterations
        )
        params.patience = check_integer(self.name, "patience", params.patience)
        if params.schedule is not None:
            params.schedule = _check_schedule(params.schedule, n, params.B.shape)
        return params

    def setup(self) -> None:
        p = self.params
        self._a = np.ascontiguousarray(p.A)
        # Output in SI: dtheta [rad or m] = diag(joint unit) C x.
        self._c = joint_unit_scales(self.chain, p.length_unit, p.angle_unit)[:, None] * p.C
        self._b_cache: dict[int, FloatArray] = {}
        self._a_is_zero = not np.any(self._a)
        self._last_x: FloatArray | None = None
        self._table_cache: dict[int, FloatArray] = {}
        sched = p.schedule
        if sched is not None:
            self._sched_joints = [int(j) for j in sched["joints"]]
            self._sched_edges = [[float(v) for v in e] for e in sched["edges"]]
            strides = []
            stride = 1
            for edges in reversed(self._sched_edges):
                strides.append(stride)
                stride *= len(edges) + 1
            self._sched_strides = strides[::-1]

    @property
    def supports_orientation(self) -> bool:  # type: ignore[override]
        """True when the current parameters can take a pose (6-D) error.

        That is when ``B`` has 6 columns (without ``error_rows``), or when ``error_rows``
        selects at least one orientation component (rows 3-5). The presets' ``B`` are
        ``n x 3`` (position only), so a pose target needs a ``B`` of shape ``(n, 6)``.
        """
        return self.orientation_unsupported_reason() is None

    def orientation_unsupported_reason(self) -> str | None:
        """Why the current parameters cannot solve pose targets, or None when they can."""
        p = self.params
        n = self.chain.n
        if p.error_rows is None:
            if p.B.shape[1] == 6:
                return None
            return (
                f"solver {self.name!r} solves position-only targets with preset "
                f"{self.preset!r}: its B has shape {tuple(p.B.shape)} (n x 3, position "
                f"error only), and a pose target needs B of shape ({n}, 6) (position rows, "
                f"then orientation rows) or error_rows selecting orientation rows 3-5"
            )
        if any(r >= 3 for r in p.error_rows):
            return None
        return (
            f"solver {self.name!r} solves position-only targets with preset "
            f"{self.preset!r}: its error_rows {list(p.error_rows)} select no orientation "
            f"component (3-5), so a pose target's orientation error would never reach B; "
            f"use B of shape ({n}, 6) or error_rows including 3, 4 or 5"
        )

    def effective_input_matrix(self, dim: int) -> FloatArray:
        """``B`` acting on the SI error ``e`` (``(dim,)``, m then rad), shape ``(n, dim)``.

        Folds the unit scales, the frame maps and ``error_rows`` into one matrix.

        Raises:
            InvalidOption: ``B`` does not fit an error of dimension ``dim``.
        """
        cached = self._b_cache.get(dim)
        if cached is not None:
            return cached
        p = self.params
        n = self.chain.n
        frame = np.eye(3) if p.error_frame is None else p.error_frame
        ori_frame = np.eye(3) if p.orientation_frame is None else p.orientation_frame
        mapping = np.zeros((dim, dim))  # SI error -> solver-unit error in the mapped axes
        mapping[:3, :3] = frame / p.length_unit
        if dim == 6:
            mapping[3:, 3:] = ori_frame / p.angle_unit
        if p.error_rows is not None:
            bad = [r for r in p.error_rows if r >= dim]
            if bad:
                raise InvalidOption(
                    f"state-space: error_rows {bad} need a pose target (the error has {dim} rows)"
                )
            selected = mapping[p.error_rows]
        else:
            if p.B.shape[1] != dim:
                kind = "position-only" if dim == 3 else "pose"
                raise InvalidOption(
                    f"state-space: B has shape {p.B.shape} but {kind} targets need B of shape "
                    f"({n}, {dim}) (or error_rows selecting {p.B.shape[1]} error components)"
                )
            selected = mapping
        b_eff = np.ascontiguousarray(p.B @ selected)
        self._b_cache[dim] = b_eff
        self._selected = selected
        return b_eff

    def effective_input_table(self, dim: int) -> FloatArray | None:
        """The scheduled ``B`` table acting on the SI error, ``(K, n, dim)``; None unscheduled."""
        if self.params.schedule is None:
            return None
        cached = self._table_cache.get(dim)
        if cached is not None:
            return cached
        self._b_cache.pop(dim, None)
        self.effective_input_matrix(dim)  # validates dim, sets the SI mapping
        table = np.ascontiguousarray(np.asarray(self.params.schedule["B"]) @ self._selected)
        self._table_cache[dim] = table
        return table

    def schedule_cell(self, q: FloatArray) -> int:
        """Index of the schedule cell containing ``q`` (0 when unscheduled)."""
        if self.params.schedule is None:
            return 0
        cell = 0
        for j, edges, stride in zip(
            self._sched_joints, self._sched_edges, self._sched_strides, strict=True
        ):
            cell += stride * bisect.bisect_right(edges, float(q[j]))
        return cell

    def parameters_dict(self) -> dict[str, Any]:
        """The parameters as JSON-ready values (the schedule's ``B`` table as nested lists)."""
        out = super().parameters_dict()
        sched = out.get("schedule")
        if sched is not None:
            out["schedule"] = {
                "joints": list(sched["joints"]),
                "edges": [list(e) for e in sched["edges"]],
                "B": np.asarray(sched["B"]).tolist(),
            }
        return out

    def attempt_extras(self) -> dict[str, Any]:
        """Final controller state ``x`` of the last attempt (``state``)."""
        x = self._last_x
        return {} if x is None else {"state": [float(v) for v in x]}

    def _solve_once(self, problem: Problem, q: FloatArray) -> tuple[Status, int]:
        b = self.effective_input_matrix(problem.dim)
        table = self.effective_input_table(problem.dim)
        a, c = self._a, self._c
        a_zero = self._a_is_zero
        before = self.params.state_update == "before-output"
        stall_limit = self.params.stall_iterations
        patience = self.params.patience
        since_best = 0
        lower, upper = self.chain.lower, self.chain.upper
        n = self.chain.n
        x = np.zeros(n)
        x_next = np.empty(n)  # the two state buffers swap roles each iteration
        dq = np.empty(n)
        prev = np.empty(n)
        be = np.empty(n)
        self._last_x = None  # set (a copy of the final state) on every return below
        best = math.inf
        idle = 0
        pose = problem.dim == 6
        for k in range(problem.max_iterations):
            e, pos_err, ori_err = problem.error(q)
            if problem.converged(pos_err, ori_err):
                self._last_x = x.copy()
                return Status.CONVERGED, k
            if problem.timed_out():
                self._last_x = x.copy()
                return Status.TIMEOUT, k
            score = pos_err + ori_err if pose else pos_err
            improved = score < best
            if improved:
                best = score
            if table is not None:
                b = table[self.schedule_cell(q)]
            np.dot(b, e, out=be)
            if not before:
                np.dot(c, x, out=dq)
            if a_zero:  # x(k+1) = A x(k) + B e(k), into the spare buffer
                x_next[:] = be
            else:
                np.dot(a, x, out=x_next)
                x_next += be
            x, x_next = x_next, x
            if before:
                np.dot(c, x, out=dq)
            prev[:] = q
            q += dq
            np.clip(q, lower, upper, out=q)
            if improved:
                idle = since_best = 0
                continue
            since_best += 1
            if since_best >= patience:
                self._last_x = x.copy()
                return Status.STALLED, k + 1
            moved = float(np.abs(q - prev).max()) if n else 0.0
            held = bool(np.any((dq != 0.0) & (q == prev)))
            if moved < 1e-12 or held:
                idle += 1
                if idle >= stall_limit:
                    self._last_x = x.copy()
                    return Status.STALLED, k + 1
            else:
                idle = 0
        self._last_x = x.copy()
        e, pos_err, ori_err = problem.error(q)
        if problem.converged(pos_err, ori_err):
            return Status.CONVERGED, problem.max_iterations
        return Status.ITERATION_LIMIT, problem.max_iterations
