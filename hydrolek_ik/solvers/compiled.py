"""The base class of solvers whose whole attempt runs in compiled code, and its batch driver.

A :class:`CompiledSolver` implements three things: :meth:`~CompiledSolver._kernel_attempt`
(one attempt in compiled code; what :meth:`~hydrolek_ik.solvers.base.Solver.solve` runs),
:meth:`~CompiledSolver._reference_attempt` (the same algorithm as a plain Python loop, kept
for tests and speed comparisons: :meth:`~CompiledSolver.solve_reference`), and
:meth:`~CompiledSolver._batch_round` (one attempt for every target of a block, in
parallel threads). :meth:`CompiledSolver.solve_batch` runs the rounds: the same starts and
restarts as per-target solves, the wall-clock budget between blocks, per-target times from
the kernels' tick counter, and the Pinocchio re-check of every answer.

Round kernels use :func:`hydrolek_ik.solvers.compiled_kernels.load_start` and
:func:`~hydrolek_ik.solvers.compiled_kernels.record_attempt` around the method's attempt.
"""

from __future__ import annotations

import dataclasses
import math
import time
from abc import abstractmethod
from collections.abc import Callable
from dataclasses import dataclass
from typing import ClassVar

import numpy as np
import numpy.typing as npt
import pinocchio as pin

from hydrolek_ik.exceptions import InvalidOption
from hydrolek_ik.model import FloatArray
from hydrolek_ik.results import STATUS_CODES, BatchResult, Result, Status
from hydrolek_ik.solvers import kinematics
from hydrolek_ik.solvers.base import Attempt, Problem, SolveOptions, Solver, as_target_set
from hydrolek_ik.solvers.tip_kinematics import KernelKinematics
from hydrolek_ik.targets import Target, TargetSet

#: Kernel status codes (:mod:`hydrolek_ik.solvers.kinematics`) -> statuses.
KERNEL_STATUS: dict[int, Status] = {
    kinematics.CONVERGED: Status.CONVERGED,
    kinematics.ITERATION_LIMIT: Status.ITERATION_LIMIT,
    kinematics.STALLED: Status.STALLED,
    kinematics.NUMERICAL_ERROR: Status.NUMERICAL_ERROR,
}

#: Tip kinematics a reference attempt may run on (see :meth:`CompiledSolver.solve_reference`).
REFERENCE_KINEMATICS = ("pinocchio", "kernel")


@dataclass(frozen=True)
class BatchRound:
    """What a round kernel needs: one attempt for each target in :attr:`block`.

    Arrays are C-contiguous; the ``(N, ...)`` ones are indexed by target number, and the
    round kernel reads and updates the in/out ones for the targets of :attr:`block` only.

    Attributes:
        block: Target indices of this round, int64 ``(k,)``.
        attempt: 0 = the given start ``starts[i]``; ``a >= 1`` = ``restarts[a - 1]``.
        starts: Given starts ``(N, n)``.
        restarts: Seeded random restarts ``(attempts - 1, n)``, shared by all targets
            (``chain.random_configurations(attempts - 1, default_rng(seed))``, as solve()).
        positions: Target positions ``(N, 3)`` [m].
        rotations: Target rotations ``(N, 3, 3)`` (identity when position-only).
        pose: True when the targets have orientations.
        position_tolerance: [m]. orientation_tolerance: [rad].
        max_iterations: Iteration limit of one attempt.
        q: In/out best configuration so far ``(N, n)``.
        best: In/out score of ``q`` (position + orientation error) ``(N,)``.
        codes: In/out kernel status code of the best attempt, int64 ``(N,)``.
        iterations: In/out iterations summed over attempts, int64 ``(N,)``.
        attempts: In/out attempts run, int64 ``(N,)``.
        done: In/out converged flags, bool ``(N,)``.
        ticks: In/out kernel ticks (:func:`~hydrolek_ik.solvers.kinematics.ticks`) summed
            over the target's attempts, int64 ``(N,)``.
    """

    block: npt.NDArray[np.int64]
    attempt: int
    starts: FloatArray
    restarts: FloatArray
    positions: FloatArray
    rotations: FloatArray
    pose: bool
    position_tolerance: float
    orientation_tolerance: float
    max_iterations: int
    q: FloatArray
    best: FloatArray
    codes: npt.NDArray[np.int64]
    iterations: npt.NDArray[np.int64]
    attempts: npt.NDArray[np.int64]
    done: npt.NDArray[np.bool_]
    ticks: npt.NDArray[np.int64]


class CompiledSolver(Solver):
    """A solver whose attempt runs in compiled code; its Python reference stays for tests."""

    #: Targets per parallel block of a batch round: the budget is checked between blocks.
    batch_block: ClassVar[int] = 1024

    def _solve_once(self, problem: Problem, q: FloatArray) -> Attempt:
        return self._kernel_attempt(problem, q)

    @abstractmethod
    def _kernel_attempt(self, problem: Problem, q: FloatArray) -> Attempt:
        """One attempt in compiled code (the contract of :meth:`Solver._solve_once`).

        It must honour ``problem.timed_out()`` within a few ms (e.g. by running the
        iterations in chunks) and fill ``problem.trace`` when it is a list.
        """

    @abstractmethod
    def _reference_attempt(self, problem: Problem, q: FloatArray) -> Attempt:
        """The same attempt as a Python loop on ``problem.error`` / ``problem.kinematics``."""

    @abstractmethod
    def _batch_round(self, r: BatchRound) -> None:
        """Attempt ``r.attempt`` for every target of ``r.block`` in parallel, updating ``r``.

        Per target it must do what :func:`~hydrolek_ik.solvers.compiled_kernels.load_start`,
        the attempt of :meth:`_kernel_attempt` (without timeout checks, whole attempt) and
        :func:`~hydrolek_ik.solvers.compiled_kernels.record_attempt` do.
        """

    def solve_reference(
        self,
        target: Target | npt.ArrayLike,
        q0: npt.ArrayLike | None = None,
        options: SolveOptions | None = None,
        kinematics: str = "pinocchio",
    ) -> Result:
        """:meth:`solve` with the Python reference attempt instead of the compiled one.

        Args:
            target, q0, options: As for :meth:`solve` (same restarts, budget, re-check).
            kinematics: ``"pinocchio"``: the attempt evaluates the tip with Pinocchio;
                ``"kernel"``: with the compiled kernel's FK, as the compiled attempt does
                (to compare the two on identical kinematics); the re-check of each
                attempt then uses the kernel's FK too (it equals Pinocchio's to ~1e-12).

        Raises:
            InvalidOption: Unknown ``kinematics``.
        """
        if kinematics not in REFERENCE_KINEMATICS:
            raise InvalidOption(
                f"kinematics must be one of {', '.join(REFERENCE_KINEMATICS)}; got {kinematics!r}"
            )
        tip = KernelKinematics(self.chain) if kinematics == "kernel" else None
        target, start, opts = self._solve_inputs(target, q0, options)
        return self._solve_checked(target, start, opts, tip, self._reference_attempt)

    # ------------------------------------------------------------------ batches
    def _warm_up_batch(self) -> None:
        """Load (or compile) the round kernel now: call it on an empty block.

        Subclasses call this at the end of :meth:`setup`, so that the first timed batch
        measures the solve and not Numba.
        """
        one = TargetSet(np.zeros((1, 3)))
        # Writable starts, as solve_batch passes them (a read-only view would compile a
        # second signature, loaded at the first timed batch).
        r = self._first_round(one, self._batch_starts(1, None), SolveOptions())
        self._batch_round(r)
        self._batch_round(dataclasses.replace(r, pose=True))

    def solve_batch(
        self,
        targets: TargetSet | npt.ArrayLike,
        q0: npt.ArrayLike | None = None,
        options: SolveOptions | None = None,
        progress: Callable[[int], None] | None = None,
    ) -> BatchResult:
        """Solve many targets in parallel threads (compiled; no Python per iteration).

        Same contract and answers as :meth:`Solver.solve_batch` (per target: q, status,
        iterations and attempts of :meth:`solve`). Attempts run in rounds (attempt ``a``
        of every unsolved target, in parallel blocks of :attr:`batch_block`); the budget
        (``options.timeout`` per target, summed) is checked between blocks, and targets
        whose round did not run in time end with their best answer so far and the status
        TIMEOUT. ``time_s`` of a target is its own compute time (kernel ticks over its
        attempts, plus its re-check), so with T threads the times sum to about T times the
        batch's wall time; if the tick counter is unusable, each block's wall time is
        shared equally. No traces.

        With a collision checker attached, a converged answer must also be collision-free,
        which the compiled rounds cannot check: targets are then solved one by one
        (:meth:`Solver.solve_batch`), each with its restarts and its collision re-check.
        """
        if self.collision is not None:
            return super().solve_batch(targets, q0, options, progress)
        tset = as_target_set(targets)
        opts = options if options is not None else SolveOptions()
        if not isinstance(opts, SolveOptions):
            raise InvalidOption(f"options must be SolveOptions; got {type(opts).__name__}")
        self.require_target_kind(tset.has_orientation)
        r = self._first_round(tset, self._batch_starts(len(tset), q0), opts)
        clock = kinematics.TickClock()
        timed_out, shared = self._run_rounds(r, opts, progress)
        clock.stop()
        times = clock.seconds(r.ticks.astype(np.float64)) if clock.usable else shared
        return self._recheck_batch(r, tset.rotations, timed_out, times, opts)

    def _first_round(self, tset: TargetSet, starts: FloatArray, opts: SolveOptions) -> BatchRound:
        """The batch's arrays, for attempt 0 with no block yet."""
        chain = self.chain
        count = len(tset)
        rng = np.random.default_rng(opts.seed)
        restarts = chain.random_configurations(opts.attempts - 1, rng)
        if tset.rotations is not None:
            rotations = _kernel_array(tset.rotations)
        else:
            rotations = np.broadcast_to(np.eye(3), (count, 3, 3)).copy()
        starts = _kernel_array(starts)
        return BatchRound(
            block=np.empty(0, dtype=np.int64),
            attempt=0,
            starts=starts,
            restarts=_kernel_array(restarts),
            positions=_kernel_array(tset.positions),
            rotations=rotations,
            pose=tset.rotations is not None,
            position_tolerance=float(opts.position_tolerance),
            orientation_tolerance=float(opts.orientation_tolerance),
            max_iterations=int(opts.max_iterations or self.default_max_iterations),
            q=starts.copy(),
            best=np.full(count, np.inf),
            codes=np.full(count, kinematics.ITERATION_LIMIT, dtype=np.int64),
            iterations=np.zeros(count, dtype=np.int64),
            attempts=np.zeros(count, dtype=np.int64),
            done=np.zeros(count, dtype=np.bool_),
            ticks=np.zeros(count, dtype=np.int64),
        )

    def _run_rounds(
        self, r: BatchRound, opts: SolveOptions, progress: Callable[[int], None] | None
    ) -> tuple[npt.NDArray[np.bool_], FloatArray]:
        """All attempt rounds; returns the timed-out flags and the block-shared wall times."""
        count = r.q.shape[0]
        timed_out = np.zeros(count, dtype=np.bool_)
        shared = np.zeros(count)
        deadline = time.perf_counter() + opts.timeout * max(1, count)
        for attempt in range(opts.attempts):
            active = np.flatnonzero(~r.done).astype(np.int64)
            if active.size == 0:
                break
            for lo in range(0, active.size, self.batch_block):
                if time.perf_counter() > deadline:
                    timed_out[active[lo:]] = True  # this round never ran for them
                    break
                block = np.ascontiguousarray(active[lo : lo + self.batch_block])
                t0 = time.perf_counter()
                self._batch_round(dataclasses.replace(r, block=block, attempt=attempt))
                shared[block] += (time.perf_counter() - t0) / block.size
            if timed_out.any():
                break
            if progress is not None:
                progress(int(np.count_nonzero(r.done)))
        if progress is not None:
            progress(count)
        return timed_out, shared

    def _recheck_batch(
        self,
        r: BatchRound,
        rotations: FloatArray | None,
        timed_out: npt.NDArray[np.bool_],
        times: FloatArray,
        opts: SolveOptions,
    ) -> BatchResult:
        """Success by Pinocchio FK and the limits, independent of the compiled kernels.

        The re-check's own time per target is added to ``times``.
        """
        chain = self.chain
        count = r.q.shape[0]
        q = np.clip(r.q, chain.lower, chain.upper)
        model, data, tip = chain.model, chain.data, chain.tip_id
        pos_err = np.empty(count)
        ori_err = np.full(count, np.nan)
        times = np.array(times, dtype=np.float64)
        for i in range(count):
            t0 = time.perf_counter()
            pin.forwardKinematics(model, data, q[i])
            placement = pin.updateFramePlacement(model, data, tip)
            d = r.positions[i] - placement.translation
            pos_err[i] = math.sqrt(float(d.dot(d)))
            if rotations is not None:
                ori_err[i] = float(np.linalg.norm(pin.log3(rotations[i] @ placement.rotation.T)))
            times[i] += time.perf_counter() - t0
        success = pos_err <= opts.position_tolerance
        if rotations is not None:
            success &= ori_err <= opts.orientation_tolerance
        return BatchResult(
            q=q,
            success=success,
            status=_batch_status(success, timed_out, r.codes),
            iterations=r.iterations.copy(),
            attempts=np.maximum(r.attempts, 1),
            position_error=pos_err,
            orientation_error=ori_err,
            time_s=times,
            solver=self.name,
        )


def _kernel_array(values: npt.ArrayLike) -> FloatArray:
    """A writable C-contiguous float64 copy (one Numba specialisation for every caller)."""
    return np.array(values, dtype=np.float64, order="C", copy=True)


def _batch_status(
    success: npt.NDArray[np.bool_], timed_out: npt.NDArray[np.bool_], codes: npt.NDArray[np.int64]
) -> npt.NDArray[np.int64]:
    """Status codes of a batch: re-check first, then the budget, then the kernel's claim."""
    status = np.empty(success.shape[0], dtype=np.int64)
    for i in range(success.shape[0]):
        if success[i]:
            status[i] = STATUS_CODES[Status.CONVERGED]
        elif timed_out[i]:
            status[i] = STATUS_CODES[Status.TIMEOUT]
        elif codes[i] == kinematics.CONVERGED:
            status[i] = STATUS_CODES[Status.RECHECK_FAILED]
        else:
            status[i] = STATUS_CODES[kernel_status(int(codes[i]))]
    return status


def kernel_status(code: int) -> Status:
    """The :class:`Status` of a kernel status code (RuntimeError if the code is unknown)."""
    status = KERNEL_STATUS.get(code)
    if status is None:
        raise RuntimeError(f"a compiled kernel returned the unknown status code {code}")
    return status


__all__ = ["KERNEL_STATUS", "BatchRound", "CompiledSolver", "kernel_status"]
