"""Pictures: regions in their colors, walls dark, trajectories drawn; PNG files that decode."""

from __future__ import annotations

import struct
import zlib

import numpy as np
import pygame  # noqa: F401  (rendering's optional extra; a dev dependency, so never skipped)
import pytest

import autotamp_envs
from autotamp_envs.render import AGENT_COLORS, COLORS, _tint, save_png

from .helpers import ALL, reference_actions


def _pixel_of(env, frame: np.ndarray, x: float, y: float) -> np.ndarray:
    """The frame pixel at world point (x, y), using the renderer's own layout constants."""
    from autotamp_envs.render import MAP_PIXELS, MARGIN, TITLE

    x0, x1, y0, y1 = env.scenario.workspace
    pad = 0.03 * max(x1 - x0, y1 - y0)
    s = MAP_PIXELS / max(x1 - x0 + 2 * pad, y1 - y0 + 2 * pad)
    col = round(MARGIN + (x - (x0 - pad)) * s)
    row = round(TITLE + MARGIN + (y1 + pad - y) * s)
    return frame[row, col]


@pytest.mark.parametrize("name", ALL)
def test_frame_shows_regions_in_their_colors_and_walls(name: str) -> None:
    env = autotamp_envs.parallel_env(name, render_mode="rgb_array")
    env.reset(seed=0)
    frame = env.render()
    assert frame.dtype == np.uint8 and frame.ndim == 3 and frame.shape[2] == 3
    inst = env.instance
    covered = [o.box for o in inst.obstacles]
    for r in inst.regions:
        # a point just inside the region's lower-left corner, clear of its label and walls
        x, y = r.box[0] + 0.25 * (r.box[1] - r.box[0]), r.box[2] + 0.25 * (r.box[3] - r.box[2])
        if any(b[0] <= x <= b[1] and b[2] <= y <= b[3] for b in covered):
            continue
        if any(np.hypot(x - s[0], y - s[1]) < 3 * env.scenario.radius for s in env.task.starts):
            continue
        assert tuple(_pixel_of(env, frame, x, y)) == _tint(COLORS[r.color]), r.name
    for o in inst.obstacles:
        cx, cy = (o.box[0] + o.box[1]) / 2, (o.box[2] + o.box[3]) / 2
        assert _pixel_of(env, frame, cx, cy).max() <= 60, o.name


def test_executed_trajectory_is_drawn() -> None:
    env = autotamp_envs.parallel_env("Wall", render_mode="rgb_array")
    env.reset(seed=0)
    before = env.render()
    env.step(reference_actions(env))
    after = env.render()
    for color in AGENT_COLORS:
        n_before = int(np.all(before == color, axis=-1).sum())
        n_after = int(np.all(after == color, axis=-1).sum())
        assert n_after > n_before + 150  # a 3-pixel line of metres (partly drawn over)


def test_save_png_round_trip(tmp_path) -> None:
    env = autotamp_envs.parallel_env("Rover", render_mode="rgb_array")
    env.reset(seed=0)
    frame = env.render()
    path = save_png(frame, tmp_path / "rover.png")
    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    pos, chunks = 8, {}
    while pos < len(data):
        (length,) = struct.unpack(">I", data[pos : pos + 4])
        kind, body = data[pos + 4 : pos + 8], data[pos + 8 : pos + 8 + length]
        (crc,) = struct.unpack(">I", data[pos + 8 + length : pos + 12 + length])
        assert crc == zlib.crc32(kind + body) & 0xFFFFFFFF
        chunks[kind] = chunks.get(kind, b"") + body
        pos += 12 + length
    w, h, depth, ctype = struct.unpack(">IIBB", chunks[b"IHDR"][:10])
    assert (h, w, depth, ctype) == (*frame.shape[:2], 8, 2)
    rows = np.frombuffer(zlib.decompress(chunks[b"IDAT"]), dtype=np.uint8).reshape(h, 1 + 3 * w)
    assert not rows[:, 0].any()  # filter type 0 on every row
    assert np.array_equal(rows[:, 1:].reshape(h, w, 3), frame)
    with pytest.raises(ValueError, match="uint8"):
        save_png(frame.astype(float), tmp_path / "bad.png")


def test_human_mode_and_no_mode() -> None:
    env = autotamp_envs.parallel_env("HouseWorld1", render_mode="human")
    env.reset(seed=0)
    assert env.render() is None
    env.step(reference_actions(env))
    env.close()
    env.close()  # closing twice is fine
    quiet = autotamp_envs.parallel_env("HouseWorld1")
    quiet.reset(seed=0)
    with pytest.warns(UserWarning, match="render_mode"):
        assert quiet.render() is None


def test_a_velocity_frame_mid_episode_is_not_titled_failed(monkeypatch) -> None:
    """Before its end a velocity episode has neither succeeded nor failed; at the end it has."""
    import autotamp_envs.render as render

    seen: list[str | None] = []
    real = render.draw_frame

    def spy(*args, **kwargs):
        seen.append(kwargs.get("status"))
        return real(*args, **kwargs)

    monkeypatch.setattr(render, "draw_frame", spy)
    env = autotamp_envs.parallel_env("Wall", control="velocity", render_mode="rgb_array")
    env.reset(seed=0)
    env.step({a: np.zeros(2) for a in env.agents})
    env.render()
    assert seen[-1] is not None and seen[-1].startswith("in progress")
    while env.agents:
        env.step({a: np.zeros(2) for a in env.agents})
    env.render()
    assert seen[-1] == "failed"  # standing still never reaches the goals
