"""Section 6.4 of the paper: a singular start that defeats the Jacobian methods.

The Table III planar arm (three 2 m links, joints limited to +/-60 deg) starts straight
(q = 0, tip at (6, 0)) and must reach (5, 0), on the line of the arm. There the Jacobian
is [[0, 0, 0], [6, 4, 2]] and the error (-1, 0) is orthogonal to every column, so the
transpose, pseudo-inverse and damped-least-squares steps are all zero and those solvers
stall without moving. IK-PID stalls too (every +/- trial moves the tip off the line).
The state-space solver with section 6.4's matrices (``paper-planar`` preset:
A = -0.5 I, C = -0.05 I, B = [[0, -1], [-1, 0], [-1, -1]] on the planar error, radians)
does not use the Jacobian and reaches the target on the paper's branch
(about 47.7, -60, -19.5 deg; the paper prints 47.6, -60.0, -18.8).

Run::

    python docs/examples/planar_singularity.py
"""

from __future__ import annotations

import numpy as np

from hydrolek_ik.description import bundled_urdf
from hydrolek_ik.exceptions import UsageError
from hydrolek_ik.model import RobotModel
from hydrolek_ik.solvers import SolveOptions, create_solver


def main() -> None:
    """Solve the singular case with every method and print the outcomes."""
    chain = RobotModel.load(bundled_urdf("planar_3dof")).chain("base_link", "tool0")
    q0 = np.zeros(chain.n)
    target = np.array([5.0, 0.0, 0.0])
    print(f"start q = {q0} -> tip {chain.fk_position(q0)}; target {target}")
    print(f"J(q0) position rows:\n{chain.jacobian(q0)[:2]}\n")
    runs = [
        ("transpose", None),
        ("pinv", None),
        ("dls", None),
        ("ik-pid", None),
        ("state-space", "paper-planar"),
        ("state-space", "jacobian"),
    ]
    for name, preset in runs:
        label = name if preset is None else f"{name} ({preset})"
        try:
            solver = create_solver(name, chain, preset=preset)
        except UsageError as exc:
            print(f"{label:28s} unavailable: {exc}")
            continue
        result = solver.solve(target, q0=q0, options=SolveOptions(position_tolerance=1e-3))
        q_deg = np.array2string(np.degrees(result.q), precision=2, suppress_small=True)
        print(
            f"{label:28s} {result.status.value:10s} iterations {result.iterations:4d}  "
            f"error {result.position_error:.2e} m  q = {q_deg} deg"
        )


if __name__ == "__main__":
    main()
