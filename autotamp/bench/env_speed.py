"""``autotamp bench env``: how fast the environments run, beside PettingZoo's MPE2.

Figures, all measured in one run (docs/environments.md and docs/rl.md record them):

* per scenario, ``control="velocity"`` steps with zero commands (every episode
  runs to its time limit; resets excluded from the per-step time), in the
  default dict observation and the array one: microseconds per step, steps per
  second, and the cost of the step's own pymunk substeps (the same world, the
  robots standing, ``substeps`` calls of ``Space.step``);
* step-time flatness: the median step time over the last 50 steps of the
  longest episode against the first 50 (the online robustness should keep a
  step's cost independent of the episode's length);
* ``gymnasium.vector.AsyncVectorEnv`` with 2 workers on the gym id (array
  observation, random commands): environment steps per second;
* MPE2's ``simple_v3`` (1 agent) and ``simple_spread_v4`` (3 agents) with zero
  continuous commands, when ``mpe2`` is installed (``pip install mpe2``, for
  this comparison only);
* one ``control="waypoints"`` step of a 4-robot Wall episode (the reference
  plan: simulate, check, observe).

Everything runs without rendering, in this process (the vector env in 2 more).
"""

from __future__ import annotations

import json
import statistics
import time
from typing import Any

import gymnasium as gym
import numpy as np

import autotamp_envs
from autotamp.bench import bench_parser
from autotamp.plugins import add_plugin_option, preload_plugins


def time_waypoint_step(scenario: str, repeats: int, seed: int) -> dict[str, float]:
    """Seconds per waypoints step (median, min, max) of the reference plan."""
    env = autotamp_envs.parallel_env(scenario)
    sc = env.scenario
    times, successes, samples = [], 0, 0
    for k in range(repeats):
        env.reset(seed=seed + k)
        task, inst = env.task, env.instance
        plans = sc.reference_plan(inst, task.starts, task.goals, 0.8 * inst.vmax)
        actions = dict(zip(env.possible_agents, plans, strict=True))
        t0 = time.perf_counter()
        *_, infos = env.step(actions)
        times.append(time.perf_counter() - t0)
        successes += infos["agent_0"]["success"]
        samples = len(infos["agent_0"]["trajectory"])
    return {
        "median_s": statistics.median(times),
        "min_s": min(times),
        "max_s": max(times),
        "success_rate": successes / repeats,
        "samples_per_agent": samples,
        "agents": sc.n_agents,
    }


def time_velocity_steps(
    scenario: str, steps: int, seed: int, observation: str = "dict"
) -> dict[str, float]:
    """Zero-command velocity steps: time per step (resets excluded) and flatness."""
    env = autotamp_envs.parallel_env(scenario, control="velocity", observation=observation)
    zeros = {a: np.zeros(2, dtype=np.float32) for a in env.possible_agents}
    env.reset(seed=seed)
    episodes, total, episode, longest = 1, 0.0, [], []
    for _ in range(steps):
        if not env.agents:
            longest = max(longest, episode, key=len)
            env.reset()
            episodes, episode = episodes + 1, []
        t0 = time.perf_counter()
        env.step(zeros)
        dt = time.perf_counter() - t0
        total += dt
        episode.append(dt)
    longest = max(longest, episode, key=len)
    k = min(50, len(longest) // 2)
    first, last = statistics.median(longest[:k]), statistics.median(longest[-k:])
    return {
        "per_step_s": total / steps,
        "steps_per_s": steps / total,
        "episodes": episodes,
        "steps": steps,
        "episode_steps": len(longest),
        "flatness": last / first,
        "substeps_s": time_substeps(env, 200),
    }


def time_substeps(env: Any, repeats: int) -> float:
    """Seconds for one step's pymunk substeps (``Space.step`` alone) in this env's world."""
    world = env._new_world()
    t0 = time.perf_counter()
    for _ in range(repeats):
        for _ in range(env.substeps):
            world.space.step(env.dt)
    return (time.perf_counter() - t0) / repeats


def time_vector(scenario: str, steps: int, seed: int, workers: int = 2) -> dict[str, float]:
    """``AsyncVectorEnv`` of ``workers`` copies of the gym id: environment steps per second."""
    env_id = autotamp_envs.env_id(scenario)
    make = [lambda: gym.make(env_id, control="velocity", observation="array")] * workers
    venv = gym.vector.AsyncVectorEnv(make)
    venv.reset(seed=seed)
    venv.action_space.seed(seed)
    t0 = time.perf_counter()
    for _ in range(steps):
        venv.step(venv.action_space.sample())
    total = time.perf_counter() - t0
    venv.close()
    return {"env_steps_per_s": steps * workers / total, "workers": workers}


def time_mpe2(steps: int, seed: int) -> dict[str, float] | None:
    """MPE2's simple_v3 and simple_spread_v4, zero continuous commands; None without mpe2."""
    try:
        from mpe2 import simple_spread_v4, simple_v3
    except ImportError:
        return None
    out = {}
    for name, module in (("simple_v3", simple_v3), ("simple_spread_v4", simple_spread_v4)):
        env = module.parallel_env(continuous_actions=True, max_cycles=10**9)
        env.reset(seed=seed)
        zeros = {a: np.zeros(env.action_space(a).shape, dtype=np.float32) for a in env.agents}
        t0 = time.perf_counter()
        for _ in range(steps):
            env.step(zeros)
        out[name] = (time.perf_counter() - t0) / steps
    return out


def main(argv: list[str] | None = None) -> int:
    """Run the benchmark and print the figures (``--json`` for one JSON object)."""
    if preload_plugins(argv, "autotamp bench env") is None:
        return 2
    parser = bench_parser("autotamp bench env", __doc__)
    add_plugin_option(parser)
    parser.add_argument(
        "--scenario",
        nargs="+",
        default=list(autotamp_envs.scenario_names()),
        choices=list(autotamp_envs.scenario_names()),
        help="scenarios for the velocity figures (default: all six)",
    )
    parser.add_argument("--velocity-steps", type=int, default=1000, help="per scenario and mode")
    parser.add_argument("--vector-steps", type=int, default=500, help="0 to leave it out")
    parser.add_argument("--repeats", type=int, default=20, help="Wall waypoint steps to time")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    args = parser.parse_args(argv)
    if args.repeats < 1 or args.velocity_steps < 1 or args.vector_steps < 0:
        parser.error("--repeats and --velocity-steps must be at least 1, --vector-steps >= 0")
    mpe = time_mpe2(max(args.velocity_steps, 500), args.seed)
    rows = {}
    for name in args.scenario:
        rows[name] = {
            obs: time_velocity_steps(name, args.velocity_steps, args.seed, obs)
            for obs in ("dict", "array")
        }
        if args.vector_steps:
            rows[name]["async2"] = time_vector(name, args.vector_steps, args.seed)
    way = time_waypoint_step("Wall", args.repeats, args.seed)
    if args.json:
        print(json.dumps({"velocity": rows, "mpe2": mpe, "waypoints_step": way}))
        return 0
    print("velocity steps, zero commands (us/step; flatness = last 50 / first 50 steps):")
    for name, r in rows.items():
        d, a = r["dict"], r["array"]
        line = (
            f"  {name:15s} dict {d['per_step_s'] * 1e6:7.0f} us ({d['steps_per_s']:6.0f}/s, "
            f"flat {d['flatness']:.2f})  array {a['per_step_s'] * 1e6:7.0f} us "
            f"(flat {a['flatness']:.2f})  pymunk substeps {d['substeps_s'] * 1e6:5.0f} us "
            f"(step = {d['per_step_s'] / d['substeps_s']:.0f}x)"
        )
        if "async2" in r:
            line += f"  AsyncVectorEnv(2) {r['async2']['env_steps_per_s']:6.0f} steps/s"
        print(line)
    if mpe is None:
        print("MPE2: not installed (pip install mpe2 to compare)")
    else:
        print(
            f"MPE2 zero commands: simple_v3 {mpe['simple_v3'] * 1e6:.0f} us/step, "
            f"simple_spread_v4 {mpe['simple_spread_v4'] * 1e6:.0f} us/step"
        )
    print(
        f"Wall: one waypoints step ({way['agents']} robots, {way['samples_per_agent']} samples "
        f"each): median {way['median_s'] * 1e3:.1f} ms (min {way['min_s'] * 1e3:.1f}, max "
        f"{way['max_s'] * 1e3:.1f}; reference plans succeeded {way['success_rate']:.0%})"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
