"""``autotamp bench env``: how fast the environments run.

Two figures (docs/environments.md records them):

* one ``control="waypoints"`` step of a 4-robot Wall episode: the reference
  plan executed in pymunk (100 Hz), checked (STL robustness, state sequence)
  and turned into observations; the median over ``--repeats`` resets;
* ``--velocity-steps`` (1,000) ``control="velocity"`` steps, resetting
  whenever an episode ends (robustness after every step, as the reward
  needs). ``--policy random`` drives random commands (episodes end early on
  collisions); ``--policy still`` sends zeros, so every episode runs to its
  time limit: the trajectory, and the cost of each step, keeps growing.

Both run the scenario without rendering, on one core.
"""

from __future__ import annotations

import json
import statistics
import time

import numpy as np

import autotamp_envs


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
    scenario: str, steps: int, seed: int, policy: str = "random"
) -> dict[str, float]:
    """Seconds for ``steps`` velocity steps (resets included)."""
    env = autotamp_envs.parallel_env(scenario, control="velocity")
    rng = np.random.default_rng(seed)
    episodes = 1
    env.reset(seed=seed)
    vmax = env.instance.vmax
    t0 = time.perf_counter()
    for _ in range(steps):
        if not env.agents:
            env.reset()
            episodes += 1
        if policy == "random":
            actions = {a: rng.uniform(-vmax, vmax, 2) for a in env.agents}
        else:
            actions = {a: np.zeros(2) for a in env.agents}
        env.step(actions)
    total = time.perf_counter() - t0
    return {"total_s": total, "per_step_s": total / steps, "episodes": episodes, "steps": steps}


def main(argv: list[str] | None = None) -> int:
    """Run the benchmark and print the figures (``--json`` for one JSON object)."""
    from agents.bench import bench_parser

    parser = bench_parser("autotamp bench env", __doc__)
    parser.add_argument(
        "--scenario",
        default="Wall",
        choices=list(autotamp_envs.scenario_names()),
        help="scenario for both figures (default: Wall, 4 robots)",
    )
    parser.add_argument("--repeats", type=int, default=20, help="waypoint steps to time")
    parser.add_argument("--velocity-steps", type=int, default=1000)
    parser.add_argument(
        "--policy",
        choices=["random", "still"],
        default="random",
        help="velocity commands: random, or zero (episodes run to the limit)",
    )
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    args = parser.parse_args(argv)
    if args.repeats < 1 or args.velocity_steps < 1:
        parser.error("--repeats and --velocity-steps must be at least 1")
    way = time_waypoint_step(args.scenario, args.repeats, args.seed)
    vel = time_velocity_steps(args.scenario, args.velocity_steps, args.seed, args.policy)
    if args.json:
        print(json.dumps({"scenario": args.scenario, "waypoints_step": way, "velocity": vel}))
        return 0
    print(
        f"{args.scenario}: one waypoints step ({way['agents']} robots, "
        f"{way['samples_per_agent']} samples each): median {way['median_s'] * 1e3:.1f} ms "
        f"(min {way['min_s'] * 1e3:.1f}, max {way['max_s'] * 1e3:.1f}; "
        f"reference plans succeeded {way['success_rate']:.0%})"
    )
    print(
        f"{args.scenario}: {vel['steps']} velocity steps ({args.policy}): {vel['total_s']:.2f} s "
        f"({vel['per_step_s'] * 1e3:.2f} ms/step, {vel['episodes']} episodes)"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
