"""The action space of ``control="waypoints"``: one timed-waypoint plan per robot.

A plan has a variable number of rows, which no built-in Gymnasium space
expresses with ``(N, 3)`` arrays, hence this small space. Its samples omit the
start row (their first time is positive), so a sample is a well-formed plan
for any start: the environment puts the start in front (see
:mod:`autotamp_envs.plans`). Samples are random, so they usually fail the task.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium import spaces

from autotamp_envs.routes import Box


class WaypointPlan(spaces.Space[np.ndarray]):
    """``(N, 3)`` float arrays of ``(x, y, t)`` rows, ``1 <= N <= max_waypoints``.

    ``contains`` checks the structure only (shape, finite values, times
    strictly increasing from ``t >= 0``); whether the first row is the start,
    and everything physical, is the environment's to judge.
    """

    def __init__(
        self,
        max_waypoints: int,
        workspace: Box,
        horizon: float,
        vmax: float,
        seed: int | np.random.Generator | None = None,
    ) -> None:
        super().__init__(shape=None, dtype=np.float64, seed=seed)
        self.max_waypoints = int(max_waypoints)
        self.workspace = tuple(float(v) for v in workspace)
        self.horizon = float(horizon)
        self.vmax = float(vmax)

    @property
    def is_np_flattenable(self) -> bool:
        return False

    def sample(self, mask: Any = None, probability: Any = None) -> np.ndarray:
        """2 to 8 random waypoints in the workspace, times increasing within the horizon."""
        if mask is not None or probability is not None:
            raise ValueError("WaypointPlan.sample takes no mask or probability")
        rng = self.np_random
        n = int(rng.integers(2, min(8, self.max_waypoints) + 1))
        x0, x1, y0, y1 = self.workspace
        xy = np.column_stack([rng.uniform(x0, x1, n), rng.uniform(y0, y1, n)])
        # Segment durations at random speeds up to vmax; the start is left implicit.
        diag = float(np.hypot(x1 - x0, y1 - y0))
        gaps = rng.uniform(0.2, 1.0, n) * diag / max(self.vmax, 1e-9)
        t = np.cumsum(gaps)
        t *= min(1.0, self.horizon / t[-1])
        return np.column_stack([xy, t])

    def contains(self, x: Any) -> bool:
        try:
            arr = np.asarray(x, dtype=float)
        except (TypeError, ValueError):
            return False
        return bool(
            arr.ndim == 2
            and arr.shape[1] == 3
            and 1 <= arr.shape[0] <= self.max_waypoints
            and np.all(np.isfinite(arr))
            and arr[0, 2] >= 0
            and np.all(np.diff(arr[:, 2]) > 0)
        )

    def __repr__(self) -> str:
        return f"WaypointPlan(max_waypoints={self.max_waypoints}, workspace={self.workspace})"

    def __eq__(self, other: object) -> bool:
        return (
            isinstance(other, WaypointPlan)
            and self.max_waypoints == other.max_waypoints
            and self.workspace == other.workspace
            and self.horizon == other.horizon
            and self.vmax == other.vmax
        )

    def __hash__(self) -> int:
        return hash((self.max_waypoints, self.workspace, self.horizon, self.vmax))
