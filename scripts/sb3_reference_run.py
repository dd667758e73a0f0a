"""Train SB3's own PPO on an RL-Zoo-format entry, through ``VecNormalize`` as RL Zoo does, and print deterministic
evaluations as it goes: the reference beside a benchmark rl-zoo row that looks wrong.

The benchmark's rl-zoo entry trains RL Zoo's tuned hyperparameters through sb3-trust's PPO (in-model
normalization, per-minibatch advantage normalization); when it lands far from RL Zoo's published number, this
shows whether SB3's PPO does the same with the same entry (a study's ``base.yml``: RL Zoo's entry as the
benchmark trains it). sb3-trust-only keys that keep SB3's behaviour are dropped (``normalize_advantage:
minibatch`` is SB3's ``True``; ``desired_kl``, ``critic_learning_rate`` and ``non_finite`` unset); any other is an
error. One JSON line per evaluation (10 deterministic episodes on the evaluation seed ``seed + 10,000``, raw
rewards, the training statistics frozen), so it can run in the background:

    nohup python scripts/sb3_reference_run.py docs/studies/ppo-Hopper-v5-1m/base.yml --seed 1000000 > h.log &

One torch thread, as the benchmark's runs.
"""

from __future__ import annotations

import argparse
import json
import time
from typing import Any, cast

import torch as th
from stable_baselines3 import PPO
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.evaluation import evaluate_policy
from stable_baselines3.common.vec_env import VecNormalize

from sb3_trust.config import BadInput, load_zoo_file, parse_policy_kwargs, select_entry
from sb3_trust.training import EVAL_SEED_OFFSET

# sb3-trust-only keys whose values here mean SB3's own behaviour, and the keys that are not PPO's arguments
SB3_EQUIVALENT = {"normalize_advantage": ("minibatch",), "desired_kl": (None,), "critic_learning_rate": (None,)}
NOT_ARGUMENTS = ("normalize", "n_envs", "policy", "n_timesteps", "policy_kwargs", "non_finite")


def sb3_arguments(entry: dict[str, Any]) -> dict[str, Any]:
    """PPO's constructor arguments for ``entry`` (raises ValueError for a key SB3's PPO would compute differently)."""
    arguments = {}
    for key, value in entry.items():
        if key in SB3_EQUIVALENT:
            if value not in SB3_EQUIVALENT[key]:
                raise ValueError(f"{key}={value!r} has no SB3 equivalent: allowed {SB3_EQUIVALENT[key]}")
            continue
        if key not in NOT_ARGUMENTS:
            arguments[key] = value
    arguments["policy_kwargs"] = parse_policy_kwargs(entry.get("policy_kwargs") or {})
    return arguments


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("config", help="RL-Zoo-format YAML with the env's entry (a study's base.yml)")
    parser.add_argument("--env", help="the entry's env id (default: the file's only key)")
    parser.add_argument("--seed", type=int, default=1_000_000)
    parser.add_argument("--timesteps", type=int, default=1_000_000)
    parser.add_argument("--eval-freq", type=int, default=100_000)
    args = parser.parse_args()
    try:
        zoo = load_zoo_file(args.config)
        env_id = args.env or next(iter(zoo))
        _, entry = select_entry(zoo, env_id, source=args.config)
        arguments = sb3_arguments(entry)
    except (BadInput, ValueError) as error:
        parser.error(str(error))
    if not entry.get("normalize"):
        raise SystemExit("the entry has no `normalize: true`: train it with sb3-trust train, no VecNormalize needed")
    th.set_num_threads(1)
    gamma = arguments.get("gamma", 0.99)
    env = VecNormalize(make_vec_env(env_id, n_envs=int(entry.get("n_envs", 1)), seed=args.seed), gamma=gamma)
    model = PPO(entry.get("policy", "MlpPolicy"), env, seed=args.seed, device="cpu", **arguments)
    start = time.perf_counter()
    while model.num_timesteps < args.timesteps:
        model.learn(args.eval_freq, reset_num_timesteps=False)
        eval_env = VecNormalize(
            make_vec_env(env_id, n_envs=1, seed=args.seed + EVAL_SEED_OFFSET), training=False, norm_reward=False
        )
        eval_env.obs_rms = env.obs_rms
        # per-episode lists only with return_episode_rewards=True
        mean, std = cast(tuple[float, float], evaluate_policy(model, eval_env, n_eval_episodes=10, deterministic=True))
        row = dict(env=env_id, seed=args.seed, steps=model.num_timesteps, mean=round(float(mean), 1))
        print(
            json.dumps({**row, "std": round(float(std), 1), "wall_s": round(time.perf_counter() - start)}), flush=True
        )


if __name__ == "__main__":
    main()
