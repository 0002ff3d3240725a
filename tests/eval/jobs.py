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
