"""The Pinocchio re-check of many answers at once: tip errors of a batch's configurations.

:func:`recheck_errors` is what :meth:`hydrolek_ik.solvers.compiled.CompiledSolver.
solve_batch` verifies its answers with (through :class:`BatchRecheck`), independently of
the compiled kernels: per
configuration one ``pinocchio.forwardKinematics`` and one ``pinocchio.updateFramePlacement``
of the tip, read through live views of the calling thread's ``Data`` into preallocated
arrays; the position errors are then computed for all targets in one vectorised
expression (the same sum, left to right, as :meth:`hydrolek_ik.solvers.base.Problem.error`
of a single solve, so the values are bit-identical to it). Orientation errors take one
``pinocchio.log3`` per target, as a single solve does.

Pinocchio's Python calls hold the GIL, so threads cannot share this loop; it costs about
0.7 us per position target on the machines we measured (``benchmarks/speed.py`` prints it
beside a bare ``forwardKinematics`` loop). What :class:`BatchRecheck` does instead is run
it beside the kernels: the compiled rounds release the GIL, so one background thread
re-checks the targets of finished blocks while the kernel threads solve the next ones.
On two cores that keeps both busy; a pool of re-checking processes would only pay where
there are more cores than the kernels' threads can use while one thread re-checks.
"""

from __future__ import annotations

import threading
import time
from concurrent.futures import Future, ThreadPoolExecutor

import numpy as np
import numpy.typing as npt
import pinocchio as pin

from hydrolek_ik.model import Chain, FloatArray


def recheck_errors(
    chain: Chain, q: FloatArray, positions: FloatArray, rotations: FloatArray | None
) -> tuple[FloatArray, FloatArray]:
    """Position [m] and orientation [rad] errors of the tip at each ``q[i]`` by Pinocchio FK.

    Args:
        chain: The chain (its Pinocchio model and the calling thread's data).
        q: Configurations ``(N, n)``, C-contiguous float64.
        positions: Target positions ``(N, 3)`` in the base frame [m].
        rotations: Target rotations ``(N, 3, 3)``, or None for position-only targets.

    Returns:
        ``(position_error (N,), orientation_error (N,))``; the orientation errors are
        NaN for position-only targets.
    """
    model, data, tip = chain.model, chain.data, chain.tip_id
    fk, update = pin.forwardKinematics, pin.updateFramePlacement
    placement = data.oMf[tip]  # updated in place by updateFramePlacement
    translation = placement.translation  # live views into data
    count = q.shape[0]
    tips = np.empty((count, 3))
    ori_err = np.full(count, np.nan)
    if rotations is None:
        # Copied through memoryviews: slice assignment costs less than numpy's setitem.
        out, source = tips.data.cast("B").cast("d"), translation.data
        j = 0
        for qi in q:
            fk(model, data, qi)
            update(model, data, tip)
            out[j : j + 3] = source
            j += 3
    else:
        rotation = placement.rotation
        log3 = pin.log3
        vectors = np.empty((count, 3))
        for i, qi in enumerate(q):
            fk(model, data, qi)
            update(model, data, tip)
            tips[i] = translation
            vectors[i] = log3(rotations[i] @ rotation.T)
        ori_err = _norms(vectors)
    return _norms(positions - tips), ori_err


class BatchRecheck:
    """Re-checks a batch's answers as their targets finish, in a background thread or at the end.

    :meth:`submit` hands over targets whose answer is final (a converged target is never
    attempted again); with ``background`` they are re-checked by the module's one
    re-check thread while the caller goes on, else when :meth:`finish` runs. :meth:`finish`
    re-checks the rest and waits for the thread. Each target's share of the re-check time
    is that of its group (the cost per target is that of one FK, the same for all).

    Args:
        chain: The chain.
        positions: Target positions ``(N, 3)`` [m].
        rotations: Target rotations ``(N, 3, 3)`` or None (position-only).
        background: Overlap the re-check with the caller's work.
    """

    def __init__(
        self, chain: Chain, positions: FloatArray, rotations: FloatArray | None, background: bool
    ) -> None:
        count = positions.shape[0]
        self.chain = chain
        self.positions = positions
        self.rotations = rotations
        self.background = background
        self.position_error = np.empty(count)
        self.orientation_error = np.full(count, np.nan)
        self.seconds = np.zeros(count)
        self._submitted = np.zeros(count, dtype=np.bool_)
        self._futures: list[Future[None]] = []

    def submit(self, q: FloatArray, indices: npt.NDArray[np.int64]) -> None:
        """Targets ``indices`` are final with configurations ``q`` (clipped, ``(k, n)``)."""
        if not self.background or indices.size == 0:
            return
        self._submitted[indices] = True
        self._futures.append(_executor().submit(self._check, q, indices))

    def finish(self, q: FloatArray) -> None:
        """Re-check every target not submitted (``q`` is all ``(N, n)``), wait for the rest."""
        rest = np.flatnonzero(~self._submitted)
        if rest.size:
            self._check(q[rest] if rest.size < q.shape[0] else q, rest)
        for future in self._futures:
            future.result()  # re-raises an error of the background re-check

    def _check(self, q: FloatArray, indices: npt.NDArray[np.int64]) -> None:
        t0 = time.perf_counter()
        rotations = None if self.rotations is None else self.rotations[indices]
        pos, ori = recheck_errors(self.chain, q, self.positions[indices], rotations)
        self.position_error[indices] = pos
        self.orientation_error[indices] = ori
        self.seconds[indices] = (time.perf_counter() - t0) / indices.size


_EXECUTOR: ThreadPoolExecutor | None = None
_EXECUTOR_LOCK = threading.Lock()


def _executor() -> ThreadPoolExecutor:
    """The one background re-check thread of the process, started on first use."""
    global _EXECUTOR
    with _EXECUTOR_LOCK:
        if _EXECUTOR is None:
            _EXECUTOR = ThreadPoolExecutor(max_workers=1, thread_name_prefix="hydrolek-recheck")
        return _EXECUTOR


def _norms(d: FloatArray) -> FloatArray:
    """Row norms of ``d`` ``(N, 3)``, summed as ``sqrt(d0 d0 + d1 d1 + d2 d2)``."""
    x, y, z = d[:, 0], d[:, 1], d[:, 2]
    return np.asarray(np.sqrt(x * x + y * y + z * z), dtype=np.float64)


__all__ = ["BatchRecheck", "recheck_errors"]
