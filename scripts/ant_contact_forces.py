"""Ant-v5 with and without the contact forces in its observation, under RL Zoo's TRPO hyperparameters.

RL Zoo's published Ant results are on Ant-v3, whose 84 contact-force numbers were all zeros under MuJoCo 2.0
(openai/gym#1541); Ant-v5 observes them (105 numbers; 27 with ``include_cfrc_ext_in_observation=False``, the
reward unchanged). This trains RL Zoo's TRPO Ant-v4 point (2 envs, 64-64, in-model normalization) for ``--steps``
steps, one seed, and prints a deterministic 10-episode evaluation every 100k steps, then the curve as JSON.

    python scripts/ant_contact_forces.py --contact-forces no --seed 1     # 2026-12-24: 2334.3 at 1M steps
    python scripts/ant_contact_forces.py --contact-forces yes --seed 1    # 2026-12-24: 1295.5 at 1M steps
"""

from __future__ import annotations

import argparse
import json
import time

import torch
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.evaluation import evaluate_policy

from sb3_trust import TRPO

# rl_zoo3 hyperparams/trpo.yml Ant-v4, as scripts/bench_mujoco.py's rl-zoo entry trains it
RL_ZOO_TRPO_ANT = {
    "n_steps": 1024,
    "batch_size": 128,
    "gamma": 0.99,
    "gae_lambda": 0.95,
    "sub_sampling_factor": 1,
    "cg_max_steps": 25,
    "cg_damping": 0.1,
    "n_critic_updates": 20,
    "learning_rate": 1e-3,
}
POLICY_KWARGS = {
    "net_arch": {"pi": [64, 64], "vf": [64, 64]},
    "normalize_observations": True,
    "normalize_rewards": True,
}
EVAL_EVERY = 100_000


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--contact-forces", choices=["yes", "no"], required=True, help="in the observation or not")
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--steps", type=int, default=1_000_000, help="training steps (a multiple of 100k)")
    args = parser.parse_args()
    torch.set_num_threads(1)
    env_kwargs = {"include_cfrc_ext_in_observation": args.contact_forces == "yes"}
    env = make_vec_env("Ant-v5", n_envs=2, seed=args.seed, env_kwargs=env_kwargs)
    model = TRPO("MlpPolicy", env, seed=args.seed, policy_kwargs=POLICY_KWARGS, **RL_ZOO_TRPO_ANT)
    start, curve = time.time(), []
    for _ in range(args.steps // EVAL_EVERY):
        model.learn(EVAL_EVERY, reset_num_timesteps=False)
        eval_env = make_vec_env("Ant-v5", n_envs=1, seed=10_000 + args.seed, env_kwargs=env_kwargs)
        mean, _ = evaluate_policy(model, eval_env, n_eval_episodes=10, deterministic=True)
        curve.append(round(float(mean), 1))
        print(args.contact_forces, args.seed, model.num_timesteps, curve[-1], round(time.time() - start), flush=True)
    print(json.dumps({"contact_forces": args.contact_forces, "seed": args.seed, "curve": curve}))


if __name__ == "__main__":
    main()
