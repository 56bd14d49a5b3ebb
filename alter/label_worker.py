"""The near-to-far labeler in a process of its own, as the real system labels beside the drive: every call is
sent over a pipe in order and run there, so the caller drives on while sweeps are inserted and labels cast,
on another core and without sharing Python's lock. The labeler sees the same calls in the same order as when
called directly, so its labels are the same, bit for bit; only when the caller gets them changes
(``AlterPipeline`` hands them on a set lag later). When it pays, and what it costs: docs/loop-bench.md."""

from __future__ import annotations

import multiprocessing
import queue
import threading
import time
import traceback
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from alter.config import AlterLabelConfig
from alter.frames import CameraImage, LidarSweep, PoseStamped
from alter.labels import ImageLabel, NearToFarLabeler

_ERRORS = {"ValueError": ValueError, "TypeError": TypeError, "FileNotFoundError": FileNotFoundError}


@dataclass(frozen=True)
class Ticket:
    """A call whose answer is still on its way (``LabelWorker.result`` waits for it)."""

    id: int


class LabelWorker:
    """A ``NearToFarLabeler`` in a child process; ``submit`` returns a ticket for the labels a sweep makes
    ready. ``init`` (a module-level function) runs first in the child, e.g. to set thread pools."""

    def __init__(self, T_base_lidar: np.ndarray, config: AlterLabelConfig = AlterLabelConfig(),
                 init: Callable[[], None] | None = None) -> None:
        ctx = multiprocessing.get_context("spawn")  # a fork of a process with running thread pools can hang
        self._conn, child = ctx.Pipe()
        self._proc = ctx.Process(target=_serve, args=(child, np.asarray(T_base_lidar, float), config, init),
                                 name="alter-label", daemon=True)
        self._proc.start()
        child.close()
        self._poses: list[PoseStamped] = []
        self._next = 0
        self._answers: dict[int, object] = {}
        self._inbox: queue.Queue = queue.Queue()
        # Answers are read as they come, on a thread: were they read only when waited for, a large answer
        # could fill the pipe while this side is still writing a sweep into it, and both would block.
        self._reader = threading.Thread(target=_read, args=(self._conn, self._inbox), name="alter-label-inbox",
                                        daemon=True)
        self._reader.start()
        self.stats: dict[str, float] = {}
        """After ``close``: the child's seconds busy with calls (wall) and its CPU seconds, all threads."""

    @property
    def pid(self) -> int | None:
        return self._proc.pid

    def _send(self, kind: str, payload) -> Ticket:
        self._next += 1
        message = (self._next, kind, payload, self._poses)
        self._poses = []
        try:
            self._conn.send(message)
        except (BrokenPipeError, OSError):
            self.result(Ticket(-1))  # raises the child's last word: its error, or that it ended
        return Ticket(self._next)

    def add_pose(self, sample: PoseStamped) -> None:
        """Odometry goes over with the next sweep or image (the labeler only reads it then)."""
        self._poses.append(sample)

    deferred = True
    """The labels of a sweep come back later: ``submit`` returns a ticket that ``result`` waits for."""

    def submit(self, sweep: LidarSweep) -> Ticket:
        """Send a sweep to the child; a ticket for the labels it makes ready."""
        return self._send("sweep", sweep)

    def add_image(self, image: CameraImage) -> None:
        self._send("image", image)

    def lidar_only(self, image: CameraImage) -> ImageLabel:
        """The LiDAR-only view of an image, once everything sent before it has run."""
        return self.result(self._send("lidar_only", image))

    def result(self, ticket: Ticket):
        """The answer to ``ticket``, raising the error of any call before it that failed."""
        while ticket.id not in self._answers:
            message = self._inbox.get()
            if message is None:
                self._inbox.put(None)  # for any later wait
                self._proc.join(timeout=5)
                raise RuntimeError(f"the label process ended unexpectedly (exit code {self._proc.exitcode})")
            n, ok, value = message
            if not ok:
                kind, text = value
                raise _ERRORS.get(kind, RuntimeError)(text)
            self._answers[n] = value
        return self._answers.pop(ticket.id)

    def close(self) -> None:
        """Stop the child (what was sent and not waited for is dropped) and keep its ``stats``."""
        if self._proc.is_alive():
            try:
                self._conn.send(None)
            except (BrokenPipeError, OSError):
                pass
            self._proc.join(timeout=30)
        if self._proc.is_alive():
            self._proc.kill()
            self._proc.join()
        self._reader.join(timeout=5)
        while not self._inbox.empty():
            message = self._inbox.get()
            if message is not None and message[0] is None:
                self.stats = message[2]
        self._conn.close()


def _read(conn, inbox: queue.Queue) -> None:
    """Move every answer from the pipe to ``inbox``; None once the child has gone."""
    try:
        while True:
            inbox.put(conn.recv())
    except (EOFError, OSError):
        inbox.put(None)


def _serve(conn, T_base_lidar: np.ndarray, config: AlterLabelConfig, init: Callable[[], None] | None) -> None:
    """The child: run each call in order; answer sweeps and LiDAR-only views; on an error, say so and stop."""
    if init is not None:
        init()
    labeler = NearToFarLabeler(T_base_lidar, config)
    busy_s, cpu0 = 0.0, time.process_time()
    while (message := conn.recv()) is not None:
        n, kind, payload, poses = message
        t0 = time.perf_counter()
        try:
            for p in poses:
                labeler.add_pose(p)
            if kind == "sweep":
                labeler.add_sweep(payload)
                conn.send((n, True, labeler.ready()))
            elif kind == "image":
                labeler.add_image(payload)
            else:
                conn.send((n, True, labeler.lidar_only(payload)))
        except Exception as exc:  # noqa: BLE001 - every failure goes back to the caller, named
            text = str(exc) if isinstance(exc, tuple(_ERRORS.values())) else traceback.format_exc()
            conn.send((n, False, (type(exc).__name__, text)))
            return
        busy_s += time.perf_counter() - t0
    conn.send((None, True, {"busy_s": busy_s, "cpu_s": time.process_time() - cpu0}))
