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
* the native vector env (``gym.make_vec(id, num_envs=64,
  vectorization_mode="vector_entry_point")``, array observation, zero
  commands) for HouseWorld1 and Wall: environment steps per second, beside
  the pymunk floor (64 worlds of the scenario, the substeps of a step each,
  ``Space.step`` alone, as env steps per second);
* MPE2's ``simple_v3`` (1 agent) and ``simple_spread_v4`` (3 agents) with zero
  continuous commands, when ``mpe2`` is installed (``pip install mpe2``, for
  this comparison only);
* one ``control="waypoints"`` step of a 4-robot Wall episode (the reference
  plan: simulate, check, observe).

Everything runs without rendering, in this process. The targets (printed with
each figure): a velocity step no slower than MPE2 ``simple_v3``'s and than 4x
its own pymunk substeps, flatness at most 1.1, and the vector env at least
20,000 env steps per second at N = 64.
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
    episodes, total, episode, longest, all_steps = 1, 0.0, [], [], []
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
        all_steps.append(dt)
    longest = max(longest, episode, key=len)
    k = min(50, len(longest) // 2)
    first, last = statistics.median(longest[:k]), statistics.median(longest[-k:])
    return {
        "per_step_s": total / steps,
        "median_step_s": statistics.median(all_steps),
        "steps_per_s": steps / total,
        "episodes": episodes,
        "steps": steps,
        "episode_steps": len(longest),
        "flatness": last / first,
        "substeps_s": time_substeps(env, 200),
    }


def time_substeps(env: Any, repeats: int) -> float:
    """Seconds for one step's pymunk substeps (``Space.step`` alone) in this env's world:
    the median over ``repeats`` steps, as the step time it is compared with."""
    world = env.scenario.build_world(env.task, dt=env.dt)
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        for _ in range(env.substeps):
            world.space.step(env.dt)
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def time_vector(scenario: str, steps: int, seed: int, num_envs: int = 64) -> dict[str, float]:
    """The native vector env, zero commands (resets included): env steps per second; and
    the pymunk floor: ``num_envs`` worlds, each step's substeps of ``Space.step`` alone."""
    venv = gym.make_vec(
        autotamp_envs.env_id(scenario),
        num_envs=num_envs,
        vectorization_mode="vector_entry_point",
        control="velocity",
        observation="array",
    )
    venv.reset(seed=seed)
    zeros = np.zeros(venv.action_space.shape, dtype=np.float32)
    t0 = time.perf_counter()
    for _ in range(steps):
        venv.step(zeros)
    total = time.perf_counter() - t0
    inner = venv.unwrapped
    worlds = [inner.scenario.build_world(task, dt=inner.dt) for task in inner.tasks]
    venv.close()
    t0 = time.perf_counter()
    for _ in range(max(1, steps // 4)):
        for w in worlds:
            for _ in range(inner.substeps):
                w.space.step(inner.dt)
    floor = (time.perf_counter() - t0) / (max(1, steps // 4) * num_envs)
    return {
        "env_steps_per_s": steps * num_envs / total,
        "num_envs": num_envs,
        "floor_env_steps_per_s": 1.0 / floor,
    }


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
    parser.add_argument("--vector-steps", type=int, default=300, help="0 to leave it out")
    parser.add_argument("--vector-envs", type=int, default=64, help="N of the vector env")
    parser.add_argument(
        "--vector-scenario",
        nargs="+",
        default=["HouseWorld1", "Wall"],
        choices=list(autotamp_envs.scenario_names()),
        help="scenarios for the vector figures",
    )
    parser.add_argument("--repeats", type=int, default=20, help="Wall waypoint steps to time")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    args = parser.parse_args(argv)
    if args.repeats < 1 or args.velocity_steps < 1 or args.vector_steps < 0:
        parser.error("--repeats and --velocity-steps must be at least 1, --vector-steps >= 0")
    if args.vector_envs < 1:
        parser.error("--vector-envs must be at least 1")
    mpe = time_mpe2(max(args.velocity_steps, 500), args.seed)
    rows = {
        name: {
            obs: time_velocity_steps(name, args.velocity_steps, args.seed, obs)
            for obs in ("dict", "array")
        }
        for name in args.scenario
    }
    vectors = {
        name: time_vector(name, args.vector_steps, args.seed, args.vector_envs)
        for name in (args.vector_scenario if args.vector_steps else [])
    }
    way = time_waypoint_step("Wall", args.repeats, args.seed)
    if args.json:
        print(json.dumps({"velocity": rows, "vector": vectors, "mpe2": mpe, "waypoints_step": way}))
        return 0
    peer = None if mpe is None else mpe["simple_v3"]

    def mark(ok: bool) -> str:
        return "ok" if ok else "MISSED"

    print(
        "velocity steps, zero commands (us/step, mean; substeps: the step's own pymunk "
        "Space.step calls, median; ratio: median step / substeps; flat = last 50 / first 50 "
        "steps of the longest episode, medians):"
    )
    print(
        f"  {'scenario':15s} {'dict':>7s} {'array':>7s} {'substeps':>8s} {'ratio':>6s} "
        f"{'flat':>5s}  targets (dict <= simple_v3, <= 4x substeps, flat <= 1.1)"
    )
    for name, r in rows.items():
        d, a = r["dict"], r["array"]
        ratio = d["median_step_s"] / d["substeps_s"]
        flat = max(d["flatness"], a["flatness"])
        checks = [
            "n/a" if peer is None else mark(d["per_step_s"] <= peer),
            mark(ratio <= 4),
            mark(flat <= 1.1)
            if d["episode_steps"] >= 100
            else f"({d['episode_steps']}-step episodes)",
        ]
        print(
            f"  {name:15s} {d['per_step_s'] * 1e6:7.0f} {a['per_step_s'] * 1e6:7.0f} "
            f"{d['substeps_s'] * 1e6:8.0f} {ratio:5.0f}x {flat:5.2f}  {', '.join(checks)}"
        )
    if mpe is None:
        print("MPE2: not installed (pip install mpe2 to compare)")
    else:
        print(
            f"MPE2 zero commands: simple_v3 {mpe['simple_v3'] * 1e6:.0f} us/step, "
            f"simple_spread_v4 {mpe['simple_spread_v4'] * 1e6:.0f} us/step"
        )
    for name, v in vectors.items():
        print(
            f"native vector env, N={v['num_envs']}, {name}: {v['env_steps_per_s']:,.0f} env "
            f"steps/s (pymunk floor {v['floor_env_steps_per_s']:,.0f}); target 20,000: "
            f"{mark(v['env_steps_per_s'] >= 20_000)}"
        )
    print(
        f"Wall: one waypoints step ({way['agents']} robots, {way['samples_per_agent']} samples "
        f"each): median {way['median_s'] * 1e3:.1f} ms (min {way['min_s'] * 1e3:.1f}, max "
        f"{way['max_s'] * 1e3:.1f}; reference plans succeeded {way['success_rate']:.0%})"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
