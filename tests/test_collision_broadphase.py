"""Broad phase: segment distances and capsule bounds never exceed the true distance."""

from __future__ import annotations

import coal
import numpy as np
import pinocchio as pin
from hypothesis import given, settings
from hypothesis import strategies as st

from hydrolek_ik.collision.broadphase import pair_lower_bounds, place_capsules, segment_distance
from hydrolek_ik.collision.geometry import bounding_capsule

coordinate = st.floats(-2.0, 2.0, allow_nan=False)
point = st.tuples(coordinate, coordinate, coordinate).map(np.array)


def brute_force(a: np.ndarray, b: np.ndarray, c: np.ndarray, d: np.ndarray, n: int = 101) -> float:
    s = np.linspace(0.0, 1.0, n)[:, None]
    first = a + s * (b - a)
    second = c + s * (d - c)
    return float(np.min(np.linalg.norm(first[:, None] - second[None], axis=2)))


@settings(max_examples=300, deadline=None, derandomize=True)
@given(
    a=point,
    b=point,
    c=point,
    d=point,
    degenerate=st.sampled_from(["none", "first", "second", "both", "parallel"]),
)
def test_segment_distance_matches_brute_force(
    a: np.ndarray, b: np.ndarray, c: np.ndarray, d: np.ndarray, degenerate: str
) -> None:
    if degenerate in ("first", "both"):
        b = a.copy()
    if degenerate in ("second", "both"):
        d = c.copy()
    if degenerate == "parallel":
        d = c + 0.7 * (b - a)
    exact = segment_distance(a, b, c, d)
    sampled = brute_force(a, b, c, d)
    assert exact <= sampled + 1e-12  # never above any sampled pair of points
    assert exact >= sampled - 0.03 * (np.linalg.norm(b - a) + np.linalg.norm(d - c)) - 1e-12


shapes = st.one_of(
    st.builds(coal.Box, st.floats(0.01, 1.0), st.floats(0.01, 1.0), st.floats(0.01, 1.0)),
    st.builds(coal.Cylinder, st.floats(0.01, 0.5), st.floats(0.01, 1.5)),
    st.builds(coal.Sphere, st.floats(0.01, 0.5)),
    st.builds(coal.Capsule, st.floats(0.01, 0.5), st.floats(0.01, 1.5)),
    st.builds(coal.Ellipsoid, st.floats(0.01, 0.5), st.floats(0.01, 0.5), st.floats(0.01, 0.5)),
)
poses = st.tuples(
    st.tuples(*[st.floats(-1.0, 1.0)] * 3), st.tuples(*[st.floats(-1.0, 1.0)] * 4)
).map(
    lambda p: pin.SE3(
        pin.Quaternion(np.array(p[1]) + np.array([0, 0, 0, 1.5])).normalized().matrix(),
        np.array(p[0]),
    )
)


@settings(max_examples=300, deadline=None, derandomize=True)
@given(shape1=shapes, pose1=poses, shape2=shapes, pose2=poses, frame=poses)
def test_capsule_bound_never_exceeds_the_coal_distance(
    shape1: coal.CollisionGeometry,
    pose1: pin.SE3,
    shape2: coal.CollisionGeometry,
    pose2: pin.SE3,
    frame: pin.SE3,
) -> None:
    # Capsules are given in a parent frame (pose1/pose2 relative to it), then placed by it.
    local = np.array([bounding_capsule(shape1, pose1), bounding_capsule(shape2, pose2)])
    placed = place_capsules(local, np.array([frame.homogeneous, frame.homogeneous]))
    bound = pair_lower_bounds(placed, np.array([0]), np.array([1]))[0]
    world1, world2 = frame * pose1, frame * pose2
    request, result = coal.DistanceRequest(), coal.DistanceResult()
    distance = coal.distance(
        shape1,
        coal.Transform3s(world1.rotation, world1.translation),
        shape2,
        coal.Transform3s(world2.rotation, world2.translation),
        request,
        result,
    )
    # coal's penetration depths are estimates (EPA); a bound is only required to be below
    # the separation distance, and below zero for overlapping shapes.
    assert bound <= max(distance, 0.0) + 1e-6


def test_capsules_are_exact_for_spheres_and_cylinders() -> None:
    identity = pin.SE3.Identity()
    np.testing.assert_allclose(
        bounding_capsule(coal.Sphere(0.3), identity), [0, 0, 0, 0, 0, 0, 0.3]
    )
    np.testing.assert_allclose(
        bounding_capsule(coal.Cylinder(0.1, 2.0), identity), [0, 0, -1, 0, 0, 1, 0.1]
    )
    box = bounding_capsule(coal.Box(0.2, 2.0, 0.4), identity)  # along the longest side (y)
    np.testing.assert_allclose(box, [0, -1, 0, 0, 1, 0, np.hypot(0.1, 0.2)])
