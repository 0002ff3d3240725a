"""Runs the pairs not yet in the results file and appends each as it finishes."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from autotamp.eval.errors import is_error
from autotamp.eval.pool import Job, run_local, run_ray
from autotamp.eval.progress_bar import Progress
from autotamp.eval.store import ResultStore, row_key

#: Consecutive infrastructure errors after which a run stops (a dead service).
ERROR_STREAK = 10


class RunStopped(RuntimeError):
    """The run stopped before its last pair; the message says why. Finished pairs are saved."""


def execute(
    jobs: Sequence[Job],
    path: str,
    store: ResultStore,
    *,
    workers: int = 1,
    timeout: float | None = None,
    backend: str = "local",
    ray_address: str | None = None,
    progress: Progress | None = None,
    error_streak: int = ERROR_STREAK,
) -> list[dict[str, Any]]:
    """Runs every job whose key has no result in ``store`` yet; returns the rows written now.

    A job's key fields (method, scenario, case, model) are copied into its row,
    so the row is written only once the work is finished: a run stopped at any
    point resumes where it stopped. Jobs whose earlier rows are errors are run
    again. After ``error_streak`` errors in a row (0: never) the run stops
    with :class:`RunStopped` rather than spend hours on a dead service, as it
    does when the results file cannot be written.
    """
    done = store.done()
    todo = [job for job in jobs if row_key(job) not in done]
    if progress is not None:
        progress.begin(len(jobs), len(jobs) - len(todo))
    written: list[dict[str, Any]] = []
    streak = 0

    def on_result(job: Job, result: dict[str, Any]) -> None:
        nonlocal streak
        row = {**result, **{k: job.get(k) for k in ("method", "scenario", "case", "model")}}
        row.setdefault("case_id", job.get("case_id"))
        row.setdefault("success", False)
        try:
            store.append(row)
        except OSError as error:
            raise RunStopped(f"cannot write {store.path}: {error}") from None
        written.append(row)
        failed = is_error(row)
        if progress is not None:
            progress.update(bool(row.get("success")), row.get("cost_usd"), error=failed)
        streak = streak + 1 if failed else 0
        if error_streak and streak >= error_streak:
            raise RunStopped(
                f"stopped after {streak} pairs in a row could not run; the last: {row['error']}"
            )

    try:
        if backend == "local":
            run_local(todo, path, on_result, workers=workers, timeout=timeout)
        elif backend == "ray":
            run_ray(todo, path, on_result, workers=workers, timeout=timeout, address=ray_address)
        else:
            raise ValueError(f"unknown backend {backend!r}; expected 'local' or 'ray'")
    finally:
        if progress is not None:
            progress.close()
    return written
