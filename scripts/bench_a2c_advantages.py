"""A2C's advantage estimator: one-step TD (gae_lambda=0, the specification's) against n-step returns
(gae_lambda=1 with n_steps=5, the default), on CartPole-v1 with 8 synchronous workers.

Each (lambda, seed) trains for --timesteps steps and is evaluated deterministically over 10 episodes on a
separate environment; the table gives the mean over seeds and a 95% bootstrap interval (10,000 resamples).

    python scripts/bench_a2c_advantages.py --network tanh64     # separate 64-64 Tanh actor and critic
    python scripts/bench_a2c_advantages.py --network spec       # the specification's shared 256-256 ReLU trunk
"""

from __future__ import annotations

import argparse

import gymnasium as gym
import numpy as np
import torch as th
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.evaluation import evaluate_policy
from stable_baselines3.common.monitor import Monitor

from sb3_trust import A2C

NETWORKS = {"tanh64": dict(net_arch=dict(pi=[64, 64], vf=[64, 64]), activation_fn=th.nn.Tanh), "spec": {}}


def run(gae_lambda: float, seed: int, timesteps: int, network: str) -> float:
    env = make_vec_env("CartPole-v1", n_envs=8, seed=seed)
    model = A2C("MlpPolicy", env, gae_lambda=gae_lambda, seed=seed, policy_kwargs=NETWORKS[network])
    model.learn(timesteps)
    eval_env = Monitor(gym.make("CartPole-v1"))
    eval_env.reset(seed=10_000 + seed)
    mean, _ = evaluate_policy(model, eval_env, n_eval_episodes=10, deterministic=True)
    return float(mean)


def bootstrap(values: list[float], rng: np.random.Generator) -> tuple[float, float]:
    means = rng.choice(np.asarray(values), size=(10_000, len(values))).mean(axis=1)
    return float(np.percentile(means, 2.5)), float(np.percentile(means, 97.5))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--network", choices=list(NETWORKS), default="tanh64", help="policy network")
    parser.add_argument("--seeds", type=int, default=5, help="seeds 0..N-1 per lambda")
    parser.add_argument("--timesteps", type=int, default=100_000, help="training steps per run")
    args = parser.parse_args()
    th.set_num_threads(1)
    rng = np.random.default_rng(0)
    print("| gae_lambda | per-seed return | mean | 95% bootstrap interval |\n|---|---|---|---|")
    for gae_lambda in (0.0, 1.0):
        returns = [run(gae_lambda, seed, args.timesteps, args.network) for seed in range(args.seeds)]
        low, high = bootstrap(returns, rng)
        per_seed = ", ".join(f"{r:.0f}" for r in returns)
        print(f"| {gae_lambda:g} | {per_seed} | {np.mean(returns):.0f} | [{low:.0f}, {high:.0f}] |", flush=True)


if __name__ == "__main__":
    main()
