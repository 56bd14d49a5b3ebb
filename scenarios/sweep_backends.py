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


@dataclass
class LocalBackend:
    """Up to ``workers`` processes at once, a fresh one (spawned) per job: a worker that dies takes only its
    own job with it. Runs write their directories themselves (this machine's file system)."""

    workers: int
    shared_files: bool = True
    _ctx: Any = field(default_factory=lambda: multiprocessing.get_context("spawn"))

    def describe(self) -> str:
        return f"local, {self.workers} process(es)"

    def share(self, value: Any) -> Any:
        return value

    def run(self, jobs: list[Job], more: Callable[[], list[Job]]) -> Iterator[tuple[Job, Outcome]]:
        """Yield (job, outcome) as jobs finish; ``more()`` is asked for jobs to add after each (retries). The
        answer is read as soon as it is sent: a large one fills the pipe, and its sender waits for the reader."""
        queue, running = list(jobs), {}
        while queue or running:
            while queue and len(running) < self.workers:
                job = queue.pop(0)
                recv, send = self._ctx.Pipe(duplex=False)
                proc = self._ctx.Process(target=_child, args=(job.fn, job.args, send), daemon=True)
                proc.start()
                send.close()
                running[proc.sentinel] = (job, proc, recv)
            ready = set(wait([*running, *(r for _, _, r in running.values())]))
            for sentinel, (job, proc, recv) in list(running.items()):
                if sentinel in ready or recv in ready:
                    del running[sentinel]
                    yield job, _collect(proc, recv)
            queue += more()

    def close(self) -> None:
        pass


def _child(fn: Callable[..., Any], args: tuple, conn) -> None:
    try:
        value = fn(*args)
    except BaseException as exc:  # noqa: BLE001  the sweep records it and goes on
        conn.send(("error", f"{type(exc).__name__}: {exc}\n{traceback.format_exc()}"))
    else:
        conn.send(("ok", value))
    conn.close()


def _collect(proc, recv) -> Outcome:
    try:
        message = recv.recv()  # the answer, or EOF once the process is gone without one
    except (EOFError, OSError):
        message = None
    proc.join()
    recv.close()
    if message is None:
        return Outcome("lost", error=f"its process exited with code {proc.exitcode} before it finished")
    return Outcome("ok", value=message[1]) if message[0] == "ok" else Outcome("error", error=message[1])


class RayBackend:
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
