"""Job functions for the runner tests (importable by spawned workers)."""

from __future__ import annotations

import os
import time


def square(job: dict) -> dict:
    time.sleep(job.get("sleep", 0.0))
    if job.get("crash"):
        os._exit(3)
    if job.get("fail"):
        raise RuntimeError("planned failure")
    x = job["case"]
    return {"value": x * x, "success": x % 2 == 0, "cost_usd": 0.01}


def service_down(job: dict) -> dict:
    """A pair whose LLM service is gone: an infrastructure error, not a result."""
    from agents.llm import ServiceError

    raise ServiceError("request to http://127.0.0.1:9/v1 failed: connection refused")


def disk_full(job: dict) -> dict:
    raise OSError(28, "No space left on device")
