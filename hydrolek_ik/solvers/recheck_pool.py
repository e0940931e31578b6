"""Worker processes for the batch re-check: started, fed and stopped from the calling process.

A :class:`RecheckWorker` is one process running :mod:`hydrolek_ik.solvers.recheck_worker`
(with this interpreter, so with this Pinocchio): it gets a chain's tip model once, then
jobs of configurations through a memory-mapped file that both processes share (an
anonymous file handed to the worker as an inherited descriptor: nothing is left on disk
if either process dies). :class:`RecheckPool` lends ready workers to batches, thread-safe;
workers start on first demand, in the background (about 0.4 s), so the batch that asked
re-checks alone and later ones share the work. A worker that fails or stops answering is
dropped and its share re-checked by the caller: a batch never depends on a worker.

The pool's size is ``HYDROLEK_IK_RECHECK_WORKERS`` (an integer >= 0; 0 turns workers off),
by default one less than the cores this process may use, at most 7. Workers need POSIX
(descriptor inheritance); elsewhere the pool is empty.
"""

from __future__ import annotations

import atexit
import contextlib
import logging
import mmap
import os
import select
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path
from typing import IO, NoReturn

import numpy as np

from hydrolek_ik.exceptions import InvalidOption
from hydrolek_ik.model import FloatArray
from hydrolek_ik.solvers.recheck_worker import (
    BANNER,
    HEADER,
    JOB,
    MAP,
    MODEL,
    QUIT,
    REPLY,
    job_bytes,
    job_layout,
)

log = logging.getLogger(__name__)
WORKER = Path(__file__).with_name("recheck_worker.py")
ENV = "HYDROLEK_IK_RECHECK_WORKERS"
#: Longest a worker may take per configuration before it is given up [s] (it needs ~1 us).
SECONDS_PER_CONFIGURATION = 1e-3
#: ... and at least this long per job [s].
MIN_JOB_SECONDS = 10.0
#: Workers that never became ready after which a pool stops starting them.
MAX_FAILED_STARTS = 3


class WorkerFailed(RuntimeError):
    """A worker could not take or finish a job (the caller re-checks that share itself)."""


class RecheckWorker:
    """One worker process, its shared file, and the tip models it has been sent."""

    def __init__(self) -> None:
        self._file, self._fd = _anonymous_file()
        self._map: mmap.mmap | None = None
        self._size = 0
        self._known: set[int] = set()
        self._pending: tuple[int, int, bool] | None = None  # k, nq, pose of the job running
        self.failed = False
        self.ready = threading.Event()
        self._proc = subprocess.Popen(
            [sys.executable, str(WORKER)],
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            bufsize=0,
            pass_fds=(self._fd,),
            close_fds=True,
        )
        threading.Thread(
            target=self._await_banner, name="hydrolek-recheck-start", daemon=True
        ).start()

    def _await_banner(self) -> None:
        try:
            banner = self._read(len(BANNER), timeout=120.0)
        except WorkerFailed:
            banner = b""
        if banner == BANNER:
            self.ready.set()
        else:
            self.failed = True
            with contextlib.suppress(subprocess.TimeoutExpired):
                self._proc.wait(timeout=1.0)  # for its exit code
            log.warning(
                "a re-check worker did not start (%s exited with code %s); batches re-check "
                "on the calling thread (set %s=0 to not try)",
                WORKER.name,
                self._proc.poll(),
                ENV,
            )

    # ------------------------------------------------------------------ jobs
    def start(
        self, key: int, payload: bytes, tip: int, q: FloatArray, rotations: FloatArray | None
    ) -> None:
        """Hand over configurations ``q`` ``(k, nq)`` (and target rotations) of tip model ``key``."""
        k, nq = q.shape
        pose = rotations is not None
        try:
            if key not in self._known:
                self._send(HEADER.pack(MODEL, key, len(payload), tip) + payload)
                self._known.add(key)
            self._reserve(job_bytes(k, nq, pose))
            q_view, rot_view = self._views(k, nq, pose)[:2]
            q_view[...] = q
            if rotations is not None:
                rot_view[...] = rotations
            self._send(HEADER.pack(JOB, key, k, int(pose)))
        except OSError as exc:
            self._fail(f"could not hand over a job: {exc}")
        self._pending = (k, nq, pose)

    def collect(self) -> tuple[FloatArray, FloatArray | None, float]:
        """The running job's ``(tips (k, 3), vectors (k, 3) or None, seconds)``."""
        if self._pending is None:
            raise WorkerFailed("no job is running")
        k, nq, pose = self._pending
        self._pending = None
        wait = max(MIN_JOB_SECONDS, SECONDS_PER_CONFIGURATION * k)
        count, seconds = REPLY.unpack(self._read(REPLY.size, timeout=wait))
        if count < 0:
            message = self._read(int(seconds), timeout=1.0).decode(errors="replace")
            self._fail(f"the worker's job failed: {message}")
        if count != k:
            self._fail(f"the worker answered for {count} configurations, not {k}")
        tips, vectors = self._views(k, nq, pose)[2:]
        return tips.copy(), (vectors.copy() if pose else None), float(seconds)

    def abandon(self) -> None:
        """Mark the worker failed if a job is still running (its answer was never read)."""
        if self._pending is not None:
            self.failed = True

    def close(self) -> None:
        """Stop the process (asked, then killed after a second) and release the file."""
        try:
            if self._proc.poll() is None and self._proc.stdin is not None:
                self._proc.stdin.write(HEADER.pack(QUIT, 0, 0, 0))
                self._proc.stdin.close()
        except OSError:
            pass
        try:
            self._proc.wait(timeout=1.0)
        except subprocess.TimeoutExpired:
            self._proc.kill()
            self._proc.wait()
        if self._proc.stdout is not None:
            self._proc.stdout.close()
        if self._map is not None:
            self._map.close()
            self._map = None
        self._file.close()

    # ------------------------------------------------------------------ plumbing
    def _views(self, k: int, nq: int, pose: bool) -> list[FloatArray]:
        return [
            np.ndarray(shape, dtype=np.float64, buffer=self._map, offset=offset)
            for shape, offset in job_layout(k, nq, pose)
        ]

    def _reserve(self, size: int) -> None:
        """Grow the shared file to at least ``size`` bytes (doubling), and remap both sides."""
        if size <= self._size:
            return
        size = max(size, 2 * self._size, mmap.PAGESIZE)
        os.ftruncate(self._fd, size)
        if self._map is not None:
            self._map.close()
        self._map = mmap.mmap(self._fd, size)
        self._size = size
        self._send(HEADER.pack(MAP, self._fd, size, 0))

    def _send(self, data: bytes) -> None:
        stdin = self._proc.stdin
        if stdin is None:
            raise OSError("the worker has no stdin")
        view = memoryview(data)
        while view:  # a raw pipe may take part of a write
            view = view[os.write(stdin.fileno(), view) :]

    def _read(self, size: int, timeout: float) -> bytes:
        stdout: IO[bytes] | None = self._proc.stdout
        if stdout is None:
            self._fail("the worker has no stdout")
        chunks, left = [], size
        while left:
            ready, _, _ = select.select([stdout], [], [], timeout)
            if not ready:
                self._proc.kill()
                self._fail(f"no answer in {timeout:g} s")
            chunk = os.read(stdout.fileno(), left)
            if not chunk:
                self._fail(f"the worker exited (code {self._proc.poll()})")
            chunks.append(chunk)
            left -= len(chunk)
        return b"".join(chunks)

    def _fail(self, message: str) -> NoReturn:
        self.failed = True
        raise WorkerFailed(message)


class RecheckPool:
    """Up to ``size`` workers, lent to one batch at a time each (thread-safe)."""

    def __init__(self, size: int) -> None:
        self.size = size
        self._lock = threading.Lock()
        self._idle: list[RecheckWorker] = []
        self._started = 0
        self._failed_starts = 0

    def acquire(self, wanted: int) -> list[RecheckWorker]:
        """Up to ``wanted`` ready workers (maybe none); starts the pool's missing workers.

        After :data:`MAX_FAILED_STARTS` workers that never became ready, it stops
        starting them (this interpreter cannot run the worker program).
        """
        with self._lock:
            for worker in [w for w in self._idle if w.failed]:
                self._idle.remove(worker)
                self._drop(worker)
                if not worker.ready.is_set():
                    self._failed_starts += 1
            if self._failed_starts >= MAX_FAILED_STARTS and self.size > self._started:
                log.warning("re-check workers do not start; batches re-check on the calling thread")
                self.size = self._started
            taken = [w for w in self._idle if w.ready.is_set() and not w.failed][:wanted]
            for worker in taken:
                self._idle.remove(worker)
            while self._started < self.size:
                try:
                    self._idle.append(RecheckWorker())
                except OSError:
                    self.size = self._started  # this system cannot start them: stop trying
                    break
                self._started += 1
            return taken

    def warm_up(self, timeout: float = 60.0) -> int:
        """Start the pool's workers and wait (at most ``timeout`` s) until they are ready.

        Batches use only ready workers, so the first large batch of a process re-checks
        alone; call this first where that batch is timed. Returns the ready workers.
        """
        deadline = time.monotonic() + timeout
        while True:
            workers = self.acquire(self.size)
            self.release(workers)
            if len(workers) >= self.size or time.monotonic() > deadline:
                return len(workers)
            time.sleep(0.02)

    def release(self, workers: list[RecheckWorker]) -> None:
        """Workers back from a batch (failed ones are stopped)."""
        with self._lock:
            for worker in workers:
                if worker.failed:
                    self._drop(worker)
                else:
                    self._idle.append(worker)

    def close(self) -> None:
        """Stop the idle workers."""
        with self._lock:
            for worker in self._idle:
                worker.close()
            self._started -= len(self._idle)
            self._idle.clear()

    def _drop(self, worker: RecheckWorker) -> None:
        worker.close()
        self._started -= 1


_POOL: RecheckPool | None = None
_POOL_PID = 0
_POOL_LOCK = threading.Lock()


def pool() -> RecheckPool:
    """The process's pool (a fresh one in a forked child: the parent's workers are not its own)."""
    global _POOL, _POOL_PID
    with _POOL_LOCK:
        if _POOL is None or os.getpid() != _POOL_PID:
            _POOL, _POOL_PID = RecheckPool(worker_count()), os.getpid()
        return _POOL


def worker_count() -> int:
    """Workers the pool may start: ``HYDROLEK_IK_RECHECK_WORKERS``, or cores - 1 (at most 7)."""
    value = os.environ.get(ENV)
    if value is not None:
        try:
            count = int(value)
        except ValueError:
            count = -1
        if count < 0:
            raise InvalidOption(
                f"{ENV} must be a whole number of re-check worker processes >= 0 "
                f"(0: re-check on the calling thread only); got {value!r}"
            )
        return count if os.name == "posix" else 0
    if os.name != "posix":
        return 0
    try:
        cores = len(os.sched_getaffinity(0))
    except AttributeError:  # no affinity call (macOS)
        cores = os.cpu_count() or 1
    return max(0, min(7, cores - 1))


def _anonymous_file() -> tuple[IO[bytes], int]:
    """A file with no name (memfd on Linux, an unlinked temporary file elsewhere)."""
    if hasattr(os, "memfd_create"):
        fd = os.memfd_create("hydrolek-recheck")
        return os.fdopen(fd, "r+b", buffering=0), fd
    f = tempfile.TemporaryFile()  # noqa: SIM115 (kept open: the worker maps it)
    return f, f.fileno()


@atexit.register
def _stop_workers() -> None:
    if _POOL is not None and os.getpid() == _POOL_PID:
        _POOL.close()


__all__ = ["ENV", "RecheckPool", "RecheckWorker", "WorkerFailed", "pool", "worker_count"]
