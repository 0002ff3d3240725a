"""Running jobs in parallel with a per-job time limit: local processes or Ray tasks.

A job is a plain dict; the work is a function named by ``"module:function"``
(so it can be imported in a fresh process) that takes the job and returns a
result dict. ``on_result(job, result)`` is called in the parent as each job
finishes, in completion order. A job past its time limit has its process
killed (local) or its task cancelled (Ray) and is reported with
``{"error": "timeout", ...}``; a crashed worker is replaced and its job
reported with ``error_kind`` ``"worker_crash"``, as are exceptions of the
infrastructure (see :mod:`autotamp.eval.errors`). Neither stops the run.
"""

from __future__ import annotations

import contextlib
import importlib
import multiprocessing
import socket
import time
import traceback
from collections import deque
from collections.abc import Callable, Iterable
from multiprocessing.connection import wait
from typing import Any

from autotamp.eval.errors import error_kind

Job = dict[str, Any]
Result = dict[str, Any]
OnResult = Callable[[Job, Result], None]


class BackendError(RuntimeError):
    """The parallel backend itself could not start (e.g. an unreachable Ray cluster)."""


def _check_reachable(address: str, timeout: float = 5.0) -> None:
    """Fails fast on a cluster address nothing listens on (Ray itself retries for minutes)."""
    host, sep, port = address.removeprefix("ray://").rpartition(":")
    if not sep or not port.isdigit():
        return  # "auto", or a form Ray resolves itself
    try:
        socket.create_connection((host, int(port)), timeout=timeout).close()
    except OSError as error:
        raise BackendError(
            f"cannot reach the Ray cluster at {address}: {error.strerror or error}"
        ) from None


def resolve(path: str) -> Callable[[Job], Result]:
    module, _, name = path.partition(":")
    if not module or not name:
        raise ValueError(f"a job function is named 'module:function', not {path!r}")
    return getattr(importlib.import_module(module), name)


def call(path: str, job: Job) -> Result:
    """Runs one job, turning any exception into a failed result that says what happened."""
    try:
        return resolve(path)(job)
    except Exception as error:
        result = {
            "error": f"{type(error).__name__}: {error}",
            "traceback": traceback.format_exc(limit=8),
        }
        kind = error_kind(error)
        if kind is not None:
            result["error_kind"] = kind
        return result


def crash_result(detail: str) -> Result:
    return {"error": f"worker crashed ({detail})", "error_kind": "worker_crash"}


def timeout_result(seconds: float) -> Result:
    return {"error": "timeout", "reason": f"stopped after the case time limit of {seconds:g} s"}


def _worker_main(conn, path: str) -> None:
    while True:
        try:
            job = conn.recv()
        except EOFError:
            return
        if job is None:
            return
        conn.send(call(path, job))


class _Worker:
    def __init__(self, ctx, path: str):
        self.conn, child = ctx.Pipe()
        self.proc = ctx.Process(target=_worker_main, args=(child, path), daemon=True)
        self.proc.start()
        child.close()
        self.job: Job | None = None
        self.deadline = float("inf")

    def give(self, job: Job, timeout: float | None) -> None:
        self.job = job
        self.deadline = time.monotonic() + timeout if timeout else float("inf")
        self.conn.send(job)

    def kill(self) -> None:
        if self.proc.is_alive():
            self.proc.kill()
        self.proc.join(timeout=5)
        self.conn.close()


def run_local(
    jobs: Iterable[Job],
    path: str,
    on_result: OnResult,
    *,
    workers: int = 1,
    timeout: float | None = None,
) -> None:
    """Runs ``jobs`` on ``workers`` long-lived spawned processes: no parent state leaks in."""
    if workers < 1:
        raise ValueError(f"workers must be at least 1, not {workers}")
    pending = deque(jobs)
    if not pending:
        return
    ctx = multiprocessing.get_context("spawn")
    pool = [_Worker(ctx, path) for _ in range(min(workers, len(pending)))]
    try:
        while pending or any(w.job is not None for w in pool):
            for w in pool:
                if w.job is None and pending:
                    w.give(pending.popleft(), timeout)
            busy = [w for w in pool if w.job is not None]
            nearest = min(w.deadline for w in busy)
            wait_s = max(0.0, min(1.0, nearest - time.monotonic()))
            ready = wait([w.conn for w in busy] + [w.proc.sentinel for w in busy], wait_s)
            for i, w in enumerate(pool):
                if w.job is None:
                    continue
                job = w.job
                if w.conn in ready:
                    try:
                        result = w.conn.recv()
                    except (EOFError, OSError):
                        result = None
                    if result is not None:
                        w.job, w.deadline = None, float("inf")
                        on_result(job, result)
                        continue
                if not w.proc.is_alive():
                    code = w.proc.exitcode
                    w.kill()
                    pool[i] = _Worker(ctx, path)
                    on_result(job, crash_result(f"exit code {code}"))
                elif time.monotonic() >= w.deadline:
                    w.kill()
                    pool[i] = _Worker(ctx, path)
                    on_result(job, timeout_result(timeout or 0))
    finally:
        for w in pool:
            if w.proc.is_alive() and w.job is None:
                with contextlib.suppress(OSError):
                    w.conn.send(None)
            w.proc.join(timeout=2)
            w.kill()


def run_ray(
    jobs: Iterable[Job],
    path: str,
    on_result: OnResult,
    *,
    workers: int = 1,
    timeout: float | None = None,
    address: str | None = None,
    init_options: dict[str, Any] | None = None,
) -> None:
    """The same jobs as Ray tasks, on the cluster at ``address`` or a local one of ``workers``."""
    try:
        import ray
    except ImportError:
        raise ImportError(
            "the Ray backend needs the 'ray' package: pip install 'autotamp[ray]'"
        ) from None
    started_here = not ray.is_initialized()
    if started_here:
        options = {"include_dashboard": False, "log_to_driver": False, **(init_options or {})}
        if address:
            _check_reachable(address)
        try:
            if address:
                ray.init(address=address, **options)
            else:
                ray.init(num_cpus=workers, **options)
        except Exception as error:  # Ray raises several types for an unreachable cluster
            where = f"the Ray cluster at {address}" if address else "a local Ray instance"
            first = (str(error).strip().splitlines() or [type(error).__name__])[0]
            raise BackendError(f"cannot start or reach {where}: {first[:300]}") from None
    remote = ray.remote(num_cpus=1, max_retries=0)(call)
    pending = deque(jobs)
    running: dict[Any, tuple[Job, float]] = {}
    limit = max(1, workers)
    try:
        while pending or running:
            # At most one task per CPU in flight, so each starts when submitted and
            # its time limit can count from submission.
            while pending and len(running) < limit:
                job = pending.popleft()
                ref = remote.remote(path, job)
                running[ref] = (job, time.monotonic() + timeout if timeout else float("inf"))
            done, _ = ray.wait(list(running), num_returns=1, timeout=1.0)
            now = time.monotonic()
            for ref in done:
                job, _ = running.pop(ref)
                try:
                    result = ray.get(ref)
                except Exception as error:  # the worker died: ``call`` catches the rest
                    result = crash_result(f"{type(error).__name__}: {str(error)[:300]}")
                on_result(job, result)
            if timeout:
                for ref, (job, deadline) in list(running.items()):
                    if now >= deadline:
                        ray.cancel(ref, force=True)
                        running.pop(ref)
                        on_result(job, timeout_result(timeout))
    finally:
        if started_here:
            ray.shutdown()
