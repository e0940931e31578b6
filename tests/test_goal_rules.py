"""The goal rules in Python floats (targets.rules) against numpy's products of the same
definitions: the bounded twist, the bound test and the axis angle."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
from hypothesis import given, settings
from hypothesis import strategies as st

from hydrolek_ik.targets import axis_angle, target_twist, within

vectors = st.lists(st.floats(-3.0, 3.0), min_size=3, max_size=3).map(np.array)


@settings(max_examples=200, deadline=None)
@given(vectors, vectors, vectors, vectors)
def test_twist_is_the_target_frame_error(
    w_t: np.ndarray, w: np.ndarray, p_t: np.ndarray, p: np.ndarray
) -> None:
    r_t, r = pin.exp3(w_t), pin.exp3(w)
    twist = target_twist(p_t, r_t, p, r)
    assert np.allclose(twist[:3], r_t.T @ (p - p_t), rtol=0.0, atol=1e-12)
    # The same rotation: near a half turn log3 is ill-conditioned (w and -w both give it),
    # so the two products' last bits may pick either; the rotation they stand for agrees.
    assert np.allclose(pin.exp3(twist[3:]), r_t.T @ r, rtol=0.0, atol=1e-9)
    assert np.linalg.norm(twist[3:]) <= np.pi + 1e-12


@settings(max_examples=200, deadline=None)
@given(st.lists(st.floats(-1.0, 1.0), min_size=6, max_size=6), st.integers(0, 5))
def test_within_is_every_component_within_its_bound(twist: list[float], free: int) -> None:
    bounds = np.full(6, 0.5)
    bounds[free] = np.inf
    tw = np.array(twist)
    assert within(tw, bounds) == bool(np.all(np.abs(tw) <= bounds))


def test_axis_angle_is_the_angle_between_the_z_axis_and_the_direction() -> None:
    rng = np.random.default_rng(5)
    for _ in range(100):
        r = pin.exp3(rng.uniform(-3, 3, 3))
        d = rng.normal(size=3)
        d /= np.linalg.norm(d)
        expected = math.acos(float(np.clip(r[:, 2] @ d, -1.0, 1.0)))
        assert abs(axis_angle(r, d) - expected) < 1e-7
