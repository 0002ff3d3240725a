"""Train PPO (stable-baselines3) on an AutoTAMP scenario: velocity control, array observation.

HouseWorld1's default task (visit the MasterBedroom, then the RestRoom, end at
the goal point; start and goal drawn per episode) for one robot, or Wall's four
robots centrally through its gym id (one policy, joint action, team reward).
Each seed writes ``<out>/<scenario>-seed<k>.csv`` (one row per finished
training episode: steps so far, return, success), the model (``.zip``) and
the evaluation of the deterministic policy on fresh episodes (``.json``);
``--plot`` draws the learning curves of every seed found in ``--out`` as PNG
(success rate and return against steps).

    pip install -e ".[rl]"
    python examples/train_ppo.py --scenario HouseWorld1 --steps 60000 --seeds 0 1 2
    python examples/train_ppo.py --scenario HouseWorld1 --plot docs/images
"""

from __future__ import annotations

import argparse
import csv
import json
import time
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

import autotamp_envs

ENV_KWARGS = {"control": "velocity", "observation": "array", "reward": "robustness"}


def make_env(scenario: str) -> gym.Env:
    return gym.make(autotamp_envs.env_id(scenario), **ENV_KWARGS)


def native_vec_env(scenario: str, n_envs: int, seed: int) -> Any:
    """The native vector env (``vector_entry_point``) as a stable-baselines3 ``VecEnv``.

    SB3 resets a finished env in the same step (the last observation goes in
    ``info["terminal_observation"]``); the Gymnasium env resets on the next
    step, so each step ends with a masked reset of the envs that finished.
    """
    from stable_baselines3.common.vec_env.base_vec_env import VecEnv

    class NativeVecEnv(VecEnv):
        def __init__(self) -> None:
            self.venv = gym.make_vec(
                autotamp_envs.env_id(scenario),
                num_envs=n_envs,
                vectorization_mode="vector_entry_point",
                **ENV_KWARGS,
            )
            inner = self.venv.unwrapped
            super().__init__(n_envs, inner.single_observation_space, inner.single_action_space)
            self._seed = seed
            self._actions = None

        def reset(self) -> np.ndarray:
            obs, _ = self.venv.reset(seed=self._seed)
            self._seed = None
            return obs

        def step_async(self, actions: np.ndarray) -> None:
            self._actions = actions

        def step_wait(self) -> tuple:
            obs, rewards, terms, truncs, infos = self.venv.step(self._actions)
            dones = terms | truncs
            out = [
                {
                    "success": bool(infos["success"][i]),
                    "TimeLimit.truncated": bool(truncs[i] and not terms[i]),
                }
                for i in range(self.num_envs)
            ]
            if dones.any():
                for i in np.flatnonzero(dones):
                    out[i]["terminal_observation"] = obs[i].copy()
                obs, _ = self.venv.reset(options={"reset_mask": dones})
            return obs, rewards.astype(np.float32), dones, out

        def close(self) -> None:
            self.venv.close()

        def get_attr(self, attr_name: str, indices: Any = None) -> list:
            return [getattr(self.venv.unwrapped, attr_name)] * self.num_envs

        def set_attr(self, attr_name: str, value: Any, indices: Any = None) -> None:
            setattr(self.venv.unwrapped, attr_name, value)

        def env_method(
            self, method_name: str, *args: Any, indices: Any = None, **kwargs: Any
        ) -> list:
            return [getattr(self.venv.unwrapped, method_name)(*args, **kwargs)]

        def env_is_wrapped(self, wrapper_class: Any, indices: Any = None) -> list:
            return [False] * self.num_envs

        def seed(self, seed: int | None = None) -> list:
            self._seed = seed
            return [None if seed is None else seed + i for i in range(self.num_envs)]

    return NativeVecEnv()


class EpisodeLog:
    """An SB3 callback writing one CSV row per finished episode (return, success)."""

    def __new__(cls, path: Path) -> Any:
        from stable_baselines3.common.callbacks import BaseCallback

        class _Log(BaseCallback):
            def _on_training_start(self) -> None:
                self.file = path.open("w", newline="")
                self.writer = csv.writer(self.file)
                self.writer.writerow(["steps", "return", "success", "length"])
                self.returns = np.zeros(self.training_env.num_envs)
                self.lengths = np.zeros(self.training_env.num_envs, dtype=int)

            def _on_step(self) -> bool:
                self.returns += self.locals["rewards"]
                self.lengths += 1
                for i, done in enumerate(self.locals["dones"]):
                    if done:
                        info = self.locals["infos"][i]
                        self.writer.writerow(
                            [
                                self.num_timesteps,
                                f"{self.returns[i]:.4f}",
                                int(bool(info.get("success", False))),
                                int(self.lengths[i]),
                            ]
                        )
                        self.returns[i], self.lengths[i] = 0.0, 0
                return True

            def _on_training_end(self) -> None:
                self.file.close()

        return _Log()


def evaluate(
    model: Any, scenario: str, episodes: int, seed: int, deterministic: bool = True
) -> dict[str, float]:
    """Success rate and mean return of the policy on fresh episodes (seeds unused in training)."""
    env = make_env(scenario)
    wins, returns = 0, []
    for k in range(episodes):
        obs, _ = env.reset(seed=10_000 + seed * 1_000 + k)
        total, done, info = 0.0, False, {}
        while not done:
            action, _ = model.predict(obs, deterministic=deterministic)
            obs, reward, terminated, truncated, info = env.step(action)
            total += float(reward)
            done = terminated or truncated
        wins += bool(info.get("success"))
        returns.append(total)
    return {"success_rate": wins / episodes, "mean_return": float(np.mean(returns))}


def train(
    scenario: str,
    steps: int,
    seed: int,
    out: Path,
    *,
    n_envs: int = 4,
    n_steps: int = 512,
    eval_episodes: int = 50,
    vector: str = "sb3",
) -> dict[str, Any]:
    """Train one seed; the CSV log, the evaluation and the timings go under ``out``."""
    import torch
    from stable_baselines3 import PPO
    from stable_baselines3.common.env_util import make_vec_env

    torch.set_num_threads(1)
    out.mkdir(parents=True, exist_ok=True)
    if vector == "native":
        venv = native_vec_env(scenario, n_envs, seed)
    else:
        venv = make_vec_env(lambda: make_env(scenario), n_envs=n_envs, seed=seed)
    model = PPO(
        "MlpPolicy",
        venv,
        n_steps=n_steps,
        batch_size=256,
        n_epochs=10,
        learning_rate=3e-4,
        gamma=0.99,
        policy_kwargs={"net_arch": [128, 128]},
        seed=seed,
        device="cpu",
        verbose=0,
    )
    start = time.perf_counter()
    model.learn(steps, callback=EpisodeLog(out / f"{scenario}-seed{seed}.csv"))
    seconds = time.perf_counter() - start
    model.save(out / f"{scenario}-seed{seed}.zip")
    result = {
        "scenario": scenario,
        "seed": seed,
        "steps": steps,
        "n_envs": n_envs,
        "vector": vector,
        "train_s": round(seconds, 1),
        **evaluate(model, scenario, eval_episodes, seed),
    }
    (out / f"{scenario}-seed{seed}.json").write_text(json.dumps(result) + "\n")
    return result


def evaluate_saved(scenario: str, runs: Path, episodes: int) -> list[dict[str, Any]]:
    """The saved models of ``runs`` on fresh episodes, deterministic and sampled actions."""
    import torch
    from stable_baselines3 import PPO

    torch.manual_seed(0)
    out = []
    for path in sorted(runs.glob(f"{scenario}-seed*.zip")):
        seed = int(path.stem.rsplit("seed", 1)[1])
        model = PPO.load(path, device="cpu")
        model.set_random_seed(seed)
        out.append(
            {
                "scenario": scenario,
                "seed": seed,
                "episodes": episodes,
                "deterministic": evaluate(model, scenario, episodes, seed, True),
                "sampled": evaluate(model, scenario, episodes, seed, False),
            }
        )
    if not out:
        raise SystemExit(f"no {scenario}-seed*.zip in {runs}: train first")
    return out


def plot(scenario: str, runs: Path, img: Path, window: int = 50) -> Path:
    """Success rate and return against steps, one line per seed, as one PNG."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    logs = sorted(runs.glob(f"{scenario}-seed*.csv"))
    if not logs:
        raise SystemExit(f"no {scenario}-seed*.csv in {runs}: train first")
    fig, (left, right) = plt.subplots(1, 2, figsize=(10, 3.6))
    for log in logs:
        rows = np.loadtxt(log, delimiter=",", skiprows=1, ndmin=2)
        if len(rows) == 0:
            continue
        steps, ret, win = rows[:, 0], rows[:, 1], rows[:, 2]
        k = min(window, len(rows))
        kernel = np.ones(k) / k
        label = log.stem.split("-")[-1]
        left.plot(steps[k - 1 :], np.convolve(win, kernel, "valid"), label=label)
        right.plot(steps[k - 1 :], np.convolve(ret, kernel, "valid"), label=label)
    left.set(xlabel="environment steps", ylabel=f"success rate (last {window} episodes)")
    right.set(xlabel="environment steps", ylabel=f"episode return (mean of last {window})")
    left.set_ylim(-0.02, 1.02)
    for ax in (left, right):
        ax.grid(alpha=0.3)
        ax.legend()
    fig.suptitle(f"PPO on autotamp/{scenario}-v0 (velocity control, array observation)")
    fig.tight_layout()
    img.mkdir(parents=True, exist_ok=True)
    path = img / f"ppo-{scenario}.png"
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--scenario", default="HouseWorld1", choices=list(autotamp_envs.scenario_names())
    )
    parser.add_argument("--steps", type=int, default=60_000, help="environment steps per seed")
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    parser.add_argument("--n-envs", type=int, default=4)
    parser.add_argument("--n-steps", type=int, default=512, help="PPO rollout per env")
    parser.add_argument("--eval-episodes", type=int, default=50)
    parser.add_argument(
        "--vector",
        choices=("sb3", "native"),
        default="sb3",
        help="SB3's DummyVecEnv of gym ids, or the native vector env (one call steps all)",
    )
    parser.add_argument("--out", type=Path, default=Path("runs/ppo"))
    parser.add_argument("--plot", type=Path, help="draw the curves of --out into this folder")
    parser.add_argument(
        "--evaluate", action="store_true", help="evaluate the models saved in --out, no training"
    )
    args = parser.parse_args(argv)
    if args.plot is not None:
        print(plot(args.scenario, args.out, args.plot))
        return 0
    if args.evaluate:
        for row in evaluate_saved(args.scenario, args.out, args.eval_episodes):
            print(json.dumps(row))
        return 0
    for seed in args.seeds:
        result = train(
            args.scenario,
            args.steps,
            seed,
            args.out,
            n_envs=args.n_envs,
            n_steps=args.n_steps,
            eval_episodes=args.eval_episodes,
            vector=args.vector,
        )
        print(json.dumps(result))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
