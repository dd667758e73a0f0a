"""A3C against A2C on this machine: throughput (steps/s) and learning per wall-clock second (time to a return).

Two measurements, each run interleaved (one run of every configuration, then the next repetition or seed), one
CSV row per run written as soon as it ends, so an interrupted benchmark resumes with ``--append`` (runs
already in the CSV are skipped):

- ``throughput``: steps/s of a whole ``learn()`` (worker start-up included) and in steady state (from the first
  step the callbacks see to the last), A3C with K workers of E environments each (``--envs-per-worker``; the
  paper's A3C: 1) against A2C with K * E environments in process (``DummyVecEnv``) and in subprocesses
  (``SubprocVecEnv``); the same network and ``n_steps``.
- ``learning``: wall time and environment steps until the mean deterministic return of ``--eval-episodes``
  episodes (a separate environment, every ``--eval-freq`` steps) reaches the env's threshold, A3C with K
  workers of E environments against A2C with K * E in-process environments at equal settings; evaluation
  time is not counted (A3C's workers wait while the main process evaluates).

    python scripts/bench_a3c.py throughput --envs CartPole-v1 Pendulum-v1 --repeats 3 --csv docs/a3c-throughput.csv
    python scripts/bench_a3c.py learning --envs CartPole-v1 --seeds 0 1 2 3 4 --csv docs/a3c-learning.csv --append
"""

from __future__ import annotations

import argparse
import csv
import itertools
import os
import statistics
import sys
import time
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import torch as th
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv
from threadpoolctl import threadpool_limits

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _machine import cpu_model, git_commit

import sb3_trust
from sb3_trust import A2C
from sb3_trust.a3c import A3C

THRESHOLDS = {"CartPole-v1": 475.0, "Pendulum-v1": -200.0, "HalfCheetah-v5": 1500.0}
#: settings given to both algorithms (RMSprop as SB3's A2C and the paper's A3C: alpha 0.99, eps 1e-5)
RMSPROP = dict(optimizer_class=th.optim.RMSprop, optimizer_kwargs=dict(alpha=0.99, eps=1e-5, weight_decay=0))
SETTINGS: dict[str, dict[str, Any]] = {
    "CartPole-v1": dict(learning_rate=7e-4, n_steps=5, max_grad_norm=0.5, policy_kwargs=dict(net_arch=[64, 64])),
    "Pendulum-v1": dict(
        learning_rate=1.5e-3,
        n_steps=8,
        gamma=0.9,
        gae_lambda=0.9,
        vf_coef=0.4,
        max_grad_norm=0.5,
        policy_kwargs=dict(net_arch=[64, 64], normalize_observations=True, log_std_init=-1, ortho_init=False),
    ),
    "HalfCheetah-v5": dict(
        learning_rate=1e-4,
        n_steps=5,
        gamma=0.995,
        gae_lambda=0.97,
        max_grad_norm=0.5,
        policy_kwargs=dict(normalize_observations=True, normalize_rewards=True),
    ),
}
CONFIGS = ("a3c", "a2c-dummy", "a2c-subproc")
CSV_FIELDS = {
    "throughput": ["env", "config", "workers", "envs_per_worker", "n_steps", "repeat", "steps", "whole_steps_per_s",
                   "steady_steps_per_s", "start_s", "load_before", "commit"],
    "learning": ["env", "algo", "workers", "envs_per_worker", "seed", "threshold", "reached", "steps",
                 "train_seconds", "last_eval", "budget", "load_before", "commit"],
}  # fmt: skip


def load_average() -> float:
    return os.getloadavg()[0]


class Timing(BaseCallback):
    """When the callbacks saw the first and the last step (steady-state rate between them)."""

    def __init__(self) -> None:
        super().__init__()
        self.first: float | None = None
        self.first_steps = 0
        self.last = 0.0
        self.last_steps = 0

    def _on_step(self) -> bool:
        now = time.perf_counter()
        if self.first is None:
            self.first, self.first_steps = now, self.num_timesteps
        self.last, self.last_steps = now, self.num_timesteps
        return True


def build(config: str, env_id: str, workers: int, per_worker: int, seed: int, settings: dict[str, Any]) -> Any:
    """``a3c``: A3C with ``workers`` workers of ``per_worker`` envs each; ``a2c-dummy`` / ``a2c-subproc``: A2C
    with ``workers * per_worker`` envs."""
    kwargs = {**settings, "policy_kwargs": {**RMSPROP, **settings.get("policy_kwargs", {})}}
    if config == "a3c":
        return A3C("MlpPolicy", env_id, n_workers=workers, envs_per_worker=per_worker, seed=seed, **kwargs)
    vec_env_cls = SubprocVecEnv if config == "a2c-subproc" else DummyVecEnv
    env = make_vec_env(env_id, n_envs=workers * per_worker, seed=seed, vec_env_cls=vec_env_cls)
    return A2C("MlpPolicy", env, seed=seed, **kwargs)


def run_throughput(env_id: str, config: str, workers: int, per_worker: int, steps: int, n_steps: int) -> dict:
    load = load_average()
    start = time.perf_counter()
    model = build(config, env_id, workers, per_worker, 0, {**SETTINGS[env_id], "n_steps": n_steps})
    timing = Timing()
    model.learn(steps, callback=timing)
    end = time.perf_counter()
    env = model.get_env()
    if env is not None:
        env.close()
    assert timing.first is not None
    steady = (timing.last_steps - timing.first_steps) / max(timing.last - timing.first, 1e-9)
    return {
        "steps": model.num_timesteps,
        "whole_steps_per_s": round(model.num_timesteps / (end - start), 1),
        "steady_steps_per_s": round(steady, 1),
        "start_s": round(timing.first - start, 2),
        "load_before": round(load, 2),
    }


class TimeToThreshold(BaseCallback):
    """Evaluate every ``eval_freq`` steps (deterministic, on its own env); stop when the mean return reaches the
    threshold. Counts training wall time only (evaluations excluded)."""

    def __init__(self, env_id: str, threshold: float, eval_freq: int, episodes: int, seed: int) -> None:
        super().__init__()
        self.env = gym.make(env_id)
        self.env.reset(seed=10_000 + seed)
        self.threshold, self.eval_freq, self.episodes = threshold, eval_freq, episodes
        self.next_eval = eval_freq
        self.eval_seconds = 0.0
        self.started = 0.0
        self.reached_at: tuple[int, float] | None = None
        self.last_eval = float("nan")

    def _on_training_start(self) -> None:
        self.started = time.perf_counter()

    def _on_step(self) -> bool:
        if self.num_timesteps < self.next_eval:
            return True
        self.next_eval += self.eval_freq
        begin = time.perf_counter()
        returns = []
        for _ in range(self.episodes):
            obs, _ = self.env.reset()
            done, total = False, 0.0
            while not done:
                action, _ = self.model.predict(obs, deterministic=True)
                obs, reward, terminated, truncated, _ = self.env.step(action)
                total += float(reward)
                done = terminated or truncated
            returns.append(total)
        self.eval_seconds += time.perf_counter() - begin
        self.last_eval = float(np.mean(returns))
        if self.last_eval >= self.threshold:
            self.reached_at = (self.num_timesteps, self.train_seconds())
            return False
        return True

    def train_seconds(self) -> float:
        return time.perf_counter() - self.started - self.eval_seconds


def run_learning(
    env_id: str, algo: str, workers: int, per_worker: int, seed: int, budget: int, args: argparse.Namespace
) -> dict:
    load = load_average()
    model = build("a3c" if algo == "a3c" else "a2c-dummy", env_id, workers, per_worker, seed, SETTINGS[env_id])
    callback = TimeToThreshold(env_id, THRESHOLDS[env_id], args.eval_freq, args.eval_episodes, seed)
    model.learn(budget, callback=callback)
    reached = callback.reached_at
    return {
        "threshold": THRESHOLDS[env_id],
        "reached": reached is not None,
        "steps": reached[0] if reached else model.num_timesteps,
        "train_seconds": round(reached[1] if reached else callback.train_seconds(), 2),
        "last_eval": round(callback.last_eval, 1),
        "budget": budget,
        "load_before": round(load, 2),
    }


def read_rows(path: Path, fields: list[str]) -> list[dict[str, str]]:
    if not path.exists():
        return []
    with path.open() as file:
        reader = csv.DictReader(file)
        if reader.fieldnames != fields:
            sys.exit(f"--append: {path} is not a CSV of this measurement (its columns are not {', '.join(fields)})")
        return list(reader)


def append_row(path: Path, fields: list[str], row: dict[str, Any]) -> None:
    new = not path.exists()
    path.parent.mkdir(parents=True, exist_ok=True)
    with path.open("a", newline="") as file:
        writer = csv.DictWriter(file, fieldnames=fields)
        if new:
            writer.writeheader()
        writer.writerow(row)
        file.flush()
        os.fsync(file.fileno())


def throughput_table(rows: list[dict[str, str]]) -> str:
    groups: dict[tuple[str, str, int, int, str], list[dict[str, str]]] = {}
    for row in rows:
        key = (row["env"], row["workers"], int(row["envs_per_worker"]), int(row["n_steps"]), row["config"])
        groups.setdefault(key, []).append(row)
    lines = [
        "| env | K | E | n_steps | config | runs | whole learn() steps/s (median) | steady steps/s (median) "
        "| x A2C in process (steady) | start-up s |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for (env, workers, per_worker, n_steps, config), group in sorted(groups.items()):
        steady = statistics.median(float(r["steady_steps_per_s"]) for r in group)
        whole = statistics.median(float(r["whole_steps_per_s"]) for r in group)
        start = statistics.median(float(r["start_s"]) for r in group)
        reference = groups.get((env, workers, per_worker, n_steps, "a2c-dummy"))
        ratio = ""
        if reference:
            ratio = f"{steady / statistics.median(float(r['steady_steps_per_s']) for r in reference):.2f}"
        lines.append(
            f"| {env} | {workers} | {per_worker} | {n_steps} | {config} | {len(group)} | {whole:.0f} | {steady:.0f} "
            f"| {ratio} | {start:.1f} |"
        )
    return "\n".join(lines)


def learning_table(rows: list[dict[str, str]]) -> str:
    groups: dict[tuple[str, str, str, str], list[dict[str, str]]] = {}
    for row in rows:
        groups.setdefault((row["env"], row["workers"], row["envs_per_worker"], row["algo"]), []).append(row)
    lines = [
        "| env | K | E | algo | seeds | reached | median s to threshold | median steps to threshold | per seed (s) |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for (env, workers, per_worker, algo), group in sorted(groups.items()):
        done = [r for r in group if r["reached"] == "True"]
        seconds = statistics.median(float(r["train_seconds"]) for r in done) if done else float("nan")
        steps = statistics.median(int(r["steps"]) for r in done) if done else float("nan")
        per_seed = ", ".join(
            f"{r['seed']}: {float(r['train_seconds']):.0f}" + ("" if r["reached"] == "True" else " (not reached)")
            for r in sorted(group, key=lambda r: int(r["seed"]))
        )
        lines.append(
            f"| {env} | {workers} | {per_worker} | {algo} | {len(group)} | {len(done)}/{len(group)} | {seconds:.0f} "
            f"| {steps:.0f} | {per_seed} |"
        )
    return "\n".join(lines)


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("mode", choices=["throughput", "learning"])
    parser.add_argument("--envs", nargs="+", default=["CartPole-v1"], choices=sorted(THRESHOLDS))
    parser.add_argument("--workers", nargs="+", type=int, default=[1, 2], help="K: A3C workers")
    parser.add_argument(
        "--envs-per-worker", nargs="+", type=int, default=[1], help="E: environments per A3C worker (A2C: K * E envs)"
    )
    parser.add_argument("--steps", type=int, default=20_000, help="throughput: steps per run")
    parser.add_argument("--repeats", type=int, default=3, help="throughput: runs of each configuration")
    parser.add_argument(
        "--n-steps",
        nargs="+",
        type=int,
        default=None,
        help="throughput: rollout lengths to measure, each for both algorithms (default: the env's setting)",
    )
    parser.add_argument("--seeds", nargs="+", type=int, default=[0, 1, 2, 3, 4], help="learning: seeds")
    parser.add_argument("--budget", type=int, default=None, help="learning: step budget (default per env)")
    parser.add_argument("--eval-freq", type=int, default=5_000, help="learning: steps between evaluations")
    parser.add_argument("--eval-episodes", type=int, default=5, help="learning: episodes per evaluation")
    parser.add_argument("--csv", type=Path, required=True, help="one row per run, written as each run ends")
    parser.add_argument("--append", action="store_true", help="keep the CSV's runs and skip them (resume)")
    return parser.parse_args(argv)


BUDGETS = {"CartPole-v1": 300_000, "Pendulum-v1": 500_000, "HalfCheetah-v5": 1_000_000}


def main(argv: list[str] | None = None) -> None:
    # A2C in this process on one core, as each A3C worker is: one torch thread, one BLAS thread (NumPy's, which
    # sb3-trust's NumPy actor calls; A2C with 16 HalfCheetah-v5 environments ran at 6,519 steps/s with one and
    # 5,961 with two here)
    th.set_num_threads(1)
    threadpool_limits(limits=1)
    args = parse_args(argv)
    fields = CSV_FIELDS[args.mode]
    if not args.append and args.csv.exists():
        args.csv.unlink()
    rows = read_rows(args.csv, fields)
    commit = git_commit()
    print(f"sb3-trust {sb3_trust.__version__} at {commit}; {cpu_model()}, {os.cpu_count()} cores", flush=True)
    if args.mode == "throughput":
        done = {(r["env"], r["config"], r["workers"], r["envs_per_worker"], r["n_steps"], r["repeat"]) for r in rows}
        # the configurations' order turns with each repetition, so none always runs right after another (a run
        # after 32 SubprocVecEnv processes starts on a machine still settling)
        runs = [
            (repeat, *setting, config)
            for repeat in range(args.repeats)
            for setting in itertools.product(args.envs, args.workers, args.envs_per_worker, args.n_steps or [None])
            for config in CONFIGS[repeat % len(CONFIGS) :] + CONFIGS[: repeat % len(CONFIGS)]
        ]
        for repeat, env_id, workers, per_worker, n_steps, config in runs:
            n_steps = n_steps or SETTINGS[env_id]["n_steps"]
            if (env_id, config, str(workers), str(per_worker), str(n_steps), str(repeat)) in done:
                continue
            result = run_throughput(env_id, config, workers, per_worker, args.steps, n_steps)
            row = dict(
                env=env_id, config=config, workers=workers, envs_per_worker=per_worker, n_steps=n_steps,
                repeat=repeat, commit=commit, **result,
            )  # fmt: skip
            append_row(args.csv, fields, row)
            rows.append({k: str(v) for k, v in row.items()})
            print(row, flush=True)
        print(throughput_table(rows))
    else:
        done = {(r["env"], r["algo"], r["workers"], r["envs_per_worker"], r["seed"]) for r in rows}
        for seed, env_id, workers, per_worker, algo in itertools.product(
            args.seeds, args.envs, args.workers, args.envs_per_worker, ("a3c", "a2c")
        ):
            if (env_id, algo, str(workers), str(per_worker), str(seed)) in done:
                continue
            budget = args.budget or BUDGETS[env_id]
            result = run_learning(env_id, algo, workers, per_worker, seed, budget, args)
            row = dict(
                env=env_id, algo=algo, workers=workers, envs_per_worker=per_worker, seed=seed, commit=commit, **result
            )
            append_row(args.csv, fields, row)
            rows.append({k: str(v) for k, v in row.items()})
            print(row, flush=True)
        print(learning_table(rows))


if __name__ == "__main__":
    main()
