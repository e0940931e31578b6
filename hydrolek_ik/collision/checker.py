"""Collision checking of chain configurations: minimum clearance and constraint rows.

A :class:`CollisionChecker` answers, for the joint vector(s) of one or more chains (every
other joint held fixed), how far the robot is from the obstacles and from itself. It is
built once; construction sorts the model's pairs into

* **static** pairs, whose two bodies keep their relative placement when only the chain
  joints move (chassis vs held arm, held arm vs obstacle...): their distances are
  computed once, here, and pairs found in collision are listed in
  :attr:`CollisionChecker.static_collisions` (with a :class:`StaticCollisionWarning`);
* **dynamic** pairs, checked by branch and bound on every call: capsule lower bounds
  (:mod:`~hydrolek_ik.collision.broadphase`) from the current placements, sorted; exact
  coal distances in that order until the next bound cannot beat the best distance found.
  The minimum is exactly the exhaustive one.

Distances are coal's signed distances [m] (negative: penetration depth). A configuration
is **in collision** when a robot-obstacle distance is below the scene's margin, or an
enabled robot-robot pair is in contact (distance <= 0).

Thread safety: the checker and its model are read-only after construction; Pinocchio
``Data`` and ``GeometryData`` are per thread (created on a thread's first call).
"""

from __future__ import annotations

import copy
import math
import threading
import warnings
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
import pinocchio as pin

from hydrolek_ik.collision.broadphase import candidates, pair_lower_bounds, place_capsules
from hydrolek_ik.collision.model import CollisionModel, JointMapping
from hydrolek_ik.collision.topology import driving_coordinates
from hydrolek_ik.exceptions import InvalidOption
from hydrolek_ik.model import Chain

FloatArray = npt.NDArray[np.float64]

__all__ = ["Clearance", "CollisionChecker", "Constraints", "StaticCollisionWarning"]

_NO_PAIR = ("", "")


class StaticCollisionWarning(UserWarning):
    """Bodies that the chain joints cannot move relative to each other are in collision."""


@dataclass(frozen=True)
class Clearance:
    """Result of :meth:`CollisionChecker.check` (distances in metres).

    Attributes:
        min_clearance_m: Smallest distance over all checked pairs (``inf`` if none).
        closest_pair: The bodies (link or obstacle names) at that distance; an obstacle
            is always second; ``("", "")`` when nothing is checked.
        in_collision: A robot-obstacle distance is below the scene margin, or an enabled
            robot-robot pair has distance <= 0.
        obstacle_clearance_m: Smallest robot-obstacle distance (``inf`` without obstacles).
        self_clearance_m: Smallest distance over enabled robot-robot pairs (``inf`` if none).
    """

    min_clearance_m: float
    closest_pair: tuple[str, str]
    in_collision: bool
    obstacle_clearance_m: float
    self_clearance_m: float


@dataclass(frozen=True)
class Constraints:
    """Distance constraints near a configuration (see :meth:`CollisionChecker.constraints`).

    Attributes:
        distances: Signed distance of each active pair, minus the margin for obstacle
            pairs (so ``>= 0`` means "clear"), shape ``(k,)`` [m].
        gradients: Their gradients with respect to the chain joints, shape ``(k, n)``
            [m/rad or m/m].
        pairs: The ``(body, body)`` names of each row (a link with several shapes can
            appear in several rows with the same names).
        is_obstacle: Whether each row is a robot-obstacle pair.
        pair_indices: Index of each row's pair in the model's checked pairs
            (:attr:`CollisionModel.pair_names`): unique, stable across calls.
    """

    distances: FloatArray
    gradients: FloatArray
    pairs: tuple[tuple[str, str], ...]
    is_obstacle: tuple[bool, ...]
    pair_indices: tuple[int, ...]


class _Category:
    """The dynamic pairs of one kind (obstacle or self) and the static minimum of that kind."""

    def __init__(self, pair_ids: list[int], model: CollisionModel, slot: dict[int, int]) -> None:
        self.pair_ids = np.array(pair_ids, dtype=np.intp)
        self.pair_list = [int(p) for p in pair_ids]
        geoms = [model.pair_geometries[p] for p in pair_ids]
        self.slot1 = np.array([slot[a] for a, _ in geoms], dtype=np.intp)
        self.slot2 = np.array([slot[b] for _, b in geoms], dtype=np.intp)
        self.static_min = math.inf
        self.static_pair = -1


class _Workspace:
    """Per-thread scratch space of a checker: Pinocchio data and capsule buffers."""

    def __init__(self, checker: CollisionChecker) -> None:
        self.data = checker.model.robot.pin_model.createData()
        self.gdata = checker.model.create_geometry_data()
        moving = len(checker._moving)
        self.poses = np.zeros((len(checker._anchor_joints), 4, 4))
        self.capsules = np.concatenate(
            (np.zeros((moving, 7)), np.asarray(checker._fixed_capsules, dtype=float))
        )
        self.moving_capsules = self.capsules[:moving]
        most = max(len(checker._obstacle.pair_list), len(checker._self.pair_list), 1)
        self.bounds = np.empty(most)
        self.order = np.empty(most, dtype=np.intp)
        # Checkers made by with_hold share this workspace; each places its own fixed capsules.
        self.owner: CollisionChecker = checker


class CollisionChecker:
    """Fast collision checks of one or more chains against the scene and the robot itself.

    Args:
        model: The collision model (robot, obstacles, enabled pairs, home).
        chains: The chain (or chains) whose joints move; their joint vectors are what
            :meth:`check` takes.
        hold: Values [rad or m] of joints outside the chains; others stay at home.
        include_static: Whether the static pairs count (the default). False checks only
            the pairs whose distance the chain joints change: "are the moving bodies
            clear?", whatever the held bodies touch among themselves (multi-goal solving
            holds another arm that way, :mod:`hydrolek_ik.multi`).

    Attributes:
        model: The collision model.
        chains: The chains, in order.
        joint_names: Chain joint names in the order of ``q`` (``n`` of them).
        static_collisions: Pairs in collision whatever the chain joints do (empty, and
            no warning, with ``include_static=False``).

    Raises:
        UsageError: Bad chains or hold values (see
            :meth:`~hydrolek_ik.collision.model.CollisionModel.full_configuration`).
    """

    def __init__(
        self,
        model: CollisionModel,
        chains: Chain | Sequence[Chain],
        hold: Mapping[str, float] | None = None,
        *,
        include_static: bool = True,
    ) -> None:
        self.model = model
        self.include_static = bool(include_static)
        self._map = JointMapping(model, chains, hold)
        self.chains = self._map.chains
        self.joint_names = self._map.joint_names
        self.n = self._map.n
        self._local = threading.local()
        self._split_pairs()
        self._evaluate_static()
        # Load (or compile, on a fresh install) the broad-phase kernels now, so that the
        # first solve's budget measures the solve and not Numba.
        self.check(np.concatenate([c.mid_configuration for c in self.chains]))

    # ------------------------------------------------------------------ construction
    def _split_pairs(self) -> None:
        model = self.model
        pin_model = model.robot.pin_model
        varying = set(int(i) for i in self._map.q_index)
        objects = model.geometry_model.geometryObjects
        joints = [int(o.parentJoint) for o in objects]
        drive = [driving_coordinates(pin_model, j, varying) for j in joints]
        dynamic = [p for p, (a, b) in enumerate(model.pair_geometries) if drive[a] != drive[b]]
        self._static = (
            [p for p, (a, b) in enumerate(model.pair_geometries) if drive[a] == drive[b]]
            if self.include_static
            else []
        )
        used = sorted({g for p in dynamic for g in model.pair_geometries[p]})
        # Capsules of geometry objects that some chain joint moves are placed on every call;
        # the others are placed once.
        self._moving = [g for g in used if drive[g]]
        self._fixed = [g for g in used if not drive[g]]
        slot = {g: k for k, g in enumerate(self._moving + self._fixed)}
        # Each moving shape is placed from its *anchor*: the last joint between it and the
        # root that a chain coordinate drives. Joints after the anchor (a held gripper) do
        # not move, so the shape is fixed in the anchor's frame: fewer poses to read.
        anchors = [self._anchor(pin_model, joints[g], varying) for g in self._moving]
        self._anchor_joints = sorted(set(anchors))
        self._anchor_index = np.array(
            [self._anchor_joints.index(a) for a in anchors], dtype=np.intp
        )
        self._moving_parents = [joints[g] for g in self._moving]
        self._obstacle = _Category([p for p in dynamic if model.pair_is_obstacle[p]], model, slot)
        self._self = _Category([p for p in dynamic if not model.pair_is_obstacle[p]], model, slot)
        self._dynamic_count = len(dynamic)

    @staticmethod
    def _anchor(pin_model: pin.Model, joint: int, varying: set[int]) -> int:
        driven = [
            int(j)
            for j in pin_model.supports[joint]
            if j > 0 and pin_model.joints[j].idx_q in varying
        ]
        return driven[-1]

    def _anchored_capsules(self, data: pin.Data) -> None:
        """Capsules of the moving shapes in their anchors' frames (at the hold values)."""
        local = np.empty((len(self._moving), 7))
        for k, (g, parent) in enumerate(zip(self._moving, self._moving_parents, strict=True)):
            anchor = self._anchor_joints[self._anchor_index[k]]
            relative = (data.oMi[anchor].inverse() * data.oMi[parent]).homogeneous
            local[k] = place_capsules(self.model.capsules[g : g + 1], relative[None])[0]
        self._local_capsules = local
        self._local_capsules.setflags(write=False)

    def _evaluate_static(
        self, data: pin.Data | None = None, gdata: pin.GeometryData | None = None
    ) -> None:
        model = self.model
        data = model.robot.pin_model.createData() if data is None else data
        gdata = model.create_geometry_data() if gdata is None else gdata
        pin.forwardKinematics(model.robot.pin_model, data, self._map.base)
        pin.updateGeometryPlacements(model.robot.pin_model, data, model.geometry_model, gdata)
        objects = model.geometry_model.geometryObjects
        fixed_poses = np.array(
            [data.oMi[int(objects[g].parentJoint)].homogeneous for g in self._fixed]
        ).reshape(-1, 4, 4)
        self._fixed_capsules = place_capsules(
            np.ascontiguousarray(model.capsules[self._fixed], dtype=float).reshape(-1, 7),
            fixed_poses,
        )
        self._fixed_capsules.setflags(write=False)
        self._anchored_capsules(data)
        collisions = []
        for p in self._static:
            d = float(pin.computeDistance(model.geometry_model, gdata, p).min_distance)
            category = self._obstacle if model.pair_is_obstacle[p] else self._self
            if d < category.static_min:
                category.static_min, category.static_pair = d, p
            if self._pair_collides(p, d):
                collisions.append(model.pair_names[p])
        self.static_collisions: tuple[tuple[str, str], ...] = tuple(collisions)
        if collisions:
            shown = ", ".join(f"{a}-{b}" for a, b in collisions[:8])
            warnings.warn(
                f"{len(collisions)} pair(s) in collision whatever the chain joints do "
                f"(held joints or scene): {shown}; every check will report a collision",
                StaticCollisionWarning,
                stacklevel=3,
            )

    def _pair_collides(self, pair: int, distance: float) -> bool:
        if self.model.pair_is_obstacle[pair]:
            return distance < self.model.margin
        return distance <= 0.0

    def _workspace(self) -> _Workspace:
        workspace = getattr(self._local, "workspace", None)
        if workspace is None:
            workspace = self._local.workspace = _Workspace(self)
        elif workspace.owner is not self:  # a checker of with_hold took it last
            workspace.capsules[len(self._moving) :] = self._fixed_capsules
            workspace.owner = self
        return workspace

    def with_hold(self, hold: Mapping[str, float] | None) -> CollisionChecker:
        """The same checker with the joints outside the chains held at ``hold`` instead.

        Shares this checker's pair sorting and per-thread scratch space, so it costs a
        forward-kinematics pass and the static pairs instead of a construction (what
        solving one arm against another arm's changing answers needs). ``hold`` replaces
        the constructor's (unnamed joints at home).

        Raises:
            UsageError: Bad hold values, as for the constructor.
        """
        clone = copy.copy(self)
        clone._map = JointMapping(self.model, self.chains, hold)
        for name in ("_obstacle", "_self"):  # the static minima are the clone's own
            category = copy.copy(getattr(self, name))
            category.static_min, category.static_pair = math.inf, -1
            setattr(clone, name, category)
        ws = self._workspace()
        clone._evaluate_static(ws.data, ws.gdata)
        return clone

    # ------------------------------------------------------------------ queries
    @property
    def pair_counts(self) -> dict[str, int]:
        """Number of checked pairs: ``static`` (computed once) and ``dynamic`` (per call)."""
        return {"static": len(self._static), "dynamic": self._dynamic_count}

    @property
    def home(self) -> FloatArray:
        """The chains' joint values in the model's home pose, shape ``(n,)`` (a new array)."""
        return np.array(self._map.base[self._map.q_index])

    def full_configuration(self, q: npt.ArrayLike | Sequence[npt.ArrayLike]) -> FloatArray:
        """The full-robot configuration checked for chain joint vector(s) ``q``."""
        return self._map.full(q)

    def _place(self, q: npt.ArrayLike | Sequence[npt.ArrayLike]) -> _Workspace:
        """Forward kinematics, geometry placements and capsules of the used shapes at ``q``."""
        ws = self._workspace()
        model = self.model.robot.pin_model
        pin.forwardKinematics(model, ws.data, self._map.full(q))
        pin.updateGeometryPlacements(model, ws.data, self.model.geometry_model, ws.gdata)
        oMi = ws.data.oMi
        poses = ws.poses
        for k, j in enumerate(self._anchor_joints):
            poses[k] = oMi[j].homogeneous
        place_capsules(self._local_capsules, poses, self._anchor_index, ws.moving_capsules)
        return ws

    def _minimum(self, ws: _Workspace, category: _Category) -> tuple[float, int]:
        """Exact minimum distance of a category by branch and bound."""
        best, best_pair = category.static_min, category.static_pair
        if not category.pair_list:
            return best, best_pair
        # Only pairs whose bound beats the static minimum, sorted by bound (compiled).
        count = candidates(ws.capsules, category.slot1, category.slot2, best, ws.bounds, ws.order)
        geometry_model, gdata, pairs = self.model.geometry_model, ws.gdata, category.pair_list
        bounds, order = ws.bounds[:count].tolist(), ws.order[:count].tolist()
        for bound, k in zip(bounds, order, strict=True):
            if bound >= best:
                break
            pair = pairs[k]
            d = pin.computeDistance(geometry_model, gdata, pair).min_distance
            if d < best:
                best, best_pair = d, pair
        return float(best), best_pair

    def check(self, q: npt.ArrayLike | Sequence[npt.ArrayLike]) -> Clearance:
        """Clearance of the robot with the chain joints at ``q``.

        Args:
            q: The chains' joint values, ``n`` numbers in :attr:`joint_names` order (or
                one vector per chain).

        Raises:
            InvalidConfiguration: Wrong length or non-finite values.
        """
        ws = self._place(q)
        obstacle, obstacle_pair = self._minimum(ws, self._obstacle)
        own, own_pair = self._minimum(ws, self._self)
        names = self.model.pair_names
        if obstacle <= own:
            minimum, pair = obstacle, obstacle_pair
        else:
            minimum, pair = own, own_pair
        return Clearance(
            min_clearance_m=minimum,
            closest_pair=names[pair] if pair >= 0 else _NO_PAIR,
            in_collision=obstacle < self.model.margin or own <= 0.0,
            obstacle_clearance_m=obstacle,
            self_clearance_m=own,
        )

    def in_collision(self, q: npt.ArrayLike | Sequence[npt.ArrayLike]) -> bool:
        """Shorthand for ``check(q).in_collision``."""
        return self.check(q).in_collision

    def constraints(
        self, q: npt.ArrayLike | Sequence[npt.ArrayLike], activation_distance: float
    ) -> Constraints:
        """Distance rows of the pairs closer than ``activation_distance``, with gradients.

        A row is ``d`` = coal's signed distance (minus the scene margin for obstacle
        pairs) of a dynamic pair with ``d < activation_distance``, and ``grad d`` with
        respect to the chain joints: ``n . (J2(p2) - J1(p1))`` where ``p1, p2`` are the
        witness points, ``n`` the unit normal from body 1 to body 2 and ``Jk(pk)`` the
        linear Jacobian of the point ``pk`` fixed to body ``k`` (zero for a body the
        chains do not move). Exact where the closest points are unique. Static pairs
        (constant distance, zero gradient) are left out. Rows are in pair order.

        Raises:
            InvalidOption: ``activation_distance`` is not a finite number.
            InvalidConfiguration: Bad ``q``.
        """
        if not isinstance(activation_distance, (int, float)) or not math.isfinite(
            activation_distance
        ):
            raise InvalidOption(
                f"activation_distance must be a finite number [m], got {activation_distance!r}"
            )
        ws = self._place(q)
        rows: list[tuple[int, float]] = []
        for category, offset in ((self._obstacle, self.model.margin), (self._self, 0.0)):
            if not category.pair_list:
                continue
            bounds = pair_lower_bounds(ws.capsules, category.slot1, category.slot2)
            for k in np.flatnonzero(bounds - offset < activation_distance).tolist():
                pair = category.pair_list[k]
                d = pin.computeDistance(self.model.geometry_model, ws.gdata, pair).min_distance
                if d - offset < activation_distance:
                    rows.append((pair, d - offset))
        rows.sort()
        return self._rows(ws, rows)

    def _rows(self, ws: _Workspace, rows: list[tuple[int, float]]) -> Constraints:
        model = self.model
        gradients = np.zeros((len(rows), self.n))
        if rows:
            data, gdata = ws.data, ws.gdata
            pin_model = model.robot.pin_model
            # forwardKinematics ran in _place; the joint Jacobians need their own pass.
            pin.computeJointJacobians(pin_model, data)
            objects = model.geometry_model.geometryObjects
            for r, (pair, _) in enumerate(rows):
                result = gdata.distanceResults[pair]
                normal = np.asarray(result.normal, dtype=float)
                g1, g2 = model.pair_geometries[pair]
                j1 = self._point_jacobian(
                    data, int(objects[g1].parentJoint), result.getNearestPoint1()
                )
                j2 = self._point_jacobian(
                    data, int(objects[g2].parentJoint), result.getNearestPoint2()
                )
                gradients[r] = normal @ (j2 - j1)
        return Constraints(
            distances=np.array([d for _, d in rows], dtype=float),
            gradients=gradients,
            pairs=tuple(model.pair_names[p] for p, _ in rows),
            is_obstacle=tuple(model.pair_is_obstacle[p] for p, _ in rows),
            pair_indices=tuple(p for p, _ in rows),
        )

    def _point_jacobian(self, data: pin.Data, joint: int, point: FloatArray) -> FloatArray:
        """Linear Jacobian ``(3, n)`` of a point fixed to ``joint``'s body, chain columns."""
        if joint == 0:
            return np.zeros((3, self.n))
        full = pin.getJointJacobian(
            self.model.robot.pin_model, data, joint, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
        )[:, self._map.v_index]
        lever = np.asarray(point, dtype=float) - np.asarray(data.oMi[joint].translation)
        # v(point) = v(joint origin) + w x lever = J_lin qdot - [lever]x J_ang qdot
        return full[:3] - np.cross(lever, full[3:].T).T

    def constraint_rows(
        self, q: npt.ArrayLike | Sequence[npt.ArrayLike], activation_distance: float
    ) -> tuple[FloatArray, FloatArray]:
        """``(distances (k,), gradients (k, n))`` of :meth:`constraints`."""
        rows = self.constraints(q, activation_distance)
        return rows.distances, rows.gradients
