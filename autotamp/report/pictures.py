"""Pictures of an episode for the report, as SVG text: crisp at any size, readable labels.

One drawing serves as the thumbnail of the front page and as the large
picture of the case page. Each robot has its colour; its plan is dashed with
a dot per waypoint and its executed path solid and translucent underneath, so
the two stay apart where they overlap; starts are ringed circles, goals
pentagons, and small time stamps mark the executed path. Waypoints and
stamps carry their time as a tooltip.
"""

from __future__ import annotations

import html
import itertools
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

from autotamp_envs.render import AGENT_COLORS, COLORS, goal_marks
from autotamp_envs.scenario import Scenario, Task

#: Longest side of the drawn map, in SVG pixels.
MAP_PIXELS = 720
#: How many time stamps a path gets at most.
STAMPS = 8

Path2D = Sequence[Sequence[float]]


def robot_color(index: int) -> str:
    """The CSS colour of robot ``index``, as the environment's own render draws it."""
    return _hex(AGENT_COLORS[index % len(AGENT_COLORS)])


def _hex(rgb: Sequence[int]) -> str:
    return "#{:02x}{:02x}{:02x}".format(*rgb)


def _tint(rgb: Sequence[int], amount: float = 0.6) -> str:
    return _hex([int(c + (255 - c) * amount) for c in rgb])


def _num(value: float) -> str:
    return f"{value:.1f}".rstrip("0").rstrip(".")


@dataclass
class _Frame:
    """World (y up) to SVG pixels (y down), with a margin around the workspace."""

    x0: float
    y1: float
    scale: float
    width: float
    height: float

    @classmethod
    def around(cls, workspace: Sequence[float], size: int = MAP_PIXELS) -> _Frame:
        x0, x1, y0, y1 = workspace
        pad = 0.03 * max(x1 - x0, y1 - y0)
        x0, x1, y0, y1 = x0 - pad, x1 + pad, y0 - pad, y1 + pad
        scale = size / max(x1 - x0, y1 - y0)
        return cls(x0, y1, scale, (x1 - x0) * scale, (y1 - y0) * scale)

    def xy(self, x: float, y: float) -> tuple[float, float]:
        return ((x - self.x0) * self.scale, (self.y1 - y) * self.scale)

    def pt(self, x: float, y: float) -> str:
        px, py = self.xy(x, y)
        return f"{_num(px)},{_num(py)}"

    def box(self, box: Sequence[float], **attrs: str) -> str:
        x, y = (box[0] - self.x0) * self.scale, (self.y1 - box[3]) * self.scale
        w, h = (box[1] - box[0]) * self.scale, (box[3] - box[2]) * self.scale
        extra = "".join(f" {k.replace('_', '-')}='{v}'" for k, v in attrs.items())
        return (
            f"<rect x='{_num(x)}' y='{_num(y)}' width='{_num(max(w, 1))}' "
            f"height='{_num(max(h, 1))}'{extra}/>"
        )


def _stamp_step(duration: float) -> float:
    """A round time step (1, 2 or 5 times a power of ten) giving at most STAMPS stamps."""
    if duration <= 0:
        return 1.0
    raw = duration / STAMPS
    power = 10 ** math.floor(math.log10(raw))
    return next(m * power for m in (1, 2, 5, 10) if m * power >= raw)


def _at_time(path: Path2D, t: float) -> tuple[float, float]:
    for a, b in itertools.pairwise(path):
        if a[2] <= t <= b[2]:
            f = 0.0 if b[2] == a[2] else (t - a[2]) / (b[2] - a[2])
            return (a[0] + f * (b[0] - a[0]), a[1] + f * (b[1] - a[1]))
    return (path[-1][0], path[-1][1])


def episode_svg(
    scenario: Scenario,
    task: Task,
    *,
    plans: Mapping[str, Path2D | None] | Sequence[Path2D | None] | None = None,
    trajectories: Mapping[str, Path2D] | Sequence[Path2D] | None = None,
    title: str = "",
    stamps: bool = True,
) -> str:
    """The map of ``task`` with each robot's plan (dashed) and executed path (solid), as SVG.

    ``plans`` and ``trajectories`` hold ``(x, y, t)`` rows per robot, in robot
    order (a mapping's values are taken in its order).
    """
    inst = scenario.instances[task.instance]
    frame = _Frame.around(scenario.workspace)
    plan_list = _as_list(plans, len(task.starts))
    traj_list = _as_list(trajectories, len(task.starts))
    font = max(11.0, min(16.0, frame.scale * 0.22))
    parts = [
        f"<svg xmlns='http://www.w3.org/2000/svg' viewBox='0 0 {_num(frame.width)} "
        f"{_num(frame.height)}' font-family='sans-serif' font-size='{_num(font)}'>",
    ]
    if title:
        parts.append(f"<title>{html.escape(title)}</title>")
    parts.append(frame.box(scenario.workspace, fill="#f5f5f5", stroke="#000"))
    for r in inst.regions:
        rgb = COLORS[r.color]
        parts.append(frame.box(r.box, fill=_tint(rgb), stroke=_hex(rgb), stroke_width="2"))
    for o in inst.obstacles:
        fill = "#000" if o.kind == "inadmissible" else "#3c3c3c"
        parts.append(frame.box(o.box, fill=fill))
    for r in inst.regions:
        x, top = frame.xy((r.box[0] + r.box[1]) / 2, r.box[3])
        h = (r.box[3] - r.box[2]) * frame.scale
        # Tall boxes get the name near their top edge, clear of start marks at the centre.
        y_label = top + font / 2 + 4 if h > 44 else top + h / 2
        parts.append(
            f"<text x='{_num(x)}' y='{_num(y_label)}' text-anchor='middle' "
            "dominant-baseline='middle' "
            f"class='region'>{html.escape(r.name)}</text>"
        )
    radius = max(2.0, scenario.radius * frame.scale)
    goals = goal_marks(scenario, task)
    several = len(task.starts) > 1
    for i, start in enumerate(task.starts):
        color = robot_color(i)
        executed = traj_list[i]
        if executed is not None and len(executed) > 1:
            points = " ".join(frame.pt(p[0], p[1]) for p in executed)
            parts.append(
                f"<polyline points='{points}' fill='none' stroke='{color}' stroke-width='5' "
                "stroke-opacity='0.45' stroke-linejoin='round' stroke-linecap='round' "
                f"class='executed'><title>robot {i}: executed</title></polyline>"
            )
        plan = plan_list[i]
        if plan is not None and len(plan) > 1:
            points = " ".join(frame.pt(p[0], p[1]) for p in plan)
            parts.append(
                f"<polyline points='{points}' fill='none' stroke='{color}' stroke-width='2' "
                f"stroke-dasharray='7 5' class='plan'><title>robot {i}: plan</title></polyline>"
            )
            for p in plan[1:]:
                cx, cy = frame.xy(p[0], p[1])
                parts.append(
                    f"<circle cx='{_num(cx)}' cy='{_num(cy)}' r='3' fill='{color}'>"
                    f"<title>robot {i} waypoint at t={p[2]:.2f} s</title></circle>"
                )
        if stamps and executed is not None and len(executed) > 1:
            parts.extend(_time_stamps(frame, executed, color, font))
        goal = goals[i]
        if goal is not None:
            parts.append(_pentagon(frame, goal, color, f"robot {i} goal"))
        sx, sy = frame.xy(*start)
        parts.append(
            f"<circle cx='{_num(sx)}' cy='{_num(sy)}' r='6' fill='{color}' stroke='#000' "
            "stroke-width='2'>"
            f"<title>robot {i} start</title></circle>"
        )
        if executed is not None and len(executed):
            ex, ey = frame.xy(executed[-1][0], executed[-1][1])
            parts.append(
                f"<circle cx='{_num(ex)}' cy='{_num(ey)}' r='{_num(radius)}' fill='none' "
                f"stroke='{color}' stroke-width='2'><title>robot {i} at the end, "
                f"t={executed[-1][2]:.2f} s</title></circle>"
            )
        if several:
            parts.append(
                f"<text x='{_num(sx)}' y='{_num(sy - radius - 8)}' text-anchor='middle' "
                f"fill='{color}' font-weight='bold'>{i}</text>"
            )
    parts.append("</svg>")
    return "\n".join(parts)


def _as_list(paths: Mapping[str, Any] | Sequence[Any] | None, n: int) -> list[Path2D | None]:
    if paths is None:
        return [None] * n
    values = list(paths.values()) if isinstance(paths, Mapping) else list(paths)
    return [values[i] if i < len(values) else None for i in range(n)]


def _time_stamps(frame: _Frame, path: Path2D, color: str, font: float) -> list[str]:
    end = float(path[-1][2])
    step = _stamp_step(end - float(path[0][2]))
    out = []
    t = math.ceil(float(path[0][2]) / step) * step
    if t == path[0][2]:
        t += step
    while t < end - 0.25 * step:
        x, y = _at_time(path, t)
        cx, cy = frame.xy(x, y)
        out.append(
            f"<g class='stamp'><circle cx='{_num(cx)}' cy='{_num(cy)}' r='2.5' fill='#fff' "
            f"stroke='{color}'/><text x='{_num(cx + 5)}' y='{_num(cy - 4)}' "
            f"font-size='{_num(font * 0.75)}' fill='{color}' stroke='#fff' stroke-width='3' "
            f"paint-order='stroke'>{_num(t)}s</text><title>t={t:g} s</title></g>"
        )
        t += step
    return out


def _pentagon(frame: _Frame, at: Sequence[float], color: str, title: str) -> str:
    cx, cy = frame.xy(at[0], at[1])
    r = 9.0
    corners = [(math.sin(2 * math.pi * k / 5), -math.cos(2 * math.pi * k / 5)) for k in range(5)]
    points = " ".join(f"{_num(cx + r * dx)},{_num(cy + r * dy)}" for dx, dy in corners)
    return (
        f"<polygon points='{points}' fill='{color}' stroke='#000'>"
        f"<title>{html.escape(title)}</title></polygon>"
    )


def series_svg(
    t: Sequence[float],
    series: Mapping[str, Sequence[float]],
    *,
    width: int = 480,
    height: int = 160,
) -> str:
    """A small line plot of named series over time (a velocity episode's reward, robustness)."""
    if not t or not series:
        raise ValueError("a plot needs times and at least one series")
    for name, values in series.items():
        if len(values) != len(t):
            raise ValueError(f"series {name!r} has {len(values)} values for {len(t)} times")
    left, right, top, bottom = 48, 10, 10, 26
    finite = [v for vs in series.values() for v in vs if math.isfinite(v)]
    lo, hi = (min(finite), max(finite)) if finite else (0.0, 1.0)
    if hi - lo < 1e-9:
        lo, hi = lo - 1, hi + 1
    t0, t1 = float(t[0]), float(t[-1]) if t[-1] > t[0] else float(t[0]) + 1

    def x(v: float) -> float:
        return left + (v - t0) / (t1 - t0) * (width - left - right)

    def y(v: float) -> float:
        return top + (hi - v) / (hi - lo) * (height - top - bottom)

    parts = [
        f"<svg xmlns='http://www.w3.org/2000/svg' viewBox='0 0 {width} {height}' "
        f"font-family='sans-serif' font-size='11' class='series'>",
        f"<rect x='{left}' y='{top}' width='{width - left - right}' "
        f"height='{height - top - bottom}' fill='#fafafa' stroke='#999'/>",
    ]
    if lo < 0 < hi:
        parts.append(
            f"<line x1='{left}' x2='{width - right}' y1='{_num(y(0))}' y2='{_num(y(0))}' "
            "stroke='#999' stroke-dasharray='3 3'/>"
        )
    for value, anchor in ((hi, "hanging"), (lo, "auto")):
        parts.append(
            f"<text x='{left - 4}' y='{_num(y(value))}' text-anchor='end' "
            f"dominant-baseline='{anchor}'>{value:.3g}</text>"
        )
    parts.append(f"<text x='{left}' y='{height - 8}'>{t0:g} s</text>")
    parts.append(f"<text x='{width - right}' y='{height - 8}' text-anchor='end'>{t1:g} s</text>")
    palette = ("#1f5fbf", "#c0392b", "#2e8b57", "#8e44ad")
    for k, (name, values) in enumerate(series.items()):
        color = palette[k % len(palette)]
        pairs = zip(t, values, strict=True)
        points = " ".join(f"{_num(x(tv))},{_num(y(v))}" for tv, v in pairs if math.isfinite(v))
        parts.append(
            f"<polyline points='{points}' fill='none' stroke='{color}' stroke-width='1.5'>"
            f"<title>{html.escape(name)}</title></polyline>"
        )
        parts.append(
            f"<text x='{left + 6 + 110 * k}' y='{top + 12}' fill='{color}'>"
            f"{html.escape(name)}</text>"
        )
    parts.append("</svg>")
    return "\n".join(parts)
