"""Throughput benchmark: end-to-end ``learn()`` steps per second of sb3-trust against the reference implementations.

Every comparison runs in this one process, interleaved (for each repeat, for each case and environment, the
reference and sb3-trust one after the other, the order alternating between repeats), with
``torch.set_num_threads(1)``, a fresh model per run and a fixed seed. Only ``learn()`` (or ``collect_rollouts``)
is timed, with ``time.perf_counter`` (``--clock cpu``: ``time.process_time``, the process's own CPU seconds, for a
machine that other jobs share); model and environment construction and an optional warm-up are not.
Each row reports the median steps/s over the repeats and the median of the per-repeat ratios (each ratio
comes from two runs adjacent in time, which cancels most of the drift of a shared machine).

Run ``python scripts/bench_throughput.py --help`` for the cases and options. The report is printed (markdown)
and also written next to the CSV (``scripts/results/throughput.md`` and ``throughput.csv`` by default).
"""

from __future__ import annotations

import argparse
import csv
import gc
import inspect
import math
import os
import platform
import shlex
import statistics
import sys
import time
import traceback
from collections.abc import Callable
from dataclasses import dataclass, field
from datetime import datetime, timezone
from functools import partial
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import sb3_contrib
import stable_baselines3
import torch as th
from _machine import cpu_model, git_commit  # scripts/_machine.py, beside this script
from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv, VecEnv, VecNormalize

import sb3_trust

RESULTS_DIR = Path(__file__).resolve().parent / "results"
DEFAULT_ENVS = ["HalfCheetah-v5", "Pendulum-v1"]
CASES = ["ppo-spec", "trpo-default", "trpo-zoo", "trpo-gsde", "a2c-spec", "rollout", "fvp"]

# Networks passed explicitly so that both sides build the same one
NET_64 = dict(pi=[64, 64], vf=[64, 64])
NET_256 = dict(pi=[256, 256], vf=[256, 256])

# PPO: sb3-trust's defaults are the specification's; SB3's PPO is configured to the same values and network
SB3_PPO_SPEC: dict[str, Any] = dict(
    ent_coef=0.01,
    n_steps=2048,
    batch_size=64,
    n_epochs=10,
    policy_kwargs=dict(net_arch=NET_256, activation_fn=th.nn.Tanh),
)

# TRPO: sb3-contrib's defaults, read from its signature and passed explicitly to both implementations
_TRPO_KEYS = [
    "learning_rate",
    "n_steps",
    "batch_size",
    "gamma",
    "cg_max_steps",
    "cg_damping",
    "line_search_shrinking_factor",
    "line_search_max_iter",
    "n_critic_updates",
    "gae_lambda",
    "normalize_advantage",
    "target_kl",
    "sub_sampling_factor",
]
_contrib_signature = inspect.signature(sb3_contrib.TRPO.__init__).parameters
TRPO_DEFAULTS: dict[str, Any] = {key: _contrib_signature[key].default for key in _TRPO_KEYS}

# RL Zoo's MuJoCo TRPO settings (hyperparams/trpo.yml, e.g. HalfCheetah-v4), normalization on
TRPO_ZOO: dict[str, Any] = dict(
    n_steps=1024,
    batch_size=128,
    cg_max_steps=25,
    cg_damping=0.1,
    n_critic_updates=20,
    learning_rate=1e-3,
    gae_lambda=0.95,
    gamma=0.99,
)
TRPO_ZOO_N_ENVS = 2
# gSDE (RL Zoo's choice for several continuous-control entries, and a dimension of the tuner's task search): the
# exploration matrix redrawn every 4 steps, sb3-contrib's defaults otherwise
GSDE: dict[str, Any] = dict(use_sde=True, sde_sample_freq=4)

# A2C: identical hyperparameters on both (sb3-trust's learning rate and n_steps; SB3's gradient clipping)
A2C_COMMON: dict[str, Any] = dict(
    learning_rate=1e-3,
    n_steps=5,
    gamma=0.99,
    gae_lambda=1.0,
    ent_coef=0.0,
    vf_coef=0.5,
    max_grad_norm=0.5,
    normalize_advantage=False,
)
A2C_NET = dict(net_arch=NET_256, activation_fn=th.nn.ReLU)

DEFAULT_ROLLOUTS = 3  # timed rollouts per learn() run for PPO and TRPO
DEFAULT_A2C_TIMESTEPS = 10_000  # 2,000 updates of 5 steps: a few rollouts of A2C would measure nothing

ModelFactory = Callable[[], BaseAlgorithm]
Measure = Callable[[], tuple[int, float]]  # -> (steps, seconds)


# --- measurements -----------------------------------------------------------------------------------------


def vec_env(env_id: str, n_envs: int, seed: int, subprocesses: bool = False) -> VecEnv:
    return make_vec_env(env_id, n_envs=n_envs, seed=seed, vec_env_cls=SubprocVecEnv if subprocesses else DummyVecEnv)


def close(model: BaseAlgorithm) -> None:
    env = model.get_env()
    if env is not None:
        env.close()


def measure_learn(factory: ModelFactory, timesteps: int | None, rollouts: int, warmup: int) -> Measure:
    """Time one ``learn()`` call of a fresh model (after ``warmup`` untimed rollouts, if any).

    ``timesteps=None`` means ``rollouts`` rollouts of the model's ``n_steps * n_envs``. The steps counted
    are those ``learn()`` actually took (it completes its last rollout).
    """

    def run() -> tuple[int, float]:
        model = factory()
        try:
            per_rollout = model.n_steps * model.n_envs  # type: ignore[attr-defined]
            budget = timesteps if timesteps is not None else rollouts * per_rollout
            if warmup > 0:
                model.learn(warmup * per_rollout)
            start_steps = model.num_timesteps
            start = CLOCK()
            model.learn(budget, reset_num_timesteps=warmup == 0)
            seconds = CLOCK() - start
            return model.num_timesteps - start_steps, seconds
        finally:
            close(model)

    return run


def measure_collection(factory: ModelFactory, timesteps: int | None, rollouts: int, warmup: int) -> Measure:
    """Time ``collect_rollouts`` alone (as ``learn()`` calls it, advantages included), no training."""

    def run() -> tuple[int, float]:
        model = factory()
        try:
            assert model.env is not None
            n_steps: int = model.n_steps  # type: ignore[attr-defined]
            per_rollout = n_steps * model.env.num_envs
            n_rollouts = rollouts if timesteps is None else max(1, math.ceil(timesteps / per_rollout))
            _, callback = model._setup_learn(
                (n_rollouts + warmup) * per_rollout, callback=None, reset_num_timesteps=True, tb_log_name="bench"
            )
            callback.on_training_start(locals(), globals())
            buffer = model.rollout_buffer  # type: ignore[attr-defined]
            for _ in range(warmup):
                model.collect_rollouts(model.env, callback, buffer, n_steps)  # type: ignore[attr-defined]
            start = CLOCK()
            for _ in range(n_rollouts):
                model.collect_rollouts(model.env, callback, buffer, n_steps)  # type: ignore[attr-defined]
            seconds = CLOCK() - start
            return n_rollouts * per_rollout, seconds
        finally:
            close(model)

    return run


def measure_raw_env(env_id: str, steps: int, seed: int, *, sample_each_step: bool = False) -> Measure:
    """``env.step`` of ``gymnasium.make(env_id)`` with random actions drawn before the clock starts, or, with
    ``sample_each_step``, a random agent: ``env.step(env.action_space.sample())`` (the loop behind DESIGN.md's
    "raw HalfCheetah-v5 steps at about 18,000 steps/s"; gymnasium's ``Box.sample`` costs more than the step
    of a light environment)."""

    def run() -> tuple[int, float]:
        env = gym.make(env_id)
        try:
            env.reset(seed=seed)
            env.action_space.seed(seed)
            actions = None if sample_each_step else [env.action_space.sample() for _ in range(steps)]
            start = CLOCK()
            for i in range(steps):
                action = env.action_space.sample() if actions is None else actions[i]
                _, _, terminated, truncated, _ = env.step(action)
                if terminated or truncated:
                    env.reset()
            return steps, CLOCK() - start
        finally:
            env.close()

    return run


# --- cases ------------------------------------------------------------------------------------------------


@dataclass
class Row:
    label: str  # what is measured for sb3-trust (the numerator)
    ours: str  # measurement key of the numerator
    reference_label: str
    reference: str  # measurement key of the denominator


@dataclass
class Group:
    """One case on one environment: measurements run back to back each repeat, and the rows built from them."""

    case: str
    env_id: str
    measurements: dict[str, Measure]  # in run order (reference first); reversed on odd repeats
    rows: list[Row]
    runs: dict[str, list[float]] = field(default_factory=dict)  # key -> steps/s per repeat (nan: failed)


def sb3_ppo(env_id: str, seed: int, n_envs: int = 1, subprocesses: bool = False) -> BaseAlgorithm:
    env = vec_env(env_id, n_envs, seed, subprocesses)
    return stable_baselines3.PPO("MlpPolicy", env, seed=seed, device="cpu", **SB3_PPO_SPEC)


def our_ppo(env_id: str, seed: int, n_envs: int = 1, subprocesses: bool = False) -> BaseAlgorithm:
    return sb3_trust.PPO("MlpPolicy", vec_env(env_id, n_envs, seed, subprocesses), seed=seed, device="cpu")


def contrib_trpo(env_id: str, seed: int, sde: bool = False) -> BaseAlgorithm:
    env = vec_env(env_id, 1, seed)
    return sb3_contrib.TRPO(
        "MlpPolicy",
        env,
        seed=seed,
        device="cpu",
        policy_kwargs=dict(net_arch=NET_64),
        **TRPO_DEFAULTS,
        **(GSDE if sde else {}),
    )


def our_trpo(env_id: str, seed: int, sde: bool = False) -> BaseAlgorithm:
    env = vec_env(env_id, 1, seed)
    return sb3_trust.TRPO(
        "MlpPolicy",
        env,
        seed=seed,
        device="cpu",
        policy_kwargs=dict(net_arch=NET_64),
        **TRPO_DEFAULTS,
        **(GSDE if sde else {}),
    )


def contrib_trpo_zoo(env_id: str, seed: int) -> BaseAlgorithm:
    env = VecNormalize(vec_env(env_id, TRPO_ZOO_N_ENVS, seed), norm_obs=True, norm_reward=False)
    return sb3_contrib.TRPO("MlpPolicy", env, seed=seed, device="cpu", policy_kwargs=dict(net_arch=NET_64), **TRPO_ZOO)


def our_trpo_zoo(env_id: str, seed: int) -> BaseAlgorithm:
    env = vec_env(env_id, TRPO_ZOO_N_ENVS, seed)
    policy_kwargs = dict(net_arch=NET_64, normalize_observations=True)
    return sb3_trust.TRPO("MlpPolicy", env, seed=seed, device="cpu", policy_kwargs=policy_kwargs, **TRPO_ZOO)


def our_trpo_fvp(env_id: str, seed: int, method: str) -> BaseAlgorithm:
    env = vec_env(env_id, 1, seed)
    return sb3_trust.TRPO("MlpPolicy", env, seed=seed, device="cpu", fisher_vector_product=method, **TRPO_DEFAULTS)


def sb3_a2c(env_id: str, seed: int) -> BaseAlgorithm:
    env = vec_env(env_id, 1, seed)
    return stable_baselines3.A2C(
        "MlpPolicy", env, seed=seed, device="cpu", use_rms_prop=False, policy_kwargs=A2C_NET, **A2C_COMMON
    )


def our_a2c(env_id: str, seed: int, default_net: bool = False) -> BaseAlgorithm:
    env = vec_env(env_id, 1, seed)
    policy_kwargs = None if default_net else A2C_NET
    return sb3_trust.A2C("MlpPolicy", env, seed=seed, device="cpu", policy_kwargs=policy_kwargs, **A2C_COMMON)


def build_group(case: str, env_id: str, args: argparse.Namespace) -> Group:
    seed, warmup, timesteps = args.seed, args.warmup, args.timesteps

    def learn(factory: Callable[..., BaseAlgorithm], default_timesteps: int | None = None, **kwargs: Any) -> Measure:
        budget = timesteps if timesteps is not None else default_timesteps
        return measure_learn(partial(factory, env_id, seed, **kwargs), budget, DEFAULT_ROLLOUTS, warmup)

    def collect(factory: Callable[..., BaseAlgorithm], n_envs: int, subprocesses: bool = False) -> Measure:
        model = partial(factory, env_id, seed, n_envs=n_envs, subprocesses=subprocesses)
        return measure_collection(model, timesteps, DEFAULT_ROLLOUTS, warmup)

    if case == "ppo-spec":
        return Group(
            case,
            env_id,
            {"sb3": learn(sb3_ppo), "ours": learn(our_ppo)},
            [Row("PPO, spec defaults", "ours", "SB3 PPO, same hparams & 256x256 Tanh net", "sb3")],
        )
    if case == "trpo-default":
        return Group(
            case,
            env_id,
            {"contrib": learn(contrib_trpo), "ours": learn(our_trpo)},
            [Row("TRPO, contrib defaults, 64x64", "ours", "sb3-contrib TRPO, defaults", "contrib")],
        )
    if case == "trpo-zoo":
        return Group(
            case,
            env_id,
            {"contrib": learn(contrib_trpo_zoo), "ours": learn(our_trpo_zoo)},
            [
                Row(
                    "TRPO, zoo settings, in-model obs norm",
                    "ours",
                    "sb3-contrib TRPO, zoo settings, VecNormalize(obs)",
                    "contrib",
                )
            ],
        )
    if case == "trpo-gsde":
        return Group(
            case,
            env_id,
            {"contrib": learn(contrib_trpo, sde=True), "ours": learn(our_trpo, sde=True)},
            [Row("TRPO, contrib defaults, 64x64, gSDE every 4 steps", "ours", "sb3-contrib TRPO, the same", "contrib")],
        )
    if case == "a2c-spec":
        sb3_label = "SB3 A2C (Adam), same hparams, separate 256x256 ReLU"
        return Group(
            case,
            env_id,
            {
                "sb3": learn(sb3_a2c, DEFAULT_A2C_TIMESTEPS),
                "ours": learn(our_a2c, DEFAULT_A2C_TIMESTEPS),
                "ours-shared": learn(our_a2c, DEFAULT_A2C_TIMESTEPS, default_net=True),
            },
            [
                Row("A2C, separate 256x256 ReLU", "ours", sb3_label, "sb3"),
                Row("A2C, its default net (shared 256-256 ReLU trunk)", "ours-shared", sb3_label, "sb3"),
            ],
        )
    if case == "rollout":
        n = args.rollout_n_envs
        raw_steps = timesteps if timesteps is not None else DEFAULT_ROLLOUTS * SB3_PPO_SPEC["n_steps"]
        return Group(
            case,
            env_id,
            {
                "raw": measure_raw_env(env_id, raw_steps, seed),
                "random-agent": measure_raw_env(env_id, raw_steps, seed, sample_each_step=True),
                "sb3": collect(sb3_ppo, 1),
                "ours": collect(our_ppo, 1),
                f"sb3-{n}": collect(sb3_ppo, n),
                f"ours-{n}": collect(our_ppo, n),
                f"sb3-sub{n}": collect(sb3_ppo, n, subprocesses=True),
                f"ours-sub{n}": collect(our_ppo, n, subprocesses=True),
            },
            [
                Row("collect_rollouts (PPO spec net), 1 env", "ours", "SB3 PPO collect_rollouts, 1 env", "sb3"),
                Row("collect_rollouts, 1 env", "ours", "raw env.step, random actions drawn beforehand", "raw"),
                Row(
                    "collect_rollouts, 1 env",
                    "ours",
                    "random agent: env.step(env.action_space.sample())",
                    "random-agent",
                ),
                Row(
                    f"collect_rollouts, {n} envs (DummyVecEnv)",
                    f"ours-{n}",
                    f"SB3 PPO collect_rollouts, {n} envs",
                    f"sb3-{n}",
                ),
                Row(f"collect_rollouts, {n} envs", f"ours-{n}", "ours, 1 env (scaling)", "ours"),
                Row(f"collect_rollouts, {n} envs", f"ours-{n}", "raw env.step, 1 env", "raw"),
                Row(
                    f"collect_rollouts, {n} envs (SubprocVecEnv)",
                    f"ours-sub{n}",
                    f"SB3 PPO collect_rollouts, {n} envs (SubprocVecEnv)",
                    f"sb3-sub{n}",
                ),
                Row(f"collect_rollouts, {n} envs (SubprocVecEnv)", f"ours-sub{n}", "ours, 1 env (scaling)", "ours"),
            ],
        )
    if case == "fvp":
        return Group(
            case,
            env_id,
            {
                "double_backprop": learn(our_trpo_fvp, method="double_backprop"),
                "analytic": learn(our_trpo_fvp, method="analytic"),
            },
            [
                Row(
                    "TRPO (ours, default 256x256 net), analytic FVP",
                    "analytic",
                    "same, double-backprop FVP",
                    "double_backprop",
                )
            ],
        )
    raise ValueError(f"unknown case {case!r}")


def build_groups(args: argparse.Namespace) -> list[Group]:
    return [build_group(case, env_id, args) for case in args.cases for env_id in args.envs]


# --- report -----------------------------------------------------------------------------------------------


# the clock of the timed runs: wall time, or with --clock cpu this process's CPU time (time.process_time: what a
# run costs when other processes share the cores; SubprocVecEnv workers' own time is then not counted)
CLOCK: Callable[[], float] = time.perf_counter


def machine_lines() -> list[str]:
    import mujoco

    load = ", ".join(f"{x:.2f}" for x in os.getloadavg())
    return [
        f"- CPU: {cpu_model()} ({os.cpu_count()} logical cores visible), load average at start: {load}",
        f"- {platform.platform()}, Python {platform.python_version()}",
        f"- torch {th.__version__} ({th.get_num_threads()} thread), stable-baselines3 {stable_baselines3.__version__}, "
        f"sb3-contrib {sb3_contrib.__version__}, sb3-trust {sb3_trust.__version__} @ {git_commit()}",
        f"- gymnasium {gym.__version__}, mujoco {mujoco.__version__}, numpy {np.__version__}",
    ]


def median(values: list[float]) -> float:
    finite = [v for v in values if math.isfinite(v)]
    return statistics.median(finite) if finite else float("nan")


def row_stats(group: Group, row: Row) -> dict[str, Any]:
    ours, ref = group.runs.get(row.ours, []), group.runs.get(row.reference, [])
    ratios = [o / r for o, r in zip(ours, ref, strict=False) if math.isfinite(o) and math.isfinite(r) and r > 0]
    return {
        "ours": median(ours),
        "reference": median(ref),
        "ratio": statistics.median(ratios) if ratios else float("nan"),
        "ratio_min": min(ratios) if ratios else float("nan"),
        "ratio_max": max(ratios) if ratios else float("nan"),
        "ours_runs": ours,
        "reference_runs": ref,
    }


def fmt(value: float, digits: int = 0) -> str:
    return "failed" if not math.isfinite(value) else f"{value:,.{digits}f}"


def markdown_table(groups: list[Group]) -> list[str]:
    lines = [
        "| case | env | sb3-trust | steps/s | against | steps/s | ratio | ratio min-max |",
        "|---|---|---|---:|---|---:|---:|---:|",
    ]
    for group in groups:
        for row in group.rows:
            s = row_stats(group, row)
            lines.append(
                f"| {group.case} | {group.env_id} | {row.label} | {fmt(s['ours'])} | {row.reference_label} | "
                f"{fmt(s['reference'])} | **{fmt(s['ratio'], 2)}x** | "
                f"{fmt(s['ratio_min'], 2)}-{fmt(s['ratio_max'], 2)} |"
            )
    return lines


def write_csv(path: Path, groups: list[Group], args: argparse.Namespace) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    with path.open("w", newline="") as f:
        writer = csv.writer(f)
        writer.writerow(
            [
                "case",
                "env",
                "ours",
                "reference",
                "ours_steps_per_s",
                "reference_steps_per_s",
                "ratio",
                "ratio_min",
                "ratio_max",
                "repeats",
                "ours_runs",
                "reference_runs",
                "timesteps",
                "warmup_rollouts",
                "seed",
            ]
        )
        for group in groups:
            for row in group.rows:
                s = row_stats(group, row)
                writer.writerow(
                    [
                        group.case,
                        group.env_id,
                        row.label,
                        row.reference_label,
                        f"{s['ours']:.1f}",
                        f"{s['reference']:.1f}",
                        f"{s['ratio']:.4f}",
                        f"{s['ratio_min']:.4f}",
                        f"{s['ratio_max']:.4f}",
                        len(s["ours_runs"]),
                        ";".join(f"{v:.1f}" for v in s["ours_runs"]),
                        ";".join(f"{v:.1f}" for v in s["reference_runs"]),
                        "default" if args.timesteps is None else args.timesteps,
                        args.warmup,
                        args.seed,
                    ]
                )


# --- command line -----------------------------------------------------------------------------------------


class _Formatter(argparse.ArgumentDefaultsHelpFormatter, argparse.RawDescriptionHelpFormatter):
    pass


EPILOG = f"""\
cases:
  ppo-spec      sb3_trust.PPO("MlpPolicy", env) at its (the specification's) defaults against stable_baselines3.PPO
                with ent_coef=0.01, n_steps=2048, batch_size=64, n_epochs=10 and net_arch pi/vf [256, 256] Tanh.
                (sb3-trust normalizes advantages over the rollout, SB3 per minibatch: no effect on speed.)
  trpo-default  sb3_trust.TRPO against sb3_contrib.TRPO, both with sb3-contrib's default hyperparameters passed
                explicitly and net_arch pi/vf [64, 64] (sb3-contrib's default network; ours defaults to 256x256).
  trpo-zoo      RL Zoo's MuJoCo TRPO settings on both ({TRPO_ZOO_N_ENVS} envs, n_steps=1024, batch_size=128,
                cg_max_steps=25, cg_damping=0.1, n_critic_updates=20, learning_rate=1e-3, gae_lambda=0.95,
                gamma=0.99), 64x64 net, observation normalization: VecNormalize(norm_obs=True, norm_reward=False)
                for sb3-contrib, policy_kwargs normalize_observations=True (in-model) for sb3-trust.
  a2c-spec      sb3_trust.A2C against stable_baselines3.A2C(use_rms_prop=False) (both Adam), n_steps=5,
                learning_rate=1e-3, gamma=0.99, gae_lambda=1.0, ent_coef=0, vf_coef=0.5, max_grad_norm=0.5,
                both with separate pi/vf [256, 256] ReLU networks (SB3 has no shared trunk); plus a row for
                sb3-trust's true default network (a shared 256-256 ReLU trunk) against the same SB3 runs.
  rollout       collect_rollouts alone (advantages included, no training) of sb3_trust.PPO and SB3's PPO
                (ppo-spec's network, n_steps=2048) after model._setup_learn(); the raw step rate of
                gymnasium.make(env) with random actions drawn beforehand, and that of a random agent
                (env.step(env.action_space.sample()), DESIGN.md's measure); and both with --rollout-n-envs
                DummyVecEnv environments to show how collection scales.
  fvp           sb3_trust.TRPO (default 256x256 net, sb3-contrib's hyperparameters) with
                fisher_vector_product="analytic" against "double_backprop" (both sb3-trust).

method:
  torch.set_num_threads(--torch-threads); for each repeat, for each case, for each env: the reference then
  sb3-trust (reversed on odd repeats), each a fresh model with the same seed on its own make_vec_env
  environment. Construction and the warm-up are not timed; the timed learn() continues the warmed-up model
  (reset_num_timesteps=False) and counts the steps it actually took. Default budget per timed run
  (--timesteps None): PPO and TRPO {DEFAULT_ROLLOUTS} rollouts ({DEFAULT_ROLLOUTS} x n_steps x n_envs steps); A2C
  {DEFAULT_A2C_TIMESTEPS:,} steps; rollout {DEFAULT_ROLLOUTS} collections, and the raw env as many steps as
  {DEFAULT_ROLLOUTS} one-env collections. steps/s: median over repeats; ratio: median of the per-repeat ratios
  (sb3-trust / reference, each from two adjacent runs), with their min and max.

examples:
  python scripts/bench_throughput.py                      # everything, defaults (run on an idle machine)
  python scripts/bench_throughput.py --cases ppo-spec trpo-default --envs HalfCheetah-v5 --repeats 5
  python scripts/bench_throughput.py --repeats 1 --timesteps 2048 --envs Pendulum-v1   # quick smoke run
"""


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(
        description="End-to-end learn() throughput (steps/s) of sb3-trust against SB3 / sb3-contrib, "
        "interleaved in one process; prints a markdown table and writes a CSV.",
        epilog=EPILOG,
        formatter_class=_Formatter,
    )
    parser.add_argument("--cases", nargs="+", choices=CASES, default=CASES, metavar="CASE", help="cases to run")
    parser.add_argument("--envs", nargs="+", default=DEFAULT_ENVS, metavar="ENV_ID", help="gymnasium env ids")
    parser.add_argument("--repeats", type=int, default=3, help="interleaved repeats per measurement (median of these)")
    parser.add_argument(
        "--timesteps",
        type=int,
        default=None,
        help="steps per timed run for every case (learn() rounds up to whole rollouts; rollout: collections "
        "of n_steps x n_envs, and raw env steps); None: per case, see 'method' below",
    )
    parser.add_argument(
        "--warmup",
        type=int,
        default=1,
        help="untimed rollouts (learn() for training cases, collect_rollouts for 'rollout') on each fresh model "
        "before its timed run; 0 times the first learn() call, env reset included",
    )
    parser.add_argument(
        "--rollout-n-envs", type=int, default=4, help="number of DummyVecEnv environments of the 'rollout' scaling rows"
    )
    parser.add_argument("--seed", type=int, default=0, help="seed of every model and environment")
    parser.add_argument("--torch-threads", type=int, default=1, help="torch.set_num_threads")
    parser.add_argument(
        "--clock",
        choices=("wall", "cpu"),
        default="wall",
        help="time the runs by the wall clock, or by this process's CPU time (a machine shared with other jobs; "
        "SubprocVecEnv workers' time is then left out)",
    )
    parser.add_argument(
        "--csv", type=Path, default=RESULTS_DIR / "throughput.csv", help="CSV output (the report goes next to it, .md)"
    )
    args = parser.parse_args(argv)
    for name in ("repeats", "rollout_n_envs", "torch_threads"):
        if getattr(args, name) < 1:
            parser.error(f"--{name.replace('_', '-')} must be at least 1")
    if args.warmup < 0:
        parser.error("--warmup must be at least 0")
    if args.timesteps is not None and args.timesteps < 1:
        parser.error("--timesteps must be at least 1")
    args.cases = list(dict.fromkeys(args.cases))
    args.envs = list(dict.fromkeys(args.envs))
    return args


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    th.set_num_threads(args.torch_threads)
    global CLOCK
    CLOCK = time.process_time if args.clock == "cpu" else time.perf_counter
    command = "python " + shlex.join(sys.argv if argv is None else [sys.argv[0], *argv])
    header = [
        f"$ {command}",
        "",
        f"Throughput, {datetime.now(timezone.utc):%Y-%m-%d %H:%M} UTC",
        *machine_lines(),
        f"- clock: {'CPU time of this process (time.process_time)' if args.clock == 'cpu' else 'wall'}",
        f"- repeats {args.repeats}, warm-up {args.warmup} rollout(s) per model (untimed), seed {args.seed}, "
        f"budget per timed run: {'per case (see --help)' if args.timesteps is None else args.timesteps}",
        "",
    ]
    print("\n".join(header), flush=True)

    groups = build_groups(args)
    failed = False
    wall_start = time.perf_counter()
    for repeat in range(args.repeats):
        for group in groups:
            keys = list(group.measurements)
            if repeat % 2 == 1:
                keys.reverse()
            for key in keys:
                gc.collect()
                try:
                    steps, seconds = group.measurements[key]()
                    rate = steps / seconds
                    note = f"{rate:,.0f} steps/s ({steps} steps in {seconds:.2f} s)"
                except Exception:
                    traceback.print_exc()
                    rate, failed, note = float("nan"), True, "FAILED"
                group.runs.setdefault(key, []).append(rate)
                elapsed = time.perf_counter() - wall_start
                print(
                    f"[repeat {repeat + 1}/{args.repeats}, {elapsed:6.0f} s] {group.case} {group.env_id} {key}: {note}",
                    file=sys.stderr,
                    flush=True,
                )
        write_csv(args.csv, groups, args)  # after every repeat, so an interrupted run leaves its results

    load = ", ".join(f"{x:.2f}" for x in os.getloadavg())
    footer = [
        *markdown_table(groups),
        "",
        f"steps/s: median of {args.repeats} interleaved run(s); ratio: median of the per-repeat ratios "
        f"(sb3-trust / reference). Wall time {time.perf_counter() - wall_start:.0f} s; load average at end: {load}.",
    ]
    if args.repeats < 3:
        footer.append(f"Note: {args.repeats} repeat(s) only; report results from at least 3.")
    print("\n".join(footer), flush=True)
    report = args.csv.with_suffix(".md")
    report.write_text("\n".join(header + footer) + "\n")
    print(f"\nCSV: {args.csv}\nreport: {report}", file=sys.stderr)
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
