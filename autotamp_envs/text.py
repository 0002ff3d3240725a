"""The text observation: everything an LLM needs to plan, and nothing it must not see.

:func:`describe` is the one function that writes it (docs/environments.md
shows an example). It never contains the reference STL. :func:`formula_words`
puts a formula in plain words, used for ``feedback="full"`` only.
"""

from __future__ import annotations

import string
from collections.abc import Sequence
from typing import Any

from autotamp_envs.scenario import Scenario, Task
from planners.stl import formula as F
from planners.stl.formula import format_number

#: The characters the text may contain (Gymnasium's ``Text`` space charset).
CHARSET = string.printable
#: Longest text the observation space admits.
MAX_TEXT_LENGTH = 32_768
_ALLOWED = frozenset(CHARSET)


def num(x: float) -> str:
    """A number as people write it: at most 3 decimals, no trailing zeros, no ``-0``."""
    return format_number(x, 3)


def box_text(box: Sequence[float]) -> str:
    return "[" + ", ".join(num(v) for v in box) + "]"


def point_text(p: Sequence[float]) -> str:
    return f"({num(p[0])}, {num(p[1])})"


def clean(text: str) -> str:
    """Keep the text inside the charset and the length limit of the space."""
    out = "".join(c if c in _ALLOWED else "?" for c in text)
    if len(out) > MAX_TEXT_LENGTH:
        out = out[: MAX_TEXT_LENGTH - 20] + "\n[text truncated]\n"
    return out


def describe(
    scenario: Scenario,
    task: Task,
    agent_names: Sequence[str],
    *,
    max_waypoints: int,
    feedback: Sequence[str] = (),
) -> str:
    """The full environment description and instruction, plus feedback on failed attempts.

    ``feedback`` lines (already worded) are appended under their own heading.
    """
    inst = scenario.instances[task.instance]
    x0, x1, y0, y1 = scenario.workspace
    n = len(agent_names)
    lines = [
        f"Scenario: {scenario.name}, instance {inst.name} "
        f"({task.instance + 1} of {len(scenario.instances)}).",
        f"Workspace: x from {num(x0)} to {num(x1)}, y from {num(y0)} to {num(y1)} (metres). "
        "Every box below is [x_min, x_max, y_min, y_max].",
        "",
        f"Robots: {n} ({', '.join(agent_names)}), each a disc of radius {num(scenario.radius)} m "
        f"with maximum speed vmax = {num(inst.vmax)} m/s."
        + (" Robots must not touch each other." if n > 1 else ""),
    ]
    for i, name in enumerate(agent_names):
        parts = [f"start {point_text(task.starts[i])}"]
        if task.goals is not None and task.goals[i] is not None:
            parts.append(
                f"goal: end at {point_text(task.goals[i])} "
                f"(within {num(scenario.goal_tolerance)} m)"
            )
        if task.goal_regions is not None and task.goal_regions[i] is not None:
            parts.append(f"goal region: {task.goal_regions[i]}")
        lines.append(f"  {name}: " + "; ".join(parts))
    if task.time_limit is not None:
        lines.append(
            f"Time limit: {num(task.time_limit)} s (hard: every plan must end by t = "
            f"{num(task.time_limit)} s)."
        )
    else:
        lines.append(f"Time limit: none (a plan may last up to {num(scenario.horizon)} s).")
    lines += ["", "Regions (name: color, function, box):"]
    lines += [f"  {r.name}: {r.color}, {r.function}, {box_text(r.box)}" for r in inst.regions]
    lines += ["", "Obstacles (touching one is a collision; name: kind, box):"]
    lines += [f"  {o.name}: {o.kind}, {box_text(o.box)}" for o in inst.obstacles]
    lines += [
        "",
        f"Plan format: for each robot, up to {max_waypoints} timed waypoints (x, y, t); the "
        "first is the robot's start at t = 0 and times strictly increase. The robot moves in "
        "a straight line at constant speed from one waypoint to the next and stays at its "
        "last waypoint.",
        "",
        f"Instruction: {task.instruction}",
    ]
    if feedback:
        lines += ["", *feedback]
    return clean("\n".join(lines) + "\n")


def feedback_lines(
    agent_names: Sequence[str],
    violations: Sequence[Sequence[str]],
    task_failures: Sequence[str],
    *,
    head: str,
    full: bool,
    attempts_left: int = 0,
) -> list[str]:
    """The lines the next observation shows about a failed attempt or episode.

    ``head`` says what failed (an attempt, or a velocity episode at time t);
    the task parts that failed are listed only with ``full`` (``feedback="full"``),
    otherwise a clean run says just that the task was not accomplished.
    """
    lines = [head]
    for name, items in zip(agent_names, violations, strict=True):
        lines += [f"  {name} {item}" for item in items]
    if full:
        lines += [f"  task part {item}" for item in task_failures]
    elif not any(violations):
        lines.append(
            "  The plan was executed without collisions or limit violations, "
            "but the task was not accomplished."
        )
    if attempts_left > 0:
        lines.append(f"Attempts left: {attempts_left}.")
    return lines


def attempt_head(attempt: int, max_attempts: int) -> str:
    return f"Feedback: attempt {attempt} of {max_attempts} failed."


def episode_head(t: float) -> str:
    return f"Feedback: the episode failed at t = {t:g} s."


# --- formulas in words (feedback="full") ---------------------------------------


def _window(interval: Any) -> str:
    if interval.is_default:
        return ""
    end = "the end" if interval.end == float("inf") else f"{num(interval.end)} s"
    return f" between {num(interval.start)} s and {end}"


def formula_words(f: Any) -> str:
    """A formula as an English phrase, e.g. ``eventually, some robot is in Kitchen``."""

    def who(agent: int | None) -> str:
        return "some robot is" if agent is None else f"agent_{agent} is"

    def group(node: Any) -> str:
        """Parenthesise compound operands so the phrase keeps the formula's grouping."""
        text = w(node)
        compound = isinstance(node, (F.And, F.Or, F.Implies, F.Equiv, F.Until))
        return f"({text})" if compound and not text.startswith("(") else text

    def w(node: Any) -> str:
        if isinstance(node, F.Enter):
            return f"{who(node.agent)} in {node.region}"
        if isinstance(node, F.NotEnter):
            who_not = "no robot is" if node.agent is None else f"agent_{node.agent} is not"
            return f"{who_not} in {node.region}"
        if isinstance(node, F.Prop):
            return node.name
        if isinstance(node, F.Not):
            return f"not ({w(node.arg)})"
        if isinstance(node, F.EachAgent):
            inner = (
                w(node.arg).replace("some robot is", "it is").replace("no robot is", "it is not")
            )
            return f"for every robot: {inner}"
        if isinstance(node, F.And):
            return f"{w(node.left)} and {w(node.right)}"
        if isinstance(node, F.Or):
            return f"({w(node.left)} or {w(node.right)})"
        if isinstance(node, F.Implies):
            return f"if {w(node.left)} then {w(node.right)}"
        if isinstance(node, F.Equiv):
            return f"({w(node.left)}) exactly when ({w(node.right)})"
        if isinstance(node, F.Finally):
            return f"eventually{_window(node.interval)}, {group(node.arg)}"
        if isinstance(node, F.Globally):
            return f"always{_window(node.interval)}, {group(node.arg)}"
        if isinstance(node, F.Until):
            return f"{group(node.left)} until{_window(node.interval)} {group(node.right)}"
        raise TypeError(f"not an STL formula: {node!r}")

    return w(f)
