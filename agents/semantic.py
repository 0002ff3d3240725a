"""What AutoTAMP's semantic check shows the LLM: the plan's region visits, or the planner's failure.

The paper's check assumes a plan that satisfies the formula exists and shows its
state sequence. Two things make that text mislead a model:

* a sampled state sequence misses a thin region (a 0.2 m door) that a fast
  robot crosses between two samples, so :func:`visits` finds every moment a
  straight segment crosses a box edge and classifies the stretches between
  them: every region entered appears, with its entry and exit times, however
  thin it is and however fast the robot;
* a plan the planner did *not* verify is no plan of the formula, so
  :func:`failure_report` says in words that the planner failed (status, time
  budget, what its best attempt missed) instead of showing a trajectory.
"""

from __future__ import annotations

import json
from collections.abc import Mapping, Sequence

import numpy as np

from planners import PlanResult
from planners.planning.geometry import interpolate
from planners.stl import Formula, conjuncts, robustness_of_parts, state_sequence, to_infix

Visit = list  # [label, entry time, exit time]


def crossing_times(waypoints: np.ndarray, regions: Mapping[str, Sequence[float]]) -> np.ndarray:
    """Sorted times at which the piecewise-linear plan's x or y meets any region's box edge.

    Between two consecutive such times (and the waypoint times) the robot is in
    the same set of regions, so one point per stretch classifies it exactly.
    """
    w = np.asarray(waypoints, dtype=float)
    times = [w[:, 2]]
    boxes = np.asarray(list(regions.values()), dtype=float).reshape(-1, 4)
    for axis, columns in ((0, boxes[:, 0:2]), (1, boxes[:, 2:4])):
        edges = np.unique(columns)
        a, b = w[:-1, axis : axis + 1], w[1:, axis : axis + 1]
        moving = np.abs(b - a) > 1e-12
        with np.errstate(divide="ignore", invalid="ignore"):
            s = np.where(moving, (edges[None, :] - a) / np.where(moving, b - a, 1.0), -1.0)
        seg, col = np.nonzero((s > 0.0) & (s < 1.0))
        t0, t1 = w[:-1, 2], w[1:, 2]
        times.append(t0[seg] + s[seg, col] * (t1[seg] - t0[seg]))
    merged = np.unique(np.concatenate(times))
    # Edges met at the same moment (a box corner) count once, so no stretch is a rounding blip.
    return merged[np.r_[True, np.diff(merged) > 1e-9]]


def visits(
    waypoints: np.ndarray,
    regions: Mapping[str, Sequence[float]],
    colors: Mapping[str, str] | None = None,
) -> list[Visit]:
    """``[label, entry, exit]`` for each stay of one robot's plan, in order, labels as in
    :func:`planners.stl.state_sequence` (``in(<color> <name>)``, ``in(road)`` outside).

    The last stay's exit is the plan's end (the robot holds its last waypoint after it).
    Stretches of zero length (a box corner only touched) are not stays.
    """
    w = np.asarray(waypoints, dtype=float)
    if w.ndim != 2 or w.shape[1] != 3 or len(w) == 0:
        raise ValueError(f"a plan is an (N, 3) array of (x, y, t) rows, got shape {w.shape}")
    end = float(w[-1, 2])
    if len(w) == 1:
        stays = state_sequence(w, regions, colors)
        return [[stays[0][0], 0.0, end]]
    times = crossing_times(w, regions)
    middles = (times[:-1] + times[1:]) / 2
    # One sample per stretch, stamped with the stretch's start: the label changes exactly there.
    samples = np.column_stack([interpolate(w, middles), times[:-1]])
    stays = state_sequence(samples, regions, colors)
    exits = [t for _, t in stays[1:]] + [round(end, 3)]
    return [[label, t, t_out] for (label, t), t_out in zip(stays, exits, strict=True)]


def visits_text(
    plans: Sequence[np.ndarray],
    agents: Sequence[str],
    regions: Mapping[str, Sequence[float]],
    colors: Mapping[str, str] | None = None,
) -> str:
    """The plan as the check prompt shows it: one JSON list of visits, or one line per robot."""
    lines = [json.dumps(visits(p, regions, colors)) for p in plans]
    if len(lines) == 1:
        return lines[0]
    return "\n".join(f"{a}: {line}" for a, line in zip(agents, lines, strict=True))


def unmet_parts(
    formula: Formula, result: PlanResult, regions: Mapping[str, Sequence[float]]
) -> list[str]:
    """The top-level conjuncts of ``formula`` that the planner's best attempt does not satisfy."""
    if not result.waypoints:
        return []
    parts = conjuncts(formula, split_each_agent=True)
    end = max(float(w[-1, 2]) for w in result.waypoints)
    times = np.unique(np.append(np.arange(0.0, end, 0.01), end))
    dense = [np.column_stack([interpolate(w, times), times]) for w in result.waypoints]
    values = robustness_of_parts(formula, parts, dense if len(dense) > 1 else dense[0], regions)
    return [to_infix(p) for p, v in zip(parts, values, strict=True) if v <= 0]


def failure_report(
    result: PlanResult,
    *,
    timeout: float,
    time_limit: float | None,
    unmet: Sequence[str] = (),
) -> str:
    """The planner's failure in words: the model must tell a wrong formula from a hard one."""
    if result.status == "timeout":
        what = f"no plan found within {timeout:g} s (the planner's time budget ran out)"
    elif result.status == "infeasible":
        what = f"the planner proved that no plan exists: {result.message}"
    else:
        what = "no plan found: every plan the planner built or repaired breaks the formula"
    lines = [f"Planner result: FAILED ({result.status}): {what}."]
    if result.message and result.status != "infeasible":
        lines.append(f"The planner's own words: {result.message}.")
    if time_limit is not None:
        lines.append(f"Every plan must end by t = {time_limit:g} s (the time limit).")
    if unmet:
        lines.append("Parts of the formula that the planner's best attempt did not achieve:")
        lines.extend(f"  {part}" for part in unmet)
    lines.append(
        "No trajectory is shown: none satisfies the formula. Check the formula against the "
        "instruction again. If it asks for more than the instruction (or something else), "
        "correct it. If it says exactly what the instruction asks, keep it unchanged: a weaker "
        "formula that is easier to plan for would be wrong."
    )
    return "\n".join(lines)


__all__ = ["crossing_times", "failure_report", "unmet_parts", "visits", "visits_text"]
