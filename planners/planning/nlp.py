"""The CasADi/IPOPT program over waypoint positions on a fixed time grid.

Variables: every agent's position at the grid times ``t_0 = 0 < ... < t_N``
(the start and, where given, the goal pinned by equal bounds) and a slack
``s`` on the smooth robustness. The program is

    maximise  w_s * s  -  w_len * sum ||p_{k+1} - p_k||^2
    s.t.      s <= rho_smooth(p)                 (log-sum-exp robustness, sharpness k)
              s <= cap                           (once satisfied with margin, shorten)
              ||p_{k+1} - p_k|| <= vmax * dt     (speed, per segment)
              n_f . p_k >= c, n_f . p_{k+1} >= c  (each segment beyond one face of each
                                                   inflated obstacle)
              e . (p^i - p^j) >= D at k, k+1     (each pair separated along one of
                                                   eight directions on each segment)

The face and direction choices are the discrete part (which side of a wall,
who passes whom); they are *parameters*, taken from the seed, so one built
solver serves every seed, start and goal of the same shape. Both constraint
families are linear and guarantee clearance over the whole segment, not only
at the grid points (both endpoints on the far side of the same face keep the
segment there). Built solvers are cached per (formula, regions, agents,
time grid, sharpness, obstacle count).
"""

from __future__ import annotations

import itertools
import math
import time
from collections import OrderedDict
from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np

from planners.stl.formula import Formula
from planners.stl.symbolic import casadi_robustness

DIRECTIONS = np.array([[math.cos(a), math.sin(a)] for a in np.arange(8) * math.pi / 4], dtype=float)

MAX_WALL_TIME = 5.0
"""Seconds one IPOPT call may run at most; within a ``solve`` it also stops at the
planner's deadline (:attr:`TrajectoryNLP.deadline`), whichever comes first."""


class _StepCost:
    """A model of an uninterruptible step's seconds, scaled to the machine it runs on.

    The models were fitted on the shared 2-core development machine; the
    prediction is multiplied by the slowest measured / predicted ratio seen
    in this process, so a slower machine soon predicts slower.
    """

    def __init__(self) -> None:
        self.ratios: list[float] = []

    def predict(self, model: float) -> float:
        return model * max([1.0, *self.ratios])

    def record(self, model: float, seconds: float) -> None:
        if model > 0.05:  # tiny steps are dominated by fixed costs: they say nothing
            self.ratios.append(seconds / model)
            del self.ratios[:-8]


_BUILD_COST = _StepCost()
_RHO_COST = _StepCost()


def build_model(nodes: int, rows: int) -> float:
    """Seconds of an ``nlpsol`` build: 1e-5 s per graph node plus 3.2e-6 s per
    constraint row to the power 1.5 (the Jacobian's sparsity work)."""
    return 1e-5 * nodes + 3.2e-6 * rows**1.5


def rho_model(formula: Formula, n_samples: int, n_agents: int) -> float:
    """Seconds to build the symbolic smooth robustness: about 2e-4 s per formula node
    and sample, more with more agents (each bare predicate spans all of them)."""
    nodes = sum(1 for _ in formula.walk())
    return 2e-4 * nodes * n_samples * (1 + n_agents) / 2


def predicted_rho_build(formula: Formula, n_samples: int, n_agents: int) -> float:
    """Predicted seconds to build the smooth robustness on this machine (cached or not)."""
    return _RHO_COST.predict(rho_model(formula, n_samples, n_agents))


class BuildTooSlow(Exception):
    """A solver build predicted to overrun the caller's time; nothing was built."""


_CACHE: OrderedDict[tuple, Any] = OrderedDict()
_CACHE_SIZE = 64


def _cache_get(key: tuple) -> Any:
    hit = _CACHE.get(key)
    if hit is not None:
        _CACHE.move_to_end(key)
    return hit


def _cache_put(key: tuple, value: Any) -> None:
    _CACHE[key] = value
    while len(_CACHE) > _CACHE_SIZE:
        _CACHE.popitem(last=False)


def window_signature(formula: Formula, times: np.ndarray) -> bytes:
    """What of the time grid the robustness expression depends on: the window index ranges.

    Two grids with the same sample count and the same sample ranges in every
    window of the formula give the same expression, so they share one build
    (always the case for formulas whose operators have no interval).
    """
    from planners.stl.signals import window_bounds

    intervals = sorted(
        {n.interval for n in formula.walk() if hasattr(n, "interval")},
        key=lambda iv: (iv.start, iv.end),
    )
    parts = [len(times).to_bytes(4, "little")]
    for iv in intervals:
        if iv.start == 0.0 and math.isinf(iv.end):
            continue
        lo, hi = window_bounds(np.asarray(times, dtype=float), iv)
        parts += [lo.astype(np.int32).tobytes(), hi.astype(np.int32).tobytes()]
    return b"".join(parts)


def robustness_function(
    formula: Formula,
    regions: dict[str, tuple[float, float, float, float]],
    n_agents: int,
    times: np.ndarray,
    sharpness: float,
    time_left: float | None = None,
) -> tuple[ca.Function | None, float | None, tuple]:
    """Smooth robustness as a CasADi Function of the stacked positions (cached).

    Returns (function, None, key), or (None, value, key) when the formula is
    decided by the grid alone (e.g. an empty window). Raises BuildTooSlow
    when building it is predicted to take longer than ``time_left`` seconds.
    """
    boxes = tuple(sorted((name, tuple(map(float, regions[name]))) for name in formula.regions()))
    key = ("rho", formula, boxes, n_agents, window_signature(formula, times), float(sharpness))
    hit = _cache_get(key)
    if hit is not None:
        return (*hit, key)
    n = len(times)
    model = rho_model(formula, n, n_agents)
    if time_left is not None and _RHO_COST.predict(model) > time_left:
        raise BuildTooSlow(f"building the robustness would take about {model:.3g} s")
    started = time.perf_counter()
    x = ca.SX.sym("x", n_agents * n * 2)
    pos = [ca.reshape(x[i * n * 2 : (i + 1) * n * 2], n, 2) for i in range(n_agents)]
    rho = casadi_robustness(
        formula, pos, np.asarray(times, float), dict(boxes), sharpness=sharpness
    )
    _RHO_COST.record(model, time.perf_counter() - started)
    if rho.is_constant():
        value: tuple = (None, float(ca.DM(rho)))
    else:
        value = (ca.Function("rho", [x], [rho]), None)
    _cache_put(key, value)
    return (*value, key)


def cached_nlp(
    formula: Formula,
    regions: dict[str, tuple[float, float, float, float]],
    n_agents: int,
    times: np.ndarray,
    sharpness: float,
    n_faces: int,
    *,
    hessian: str = "limited-memory",
    max_iter: int = 200,
    time_left: float | None = None,
    max_wall_time: float | None = MAX_WALL_TIME,
) -> TrajectoryNLP | None:
    """A built solver for this shape, from the cache when one exists.

    The time grid enters only through the robustness windows (see
    :func:`window_signature`); step lengths are parameters. None when a new
    build is predicted to take longer than ``time_left`` seconds. ``max_wall_time``
    None lets IPOPT stop on ``max_iter`` alone (a work budget, whatever the machine's load).
    """
    started = time.perf_counter()
    try:
        fn, trivial, rkey = robustness_function(
            formula, regions, n_agents, times, sharpness, time_left
        )
    except BuildTooSlow:
        return None
    key = ("nlp", rkey, n_faces, hessian, int(max_iter), max_wall_time)
    hit = _cache_get(key)
    if hit is not None:
        hit.cache_hits += 1
        return hit
    if time_left is not None:
        time_left -= time.perf_counter() - started
    try:
        nlp = TrajectoryNLP(
            fn,
            trivial,
            n_agents,
            len(times) - 1,
            n_faces,
            hessian=hessian,
            max_iter=max_iter,
            time_left=time_left,
            max_wall_time=max_wall_time,
        )
    except BuildTooSlow:
        return None
    _cache_put(key, nlp)
    return nlp


def clear_cache() -> None:
    """Forget every built solver (tests use it to time cold builds)."""
    _CACHE.clear()


@dataclass
class NLPOutcome:
    positions: list[np.ndarray]  # (N+1, 2) per agent
    slack: float
    iterations: int
    status: str
    success: bool
    x: np.ndarray
    lam_x: np.ndarray
    lam_g: np.ndarray


class _DeadlineStop(ca.Callback):
    """IPOPT's per-iteration callback: asks it to stop once ``deadline`` has passed."""

    def __init__(self, nx: int, ng: int, n_params: int) -> None:
        ca.Callback.__init__(self)
        self.sizes = {"x": nx, "lam_x": nx, "g": ng, "lam_g": ng, "lam_p": n_params, "f": 1}
        self.deadline = math.inf
        self.construct("deadline_stop", {})

    def get_n_in(self) -> int:
        return ca.nlpsol_n_out()

    def get_n_out(self) -> int:
        return 1

    def get_name_in(self, i: int) -> str:
        return ca.nlpsol_out(i)

    def get_name_out(self, i: int) -> str:
        return "stop"

    def get_sparsity_in(self, i: int) -> ca.Sparsity:
        return ca.Sparsity.dense(self.sizes.get(ca.nlpsol_out(i), 0), 1)

    def eval(self, arg: list) -> list:
        return [1 if time.perf_counter() > self.deadline else 0]


class TrajectoryNLP:
    """One built IPOPT solver for a (robustness function, agents, grid size, obstacles) shape.

    Parameters at solve time: ``w_s``, per-segment energy weights and squared
    speed limits (so any grid with the same window structure fits), obstacle
    faces and pair directions.
    """

    def __init__(
        self,
        rho_fn: ca.Function | None,
        trivial: float | None,
        n_agents: int,
        n_steps: int,
        n_faces: int,
        *,
        hessian: str = "limited-memory",
        max_iter: int = 200,
        ipopt: dict[str, Any] | None = None,
        time_left: float | None = None,
        max_wall_time: float | None = MAX_WALL_TIME,
    ) -> None:
        self.n_agents = n_agents
        self.N = n_steps
        self.n_faces = n_faces
        self.cache_hits = 0
        self.trivial = trivial
        self.rho_fn = rho_fn
        N, K, A = self.N, n_faces, n_agents
        self.pairs = [(i, j) for i in range(A) for j in range(i + 1, A)]
        npos = A * (N + 1) * 2
        x = ca.SX.sym("x", npos + 1)
        s = x[npos]
        pos = [ca.reshape(x[i * (N + 1) * 2 : (i + 1) * (N + 1) * 2], N + 1, 2) for i in range(A)]
        n_obs_p = A * N * K * 3
        n_pair_p = len(self.pairs) * N * 3
        p = ca.SX.sym("p", 1 + 2 * N + n_obs_p + n_pair_p)
        w_s = p[0]
        w_len = p[1 : 1 + N]
        vlim2 = p[1 + N : 1 + 2 * N]
        g: list[Any] = []
        lbg: list[np.ndarray] = []
        ubg: list[np.ndarray] = []
        if rho_fn is not None:
            g.append(rho_fn(x[:npos]) - s)
            lbg.append(np.zeros(1))
            ubg.append(np.full(1, np.inf))
        energy = 0
        for P in pos:
            d = P[1:, :] - P[:-1, :]
            sq = d[:, 0] ** 2 + d[:, 1] ** 2
            energy = energy + ca.dot(w_len, sq)
            g.append(sq * vlim2 - 1.0)  # vlim2 holds 1 / vlim^2: relative, well scaled
            lbg.append(np.full(N, -np.inf))
            ubg.append(np.zeros(N))
        off = 1 + 2 * N
        if K:
            for P in pos:
                prm = ca.reshape(p[off : off + N * K * 3], N * K, 3)
                off += N * K * 3
                for end in (P[:-1, :], P[1:, :]):
                    ex = ca.repmat(end[:, 0], K, 1)  # index o * N + k
                    ey = ca.repmat(end[:, 1], K, 1)
                    g.append(prm[:, 0] * ex + prm[:, 1] * ey - prm[:, 2])
                    lbg.append(np.zeros(N * K))
                    ubg.append(np.full(N * K, np.inf))
        for i, j in self.pairs:
            prm = ca.reshape(p[off : off + N * 3], N, 3)
            off += N * 3
            rel = pos[i] - pos[j]
            for end in (rel[:-1, :], rel[1:, :]):
                g.append(prm[:, 0] * end[:, 0] + prm[:, 1] * end[:, 1] - prm[:, 2])
                lbg.append(np.zeros(N))
                ubg.append(np.full(N, np.inf))
        f = -w_s * s + energy
        self.lbg = np.concatenate(lbg) if lbg else np.zeros(0)
        self.ubg = np.concatenate(ubg) if ubg else np.zeros(0)
        opts = {
            "print_time": False,
            "record_time": True,
            "ipopt": {
                "print_level": 0,
                "sb": "yes",
                "tol": 1e-3,
                "acceptable_tol": 1e-2,
                "acceptable_iter": 3,
                "constr_viol_tol": 1e-6,
                "acceptable_constr_viol_tol": 1e-5,
                "mu_strategy": "adaptive",
                "hessian_approximation": hessian,
                "max_iter": int(max_iter),
                # IPOPT's own default (1e20 s) where the iterations alone should decide
                "max_wall_time": 1e20 if max_wall_time is None else float(max_wall_time),
                **(ipopt or {}),
            },
        }
        self._stop = _DeadlineStop(npos + 1, len(self.lbg), int(p.shape[0]))
        opts["iteration_callback"] = self._stop
        problem = {"x": x, "p": p, "f": f, "g": ca.vertcat(*g)}
        nodes = ca.Function("size", [x, p], [problem["g"], f]).n_nodes()
        model = build_model(nodes, len(self.lbg))
        if time_left is not None and _BUILD_COST.predict(model) > time_left:
            raise BuildTooSlow(f"building the solver would take about {model:.3g} s")
        started = time.perf_counter()
        self.solver = ca.nlpsol("stl_nlp", "ipopt", problem, opts)
        _BUILD_COST.record(model, time.perf_counter() - started)
        self.npos = npos
        self.n_params = int(p.shape[0])

    # --- packing ---------------------------------------------------------------

    def pack(self, positions: list[np.ndarray], s: float) -> np.ndarray:
        return np.concatenate(
            [np.asarray(P, float).reshape(-1, order="F") for P in positions] + [[s]]
        )

    def unpack(self, x: np.ndarray) -> tuple[list[np.ndarray], float]:
        N = self.N
        out = []
        for i in range(self.n_agents):
            flat = x[i * (N + 1) * 2 : (i + 1) * (N + 1) * 2]
            out.append(np.asarray(flat).reshape(N + 1, 2, order="F"))
        return out, float(x[self.npos])

    def smooth_robustness(self, positions: list[np.ndarray]) -> float:
        if self.rho_fn is None:
            return float(self.trivial)
        return float(self.rho_fn(self.pack(positions, 0.0)[:-1]))

    def params(
        self,
        w_s: float,
        w_len: np.ndarray,
        vlim: np.ndarray,
        obstacle_faces: np.ndarray | None,
        pair_faces: np.ndarray | None,
    ) -> np.ndarray:
        """Parameter vector; per-segment energy weights and speed limits (length N);
        faces as (A, N, O, 3) and (pairs, N, 3) arrays of rows (nx, ny, c)."""
        w_len = np.broadcast_to(np.asarray(w_len, float), (self.N,))
        vlim = np.broadcast_to(np.asarray(vlim, float), (self.N,))
        parts = [np.array([w_s]), w_len, 1.0 / (vlim * vlim)]
        if self.n_faces:
            faces = np.asarray(obstacle_faces, float)
            for i in range(self.n_agents):
                # layout o * N + k, columns nx, ny, c (column-major reshape in CasADi)
                block = faces[i].transpose(1, 0, 2).reshape(self.N * self.n_faces, 3)
                parts.append(block.reshape(-1, order="F"))
        if self.pairs:
            faces = np.asarray(pair_faces, float)
            for q in range(len(self.pairs)):
                parts.append(faces[q].reshape(-1, order="F"))
        return np.concatenate(parts)

    def solve(
        self,
        x0: np.ndarray,
        lbx: np.ndarray,
        ubx: np.ndarray,
        p: np.ndarray,
        *,
        lam_x0: np.ndarray | None = None,
        lam_g0: np.ndarray | None = None,
        rho_offset: float = 0.0,
        deadline: float = math.inf,
    ) -> NLPOutcome:
        """One IPOPT run; ``rho_offset`` asks for ``rho_smooth - s >= offset``
        (the smoothing error bound, so that ``s > 0`` proves exact robustness > 0).
        At ``deadline`` (a ``time.perf_counter()`` value) IPOPT stops at its current
        iterate."""
        self._stop.deadline = deadline
        lbg = self.lbg.copy()
        if self.rho_fn is not None:
            lbg[0] = rho_offset
        args: dict[str, Any] = {
            "x0": x0,
            "lbx": lbx,
            "ubx": ubx,
            "lbg": lbg,
            "ubg": self.ubg,
            "p": p,
        }
        if lam_x0 is not None and lam_g0 is not None:
            args["lam_x0"] = lam_x0
            args["lam_g0"] = lam_g0
        out = self.solver(**args)
        stats = self.solver.stats()
        x = np.asarray(out["x"]).ravel()
        positions, s = self.unpack(x)
        return NLPOutcome(
            positions=positions,
            slack=s,
            iterations=int(stats.get("iter_count", 0)),
            status=str(stats.get("return_status", "")),
            success=bool(stats.get("success", False)),
            x=x,
            lam_x=np.asarray(out["lam_x"]).ravel(),
            lam_g=np.asarray(out["lam_g"]).ravel(),
        )


def choose_faces(
    positions: list[np.ndarray], obstacles: np.ndarray, clearance: np.ndarray, k: int
) -> np.ndarray:
    """Per agent and segment, half-planes keeping it clear of its ``k`` nearest obstacles.

    For each of those obstacles the face both segment endpoints are furthest
    beyond is chosen (the discrete choice of the side to pass on). Returns
    (A, N, k, 3) rows ``(nx, ny, c)`` meaning ``nx*x + ny*y >= c``; unused
    rows are ``(0, 0, -1)``. ``clearance`` is (A, n_obs): the inflation each agent
    needs from each box.
    """
    from planners.planning.geometry import segment_box_distance

    A = len(positions)
    N = positions[0].shape[0] - 1
    n_obs = obstacles.shape[0]
    out = np.zeros((A, N, k, 3))
    out[..., 2] = -1.0
    if n_obs == 0 or k == 0:
        return out
    normals = np.array([[-1.0, 0.0], [1.0, 0.0], [0.0, -1.0], [0.0, 1.0]])
    for i, P in enumerate(positions):
        a, b = P[:-1], P[1:]
        dist = segment_box_distance(a, b, obstacles) - clearance[i][None, :]  # (N, n_obs)
        near = np.argsort(dist, axis=1, kind="stable")[:, :k]
        for slot in range(min(k, n_obs)):
            o = near[:, slot]
            box = obstacles[o]  # (N, 4)
            c = clearance[i, o]
            rhs = np.stack([-(box[:, 0] - c), box[:, 1] + c, -(box[:, 2] - c), box[:, 3] + c], 1)
            ma = a @ normals.T - rhs  # (N, 4)
            mb = b @ normals.T - rhs
            best = np.argmax(np.minimum(ma, mb), axis=1)
            out[i, :, slot, 0:2] = normals[best]
            out[i, :, slot, 2] = rhs[np.arange(N), best]
    return out


def choose_directions(positions: list[np.ndarray], distance: float) -> np.ndarray:
    """Per pair and segment, the direction (of eight) that separates the pair best."""
    A = len(positions)
    N = positions[0].shape[0] - 1
    pairs = [(i, j) for i in range(A) for j in range(i + 1, A)]
    out = np.zeros((len(pairs), N, 3))
    for q, (i, j) in enumerate(pairs):
        rel = positions[i] - positions[j]
        ma = rel[:-1] @ DIRECTIONS.T
        mb = rel[1:] @ DIRECTIONS.T
        best = np.argmax(np.minimum(ma, mb), axis=1)
        out[q, :, 0:2] = DIRECTIONS[best]
        out[q, :, 2] = distance
    return out


GRID_SIZES = (8, 12, 16, 24, 32, 48, 64, 96, 128, 160, 192, 256)
"""NLP grid sizes: seeds are padded up to one of these so built solvers get reused."""


def split_for_faces(w: np.ndarray, boxes: np.ndarray, tol: float) -> np.ndarray:
    """Insert waypoints so that every segment lies beyond one face of every box.

    A segment that avoids a box without being beyond a single face of it (it
    rounds a corner) is split where it crosses the box's face lines; each
    piece then lies in one outer cell of the 3x3 partition those lines make.
    """
    if boxes.shape[0] == 0 or w.shape[0] < 2:
        return w
    rows = [w[0]]
    for a, b in itertools.pairwise(w):
        pa, pb = a[:2], b[:2]
        ma = np.stack(
            [boxes[:, 0] - pa[0], pa[0] - boxes[:, 1], boxes[:, 2] - pa[1], pa[1] - boxes[:, 3]], 1
        )
        mb = np.stack(
            [boxes[:, 0] - pb[0], pb[0] - boxes[:, 1], boxes[:, 2] - pb[1], pb[1] - boxes[:, 3]], 1
        )
        bad = np.max(np.minimum(ma, mb), axis=1) < -tol
        cuts: list[float] = []
        d = pb - pa
        for o in np.flatnonzero(bad):
            x0, x1, y0, y1 = boxes[o]
            for axis, lines in ((0, (x0, x1)), (1, (y0, y1))):
                if abs(d[axis]) < 1e-15:
                    continue
                for line in lines:
                    s_ = (line - pa[axis]) / d[axis]
                    if 1e-9 < s_ < 1 - 1e-9:
                        cuts.append(float(s_))
        for s_ in sorted(set(cuts)):
            rows.append(a + s_ * (b - a))
        rows.append(b)
    out = np.array(rows)
    keep = np.concatenate([[True], np.diff(out[:, 2]) > 1e-9])
    return out[keep]


def grid_from_seed(
    seed: list[np.ndarray],
    obstacles: np.ndarray,
    clearance: np.ndarray,
    max_dt: float,
    min_points: int,
    max_points: int,
) -> np.ndarray:
    """The NLP time grid: the seed's waypoint times (split at face crossings), refined.

    Keeping every seed vertex on the grid makes the seed itself a feasible
    start for the NLP (all its segments clear with one face each). Intervals
    longer than ``max_dt`` are halved, then the longest are halved until the
    count reaches a size in :data:`GRID_SIZES`.
    """
    times = [np.array([0.0])]
    for i, w in enumerate(seed):
        boxes = (
            obstacles + np.outer(clearance[i], [-1.0, 1.0, -1.0, 1.0])
            if obstacles.size
            else obstacles
        )
        times.append(split_for_faces(w, boxes, 1e-9)[:, 2])
    t = np.unique(np.concatenate(times))
    t = t[np.concatenate([[True], np.diff(t) > 1e-9])]
    end = t[-1]
    if end <= 0:
        return np.linspace(0.0, 1e-3, min_points + 1)
    limit = max(max_points, min_points)
    if len(t) - 1 > limit:
        return np.linspace(0.0, end, limit + 1)
    while True:
        dt = np.diff(t)
        long_ = dt > max_dt * (1 + 1e-9)
        if not np.any(long_) or len(t) - 1 + int(long_.sum()) > limit:
            break
        mids = (t[:-1] + t[1:])[long_] / 2
        t = np.sort(np.concatenate([t, mids]))
    n = len(t) - 1
    size = next((s for s in GRID_SIZES if s >= max(n, min_points)), None)
    if size is None or size > limit:
        size = max(n, min(limit, max(min_points, n)))
    while len(t) - 1 < size:
        dt = np.diff(t)
        k = int(np.argmax(dt))
        t = np.insert(t, k + 1, (t[k] + t[k + 1]) / 2)
    return t
