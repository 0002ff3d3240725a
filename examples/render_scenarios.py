"""Render one episode of each AutoTAMP scenario to PNG.

Each scenario is reset with a seed, its hand-made reference plan (the correct
solution of the default task) is executed in the pymunk simulation, and the
resulting frame is saved: map, regions, walls, start/goal marks, the plan
(dashed) and the executed trajectory (solid) per robot.

    python examples/render_scenarios.py --out renders --all-instances
"""

from __future__ import annotations

import argparse
import os
from pathlib import Path

os.environ.setdefault("SDL_VIDEODRIVER", "dummy")  # draw off screen

import autotamp_envs
from autotamp_envs.render import save_png


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("renders"), help="folder for the PNGs")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument(
        "--all-instances", action="store_true", help="every instance, not just the first"
    )
    args = parser.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    for name in autotamp_envs.scenario_names("fixed"):
        scenario = autotamp_envs.get_scenario(name)
        count = len(scenario.instances) if args.all_instances else 1
        for k in range(count):
            env = autotamp_envs.parallel_env(name, instance=k, render_mode="rgb_array")
            env.reset(seed=args.seed)
            task, inst = env.task, env.instance
            plans = scenario.reference_plan(inst, task.starts, task.goals, 0.8 * inst.vmax)
            *_, infos = env.step(dict(zip(env.possible_agents, plans, strict=True)))
            path = save_png(env.render(), args.out / f"{name}_{inst.name}.png")
            info = infos["agent_0"]
            print(f"{path}: success={info['success']} robustness={info['robustness']:.3f}")
            env.close()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
