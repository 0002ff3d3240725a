"""Runs the pairs not yet in the results file and appends each as it finishes."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from agents.eval.pool import Job, run_local, run_ray
from agents.eval.progress import Progress
from agents.eval.store import ResultStore, row_key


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
) -> list[dict[str, Any]]:
    """Runs every job whose key is not in ``store`` yet; returns the rows written now.

    A job's key fields (method, scenario, case, model) are copied into its row,
    so the row is written only once the work is finished: a run stopped at any
    point resumes where it stopped.
    """
    done = store.done()
    todo = [job for job in jobs if row_key(job) not in done]
    if progress is not None:
        progress.begin(len(jobs), len(jobs) - len(todo))
    written: list[dict[str, Any]] = []

    def on_result(job: Job, result: dict[str, Any]) -> None:
        row = {**result, **{k: job.get(k) for k in ("method", "scenario", "case", "model")}}
        row.setdefault("case_id", job.get("case_id"))
        row.setdefault("success", False)
        store.append(row)
        written.append(row)
        if progress is not None:
            progress.update(bool(row.get("success")), row.get("cost_usd"))

    if backend == "local":
        run_local(todo, path, on_result, workers=workers, timeout=timeout)
    elif backend == "ray":
        run_ray(todo, path, on_result, workers=workers, timeout=timeout, address=ray_address)
    else:
        raise ValueError(f"unknown backend {backend!r}; expected 'local' or 'ray'")
    if progress is not None:
        progress.close()
    return written
