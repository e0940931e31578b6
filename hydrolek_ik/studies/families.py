"""The families of cases the singularity study runs, each a :class:`Family`.

* ``planar-line``: section 6.4 generalised. The bundled planar arm stretched at angle
  ``phi`` (``q = (phi, 0, 0)``, a singular configuration: every joint's motion is normal
  to the arm) must reach a target on the arm's own line at distance ``r < 6`` m (the
  paper's case is ``phi = 0``, ``r = 5``). The error is along the arm, so ``J^T e = 0``
  exactly at the start. Starts are the stretched arm, exactly or with its two outer
  joints bent by :data:`OFFSETS` (random signs); targets are the tips of uniform
  in-limit configurations whose direction ``phi`` joint 1 can take.
The ``arm-*`` families are on the arm of the command's chain (default: the right
HydroLek arm, on which the facts below were measured).

* ``arm-position-uniform`` / ``arm-pose-uniform``: the standard sweep (uniform
  in-limit configurations, FK'd, from mid-range), as the reference.
* ``arm-position-least``: the arm's least-conditioned region of the position
  Jacobian (its position Jacobian is never singular inside the limits: ``sigma_3`` stays
  above about 0.087 m); starts at local minima of ``sigma_3``, exactly or perturbed by
  :data:`OFFSETS`, targets the FK of configurations :data:`REACH` away from them.
* ``arm-pose-singular``: the same around configurations where the full 6 x 6
  Jacobian *is* singular (``det J = 0`` crosses the interior of the limits), with pose
  targets.

Every family is seeded and its size is one number (``n`` cases).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import least_squares

from hydrolek_ik.description import bundled_urdf
from hydrolek_ik.exceptions import InvalidOption
from hydrolek_ik.model import Chain, FloatArray, RobotModel
from hydrolek_ik.studies.cases import CaseSet
from hydrolek_ik.studies.conditioning import SINGULAR_SIGMA, least_conditioned, sigma_min
from hydrolek_ik.targets import TargetSet, sample_targets

#: Perturbations of a singular (or least-conditioned) start [rad]: 0 = exactly on it.
OFFSETS = (0.0, 1e-3, 1e-2, 1e-1, 0.3)

#: Joint-space distances [rad] of the targets' source configurations from the set point.
REACH = (0.05, 0.2, 0.5)

#: The paper's planar case: target (5, 0, 0) from the stretched arm along x.
PAPER_PLANAR_CASE = (0.0, 5.0)

#: Family names in report order.
FAMILIES = (
    "planar-line",
    "arm-position-uniform",
    "arm-position-least",
    "arm-pose-uniform",
    "arm-pose-singular",
)


@dataclass(frozen=True)
class Family:
    """One family of cases.

    Attributes:
        name: One of :data:`FAMILIES`.
        description: One line for the report.
        chain: The chain solved.
        cases: The cases (targets, starts, sources, groups).
        rows: Jacobian rows the distance is measured on: 3 (position) or 6 (pose).
        offset: ``(N,)`` perturbation of each start from the set point [rad] (NaN: the
            start is mid-range, not near the set).
        singular: True when the family's set is truly singular (``sigma = 0``), False
            when it is only the least-conditioned region.
    """

    name: str
    description: str
    chain: Chain
    cases: CaseSet
    rows: int
    offset: FloatArray
    singular: bool

    @property
    def sigma_start(self) -> FloatArray:
        """``sigma_r`` at each start ``(N,)``."""
        return sigma_min(self.chain, self.cases.starts, self.rows)

    @property
    def sigma_source(self) -> FloatArray:
        """``sigma_r`` at each target's source configuration ``(N,)``."""
        return sigma_min(self.chain, self.cases.sources, self.rows)


def _offset_group(offset: float) -> str:
    return "mid-range start" if math.isnan(offset) else f"start offset {offset:g} rad"


def _unit(rng: np.random.Generator, n: int) -> FloatArray:
    v = rng.standard_normal(n)
    return np.asarray(v / max(float(np.linalg.norm(v)), 1e-300), dtype=float)


def planar_chain() -> Chain:
    """The bundled 3-DOF planar arm of Table III (``base_link`` -> ``tool0``)."""
    return RobotModel.load(bundled_urdf("planar_3dof")).chain("base_link", "tool0")


def _planar_paper_source(chain: Chain) -> FloatArray:
    """A solution of the paper's (5, 0) on its branch (theta2 = -60 deg), by least squares."""
    goal = np.array([PAPER_PLANAR_CASE[1], 0.0, 0.0])

    def res(q: FloatArray) -> FloatArray:
        return np.asarray(chain.fk_position(q) - goal)[:2]

    sol = least_squares(
        res,
        np.radians([47.6, -60.0, -18.8]),
        bounds=(chain.lower, chain.upper),
        xtol=1e-15,
        ftol=1e-15,
        gtol=1e-15,
    )
    return np.asarray(sol.x, dtype=float)


def planar_line(n: int, seed: int = 0, chain: Chain | None = None) -> Family:
    """``planar-line`` (see the module docstring); case 0 is the paper's own."""
    chain = planar_chain() if chain is None else chain
    rng = np.random.default_rng((seed, 64))
    sources, starts, offsets = [_planar_paper_source(chain)], [np.zeros(chain.n)], [0.0]
    limit = float(chain.upper[0])
    while len(sources) < n:
        q = chain.random_configurations(1, rng)[0]
        tip = chain.fk_position(q)
        phi, r = math.atan2(tip[1], tip[0]), math.hypot(tip[0], tip[1])
        if not (abs(phi) < limit and r < 6.0 - 1e-3):
            continue
        offset = OFFSETS[len(sources) % len(OFFSETS)]
        bend = offset * np.where(rng.random(chain.n - 1) < 0.5, -1.0, 1.0)
        starts.append(np.concatenate([[phi], bend]))
        sources.append(q)
        offsets.append(offset)
    return _family(
        "planar-line",
        "planar arm stretched at angle phi (J^T e = 0), target on its line at r < 6 m",
        chain,
        np.array(sources[:n]),
        np.clip(np.array(starts[:n]), chain.lower, chain.upper),
        np.array(offsets[:n]),
        rows=3,
        pose=False,
        singular=True,
        exact_first=np.array([PAPER_PLANAR_CASE[1], 0.0, 0.0]),
    )


def uniform(chain: Chain, n: int, seed: int = 0, pose: bool = False) -> Family:
    """``arm-*-uniform``: the standard sweep's targets from mid-range."""
    targets = sample_targets(chain, n, seed, orientation=pose)
    sources = np.asarray(targets.configurations, dtype=float)
    kind = "pose" if pose else "position"
    return _family(
        f"arm-{kind}-uniform",
        f"{chain.robot.name}: uniform in-limit {kind} targets (the standard sweep, seed {seed}) "
        "from mid-range",
        chain,
        sources,
        np.tile(chain.mid_configuration, (n, 1)),
        np.full(n, math.nan),
        rows=6 if pose else 3,
        pose=pose,
        singular=False,
    )


def near_set(
    chain: Chain, n: int, seed: int = 0, pose: bool = False, minima: int = 8, samples: int = 4000
) -> Family:
    """``arm-position-least`` / ``arm-pose-singular`` (see the module docstring).

    ``minima`` local minima of sigma are searched from the worst of ``samples`` uniform
    configurations (:func:`~hydrolek_ik.studies.conditioning.least_conditioned`).
    """
    rows = 6 if pose else 3
    points = least_conditioned(chain, rows, count=minima, samples=samples, seed=seed)
    if not points:
        raise InvalidOption("no minimum of sigma found (samples too few)")
    if points[0].sigma < SINGULAR_SIGMA:  # a singular set exists: start only on it
        points = [p for p in points if p.sigma < SINGULAR_SIGMA]
    rng = np.random.default_rng((seed, 65 + rows))
    sources, starts, offsets = [], [], []
    for i in range(n):
        centre = points[i % len(points)].q
        offset = OFFSETS[(i // len(points)) % len(OFFSETS)]
        reach = REACH[(i // (len(points) * len(OFFSETS))) % len(REACH)]
        starts.append(centre + offset * _unit(rng, chain.n))
        sources.append(centre + reach * _unit(rng, chain.n))
        offsets.append(offset)
    singular = bool(points[0].sigma < SINGULAR_SIGMA)
    what = "singular full Jacobian" if pose else "least-conditioned position Jacobian"
    return _family(
        "arm-pose-singular" if pose else "arm-position-least",
        f"{chain.robot.name}: starts at {len(points)} local minima of sigma ({what}; lowest "
        f"{points[0].sigma:.3g}), targets {', '.join(f'{r:g}' for r in REACH)} rad away",
        chain,
        np.clip(np.array(sources), chain.lower, chain.upper),
        np.clip(np.array(starts), chain.lower, chain.upper),
        np.array(offsets),
        rows=rows,
        pose=pose,
        singular=singular,
    )


def _family(
    name: str,
    description: str,
    chain: Chain,
    sources: FloatArray,
    starts: FloatArray,
    offsets: FloatArray,
    rows: int,
    pose: bool,
    singular: bool,
    exact_first: FloatArray | None = None,
) -> Family:
    """A family from its sources and starts; ``exact_first`` replaces the first target's
    position (the paper's (5, 0, 0) exactly, not the FK of its least-squares source, which
    is 4e-15 m off and would make ``J^T e`` a round-off residue instead of zero)."""
    poses = chain.fk_batch(sources)
    positions = poses[:, :3, 3].copy()
    if exact_first is not None:
        positions[0] = exact_first
    targets = TargetSet(positions, poses[:, :3, :3].copy() if pose else None, sources.copy())
    groups = np.array([_offset_group(float(o)) for o in offsets])
    cases = CaseSet(targets, starts, sources, groups)
    return Family(name, description, chain, cases, rows, offsets, singular)


def build_families(
    arm: Chain, n: int, seed: int = 0, names: tuple[str, ...] = FAMILIES, quick: bool = False
) -> list[Family]:
    """The families of ``names`` with ``n`` cases each on ``arm`` (and the planar arm).

    ``quick`` searches fewer minima of sigma (4 from 2000 samples instead of 8 from 4000).

    Raises:
        InvalidOption: ``n < 1`` or an unknown family name.
    """
    if n < 1:
        raise InvalidOption(f"n must be >= 1; got {n}")
    unknown = [x for x in names if x not in FAMILIES]
    if unknown:
        raise InvalidOption(f"unknown families {unknown}; choose from {', '.join(FAMILIES)}")
    m, k = (4, 2000) if quick else (8, 4000)
    make = {
        "planar-line": lambda: planar_line(n, seed),
        "arm-position-uniform": lambda: uniform(arm, n, seed),
        "arm-position-least": lambda: near_set(arm, n, seed, minima=m, samples=k),
        "arm-pose-uniform": lambda: uniform(arm, n, seed, pose=True),
        "arm-pose-singular": lambda: near_set(arm, n, seed, True, minima=m, samples=k),
    }
    return [make[x]() for x in names]
