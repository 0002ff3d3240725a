"""The physics core: robots as pymunk discs among static walls (no spaces, no rendering).

Robots are DYNAMIC bodies whose velocity is set inside pymunk's velocity
integration (``velocity_func``), so the contact solver still corrects it:
a robot driven into a wall stops at the wall instead of tunnelling through.
pymunk moves a body by the velocity of the previous step, so a robot that
touches nothing also gets its command as its current velocity: free motion
follows the command within the same step, exactly. Every contact that begins
is recorded with the names of what touched.

:func:`execute_plans` runs timed-waypoint plans with a velocity-capped
tracking controller; :class:`World` is also stepped directly by the velocity
control mode.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import pymunk

from autotamp_envs.routes import Box

ROBOT, WALL = 1, 2

try:  # chipmunk's own step (see World._space_step)
    from pymunk._chipmunk import lib as _lib

    _CP_STEP = _lib.cpSpaceStep
except (ImportError, AttributeError):  # pragma: no cover - another pymunk build
    _CP_STEP = None
BOUNDARY_NAME = "workspace boundary"


@dataclass(frozen=True)
class Contact:
    """Robot ``agent`` began touching ``other`` at time ``t``, robot centre at ``(x, y)``."""

    t: float
    agent: int
    other: str
    x: float
    y: float


class World:
    """One pymunk space: static obstacles, the workspace boundary, ``n`` robot discs.

    ``obstacles`` are ``(name, box)`` pairs; robots are named ``agent_names[i]``
    in contacts. Build a fresh World per execution: it is cheap (tens of
    shapes) and leaves no stale contact state between attempts.
    """

    def __init__(
        self,
        workspace: Box,
        obstacles: Sequence[tuple[str, Box]],
        radius: float,
        starts: Sequence[Sequence[float]],
        *,
        vmax: float,
        dt: float = 0.01,
        agent_names: Sequence[str] | None = None,
    ) -> None:
        self.dt = float(dt)
        self.vmax = float(vmax)
        self.radius = float(radius)
        self.t = 0.0
        self.contacts: list[Contact] = []
        self.agent_names = list(agent_names or [f"agent_{i}" for i in range(len(starts))])
        space = pymunk.Space()
        space.gravity = (0.0, 0.0)
        space.damping = 1.0
        space.collision_slop = min(1e-3, 0.01 * radius)
        self.space = space
        self._names: dict[pymunk.Shape, str] = {}
        for name, box in obstacles:
            shape = pymunk.Poly.create_box_bb(space.static_body, pymunk.BB(*_bb(box)))
            self._add_static(shape, name)
        x0, x1, y0, y1 = workspace
        corners = [(x0, y0), (x1, y0), (x1, y1), (x0, y1)]
        for a, b in zip(corners, corners[1:] + corners[:1], strict=False):
            self._add_static(pymunk.Segment(space.static_body, a, b, 0.0), BOUNDARY_NAME)
        self.bodies: list[pymunk.Body] = []
        self._agent_of: dict[pymunk.Shape, int] = {}
        for i, (x, y) in enumerate(starts):
            body = pymunk.Body(1.0, pymunk.moment_for_circle(1.0, 0.0, radius))
            body.position = (float(x), float(y))
            shape = pymunk.Circle(body, radius)
            shape.collision_type = ROBOT
            shape.elasticity = 0.0
            shape.friction = 0.0
            space.add(body, shape)
            self.bodies.append(body)
            self._agent_of[shape] = i
        self._touching = [0] * len(self.bodies)
        self._last: np.ndarray | None = None  # positions after the last advance
        self._steps: dict[int, np.ndarray] = {}
        self._commands = [(0.0, 0.0)] * len(self.bodies)
        self._steered = [False] * len(self.bodies)  # velocity_func attached (while touching)
        space.on_collision(ROBOT, WALL, begin=self._robot_wall, separate=self._separate)
        space.on_collision(ROBOT, ROBOT, begin=self._robot_robot, separate=self._separate)

    def _space_step(self, dt: float) -> None:
        """``Space.step(dt)``; chipmunk's step called directly when nothing is queued.

        pymunk's ``Space.step`` checks new bodies and runs queued additions,
        removals and post-step callbacks around chipmunk's ``cpSpaceStep``; a
        world whose shapes never change has none of them after the first
        step, and that wrapper costs about twice the step itself. The physics
        is the same call either way.
        """
        space = self.space
        if _CP_STEP is None or (
            space._bodies_to_check
            or space._add_later
            or space._remove_later
            or space._post_step_callbacks
            or space.threaded
        ):
            space.step(dt)
            return
        space._locked = True
        try:
            _CP_STEP(space._space, dt)
        finally:
            space._locked = False
        if space._add_later or space._remove_later or space._post_step_callbacks:
            space.add(*space._add_later)  # queued by a callback: finish as pymunk does
            space._add_later.clear()
            while space._remove_later:
                space._remove(space._remove_later.popitem()[0])
            for key in list(space._post_step_callbacks):
                space._post_step_callbacks[key](space)
            space._post_step_callbacks.clear()

    def _add_static(self, shape: pymunk.Shape, name: str) -> None:
        shape.collision_type = WALL
        shape.elasticity = 0.0
        shape.friction = 0.0
        self.space.add(shape)
        self._names[shape] = name

    def _robot_wall(self, arbiter: pymunk.Arbiter, space: pymunk.Space, data: object) -> None:
        robot, wall = arbiter.shapes
        if robot.collision_type != ROBOT:
            robot, wall = wall, robot
        i = self._agent_of[robot]
        self._touching[i] += 1
        x, y = robot.body.position
        self.contacts.append(Contact(self.t, i, self._names.get(wall, "wall"), x, y))

    def _robot_robot(self, arbiter: pymunk.Arbiter, space: pymunk.Space, data: object) -> None:
        a, b = arbiter.shapes
        i, j = self._agent_of[a], self._agent_of[b]
        for k, other in ((i, j), (j, i)):
            self._touching[k] += 1
            x, y = self.bodies[k].position
            self.contacts.append(Contact(self.t, k, self.agent_names[other], x, y))

    def _separate(self, arbiter: pymunk.Arbiter, space: pymunk.Space, data: object) -> None:
        for shape in arbiter.shapes:
            i = self._agent_of.get(shape)
            if i is not None:
                self._touching[i] = max(0, self._touching[i] - 1)

    @property
    def positions(self) -> np.ndarray:
        """Robot centres, shape ``(n, 2)``."""
        return np.array([tuple(b.position) for b in self.bodies], dtype=float)

    def step(self, velocities: np.ndarray) -> None:
        """Advance one ``dt`` with the given ``(n, 2)`` velocity commands, capped at vmax."""
        self._apply(self._capped(velocities))
        # Contacts found during this step are stamped with its end time.
        self.t += self.dt
        self._space_step(self.dt)
        self._last = None

    def advance(self, velocities: np.ndarray, substeps: int) -> np.ndarray:
        """``substeps`` steps of :meth:`step` with one command; positions after each, ``(k, n, 2)``.

        The same motion as calling :meth:`step` ``substeps`` times. While no
        robot touches anything the commands stay set, so a step is one pymunk
        call, and if nothing began touching either, every robot moved in a
        straight line at its command: the positions in between are read off
        that line instead of from each body.
        """
        commands = self._capped(velocities)
        bodies, dt = self.bodies, self.dt
        free = not (any(self._touching) or any(self._steered))
        start = self._last if free and self._last is not None else self.positions
        n_contacts = len(self.contacts)
        out = np.empty((substeps, len(bodies), 2))
        k = 0
        if free:
            self._apply(commands)
            contacts, touching, step = self.contacts, self._touching, self._space_step
            while k < substeps:
                self.t += dt
                step(dt)
                k += 1
                if len(contacts) != n_contacts or any(touching):
                    break  # a contact began: read the bodies from here on
            else:
                out[:] = self._straight(start, commands, substeps)
                out[-1] = self.positions
            if k < substeps or len(contacts) != n_contacts or any(touching):
                out[:k] = self._straight(start, commands, k)
                out[k - 1] = [b.position for b in bodies]
        for j in range(k, substeps):  # in contact: commands through the velocity phase
            self._apply(commands)
            self.t += dt
            self._space_step(dt)
            out[j] = [b.position for b in bodies]
        self._last = out[-1].copy()  # where the bodies are: the next call starts there
        return out

    def _straight(
        self, start: np.ndarray, commands: list[tuple[float, float]], k: int
    ) -> np.ndarray:
        """Positions after 1..k steps of free motion at the commands, ``(k, n, 2)``."""
        steps = self._steps.get(k)
        if steps is None:
            steps = self._steps[k] = np.arange(1, k + 1)[:, None, None] * self.dt
        return start[None] + steps * np.asarray(commands)[None]

    def _capped(self, velocities: np.ndarray) -> list[tuple[float, float]]:
        out = []
        vmax = self.vmax
        for v in velocities:
            vx, vy = float(v[0]), float(v[1])
            speed = math.hypot(vx, vy)
            if speed > vmax:
                vx, vy = vx * vmax / speed, vy * vmax / speed
            out.append((vx, vy))
        return out

    def _apply(self, commands: list[tuple[float, float]]) -> None:
        for i, body in enumerate(self.bodies):
            vx, vy = self._commands[i] = commands[i]
            if self._touching[i]:
                # In contact: the command enters in pymunk's velocity phase, before the
                # contact solver corrects it (set directly, it would push into the wall).
                if not self._steered[i]:
                    body.velocity_func = self._velocity_func(i)
                    self._steered[i] = True
            else:
                if self._steered[i]:
                    body.velocity_func = pymunk.Body.update_velocity
                    self._steered[i] = False
                body.velocity = (vx, vy)  # no gravity, no damping: it stays the command

    def _velocity_func(self, i: int) -> object:
        def commanded(body: pymunk.Body, gravity: object, damping: float, dt: float) -> None:
            body.velocity = self._commands[i]

        return commanded


def _bb(box: Box) -> tuple[float, float, float, float]:
    x0, x1, y0, y1 = box
    return (x0, y0, x1, y1)  # pymunk.BB(left, bottom, right, top)


def reference_position(plan: np.ndarray, t: float | np.ndarray) -> np.ndarray:
    """Linear interpolation of a plan's ``(x, y)`` at time(s) ``t`` (held after its end)."""
    times = plan[:, 2]
    return np.stack([np.interp(t, times, plan[:, 0]), np.interp(t, times, plan[:, 1])], axis=-1)


def execute_plans(world: World, plans: Sequence[np.ndarray]) -> list[np.ndarray]:
    """Run every robot along its plan until the last plan ends; the sampled trajectories.

    Controller: at each step the command is the velocity that would put the
    robot on its reference at the end of the step, capped at vmax. A feasible
    plan is tracked exactly; a too-fast one lags; one blocked by a wall slides
    along it. A robot whose plan ended holds its last waypoint. Samples are
    taken every ``world.dt`` from t=0 to the first sample at or after the end
    of the longest plan, one ``(N, 3)`` array of ``(x, y, t)`` per robot.
    """
    end = max(float(p[-1, 2]) for p in plans)
    n_steps = max(0, math.ceil(end / world.dt - 1e-9))
    n = len(plans)
    out = np.empty((n, n_steps + 1, 3))
    times = np.arange(n_steps + 1) * world.dt
    out[:, :, 2] = times
    refs = np.stack([reference_position(p, times) for p in plans])  # (n, steps+1, 2)
    pos = world.positions
    out[:, 0, :2] = pos
    for k in range(n_steps):
        world.step((refs[:, k + 1] - pos) / world.dt)
        pos = world.positions
        out[:, k + 1, :2] = pos
    return [out[i] for i in range(n)]
