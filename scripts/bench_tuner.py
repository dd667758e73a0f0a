"""sb3-trust's tuner against RL Zoo's on Pendulum-v1 with PPO: the same trial budget and steps per trial.

Each tuner runs ``--n-trials`` trials of ``--n-timesteps`` steps (its own defaults otherwise: RL Zoo's sampler,
median pruner and ``hyperparams/ppo.yml`` entry for Pendulum-v1; sb3-trust's ``default`` preset and full search).
Then the config each one found is trained again on fresh seeds (``--seeds``, none of them used while tuning),
each with its own library (RL Zoo's with SB3's PPO, sb3-trust's through ``sb3_trust.training``), and evaluated
deterministically on a separate environment: the table reports that re-evaluated return (mean and spread over
seeds), the tuner's own best objective value, and the tuner's wall time. It prints a markdown table and writes
``scripts/results/tuner.csv`` and ``scripts/results/tuner.md``.

rl_zoo3 is a benchmark-only dependency (``pip install rl_zoo3 pandas``; RL Zoo's report after ``-optimize``
needs pandas without declaring it): nothing in sb3-trust imports either.

    python scripts/bench_tuner.py --n-trials 20 --n-timesteps 50000 --seeds 3
    python scripts/bench_tuner.py --n-trials 2 --n-timesteps 2048 --seeds 2 --n-evaluations 2   # smoke test
"""

from __future__ import annotations

import argparse
import csv
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np
import optuna
import torch as th
import yaml

ENV_ID = "Pendulum-v1"
RESULTS = Path(__file__).parent / "results"
# fresh seeds for the re-evaluation, far from both tuners' trial seeds
FRESH_SEED = 1_000_000
EVAL_OFFSET = 10_000
ENV = {**os.environ, "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1", "MPLBACKEND": "Agg"}


def run(command: list[str]) -> float:
    """Run a tuner; its wall time in seconds."""
    start = time.perf_counter()
    result = subprocess.run(command, env=ENV, capture_output=True, text=True)
    seconds = time.perf_counter() - start
    if result.returncode != 0:
        sys.exit(f"failed ({result.returncode}): {' '.join(command)}\n{result.stdout[-2000:]}\n{result.stderr[-4000:]}")
    return seconds


def tune_sb3_trust(args: argparse.Namespace, folder: Path) -> tuple[float, float, Path]:
    output = folder / "sb3_trust"
    command = [
        sys.executable, "-m", "sb3_trust.tuning", "--algo", "ppo", "--env", ENV_ID, "--preset", "default",
        "--n-trials", str(args.n_trials), "--n-timesteps", str(args.n_timesteps),
        "--n-evaluations", str(args.n_evaluations), "--n-eval-episodes", str(args.eval_episodes),
        "--n-jobs", str(args.n_jobs), "--output", str(output), "--no-progress-bar", "--device", "cpu",
    ]  # fmt: skip
    seconds = run(command)
    study = optuna.load_study(
        study_name=f"ppo-{ENV_ID}-default-full",
        storage=optuna.storages.JournalStorage(
            optuna.storages.journal.JournalFileBackend(str(output / "study.journal"))
        ),
    )
    return seconds, float(study.best_value), output / "best.yml"


def tune_rl_zoo(args: argparse.Namespace, folder: Path) -> tuple[float, float, dict[str, Any]]:
    from rl_zoo3.hyperparams_opt import convert_onpolicy_params

    storage = f"sqlite:///{folder / 'rl_zoo.db'}"
    command = [
        sys.executable, "-m", "rl_zoo3.train", "--algo", "ppo", "--env", ENV_ID, "-optimize",
        "--n-trials", str(args.n_trials), "--n-timesteps", str(args.n_timesteps),
        "--n-evaluations", str(args.n_evaluations), "--eval-episodes", str(args.eval_episodes),
        "--n-jobs", str(args.n_jobs), "--sampler", "tpe", "--pruner", "median", "--storage", storage,
        "--study-name", "bench", "-f", str(folder / "rl_zoo_logs"), "--device", "cpu", "--seed", "0",
    ]  # fmt: skip
    seconds = run(command)
    study = optuna.load_study(study_name="bench", storage=storage)
    return seconds, float(study.best_value), convert_onpolicy_params(study.best_trial.params)


def reevaluate_sb3_trust(best_yml: Path, args: argparse.Namespace) -> list[float]:
    from sb3_trust.training import resolve_run_config, train

    returns = []
    for k in range(args.seeds):
        run_config = resolve_run_config(algo="ppo", env_id=ENV_ID, config_path=best_yml, seed=FRESH_SEED + k)
        with tempfile.TemporaryDirectory() as output:
            result = train(run_config, output=Path(output) / "run", progress_bar=False, n_eval_episodes=args.episodes)
        returns.append(result.evaluation.mean_reward)
    return returns


def reevaluate_rl_zoo(hyperparameters: dict[str, Any], args: argparse.Namespace) -> list[float]:
    """RL Zoo's found config on top of its Pendulum-v1 entry, trained with SB3's PPO as RL Zoo does."""
    import rl_zoo3
    from stable_baselines3 import PPO
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.evaluation import evaluate_policy

    entry = yaml.safe_load((Path(rl_zoo3.__file__).parent / "hyperparams" / "ppo.yml").read_text())[ENV_ID]
    n_envs = entry.pop("n_envs", 1)
    for key in ("n_timesteps", "policy", "normalize"):
        entry.pop(key, None)
    kwargs = {**entry, **hyperparameters}
    returns = []
    for k in range(args.seeds):
        seed = FRESH_SEED + k
        model = PPO("MlpPolicy", make_vec_env(ENV_ID, n_envs=n_envs, seed=seed), seed=seed, device="cpu", **kwargs)
        model.learn(args.n_timesteps)
        rewards, _ = evaluate_policy(
            model, make_vec_env(ENV_ID, seed=seed + EVAL_OFFSET), n_eval_episodes=args.episodes, deterministic=True
        )
        returns.append(float(rewards))
    return returns


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--n-trials", type=int, default=20)
    parser.add_argument("--n-timesteps", type=int, default=50_000, help="training steps per trial")
    parser.add_argument("--n-evaluations", type=int, default=5, help="evaluations per trial (both tuners)")
    parser.add_argument("--eval-episodes", type=int, default=5, help="episodes per evaluation while tuning")
    parser.add_argument("--n-jobs", type=int, default=1, help="sb3-trust: processes; RL Zoo: threads")
    parser.add_argument("--seeds", type=int, default=3, help="fresh seeds the found configs are retrained with")
    parser.add_argument("--episodes", type=int, default=10, help="deterministic episodes per re-evaluation")
    parser.add_argument("--output", type=Path, default=RESULTS)
    args = parser.parse_args()
    th.set_num_threads(1)

    rows = []
    with tempfile.TemporaryDirectory() as scratch:
        folder = Path(scratch)
        seconds, objective, best_yml = tune_sb3_trust(args, folder)
        rows.append(("sb3-trust tune", seconds, objective, reevaluate_sb3_trust(best_yml, args)))
        seconds, objective, zoo_params = tune_rl_zoo(args, folder)
        rows.append(("rl_zoo3 -optimize", seconds, objective, reevaluate_rl_zoo(zoo_params, args)))

    header = (
        f"PPO on {ENV_ID}: {args.n_trials} trials x {args.n_timesteps} steps, {args.n_evaluations} evaluations per "
        f"trial, n_jobs {args.n_jobs}; found config retrained on {args.seeds} fresh seeds, {args.episodes} "
        "deterministic episodes each"
    )
    lines = [
        header,
        "",
        "| tuner | wall time (s) | best objective while tuning | re-evaluated return (mean) | min .. max over seeds |",
        "| --- | ---: | ---: | ---: | ---: |",
    ]
    for name, seconds, objective, returns in rows:
        lines.append(
            f"| {name} | {seconds:.0f} | {objective:.1f} | {np.mean(returns):.1f} | "
            f"{min(returns):.1f} .. {max(returns):.1f} |"
        )
    table = "\n".join(lines)
    print(table)
    args.output.mkdir(parents=True, exist_ok=True)
    (args.output / "tuner.md").write_text(table + "\n")
    with (args.output / "tuner.csv").open("w", newline="") as file:
        writer = csv.writer(file)
        writer.writerow(["tuner", "wall_seconds", "best_objective", "seed", "reevaluated_return"])
        for name, seconds, objective, returns in rows:
            for k, value in enumerate(returns):
                writer.writerow([name, f"{seconds:.1f}", objective, FRESH_SEED + k, value])


if __name__ == "__main__":
    main()
