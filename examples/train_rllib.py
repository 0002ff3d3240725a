"""Train a multi-robot AutoTAMP scenario with Ray RLlib: PPO, one policy shared by the robots.

The PettingZoo parallel env (velocity control, array observation: each
robot's own vector ends with its one-hot index) goes through RLlib's
``ParallelPettingZooEnv``; every robot maps to the policy ``shared``. Rollouts
run in ``--env-runners`` Ray actors, so the same script trains on a cluster:
start Ray there (``ray start --head`` on one node, ``ray start
--address=HEAD:6379`` on the others) and pass ``--address HEAD:6379`` (or
``auto`` on a node of the cluster) with as many env runners as it has CPUs.

    pip install -e ".[rl]"
    python examples/train_rllib.py --scenario Wall --iterations 20 --env-runners 2
"""

from __future__ import annotations

import argparse
import json
import os
from typing import Any

import autotamp_envs

ENV_KWARGS = {"control": "velocity", "observation": "array", "reward": "robustness"}


def env_creator(config: dict[str, Any]) -> Any:
    """An RLlib multi-agent env of ``config["scenario"]`` (called in every env runner)."""
    from ray.rllib.env.wrappers.pettingzoo_env import ParallelPettingZooEnv

    return ParallelPettingZooEnv(autotamp_envs.parallel_env(config["scenario"], **ENV_KWARGS))


def build(scenario: str, env_runners: int, rollout: int, seed: int) -> Any:
    """The PPO algorithm: one shared policy, ``env_runners`` remote rollout actors."""
    from ray.rllib.algorithms.ppo import PPOConfig
    from ray.tune.registry import register_env

    name = f"autotamp_{scenario}"
    register_env(name, env_creator)
    config = (
        PPOConfig()
        .environment(name, env_config={"scenario": scenario})
        .framework("torch")
        .env_runners(
            num_env_runners=env_runners,
            num_cpus_per_env_runner=0.5,
            rollout_fragment_length=rollout,
        )
        .training(train_batch_size_per_learner=rollout * max(1, env_runners), minibatch_size=128)
        .multi_agent(
            policies={"shared"},
            policy_mapping_fn=lambda agent_id, episode, **kwargs: "shared",
        )
        .debugging(seed=seed)
    )
    return config.build_algo()


def summary(result: dict[str, Any]) -> dict[str, Any]:
    """The figures of one training iteration worth printing."""
    runners = result.get("env_runners", {})
    return {
        "iteration": result.get("training_iteration"),
        "env_steps": result.get("num_env_steps_sampled_lifetime"),
        "episode_return_mean": runners.get("episode_return_mean"),
        "episodes": runners.get("num_episodes"),
    }


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenario", default="Wall", choices=list(autotamp_envs.scenario_names()))
    parser.add_argument("--iterations", type=int, default=20)
    parser.add_argument("--env-runners", type=int, default=2)
    parser.add_argument("--rollout", type=int, default=200, help="steps per env runner")
    parser.add_argument("--address", help="Ray cluster address (default: a local Ray)")
    parser.add_argument("--num-cpus", type=int, default=2, help="CPUs of a local Ray")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args(argv)
    if not args.address:  # a private local Ray: no token needed (set before ray is imported)
        os.environ.setdefault("RAY_AUTH_MODE", "disabled")
    import ray

    if args.address:
        ray.init(address=args.address)
    else:
        ray.init(num_cpus=args.num_cpus, include_dashboard=False)
    try:
        algo = build(args.scenario, args.env_runners, args.rollout, args.seed)
        for _ in range(args.iterations):
            print(json.dumps(summary(algo.train()), default=float), flush=True)
        algo.stop()
    finally:
        ray.shutdown()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
