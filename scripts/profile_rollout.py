"""Where one rollout step of sb3-trust's PPO goes, in microseconds: the raw environment, SB3's Monitor, the actor,
and everything else ``collect_rollouts`` does (the step loop, the VecEnv, the buffer, callbacks, the end-of-rollout
pass and GAE).

It explains the rollout rows of ``scripts/bench_throughput.py``: collection can reach half the raw environment's
step rate only if the actor and everything else together cost less than one raw environment step. Each part is
timed alone with ``time.perf_counter`` (interleaved, the fastest of ``--repeats``: the cost without
interference from other processes), in this process, with
``torch.set_num_threads(1)``. The parts are timed separately, so they need not add up exactly to the whole.

    python scripts/profile_rollout.py                       # HalfCheetah-v5 and Pendulum-v1
    python scripts/profile_rollout.py --envs Hopper-v5 --steps 4096
"""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Callable

import gymnasium as gym
import torch as th
from _machine import cpu_model, git_commit  # scripts/_machine.py, beside this script
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.monitor import Monitor

import sb3_trust
from sb3_trust.common.on_policy import _action_sampler


def env_steps(env: gym.Env, steps: int, seed: int) -> float:
    """Seconds for ``steps`` calls of ``env.step`` with random actions drawn beforehand (resets not timed)."""
    env.reset(seed=seed)
    env.action_space.seed(seed)
    actions = [env.action_space.sample() for _ in range(steps)]
    seconds = 0.0
    start = time.perf_counter()
    for action in actions:
        _, _, terminated, truncated, _ = env.step(action)
        if terminated or truncated:
            seconds += time.perf_counter() - start
            env.reset()
            start = time.perf_counter()
    env.close()
    return seconds + time.perf_counter() - start


def parts(env_id: str, steps: int, seed: int) -> dict[str, Callable[[], float]]:
    """Each part's measurement: a call returning seconds per step."""

    def raw() -> float:
        return env_steps(gym.make(env_id), steps, seed) / steps

    def monitored() -> float:
        return env_steps(Monitor(gym.make(env_id)), steps, seed) / steps

    model = sb3_trust.PPO("MlpPolicy", make_vec_env(env_id, 1, seed=seed), n_steps=steps, seed=seed)
    _, callback = model._setup_learn(10 * steps, callback=None, reset_num_timesteps=True, tb_log_name="profile")
    callback.on_training_start(locals(), globals())
    model.collect_rollouts(model.env, callback, model.rollout_buffer, steps)  # warm-up
    observations = model.rollout_buffer.observations[:, :1]  # (steps, 1, ...): one env's observations

    def actor() -> float:
        sample = _action_sampler(model.policy, model.device, steps, 1)
        start = time.perf_counter()
        for obs in observations:
            sample(obs)
        return (time.perf_counter() - start) / steps

    def collection() -> float:
        start = time.perf_counter()
        model.collect_rollouts(model.env, callback, model.rollout_buffer, steps)
        return (time.perf_counter() - start) / steps

    return {"raw env.step": raw, "Monitor(env).step": monitored, "actor": actor, "collect_rollouts": collection}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--envs", nargs="+", default=["HalfCheetah-v5", "Pendulum-v1"], help="gymnasium env ids")
    parser.add_argument("--steps", type=int, default=2048, help="steps per measurement (one rollout)")
    parser.add_argument("--repeats", type=int, default=5, help="interleaved repeats (the fastest is kept)")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args(argv)
    if args.steps < 1 or args.repeats < 1:
        parser.error("--steps and --repeats must be at least 1")
    th.set_num_threads(1)
    print(f"$ python {' '.join(sys.argv)}")
    print(f"sb3-trust {git_commit()}; {cpu_model()}; torch.set_num_threads(1); fastest of {args.repeats}\n")
    print(
        "| env | raw env.step | Monitor overhead | actor (NumPy, sampled) | everything else | collect_rollouts "
        "| collection / raw rate |"
    )
    print("|---|---:|---:|---:|---:|---:|---:|")
    for env_id in args.envs:
        measures = parts(env_id, args.steps, args.seed)
        times: dict[str, list[float]] = {name: [] for name in measures}
        for _ in range(args.repeats):
            for name, measure in measures.items():
                times[name].append(measure())
        us = {name: 1e6 * min(values) for name, values in times.items()}
        monitor = us["Monitor(env).step"] - us["raw env.step"]
        rest = us["collect_rollouts"] - us["Monitor(env).step"] - us["actor"]
        print(
            f"| {env_id} | {us['raw env.step']:.1f} µs | {monitor:.1f} µs | {us['actor']:.1f} µs | {rest:.1f} µs "
            f"| {us['collect_rollouts']:.1f} µs | {us['raw env.step'] / us['collect_rollouts']:.2f}x |"
        )
    print(
        "\neverything else = collect_rollouts - Monitor(env).step - actor: the step loop, the VecEnv, the buffer, "
        "callbacks, NaN checks, the end-of-rollout pass and GAE, per step."
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
