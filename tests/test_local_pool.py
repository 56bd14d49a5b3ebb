"""The local backend's worker processes: reused from job to job (a sweep pays the imports once per worker, not once
per run), replaced after ``recycle_after`` jobs and after a job that raised, and a worker that dies loses only the
job it was running. The jobs are standard-library calls, so each worker starts in a fraction of a second."""

from __future__ import annotations

import operator
import os

from scenarios.sweep_backends import Job, LocalBackend


def _outcomes(backend: LocalBackend, jobs: list[Job]) -> dict[str, object]:
    with backend:
        return {job.key: outcome for job, outcome in backend.run(jobs, lambda: [])}


def test_a_worker_runs_job_after_job_until_it_is_due_for_replacement():
    jobs = [Job(f"pid{i}", os.getpid, ()) for i in range(5)]
    got = _outcomes(LocalBackend(1, recycle_after=3), jobs)
    pids = [got[f"pid{i}"].value for i in range(5)]
    assert all(got[k].status == "ok" for k in got)
    assert pids[0] == pids[1] == pids[2] != pids[3] == pids[4]
    assert os.getpid() not in pids


def test_a_worker_that_dies_loses_only_its_own_job_and_is_replaced():
    jobs = [Job("dies", os._exit, (3,)), *(Job(f"pid{i}", os.getpid, ()) for i in range(4))]
    got = _outcomes(LocalBackend(2), jobs)
    assert got["dies"].status == "lost"
    assert "exited with code 3" in got["dies"].error
    assert all(got[f"pid{i}"].status == "ok" for i in range(4))
    assert len({got[f"pid{i}"].value for i in range(4)}) <= 2  # the survivor and the one replacing the dead


def test_a_job_that_raises_is_an_error_and_its_worker_is_not_trusted_again():
    got = _outcomes(LocalBackend(1), [Job("before", os.getpid, ()), Job("raises", operator.truediv, (1, 0)),
                                      Job("after", os.getpid, ())])
    assert got["raises"].status == "error"
    assert got["raises"].error.startswith("ZeroDivisionError")
    assert got["before"].value != got["after"].value


def test_closing_stops_the_idle_workers():
    backend = LocalBackend(2)
    with backend:
        list(backend.run([Job("a", os.getpid, ()), Job("b", os.getpid, ())], lambda: []))
        workers = list(backend._idle)
        assert workers and all(w.proc.is_alive() for w in workers)
    assert not backend._idle
    assert not any(w.proc.is_alive() for w in workers)
