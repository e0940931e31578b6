"""Playback of sweep and track folders in the viewer: scene markers and GUI controls.

* :class:`SweepPlayer`: the sweep's targets as points (green solved, red failed, per run),
  a run dropdown and a slider stepping through the run's solutions, each shown on the
  robot, its target marked.
* :class:`TrackPlayer`: the tip's path (red where a waypoint failed), play/pause and a
  time slider that poses the robot at each waypoint.

Both take an optional GUI ``order`` for their folder and pose the robot through ``apply(joint_names, q)``, the viewer's one way to change
the configuration (it redraws the robot, the gizmos and the sliders). Files are read by
:mod:`hydrolek_ik.viewer.playback`.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from hydrolek_ik.exceptions import UsageError
from hydrolek_ik.model import Chain, FloatArray
from hydrolek_ik.viewer.live import LiveIK
from hydrolek_ik.viewer.playback import SweepPlayback, TrackPlayback, sweep_targets

Apply = Callable[[Sequence[str], FloatArray], None]

SOLVED_COLOR = np.array([40, 170, 60], dtype=np.uint8)
FAILED_COLOR = np.array([230, 30, 30], dtype=np.uint8)
CURRENT_COLOR = (30, 100, 255)
#: Track statuses drawn as fine; any other non-empty status is drawn red.
GOOD_STATUSES = {"", "converged", "ok", "success"}


def _to_world(live: LiveIK, chain: Chain, points: FloatArray) -> FloatArray:
    with live.lock:
        world_T_base = live.state.frame_pose(chain.base_frame)
    return points @ world_T_base[:3, :3].T + world_T_base[:3, 3]


def sweep_chain(live: LiveIK, playback: SweepPlayback) -> Chain:
    """The chain a sweep ran on: from ``run.json``, else the arm with its joints or count."""
    robot = live.robot
    if playback.base in robot.frame_names and playback.tip in robot.frame_names:
        for c in live.chains:
            if (c.base_frame, c.tip_frame) == (playback.base, playback.tip):
                return c
        return robot.chain(str(playback.base), str(playback.tip))
    for c in live.chains:
        if playback.joint_names is not None and list(c.joint_names) == playback.joint_names:
            return c
    for c in live.chains:
        if playback.joint_names is None and c.n == playback.n_joints:
            return c
    raise UsageError(
        f"cannot tell which chain the sweep in {playback.folder} ran on "
        f"({playback.n_joints} joints; no run.json with its base and tip)"
    )


class SweepPlayer:
    """Step through a sweep's solutions (see the module docstring)."""

    def __init__(
        self,
        server: Any,
        live: LiveIK,
        playback: SweepPlayback,
        apply: Apply,
        order: float | None = None,
    ) -> None:
        self._live, self._pb, self._apply = live, playback, apply
        self.chain = sweep_chain(live, playback)
        self.joint_names = playback.joint_names or list(self.chain.joint_names)
        if len(self.joint_names) != playback.n_joints:
            raise UsageError(
                f"{playback.folder}: {playback.n_joints} joint columns, but chain "
                f"{self.chain.base_frame}->{self.chain.tip_frame} has {self.chain.n} joints"
            )
        self.runs = playback.runs()
        self.labels = [f"{s} @ {1e3 * tol:g} mm" for s, tol in self.runs]
        positions, self.targets_note = sweep_targets(playback, self.chain)
        self._positions = positions
        self._scene = server.scene
        self._cloud: Any = None
        self._marker = server.scene.add_icosphere(
            "/playback/current", radius=0.03, color=CURRENT_COLOR
        )
        gui = server.gui
        with gui.add_folder(f"Sweep: {playback.folder.name}", order=order):
            self.run = gui.add_dropdown("Run", self.labels, initial_value=self.labels[0])
            self.step = gui.add_slider("Solution", min=0, max=1, step=1, initial_value=0)
            self.prev = gui.add_button("Previous")
            self.next = gui.add_button("Next")
            self.info = gui.add_markdown("")
        self.run.on_update(lambda _: self.select_run(self.labels.index(self.run.value)))
        self.step.on_update(lambda _: self.show(int(self.step.value)))
        self.prev.on_click(lambda _: self._nudge(-1))
        self.next.on_click(lambda _: self._nudge(+1))
        self.records = playback.records_of(self.runs[0])
        self.select_run(0)

    def _nudge(self, delta: int) -> None:
        self.step.value = int(np.clip(int(self.step.value) + delta, 0, len(self.records) - 1))

    def _points(self) -> FloatArray:
        """World positions of the run's targets (or reached tips when targets are unknown)."""
        if self._positions is not None:
            idx = np.array([min(r.index, len(self._positions) - 1) for r in self.records])
            base_points = self._positions[idx]
        else:
            base_points = self.chain.fk_batch(np.array([r.q for r in self.records]))[:, :3, 3]
        return _to_world(self._live, self.chain, base_points)

    def select_run(self, k: int) -> None:
        """Show run ``k``: its targets coloured by success, its first solution."""
        self.records = self._pb.records_of(self.runs[k])
        self.points = self._points()
        colors = np.array([SOLVED_COLOR if r.success else FAILED_COLOR for r in self.records])
        if self._cloud is not None:
            self._cloud.remove()
        self._cloud = self._scene.add_point_cloud(
            "/playback/targets", self.points, colors, point_size=0.015, point_shape="circle"
        )
        self.step.max = max(len(self.records) - 1, 1)
        if int(self.step.value) != 0:
            self.step.value = 0  # shows solution 0 through the slider's callback
        else:
            self.show(0)

    def show(self, i: int) -> None:
        """Pose the robot at solution ``i`` of the current run and mark its target."""
        i = int(np.clip(i, 0, len(self.records) - 1))
        r = self.records[i]
        self._apply(self.joint_names, r.q)
        self._marker.position = self.points[i]
        failed = sum(not x.success for x in self.records)
        where = "target" if self._positions is not None else "reached tip"
        self.info.content = "  \n".join(
            [
                f"{where} {r.index}: {'solved' if r.success else 'FAILED'} ({r.status})",
                f"{len(self.records)} solutions, {failed} failed (red)",
                self.targets_note,
            ]
        )


class TrackPlayer:
    """Play a track's trajectory (see the module docstring)."""

    def __init__(
        self,
        server: Any,
        live: LiveIK,
        playback: TrackPlayback,
        apply: Apply,
        order: float | None = None,
    ) -> None:
        self._live, self._pb, self._apply = live, playback, apply
        self.joint_names = track_joint_names(live, playback)
        self._playing = threading.Event()
        self._thread: threading.Thread | None = None
        self._draw_path(server)
        t0, t1 = float(playback.t[0]), float(playback.t[-1])
        gui = server.gui
        with gui.add_folder(f"Track: {playback.folder.name}", order=order):
            self.play = gui.add_button("Play")
            self.time = gui.add_slider(
                "Time [s]",
                min=t0,
                max=max(t1, t0 + 1e-3),
                step=max((t1 - t0) / 1000.0, 1e-4),
                initial_value=t0,
            )
            self.info = gui.add_markdown("")
        self.play.on_click(lambda _: self.toggle())
        self.time.on_update(lambda _: self.show_time(float(self.time.value)))
        self.show_time(t0)

    def _draw_path(self, server: Any) -> None:
        """The tip path of the arm whose joints the track moves, red where it failed."""
        arm = next(
            (c for c in self._live.chains if set(c.joint_names) <= set(self.joint_names)), None
        )
        if arm is None or len(self._pb.t) < 2:
            return
        cols = [self.joint_names.index(n) for n in arm.joint_names]
        tips = _to_world(self._live, arm, arm.fk_batch(self._pb.q[:, cols])[:, :3, 3])
        bad = np.array([s.strip().lower() not in GOOD_STATUSES for s in self._pb.status])
        colors = np.where((bad[1:] | bad[:-1])[:, None], FAILED_COLOR, SOLVED_COLOR)
        segments = np.stack([tips[:-1], tips[1:]], axis=1)
        server.scene.add_line_segments(
            "/playback/path",
            segments,
            np.repeat(colors[:, None, :], 2, axis=1),
            thickness=3.0,
            thickness_units="screen",
        )

    def show_time(self, t: float) -> None:
        """Pose the robot at the waypoint of time ``t``."""
        i = self._pb.index_at(t)
        self._apply(self.joint_names, self._pb.q[i])
        err = self._pb.position_error[i]
        shown = "n/a" if np.isnan(err) else f"{1e3 * err:.3f} mm"
        self.info.content = (
            f"waypoint {i + 1}/{len(self._pb.t)}, t = {self._pb.t[i]:.3f} s  \n"
            f"status {self._pb.status[i] or 'n/a'}, position error {shown}"
        )

    def toggle(self) -> None:
        """Play from the slider's time, or pause."""
        if self._playing.is_set():
            self._playing.clear()
            self.play.label = "Play"
            return
        self._playing.set()
        self.play.label = "Pause"
        self._thread = threading.Thread(target=self._run, name="track-playback", daemon=True)
        self._thread.start()

    def _run(self) -> None:
        t_end = float(self._pb.t[-1])
        start_wall = time.perf_counter()
        start_t = float(self.time.value)
        if start_t >= t_end:
            start_t = float(self._pb.t[0])
        while self._playing.is_set():
            t = min(start_t + time.perf_counter() - start_wall, t_end)
            self.time.value = t  # shows the waypoint through the slider's callback
            if t >= t_end:
                break
            time.sleep(1.0 / 30.0)
        self._playing.clear()
        self.play.label = "Play"

    def stop(self) -> None:
        """Stop playing (the thread ends within a frame)."""
        self._playing.clear()


def track_joint_names(live: LiveIK, playback: TrackPlayback) -> list[str]:
    """The track's joint names: its ``q_<name>`` columns, or the arm with that many joints."""
    if playback.joint_names is not None:
        return playback.joint_names
    n = playback.q.shape[1]
    matches = [c for c in live.chains if c.n == n]
    if len(matches) == 1:
        return list(matches[0].joint_names)
    raise UsageError(
        f"{playback.folder}: trajectory.csv has q_1 .. q_{n} without joint names and "
        f"{len(matches)} chains of the viewer have {n} joints; name the columns q_<joint name>"
    )
