"""Pictures of an episode: the map, regions in their colors and names, walls, start and
goal marks, planned waypoints (dashed) and executed trajectories (solid) per robot.

Drawing uses pygame (the ``render`` extra: ``pip install pygame``), imported
only when a frame is drawn; :func:`save_png` needs nothing but numpy and zlib.
"""

from __future__ import annotations

import itertools
import math
import os
import struct
import zlib
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from autotamp_envs.scenario import REGION_COLORS, Scenario, Task

#: Longest side of the map in pixels.
MAP_PIXELS = 720
MARGIN = 24
TITLE = 30

#: Region colour name -> RGB (the one table, beside :class:`~autotamp_envs.scenario.Region`).
COLORS = REGION_COLORS
#: Robot colors, chosen apart from the region colors.
AGENT_COLORS = [(230, 110, 0), (0, 130, 130), (130, 70, 20), (70, 70, 70)]


def _pygame() -> Any:
    os.environ.setdefault("PYGAME_HIDE_SUPPORT_PROMPT", "1")
    try:
        import pygame
    except ImportError as exc:  # pragma: no cover - depends on the installation
        raise ImportError(
            "rendering needs pygame: pip install pygame (or the autotamp 'render' extra)"
        ) from exc
    if not pygame.font.get_init():
        pygame.font.init()
    return pygame


def _tint(rgb: tuple[int, int, int], amount: float = 0.55) -> tuple[int, int, int]:
    return tuple(int(c + (255 - c) * amount) for c in rgb)  # type: ignore[return-value]


class _Canvas:
    """World-to-pixel mapping (y up) on a pygame surface."""

    def __init__(self, pygame: Any, workspace: Sequence[float]) -> None:
        x0, x1, y0, y1 = workspace
        # Show a little outside the workspace: walls often overhang it.
        pad = 0.03 * max(x1 - x0, y1 - y0)
        self.x0, self.x1, self.y0, self.y1 = x0 - pad, x1 + pad, y0 - pad, y1 + pad
        self.s = MAP_PIXELS / max(self.x1 - self.x0, self.y1 - self.y0)
        self.w = round((self.x1 - self.x0) * self.s) + 2 * MARGIN
        self.h = round((self.y1 - self.y0) * self.s) + 2 * MARGIN + TITLE
        self.pg = pygame
        self.surf = pygame.Surface((self.w, self.h))
        self.surf.fill((255, 255, 255))
        size = max(11, min(16, int(self.s * 0.22)))
        self.font = pygame.font.Font(None, size + 4)
        self.title_font = pygame.font.Font(None, 24)

    def px(self, x: float, y: float) -> tuple[int, int]:
        return (
            round(MARGIN + (x - self.x0) * self.s),
            round(TITLE + MARGIN + (self.y1 - y) * self.s),
        )

    def rect(self, box: Sequence[float]) -> Any:
        left, top = self.px(box[0], box[3])
        right, bottom = self.px(box[1], box[2])
        return self.pg.Rect(left, top, max(1, right - left), max(1, bottom - top))

    def label(
        self, text: str, at: tuple[int, int], color: tuple[int, int, int] = (0, 0, 0)
    ) -> None:
        img = self.font.render(text, True, color)
        r = img.get_rect(center=at)
        self.surf.blit(img, r)

    def dashed(
        self, color: tuple[int, int, int], pts: list[tuple[int, int]], dash: int = 7
    ) -> None:
        for a, b in itertools.pairwise(pts):
            length = math.hypot(b[0] - a[0], b[1] - a[1])
            n = max(1, int(length // dash))
            for k in range(0, n, 2):
                p = (a[0] + (b[0] - a[0]) * k / n, a[1] + (b[1] - a[1]) * k / n)
                q = (
                    a[0] + (b[0] - a[0]) * min(k + 1, n) / n,
                    a[1] + (b[1] - a[1]) * min(k + 1, n) / n,
                )
                self.pg.draw.line(self.surf, color, p, q, 2)


def _pentagon(center: tuple[int, int], r: float) -> list[tuple[float, float]]:
    return [
        (
            center[0] + r * math.sin(2 * math.pi * k / 5),
            center[1] - r * math.cos(2 * math.pi * k / 5),
        )
        for k in range(5)
    ]


def goal_marks(scenario: Scenario, task: Task) -> list[tuple[float, float] | None]:
    """Where each robot's goal is drawn: its goal point, else a point in its goal region."""
    inst = scenario.instances[task.instance]
    marks: list[tuple[float, float] | None] = []
    for i in range(len(task.starts)):
        goal = None if task.goals is None else task.goals[i]
        if goal is None and task.goal_regions is not None and task.goal_regions[i] is not None:
            b = inst.region(task.goal_regions[i]).box
            goal = ((b[0] + b[1]) / 2, (b[2] + b[3]) / 2 - 0.25 * (b[3] - b[2]))
        marks.append(None if goal is None else (float(goal[0]), float(goal[1])))
    return marks


def draw_frame(
    scenario: Scenario,
    task: Task,
    *,
    plans: Sequence[np.ndarray] | None = None,
    trajectories: Sequence[np.ndarray] | None = None,
    positions: np.ndarray | None = None,
    status: str | None = None,
    attempt: int = 0,
) -> np.ndarray:
    """One RGB frame, shape ``(H, W, 3)`` uint8."""
    pg = _pygame()
    inst = scenario.instances[task.instance]
    c = _Canvas(pg, scenario.workspace)
    surf = c.surf
    pg.draw.rect(surf, (245, 245, 245), c.rect(scenario.workspace))
    for r in inst.regions:
        rgb = COLORS[r.color]
        rect = c.rect(r.box)
        pg.draw.rect(surf, _tint(rgb), rect)
        pg.draw.rect(surf, rgb, rect, 2)
    for o in inst.obstacles:
        color = (0, 0, 0) if o.kind == "inadmissible" else (60, 60, 60)
        pg.draw.rect(surf, color, c.rect(o.box))
    pg.draw.rect(surf, (0, 0, 0), c.rect(scenario.workspace), 1)
    for r in inst.regions:
        rect = c.rect(r.box)
        # Tall boxes get the name near their top edge, clear of start marks at the centre.
        at = (rect.centerx, rect.top + 11) if rect.height > 44 else rect.center
        c.label(r.name, at)
    radius_px = max(2, round(scenario.radius * c.s))
    goals = goal_marks(scenario, task)
    for i, start in enumerate(task.starts):
        color = AGENT_COLORS[i % len(AGENT_COLORS)]
        goal = goals[i]
        if goal is not None:
            pg.draw.polygon(surf, color, _pentagon(c.px(*goal), 8))
            pg.draw.polygon(surf, (0, 0, 0), _pentagon(c.px(*goal), 8), 1)
        if plans is not None:
            pts = [c.px(x, y) for x, y, _ in plans[i]]
            if len(pts) > 1:
                c.dashed(color, pts)
            for p in pts[1:]:
                pg.draw.circle(surf, color, p, 3)
        if trajectories is not None:
            pts = [c.px(x, y) for x, y, _ in trajectories[i]]
            if len(pts) > 1:
                pg.draw.lines(surf, color, False, pts, 3)
        pg.draw.circle(surf, (0, 0, 0), c.px(*start), 5)
        if positions is not None:
            p = c.px(*positions[i])
            pg.draw.circle(surf, color, p, radius_px, 2)
        if len(task.starts) > 1:
            sx, sy = c.px(*start)
            c.label(str(i), (sx, sy - radius_px - 8), color)
    title = f"{scenario.name} / {inst.name}"
    if attempt:
        title += f" - attempt {attempt}: {status}"
    surf.blit(c.title_font.render(title, True, (0, 0, 0)), (MARGIN, 6))
    return np.ascontiguousarray(pg.surfarray.array3d(surf).swapaxes(0, 1))


def save_png(image: np.ndarray, path: str | os.PathLike[str]) -> Path:
    """Write an ``(H, W, 3)`` uint8 image as PNG (no dependency beyond numpy and zlib)."""
    img = np.asarray(image)
    if img.ndim != 3 or img.shape[2] != 3 or img.dtype != np.uint8:
        raise ValueError(f"expected an (H, W, 3) uint8 image, got {img.shape} {img.dtype}")
    h, w, _ = img.shape
    raw = b"".join(b"\x00" + img[row].tobytes() for row in range(h))

    def chunk(kind: bytes, data: bytes) -> bytes:
        body = kind + data
        return (
            struct.pack(">I", len(data)) + body + struct.pack(">I", zlib.crc32(body) & 0xFFFFFFFF)
        )

    png = (
        b"\x89PNG\r\n\x1a\n"
        + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, 2, 0, 0, 0))
        + chunk(b"IDAT", zlib.compress(raw, 6))
        + chunk(b"IEND", b"")
    )
    out = Path(path)
    out.write_bytes(png)
    return out


class Window:
    """The ``render_mode="human"`` window (pygame display)."""

    def __init__(self, caption: str) -> None:
        self.pg = _pygame()
        self.caption = caption
        self.screen: Any = None

    def show(self, frame: np.ndarray) -> None:
        pg = self.pg
        h, w, _ = frame.shape
        if self.screen is None or self.screen.get_size() != (w, h):
            pg.display.init()
            self.screen = pg.display.set_mode((w, h))
            pg.display.set_caption(self.caption)
        pg.surfarray.blit_array(self.screen, frame.swapaxes(0, 1))
        pg.event.pump()
        pg.display.flip()

    def close(self) -> None:
        if self.screen is not None:
            self.pg.display.quit()
            self.screen = None
