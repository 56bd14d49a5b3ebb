"""Where a sweep's jobs run: ``local`` (processes on this machine, the default) or ``ray`` (tasks on a Ray
cluster, or a Ray started here). A backend takes jobs and yields each one's outcome as it finishes: its value,
the error it raised, or that its worker died (the sweep retries that once)."""

from __future__ import annotations

import multiprocessing
import os
import traceback
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from multiprocessing.connection import wait
from typing import Any, Literal

BACKENDS = ("local", "ray")
ENV_PASSED = ("MUJOCO_GL", "PYOPENGL_PLATFORM", "ALTER_SIM_CACHE")
"""Variables a Ray worker gets from the driver (rendering back end, heads cache)."""


@dataclass
class Job:
    """A function call the sweep wants made: ``fn(*args)`` on ``cpus`` CPUs; ``key`` names it in the sweep."""

    key: str
    fn: Callable[..., Any]
    args: tuple
    cpus: int = 1
    attempts: int = 0


@dataclass
class Outcome:
    status: Literal["ok", "error", "lost"]
    value: Any = None
    error: str = ""


RECYCLE_AFTER = 20
"""Jobs a local worker process runs before it is replaced: its imports (about 13 s on 2 cores) are paid once per
20 runs, and whatever a long-lived process accumulates is bounded."""


class _Closing:
    """``with backend:`` closes it (its worker processes, or the Ray it started) however the block ends."""

    def close(self) -> None:
        raise NotImplementedError

    def __enter__(self):
        return self

    def __exit__(self, *exc) -> None:
        self.close()


@dataclass
class _Worker:
    """A spawned process that runs the jobs sent down its pipe, one at a time, until it is sent None."""

    proc: Any
    conn: Any
    done: int = 0


@dataclass
class LocalBackend(_Closing):
    """Up to ``workers`` processes at once, each running jobs one after another (replaced every
    ``recycle_after`` jobs): a worker that dies takes only its own job with it, and a new one takes its place.
    Runs write their directories themselves (this machine's file system)."""

    workers: int
    recycle_after: int = RECYCLE_AFTER
    shared_files: bool = True
    _ctx: Any = field(default_factory=lambda: multiprocessing.get_context("spawn"))
    _idle: list[_Worker] = field(default_factory=list)

    def describe(self) -> str:
        return f"local, {self.workers} process(es)"

    def share(self, value: Any) -> Any:
        return value

    def run(self, jobs: list[Job], more: Callable[[], list[Job]]) -> Iterator[tuple[Job, Outcome]]:
        """Yield (job, outcome) as jobs finish; ``more()`` is asked for jobs to add after each (retries). The
        answer is read as soon as it is sent: a large one fills the pipe, and its sender waits for the reader."""
        queue, busy = list(jobs), {}
        while queue or busy:
            while queue and len(busy) < self.workers:
                job, worker = queue.pop(0), self._worker()
                worker.conn.send((job.fn, job.args))
                busy[worker.conn] = (job, worker)
            ready = set(wait([*busy, *(w.proc.sentinel for _, w in busy.values())]))
            for conn, (job, worker) in list(busy.items()):
                if conn in ready or worker.proc.sentinel in ready:
                    del busy[conn]
                    yield job, self._collect(worker)
            queue += more()

    def _worker(self) -> _Worker:
        if self._idle:
            return self._idle.pop()
        here, there = self._ctx.Pipe(duplex=True)
        proc = self._ctx.Process(target=_serve, args=(there,), daemon=True)
        proc.start()
        there.close()
        return _Worker(proc, here)

    def _collect(self, worker: _Worker) -> Outcome:
        """The job's answer; the worker goes back to the idle ones, or is retired when it died, raised (what a
        failed run leaves behind is not trusted) or is due."""
        try:
            message = worker.conn.recv()  # the answer, or EOF once the process is gone without one
        except (EOFError, OSError):
            message = None
        worker.done += 1
        if message is None:
            worker.proc.join()
            worker.conn.close()
            return Outcome("lost", error=f"its process exited with code {worker.proc.exitcode} before it finished")
        if message[0] != "ok" or worker.done >= self.recycle_after:
            _retire(worker)
        else:
            self._idle.append(worker)
        return Outcome("ok", value=message[1]) if message[0] == "ok" else Outcome("error", error=message[1])

    def close(self) -> None:
        while self._idle:
            _retire(self._idle.pop())


def _serve(conn) -> None:
    """A local worker's loop: run each (fn, args) received and send back its value or its error."""
    while True:
        try:
            task = conn.recv()
        except (EOFError, OSError):
            return
        if task is None:
            return
        fn, args = task
        try:
            value = fn(*args)
        except BaseException as exc:  # noqa: BLE001  the sweep records it and goes on
            conn.send(("error", f"{type(exc).__name__}: {exc}\n{traceback.format_exc()}"))
        else:
            conn.send(("ok", value))


def _retire(worker: _Worker) -> None:
    try:
        worker.conn.send(None)
    except OSError:
        pass
    worker.proc.join(timeout=30)
    if worker.proc.is_alive():
        worker.proc.kill()
        worker.proc.join()
    worker.conn.close()


class RayBackend(_Closing):
    """One Ray task per job, with the job's CPU request; runs come back packed and are written here (the
    cluster's machines need not share a file system with this one). Ray is imported only when this is made."""

    shared_files = False

    def __init__(self, address: str | None = None, num_cpus: int | None = None) -> None:
        try:
            import ray
        except ImportError:
            raise ValueError("--backend ray: Ray is not installed; pip install 'alter-sim[ray]'") from None
        self._ray = ray
        env = {k: os.environ[k] for k in ENV_PASSED if k in os.environ}
        kwargs: dict[str, Any] = {"runtime_env": {"env_vars": env}, "log_to_driver": False}
        if address is None:
            kwargs |= {"num_cpus": num_cpus or os.cpu_count() or 1, "include_dashboard": False}
        try:
            ray.init(address=address, **kwargs)
        except (ConnectionError, RuntimeError, ValueError) as exc:
            raise ValueError(f"--address {address}: cannot join the Ray cluster ({exc})") from None
        self.address = address

    def describe(self) -> str:
        cpus = int(self._ray.cluster_resources().get("CPU", 0))
        return f"ray ({self.address or 'started here'}, {cpus} CPU(s))"

    def share(self, value: Any) -> Any:
        """Put ``value`` in the object store once; tasks given the reference receive the value."""
        return self._ray.put(value)

    def run(self, jobs: list[Job], more: Callable[[], list[Job]]) -> Iterator[tuple[Job, Outcome]]:
        ray = self._ray
        pending = {self._submit(j): j for j in jobs}
        while pending:
            done, _ = ray.wait(list(pending), num_returns=1)
            job = pending.pop(done[0])
            try:
                outcome = Outcome("ok", value=ray.get(done[0]))
            except ray.exceptions.RayTaskError as exc:  # the job raised: its error, as the job saw it
                outcome = Outcome("error", error=str(exc.cause if exc.cause is not None else exc))
            except ray.exceptions.RayError as exc:  # its worker or node died
                outcome = Outcome("lost", error=f"{type(exc).__name__}: {str(exc).splitlines()[0]}")
            yield job, outcome
            pending |= {self._submit(j): j for j in more()}

    def _submit(self, job: Job):
        remote = self._ray.remote(job.fn).options(num_cpus=job.cpus, max_retries=0, name=f"alter-sim {job.key}")
        return remote.remote(*job.args)

    def close(self) -> None:
        self._ray.shutdown()


def make_backend(name: str, workers: int, address: str | None = None):
    """The backend named on the command line."""
    if name == "local":
        if address is not None:
            raise ValueError("--address: only with --backend ray")
        return LocalBackend(workers)
    if name == "ray":
        return RayBackend(address, num_cpus=None)
    raise ValueError(f"--backend {name}: one of {', '.join(BACKENDS)}")
