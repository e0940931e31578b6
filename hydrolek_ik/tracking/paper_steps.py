"""The paper's two iterations (IK-PID, state-space) as steps with state, within a joint box.

The per-tick controller mode (:mod:`hydrolek_ik.tracking.ticks`) runs a fixed number of
``ik-pid`` or ``state-space`` iterations per control tick, their state (``ik-pid``: the
PID sum and previous error; ``state-space``: ``x``) carried from tick to tick, which the
solvers' whole-attempt kernels do not expose: these classes are those iterations with
their state on the object. (Bounded tracking does not need them: the solvers' own
attempts, compiled and reference, read the problem's joint box.)

Both run in Python on Pinocchio FK. Units as the solvers': errors in their length and angle
units internally, joint values in rad (m for prismatic joints).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pinocchio as pin

from hydrolek_ik.model import Chain, FloatArray
from hydrolek_ik.solvers.paper_support import joint_unit_scales
from hydrolek_ik.solvers.secant import secant_update

#: Solvers with these steps (registered names).
PAPER_SOLVERS = ("ik-pid", "state-space")


class _Tip:
    """Tip placement by Pinocchio."""

    def __init__(self, chain: Chain) -> None:
        self._model, self._data, self._tip = chain.model, chain.data, chain.tip_id

    def placement(self, q: FloatArray) -> tuple[FloatArray, FloatArray]:
        pin.forwardKinematics(self._model, self._data, q)
        m = pin.updateFramePlacement(self._model, self._data, self._tip)
        return m.translation, m.rotation


class IKPIDStep:
    """``ik-pid``'s pass over the joints (Algorithm I), its PID state kept on the object.

    ``sigma`` is the PID sum and ``previous`` the error ``|e(k-1)|`` of the last joint move
    (None before the first); errors are in the solver's units (``length_unit``; pose
    targets combine the angle with ``orientation_scale``, as the solver does).
    """

    def __init__(self, solver: Any) -> None:
        p, chain = solver.params, solver.chain
        self.gains = (float(p.kp), float(p.ki), float(p.kd))
        self.scale = joint_unit_scales(chain, p.length_unit, p.angle_unit).tolist()
        self.inv_len = 1.0 / float(p.length_unit)
        self.ori_w = float(p.orientation_scale) / float(p.angle_unit)
        self.order = list(range(chain.n - 1, -1, -1))  # the last joint first
        self.tip = _Tip(chain)
        self.sigma = 0.0
        self.previous: float | None = None

    def measure(
        self, q: FloatArray, position: FloatArray, rotation: FloatArray | None
    ) -> tuple[float, float, float]:
        """``(|e| in solver units, position error [m], orientation error [rad])`` of ``q``."""
        t, r = self.tip.placement(q)
        dx, dy, dz = position[0] - t[0], position[1] - t[1], position[2] - t[2]
        pos = math.sqrt(dx * dx + dy * dy + dz * dz)
        if rotation is None:
            return pos * self.inv_len, pos, 0.0
        ori = float(np.linalg.norm(pin.log3(rotation @ r.T)))
        a, b = pos * self.inv_len, ori * self.ori_w
        return math.sqrt(a * a + b * b), pos, ori

    def run_pass(
        self,
        q: FloatArray,
        position: FloatArray,
        rotation: FloatArray | None,
        lower: FloatArray,
        upper: FloatArray,
        tolerances: tuple[float, float] | None = None,
    ) -> tuple[bool, bool]:
        """One pass over the joints, moves saturated at ``[lower, upper]``.

        With ``tolerances`` ``(position [m], orientation [rad])`` the pass stops after the
        move that reaches them (the solver's success test after every move).

        Returns:
            ``(moved, reached)``: whether any joint moved, and whether the tolerances
            were reached (False without ``tolerances``).
        """
        kp, ki, kd = self.gains
        err, pos, ori = self.measure(q, position, rotation)
        prev = err if self.previous is None else self.previous
        sigma, moved, reached = self.sigma, False, False
        for i in self.order:
            sigma += err
            step = abs(kp * err + ki * sigma + kd * (err - prev)) * self.scale[i]
            prev = err
            old = float(q[i])
            best = (old, err, pos, ori)
            for value in (min(old + step, float(upper[i])), max(old - step, float(lower[i]))):
                if value != old:
                    q[i] = value
                    trial = self.measure(q, position, rotation)
                    if trial[0] < best[1]:
                        best = (value, *trial)
            q[i] = best[0]
            if best[0] != old:
                moved = True
                err, pos, ori = best[1], best[2], best[3]
                if tolerances is not None and _within(pos, ori, rotation, tolerances):
                    reached = True
                    break
        self.sigma, self.previous = sigma, prev
        return moved, reached


class StateSpaceStep:
    """``state-space``'s ``x+ = A x + B e``, ``dtheta = C x`` (Algorithm II), ``x`` kept.

    With the solver's ``secant`` the gain is corrected as in its attempts
    (:func:`~hydrolek_ik.solvers.secant.secant_update`, reset on entering another
    schedule cell), and the correction is carried from tick to tick. The error's fall is
    taken against the current target (the error the previous tip placement has now, minus
    ``e``), which is the tip's own move: a moving target's motion is not mistaken for the
    arm's response. Call :meth:`error` for ``q`` before each :meth:`step`.
    """

    def __init__(self, solver: Any, dim: int) -> None:
        p, chain = solver.params, solver.chain
        self.solver = solver
        self.a = np.ascontiguousarray(p.A, dtype=float)
        self.a_zero = not np.any(self.a)
        self.c = joint_unit_scales(chain, p.length_unit, p.angle_unit)[:, None] * p.C
        self.b = solver.effective_input_matrix(dim)
        self.table = solver.effective_input_table(dim)
        self.before = p.state_update == "before-output"
        self.tip = _Tip(chain)
        self.e = np.zeros(dim)
        #: The controller state (solver units).
        self.x = np.zeros(chain.n)
        self.secant = bool(p.secant)
        #: The secant-corrected gain and its schedule cell (-1: none yet).
        self.h = np.zeros((chain.n, dim))
        self.cell = -1
        self._q_prev = np.zeros(chain.n)
        self._tip_prev: tuple[FloatArray, FloatArray] | None = None
        self._tip_now: tuple[FloatArray, FloatArray] | None = None
        self._target: tuple[FloatArray, FloatArray | None] | None = None

    def error(self, q: FloatArray, position: FloatArray, rotation: FloatArray | None) -> FloatArray:
        """The task error of ``q`` (m, then the rotation vector in rad), reused buffer."""
        t, r = self.tip.placement(q)
        self._tip_now, self._target = (t.copy(), r.copy()), (position, rotation)
        return self._error_of(self._tip_now, self.e)

    def _error_of(self, tip: tuple[FloatArray, FloatArray], out: FloatArray) -> FloatArray:
        """The error of the tip placement ``tip`` against the last target, into ``out``."""
        if self._target is None:
            raise RuntimeError("StateSpaceStep: call error(q, ...) before step")
        position, rotation = self._target
        out[:3] = position - tip[0]
        if rotation is not None:
            out[3:] = pin.log3(rotation @ tip[1].T)
        return out

    def step(
        self, q: FloatArray, e: FloatArray, lower: FloatArray, upper: FloatArray
    ) -> FloatArray:
        """One iteration on the error ``e`` of ``q``: ``q`` moves (saturated), returns ``dq``."""
        cell = 0 if self.table is None else self.solver.schedule_cell(q)
        b = self.b if self.table is None else self.table[cell]
        if self.secant:
            b = self._corrected(q, e, cell, b)
        be = b @ e
        if self.before:
            self.x = be if self.a_zero else self.a @ self.x + be
            dq = self.c @ self.x
        else:
            dq = self.c @ self.x
            self.x = be if self.a_zero else self.a @ self.x + be
        q += dq
        np.clip(q, lower, upper, out=q)
        return np.asarray(dq)

    def _corrected(self, q: FloatArray, e: FloatArray, cell: int, b: FloatArray) -> FloatArray:
        """The secant-corrected gain for this step (see the class docstring)."""
        if cell != self.cell or self._tip_prev is None:
            self.h[:] = b
            self.cell = cell
        else:
            before = self._error_of(self._tip_prev, np.empty_like(e))
            secant_update(self.h, q - self._q_prev, before - e)
        self._q_prev[:] = q
        self._tip_prev = self._tip_now
        return self.h


def _within(pos: float, ori: float, rotation: FloatArray | None, tol: tuple[float, float]) -> bool:
    return pos <= tol[0] and (rotation is None or ori <= tol[1])


__all__ = ["PAPER_SOLVERS", "IKPIDStep", "StateSpaceStep"]
