"""The STL planner: discrete search for seeds, CasADi/IPOPT to polish, exact check to accept.

Pipeline of :meth:`STLPlanner.solve`:

1. Cheap proofs of infeasibility (a goal inside an obstacle, a goal farther
   than ``vmax * horizon`` in a straight line, two goals closer than two radii).
2. Discrete search (:mod:`planners.planning.seeding`): visit orders and
   agent-to-target assignments on shortest collision-free paths, ranked by
   exact robustness; for several robots, a prioritised space-time search
   (:mod:`planners.planning.spacetime`) removes robot-robot conflicts. A
   seed that verifies is returned as it is (unless ``polish=True``); the
   search runs again with shallower region visits if nothing verified.
3. NLP (:mod:`planners.planning.nlp`) from the best seeds that did not
   verify: smooth robustness, speed and clearance constraints, continuation
   on the sharpness (smooth first, then sharper, each level warm-started from
   the last), a trust region around the seed.
4. Multi-start: seeded random perturbations of the best plan, through the NLP.

A plan is returned as ``"solved"`` only after :func:`planners.planning.verify.verify`
accepted it. The result says which mechanism produced it.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, fields
from typing import Any

import numpy as np

from planners.planning.geometry import interpolate
from planners.planning.nlp import (
    MAX_WALL_TIME,
    cached_nlp,
    choose_directions,
    choose_faces,
    grid_from_seed,
    predicted_rho_build,
)
from planners.planning.problem import PlanningProblem, inside_box
from planners.planning.reading import read_task
from planners.planning.result import PlanResult
from planners.planning.roadmap import RoadmapTimeout
from planners.planning.seeding import (
    Candidate,
    SeedBuilder,
    beam_search,
    rebalance,
    region_margin,
)
from planners.planning.verify import (
    Verification,
    compact,
    hold_until,
    obstacle_clearance,
    required_duration,
    retimed,
    verify,
)
from planners.stl.rewrite import normal_form
from planners.stl.robustness import smooth_error_bound

SPARE_SEEDS = 3
"""With several robots, satisfying seeds whose robots stay in conflict may be tried up to
this many times ``max_seeds`` in all before the NLP takes over."""


@dataclass
class PlannerOptions:
    """Tuning knobs of :class:`STLPlanner`; every one has a default that needs no tuning.

    Lengths are in workspace units; ``None`` means "derive from the problem".
    """

    # extra clearance beyond the radius; default 1% of the diagonal, at most the radius
    # (a robot's tracking error does not grow with the map: on a 30 m map 1% would
    # close 1 m aisles)
    margin: float | None = None
    speed_fraction: float = 0.9  # seeds move at this fraction of vmax
    beam_width: int = 4
    branching: int = 8  # children evaluated per beam state (nearest new legs first)
    max_depth: int | None = None  # default: number of targets + 3
    max_seeds: int = 3  # satisfying seeds to try before multi-start
    visit_depths: tuple[float, ...] = (0.4, 0.12)  # how deep seeds enter regions (of half-size)
    polish: bool = False  # also run the NLP on seeds that already verify (margin, length)
    sharpness: tuple[float, ...] = (24.0, 96.0, 384.0)  # times 1 / rho_cap, smooth to sharp
    faces_per_segment: int = 2  # nearest obstacles constrained per segment
    rho_cap: float | None = None  # robustness the NLP aims for before shortening
    step_length: float | None = None  # path length per NLP grid step
    max_points: int = 150  # NLP grid steps at most
    min_points: int = 8
    multistart: int = 2  # perturbed restarts when no seed gives a verified plan
    hessian: str = "limited-memory"  # or "exact" (slow to build for long grids)
    max_iter: int = 150  # IPOPT iterations per solve
    # A work budget: states the discrete search evaluates per pass. Given, the planner's
    # time-driven cuts are off (the search's time shares, IPOPT's wall-time stop, NLP
    # levels skipped or grids coarsened for the time left): its result does not depend on
    # the machine's speed or load; the timeout only stops a run that overran it (status
    # "timeout"). See docs/planner.md, "Work budgets".
    max_expansions: int | None = None
    trust_region: float | None = None  # how far the NLP may move a seed point (10% of diag)
    length_weight: float = 1.0
    priorities: int = 3  # robot orders tried by the space-time conflict search
    max_waypoints: int | None = 64  # longest plan per robot (the environments' default limit)
    good_robustness: float | None = None  # verified but below this: a fallback (rho_cap / 10)


def default_margin(problem: PlanningProblem) -> float:
    """The planner's extra clearance: 1% of the workspace diagonal, capped at the robot
    radius (for robots of radius 0 the 1% alone)."""
    wide = 0.01 * problem.scale
    return min(wide, problem.radius) if problem.radius > 0 else wide


class STLPlanner:
    """Plans timed waypoints satisfying an STL formula; see the module docstring.

    ``seed`` fixes every random choice (multi-start perturbations, priority
    orders), so equal inputs give equal plans unless the ``timeout`` cuts a
    run short; with a work budget (``max_expansions``, with ``max_iter``) no
    time share cuts one either, only the timeout itself. Keep one planner for
    many calls: built NLPs are cached per formula and problem shape
    (module-wide), and a repeated call on the same problem starts from the
    last solution (a warm start).
    """

    def __init__(self, *, seed: int = 0, timeout: float = 30.0, **options: Any) -> None:
        names = {f.name for f in fields(PlannerOptions)}
        unknown = sorted(set(options) - names)
        if unknown:
            raise TypeError(f"unknown planner option(s) {unknown}; known: {sorted(names)}")
        if not (isinstance(timeout, (int, float)) and timeout > 0 and math.isfinite(timeout)):
            raise ValueError(f"timeout must be a positive number of seconds, got {timeout!r}")
        self.seed = int(seed)
        self.timeout = float(timeout)
        self.options = PlannerOptions(**options)
        budget = self.options.max_expansions
        if budget is not None and not (isinstance(budget, int) and budget > 0):
            raise ValueError(f"max_expansions must be a positive integer or None, got {budget!r}")
        self._warm: dict[tuple, list[np.ndarray]] = {}

    # --- public -----------------------------------------------------------------

    def solve(self, problem: PlanningProblem) -> PlanResult:
        """Plan for ``problem``; never raises on a well-formed problem."""
        if not isinstance(problem, PlanningProblem):
            raise TypeError(f"expected a PlanningProblem, got {type(problem).__name__}")
        run = _Run(self, problem)
        try:
            return run.execute()
        except RoadmapTimeout as stopped:  # very many obstacles: no roadmap in the time
            return run.give_up(f"the time ran out building a roadmap ({stopped})")

    def refine(self, problem: PlanningProblem, waypoints: list[np.ndarray]) -> PlanResult:
        """Repair (or, if it already verifies, polish) a given plan with the NLP alone.

        For plans from elsewhere (an LLM's waypoints, a previous solution after
        a small change of the problem): the plan's own waypoint times and
        positions seed the NLP; no discrete search is run. The plan must have
        one ``(N, 3)`` array per robot starting at its start at ``t = 0``.
        """
        if not isinstance(problem, PlanningProblem):
            raise TypeError(f"expected a PlanningProblem, got {type(problem).__name__}")
        from planners.planning.verify import check_shape

        plans = check_shape(problem, list(waypoints))
        run = _Run(self, problem)
        ver = run.consider(plans, "given")
        out = run.refine(plans, "given", seed_ok=ver.ok)
        if out is None and ver.ok:
            out = run.accept(
                plans, ver, "the given plan verifies; the NLP did not improve it", "given"
            )
        if out is None and run.fallback is not None:
            out = run.fallback
        if out is not None:
            return out
        best_ver, best_plans, mech = run.best  # type: ignore[misc]
        status = "timeout" if run.left() <= 0 else "failed"
        what = "; ".join(best_ver.violations[:3])
        return run.result(status, best_plans, best_ver, f"NLP found no verified plan: {what}", mech)


class _Run:
    """State of one ``solve`` call."""

    def __init__(self, planner: STLPlanner, problem: PlanningProblem) -> None:
        self.planner = planner
        self.opt = planner.options
        self.problem = problem
        self.t0 = time.perf_counter()
        self.deadline = self.t0 + planner.timeout
        self.rng = np.random.default_rng(planner.seed)
        self.iterations = 0
        self.nlp_solves = 0
        # seconds the last NLP level took (building its solver included): a level is not
        # started when less time is left, since a build cannot be interrupted
        self.level_cost = 0.0
        # a work budget: counts decide where the search and the NLP stop, not the clock
        self.by_work = self.opt.max_expansions is not None
        self.best: tuple[Verification, list[np.ndarray], str] | None = None
        self.stats: dict[str, Any] = {"seeds": [], "nlp": []}
        p = problem
        self.margin = self.opt.margin if self.opt.margin is not None else default_margin(p)
        # the search and the NLP work on an equivalent normal form (same exact robustness
        # on every plan within the horizon); plans are verified against p.formula
        self.formula = normal_form(p.formula, p.horizon)
        self.searched = p if self.formula == p.formula else p.replace(formula=self.formula)
        self.reading = read_task(self.formula, p.n_agents)
        margins = [region_margin(np.array(p.regions[t.region])) for t in self.reading.targets]
        margins = [m for m in margins if m > 0]  # a flat region has no inside to aim for
        cap = self.opt.rho_cap
        if cap is None:
            cap = 0.8 * min(margins) if margins else 0.02 * p.scale
        self.cap = float(cap)
        good = self.opt.good_robustness
        self.good = 0.1 * self.cap if good is None else float(good)
        self.fallback: PlanResult | None = None

    # --- helpers -----------------------------------------------------------------

    def left(self) -> float:
        return self.deadline - time.perf_counter()

    def accept(
        self, plans: list[np.ndarray], ver: Verification, message: str, mechanism: str
    ) -> PlanResult | None:
        """The solved result, or None (kept as fallback) while its margin is thin."""
        out = self.solved(plans, ver, message, mechanism)
        if out.robustness >= self.good:
            return out
        if self.fallback is None or out.robustness > self.fallback.robustness:
            self.fallback = out
        return None

    def solved(
        self, plans: list[np.ndarray], ver: Verification, message: str, mechanism: str
    ) -> PlanResult:
        """A verified plan, held still to the end of the formula's windows and shortened
        to ``max_waypoints`` per robot where needed."""
        plans = hold_until(plans, required_duration(self.problem))
        limit = self.opt.max_waypoints
        if limit is not None and any(len(w) > limit for w in plans):
            short = compact(self.problem, plans, limit)
            if short is None:
                message += f"; could not shorten it to {limit} waypoints per robot"
            else:
                plans, ver = short
        return self.result("solved", plans, ver, message, mechanism)

    def result(
        self,
        status: str,
        plans: list[np.ndarray] | None,
        ver: Verification | None,
        message: str,
        mechanism: str = "",
    ) -> PlanResult:
        self.stats["nlp_solves"] = self.nlp_solves
        self.stats["nlp_iterations"] = self.iterations
        evaluations = int(self.stats.get("search_evaluations", 0))
        return PlanResult(
            status=status,  # type: ignore[arg-type]
            waypoints=[np.array(w) for w in plans] if plans else [],
            robustness=float(ver.robustness) if ver is not None else -math.inf,
            solve_time=time.perf_counter() - self.t0,
            iterations=self.iterations + evaluations,
            message=message,
            mechanism=mechanism,
            violations=list(ver.violations) if ver is not None else [],
            stats=self.stats,
        )

    def consider(self, plans: list[np.ndarray], mechanism: str) -> Verification:
        ver = verify(self.problem, plans)
        key = (ver.ok, -len(ver.violations), ver.robustness)
        if self.best is None or key > (
            self.best[0].ok,
            -len(self.best[0].violations),
            self.best[0].robustness,
        ):
            self.best = (ver, plans, mechanism)
        return ver

    # --- the pipeline ---------------------------------------------------------------

    def execute(self) -> PlanResult:
        reason = self.infeasible()
        if reason:
            return self.result("infeasible", None, None, reason)
        p = self.problem
        depth = self.opt.max_depth
        if depth is None:
            depth = len(self.reading.targets) + 3
        # warm start: the last solution for the same geometry, starts and goals (the
        # formula may have changed, as in the LLM methods' correction loops)
        warm_key = (
            p.geometry_key,
            p.starts.tobytes(),
            None if p.goals is None else p.goals.tobytes(),
        )

        def done(out: PlanResult) -> PlanResult:
            self.planner._warm[warm_key] = out.waypoints
            while len(self.planner._warm) > 32:
                self.planner._warm.pop(next(iter(self.planner._warm)))
            return out

        pending: list[tuple[list[np.ndarray], str]] = []
        warm = self.planner._warm.get(warm_key)
        if warm is not None:
            ver = self.consider(warm, "warm-start")
            if ver.ok:
                out = self.accept(warm, ver, "the previous solution verifies", "warm-start")
                if out is not None:
                    return done(out)
        # 1. discrete search, deep visits first, then shallow ones (tight time limits)
        evaluations = 0
        for k, frac in enumerate(self.opt.visit_depths):
            builder = SeedBuilder(
                self.searched,
                self.reading,
                clearance=p.radius + self.margin,
                speed=self.opt.speed_fraction * p.vmax,
                avoid_margin=self.cap,
                depth=frac,
                deadline=self.deadline,
            )
            share = (k + 1) / len(self.opt.visit_depths)
            # seeds whose robots the space-time search cannot get past each other do not
            # count towards max_seeds (up to SPARE_SEEDS times as many): another split
            # of the targets may let them through
            jammed = 0
            for offered, cand in enumerate(
                beam_search(
                    builder,
                    width=self.opt.beam_width,
                    max_depth=depth,
                    deadline=(
                        self.deadline
                        if self.by_work
                        else self.t0 + 0.5 * share * self.planner.timeout
                    ),
                    max_solutions=self.opt.max_seeds * (1 + SPARE_SEEDS * (p.n_agents > 1)),
                    branching=self.opt.branching,
                    max_expansions=self.opt.max_expansions,
                ),
                start=1,
            ):
                if p.n_agents > 1:  # a balanced split of the team's visits (makespan)
                    budget = time.perf_counter() + 0.25 * max(self.left(), 0.0)
                    cand = rebalance(builder, cand, budget)
                plans, source = cand.waypoints, "search"
                if p.n_agents > 1:
                    plans, source, stuck = self.deconflict(builder, cand)
                    jammed += stuck
                if k:
                    source += "(shallow)"
                self.stats["seeds"].append(
                    {"state": cand.visits, "robustness": cand.robustness, "source": source}
                )
                self.stats["search_evaluations"] = evaluations + builder.evaluations
                ver = self.consider(plans, source)
                if ver.ok and not self.opt.polish:
                    out = self.accept(plans, ver, "seed verified", source)
                    if out is not None:
                        return done(out)
                pending.append((plans, source))
                if self.left() <= 0 or offered - jammed >= self.opt.max_seeds:
                    break
            evaluations += builder.evaluations
            self.stats["search_evaluations"] = evaluations
            if self.fallback is not None and not self.opt.polish:
                break
        # 2. NLP on the seeds: repair (continuation) or polish; the previous solution last
        tries = pending[: self.opt.max_seeds + 1]
        if warm is not None:
            tries.append((warm, "warm-start"))
        for plans, source in tries:
            if self.left() <= 0:
                break
            out = self.try_seed(plans, source)
            if out is not None:
                return done(out)
        # 3. multi-start around the best plan seen so far
        if self.best is not None and self.fallback is None:
            base = self.best[1]
            for k in range(self.opt.multistart):
                if self.left() <= 0:
                    break
                plans = self.perturb(base, 0.05 * p.scale * (k + 1))
                out = self.try_seed(plans, f"multistart{k + 1}")
                if out is not None:
                    return done(out)
        if self.fallback is not None:
            self.fallback.message += " (thin margin: nothing more robust found)"
            self.fallback.solve_time = time.perf_counter() - self.t0
            return self.fallback
        return self.give_up()

    def give_up(self, why: str = "") -> PlanResult:
        """The end without a verified plan: the best plan seen, and why it stopped."""
        if self.fallback is not None:
            self.fallback.solve_time = time.perf_counter() - self.t0
            return self.fallback
        # an NLP left out because it could not finish in time is a timeout, not a failure
        out_of_time = bool(why) or self.left() <= 0 or self.stats.get("nlp_skipped", 0) > 0
        status = "timeout" if out_of_time else "failed"
        if self.best is None:
            return self.result(status, None, None, why or "no candidate plan was found")
        ver, plans, mech = self.best
        what = "; ".join(ver.violations[:3]) or f"robustness {ver.robustness:.3g}"
        word = why or ("ran out of time" if status == "timeout" else "found no verified plan")
        return self.result(status, plans, ver, f"{word}; best plan: {what}", mech)

    def try_seed(self, plans: list[np.ndarray], source: str) -> PlanResult | None:
        ver = self.consider(plans, source)
        if ver.ok and not self.opt.polish:
            out = self.accept(plans, ver, "seed verified", source)
            if out is not None:
                return out
        out = self.refine(plans, source, seed_ok=ver.ok)
        if out is not None:
            return out
        if ver.ok:
            return self.accept(plans, ver, "seed verified (NLP did not improve it)", source)
        return None

    def refine(self, seed: list[np.ndarray], source: str, *, seed_ok: bool) -> PlanResult | None:
        """NLP from a seed with continuation on the sharpness; a verified result or None.

        A seed that already verifies is polished once at the middle sharpness
        (more margin, shorter path); one that does not goes through every
        level, smooth to sharp, each warm-started from the last.
        """
        p = self.problem
        if self.left() <= 0:
            return None
        obstacles = np.array(p.obstacles, dtype=float).reshape(-1, 4)
        clearance = obstacle_clearance(p, p.radius + self.margin)
        duration = max(float(w[-1, 2]) for w in seed)
        if duration > p.horizon:  # too slow a seed: squeeze it in time, the NLP repairs speed
            seed = [np.column_stack([w[:, :2], w[:, 2] * p.horizon / duration]) for w in seed]
        step = self.opt.step_length
        if step is None:
            step = max(2.5 * self.cap, 0.015 * p.scale)
        times = grid_from_seed(
            seed, obstacles, clearance, step / p.vmax, self.opt.min_points, self.opt.max_points
        )
        # a build cannot be interrupted: a grid whose robustness build is predicted not
        # to fit in half the time left is made coarser (the prediction is linear in it)
        estimate = predicted_rho_build(self.formula, len(times), p.n_agents)
        if not self.by_work and estimate > 0.5 * self.left():
            shrink = max(0.5 * self.left(), 0.0) / estimate
            points = max(self.opt.min_points, int((len(times) - 1) * shrink))
            times = grid_from_seed(
                seed, obstacles, clearance, step / p.vmax, self.opt.min_points, points
            )
        N = len(times) - 1
        positions = [interpolate(w, times) for w in seed]
        for i in range(p.n_agents):
            positions[i][0] = p.starts[i]
            if p.goals is not None:
                positions[i][-1] = p.goals[i]
        dt = np.diff(times)
        vlim = p.vmax * dt * 0.995
        lbx, ubx = self.bounds(N)
        lam = None
        x = None
        levels = self.opt.sharpness
        if seed_ok:
            levels = levels[:1]
        delta = self.opt.trust_region
        if delta is None:
            delta = 0.1 * p.scale
        if seed_ok:
            delta = min(delta, 2 * self.cap)
        flat0 = np.clip(
            np.concatenate([P.reshape(-1, order="F") for P in positions]), lbx[:-1], ubx[:-1]
        )
        positions = [
            flat0[i * (N + 1) * 2 : (i + 1) * (N + 1) * 2].reshape(N + 1, 2, order="F")
            for i in range(p.n_agents)
        ]
        lbx[:-1] = np.maximum(lbx[:-1], flat0 - delta)
        ubx[:-1] = np.minimum(ubx[:-1], flat0 + delta)
        n_faces = min(self.opt.faces_per_segment, obstacles.shape[0])
        for level, mult in enumerate(levels):
            if self.left() <= (0.0 if self.by_work else self.level_cost):
                self.stats.setdefault("nlp_skipped", 0)
                self.stats["nlp_skipped"] += 1
                return None
            started = time.perf_counter()
            k = mult / self.cap
            nlp = cached_nlp(
                self.formula,
                dict(p.regions),
                p.n_agents,
                times,
                k,
                n_faces,
                hessian=self.opt.hessian,
                max_iter=self.opt.max_iter,
                time_left=None if self.by_work else self.left(),
                max_wall_time=None if self.by_work else MAX_WALL_TIME,
            )
            if nlp is None:  # building it would overrun the deadline
                self.stats["nlp_skipped"] = self.stats.get("nlp_skipped", 0) + 1
                return None
            if nlp.trivial is not None and nlp.trivial < 0:
                return None
            offset = smooth_error_bound(self.formula, N + 1, p.n_agents, sharpness=k)
            faces = choose_faces(positions, obstacles, clearance, n_faces) if n_faces else None
            dirs = (
                choose_directions(positions, 2 * p.radius + self.margin) if p.n_agents > 1 else None
            )
            # energy sum |dp|^2 / dt, normalised to 1 for every robot at vmax throughout
            energy_ref = p.vmax**2 * float(times[-1]) * p.n_agents
            w_len = self.opt.length_weight / (energy_ref * dt)
            prm = nlp.params(10.0 / self.cap, w_len, vlim, faces, dirs)
            s0 = min(nlp.smooth_robustness(positions) - offset, self.cap)
            x0 = nlp.pack(positions, s0) if x is None else x
            ubx[-1] = self.cap
            try:
                out = nlp.solve(
                    x0,
                    lbx,
                    ubx,
                    prm,
                    lam_x0=None if lam is None else lam[0],
                    lam_g0=None if lam is None else lam[1],
                    rho_offset=offset,
                    deadline=self.deadline,
                )
            except RuntimeError as exc:  # IPOPT refusing the point: record, move on
                self.stats["nlp"].append({"source": source, "error": str(exc)[-200:]})
                return None
            finally:
                self.level_cost = time.perf_counter() - started
            self.nlp_solves += 1
            self.iterations += out.iterations
            plans = [np.column_stack([P, times]) for P in out.positions]
            for i in range(p.n_agents):
                plans[i][0, :2] = p.starts[i]
                if p.goals is not None:
                    plans[i][-1, :2] = p.goals[i]
            mech = f"{source}+nlp" + ("+continuation" if level > 0 else "")
            ver = self.consider(plans, mech)
            slow = None if ver.ok else retimed(plans, p.vmax)
            if slow is not None:  # IPOPT stopped short of its speed limits: slow down
                slower = self.consider(slow, mech + "+retimed")
                if slower.ok:
                    plans, ver, mech = slow, slower, mech + "+retimed"
            self.stats["nlp"].append(
                {
                    "source": source,
                    "sharpness": k,
                    "status": out.status,
                    "iterations": out.iterations,
                    "points": N + 1,
                    "robustness": ver.robustness,
                    "ok": ver.ok,
                }
            )
            if ver.ok:
                out_ = self.accept(
                    plans,
                    ver,
                    f"verified: robustness {ver.robustness:.3g} after {level + 1} NLP level(s)",
                    mech,
                )
                if out_ is not None:
                    return out_
            positions = out.positions
            x, lam = out.x, (out.lam_x, out.lam_g)
        return None

    def bounds(self, N: int) -> tuple[np.ndarray, np.ndarray]:
        p = self.problem
        ws = np.array(p.workspace, dtype=float)
        r = p.radius
        lo_x, hi_x, lo_y, hi_y = ws[0] + r, ws[1] - r, ws[2] + r, ws[3] - r
        pts = [p.starts] + ([p.goals] if p.goals is not None else [])
        allp = np.vstack(pts)
        lo_x, hi_x = min(lo_x, allp[:, 0].min()), max(hi_x, allp[:, 0].max())
        lo_y, hi_y = min(lo_y, allp[:, 1].min()), max(hi_y, allp[:, 1].max())
        lb, ub = [], []
        for i in range(p.n_agents):
            bx_lo = np.full(N + 1, lo_x)
            bx_hi = np.full(N + 1, hi_x)
            by_lo = np.full(N + 1, lo_y)
            by_hi = np.full(N + 1, hi_y)
            bx_lo[0] = bx_hi[0] = p.starts[i, 0]
            by_lo[0] = by_hi[0] = p.starts[i, 1]
            if p.goals is not None:
                bx_lo[-1] = bx_hi[-1] = p.goals[i, 0]
                by_lo[-1] = by_hi[-1] = p.goals[i, 1]
            lb += [bx_lo, by_lo]
            ub += [bx_hi, by_hi]
        lb.append(np.array([-np.inf]))
        ub.append(np.array([self.cap]))
        return np.concatenate(lb), np.concatenate(ub)

    def perturb(self, plans: list[np.ndarray], sigma: float) -> list[np.ndarray]:
        out = []
        for i, w in enumerate(plans):
            q = w.copy()
            noise = self.rng.normal(0.0, sigma, size=(q.shape[0], 2))
            noise[0] = 0.0
            if self.problem.goals is not None:
                noise[-1] = 0.0
            q[:, :2] += noise
            q[0, :2] = self.problem.starts[i]
            out.append(q)
        return out

    def deconflict(
        self, builder: SeedBuilder, cand: Candidate
    ) -> tuple[list[np.ndarray], str, bool]:
        """The candidate's plans with robot conflicts resolved, their mechanism, and
        whether the conflicts remained (no priority order got the robots past each other)."""
        from planners.planning.spacetime import resolve_conflicts

        plans = resolve_conflicts(
            self.problem,
            builder,
            cand,
            margin=self.margin,
            rng=self.rng,
            orders=self.opt.priorities,
            deadline=self.deadline,
        )
        if plans is None:
            return cand.waypoints, "search", True
        if plans is cand.waypoints:
            return plans, "search", False
        return plans, "search+prioritized", False

    def infeasible(self) -> str:
        p = self.problem
        if p.goals is None:
            return ""
        ws = p.workspace
        for i, g in enumerate(p.goals):
            if not (ws[0] <= g[0] <= ws[1] and ws[2] <= g[1] <= ws[3]):
                return f"goal of agent {i} {tuple(g)} lies outside the workspace {ws}"
            for j, b in enumerate(p.obstacles):
                if inside_box(g, b):
                    return f"goal of agent {i} {tuple(g)} lies inside obstacle {j} {list(b)}"
            d = float(np.linalg.norm(g - p.starts[i]))
            if d > p.vmax * p.horizon * (1 + 1e-9):
                return (
                    f"agent {i} cannot reach its goal in time: {d:.4g} away in a straight line "
                    f"needs {d / p.vmax:.4g} s at vmax {p.vmax}, the limit is {p.horizon} s"
                )
        for i in range(p.n_agents):
            for j in range(i + 1, p.n_agents):
                d = float(np.linalg.norm(p.goals[i] - p.goals[j]))
                if d < 2 * p.radius:
                    return f"goals of agents {i} and {j} are {d:.4g} apart, closer than two radii"
        return ""
