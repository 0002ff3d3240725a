"""The paper's state sequence: which region a trajectory is in, and from when.

AutoTAMP's semantic checker shows the LLM the trajectory as text, e.g.
``[["in(road)", 0.0], ["in(green MasterBedroom)", 0.6], ...]``; this builds it.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from planners.stl.signals import (
    RegionMap,
    TrajectoryLike,
    check_box,
    check_trajectory,
    split_agents,
)

State = list[str | float]  # [label, time]: a list, so it prints and JSON-dumps as in the paper


def state_sequence(
    trajectories: TrajectoryLike,
    regions: RegionMap,
    colors: Mapping[str, str] | None = None,
    outside: str = "road",
) -> list[State] | list[list[State]]:
    """Region membership changes along a trajectory, as ``[label, time]`` pairs.

    Choices (so the text is deterministic and unambiguous):

    * Sample-based: each sample ``(x, y, t)`` is classified on its own; a region
      crossed strictly between two samples does not appear, so resample a plan
      densely first if that matters.
    * Boxes are closed (a point on an edge is inside). Where boxes overlap, the
      smallest-area region wins (a room inside a floor); equal areas go to the
      region listed first in ``regions``.
    * Label ``in(<color> <name>)`` when ``colors`` gives the region a color,
      else ``in(<name>)``; a point in no region is ``in(<outside>)``.
    * The first sample is always recorded, later ones only when the label
      changes; times are rounded to 3 decimals.
    * One ``(N, 3)`` trajectory gives one sequence; a list of trajectories (one
      per agent) gives a list of sequences in the same order. Agents need not
      share a time grid here.
    """
    items, many = split_agents(trajectories)
    if not isinstance(regions, Mapping):
        raise TypeError("regions must map names to [x_min, x_max, y_min, y_max]")
    names = list(regions)
    boxes = np.array([check_box(n, regions[n]) for n in names], dtype=float).reshape(-1, 4)
    colors = dict(colors or {})
    labels = [f"in({colors[n]} {n})" if colors.get(n) else f"in({n})" for n in names] + [
        f"in({outside})"
    ]
    # Stable order by area so argmax over "inside" picks the smallest, then the first listed.
    order = np.argsort((boxes[:, 1] - boxes[:, 0]) * (boxes[:, 3] - boxes[:, 2]), kind="stable")
    checked = [check_trajectory(a, i) for i, a in enumerate(items)]
    sequences = [_one(arr, boxes[order], order, labels) for arr in checked]
    return sequences if many else sequences[0]


def _one(traj: np.ndarray, boxes: np.ndarray, order: np.ndarray, labels: list[str]) -> list[State]:
    x, y = traj[:, 0:1], traj[:, 1:2]  # (N, 1) against (R,) boxes
    inside = (boxes[:, 0] <= x) & (x <= boxes[:, 1]) & (boxes[:, 2] <= y) & (y <= boxes[:, 3])
    which = np.full(len(traj), len(labels) - 1)  # the "outside" label
    hit = inside.any(axis=1)
    if hit.any():
        which[hit] = order[np.argmax(inside[hit], axis=1)]
    change = np.flatnonzero(np.r_[True, which[1:] != which[:-1]])
    return [[labels[which[i]], round(float(traj[i, 2]), 3)] for i in change]


__all__ = ["state_sequence"]
