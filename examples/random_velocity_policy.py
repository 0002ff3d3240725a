"""Run a random velocity policy in an AutoTAMP scenario (control="velocity", for RL).

Every step each robot gets a random (vx, vy), held for ``step_dt`` seconds;
the reward is shaped by the task's STL robustness (docs/rl.md), so an
episode's return is mostly how much closer to satisfying the task the robots
ended than they started, less 1 for a collision. Episodes end on success or a
collision, or are truncated at the time limit.

    python examples/random_velocity_policy.py --scenario Rover --episodes 5
"""

from __future__ import annotations

import argparse

import numpy as np

import autotamp_envs


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenario", default="Rover", choices=list(autotamp_envs.scenario_names()))
    parser.add_argument("--episodes", type=int, default=3)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args(argv)
    env = autotamp_envs.parallel_env(args.scenario, control="velocity")
    rng = np.random.default_rng(args.seed)
    for episode in range(args.episodes):
        env.reset(seed=args.seed + episode)
        total, steps = 0.0, 0
        while env.agents:
            vmax = env.instance.vmax
            actions = {a: rng.uniform(-vmax, vmax, 2) for a in env.agents}  # clipped to vmax
            _, rewards, _, _, infos = env.step(actions)
            total += rewards["agent_0"]
            steps += 1
        info = infos["agent_0"]
        first = [f"{a} {v}" for a, i in infos.items() for v in i["violations"]][:1]
        ending = "success" if info["success"] else (first[0] if first else "time up")
        print(
            f"episode {episode}: {steps} steps, return {total:+.3f}, "
            f"robustness {info['robustness']:+.3f}, {ending}"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
