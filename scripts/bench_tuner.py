"""sb3-trust's tuner against RL Zoo's, across tasks; and the choice of sampler and pruner.

``compare`` (the default): for each task (algorithm, env, steps per trial), both tuners run the same number of
trials of the same steps with the same parallel jobs, each with its own defaults otherwise (sb3-trust: the task
search, its default sampler and pruner; RL Zoo: its sampler for the algorithm, TPE, the median pruner), from the
same start: each from its own shipped entry for the env where both ship one (sb3-trust's ``zoo_configs/``, RL
Zoo's ``hyperparams/``; sb3-trust's trial 0 is its entry as ``sb3-trust train --config`` trains it), both from
library defaults where they do not (sb3-trust's ``default`` preset, which for PPO is its constructor defaults, and
an RL Zoo entry naming only the policy). Then each found configuration is trained
again on 5 fresh seeds (never used while tuning) with its own library (sb3-trust's through
``sb3_trust.training``; RL Zoo's with SB3's or sb3-contrib's algorithm, as ``rl_zoo3.train`` builds it) for the
same steps, and evaluated deterministically over 10 episodes on a separate environment. The table gives the mean
over seeds, the 95% bootstrap interval of the difference (sb3-trust minus RL Zoo), the success rate where the env
reports one, and each tuner's wall time.

``ablate``: which change decides a task. sb3-trust's found configuration retrained on the same fresh seeds with
one or more hyperparameters changed (``--variants use_sde=true target_kl=0.01``), or its shipped entry as it is
(``entry``, its trial 0), or RL Zoo's found configuration trained by sb3-trust's algorithm (``rl-zoo``),
beside both found configurations (rows in ``tuner_ablation.csv``).

``search``: small sb3-trust studies under each sampler and pruner, repeated with different seeds, on cheap tasks:
the best objective each study found and its wall time.

Results go to ``scripts/results/tuner.csv`` (``search``: ``tuner_search.csv``), one row per finished unit (a
study, or one re-evaluated seed), written as it finishes; ``--append`` keeps the rows there and skips their units,
so an interrupted run loses at most the unit it was in. The found configs are kept beside the CSV
(``tuner_configs/``, each study's trials beside them as ``*_trials.csv``), so a resumed run re-evaluates them
without tuning again. Markdown tables go to
``tuner.md`` / ``tuner_search.md``.

rl_zoo3 is a benchmark-only dependency (``pip install rl_zoo3 pandas``), and so is Box2D for
LunarLanderContinuous-v3 (``pip install "gymnasium[box2d]"``); nothing in sb3-trust imports them.

    python scripts/bench_tuner.py compare --append                       # the README's table (hours)
    python scripts/bench_tuner.py compare --tiny --output /tmp/bench     # end to end in minutes
    python scripts/bench_tuner.py search --append                        # sampler and pruner
    python scripts/bench_tuner.py ablate --tasks trpo:Pendulum-v1 --variants entry use_sde=true --output docs/tuner
    python scripts/bench_tuner.py table --output docs/tuner              # the tables of the rows so far
    python scripts/bench_tuner.py table --output docs/tuner --write README.md docs/tuning.md   # ... into the docs
"""

from __future__ import annotations

import argparse
import csv
import json
import multiprocessing as mp
import os
import subprocess
import sys
import tempfile
import time
from collections.abc import Iterable, Mapping
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import optuna
import torch as th
import yaml

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _docs import MarkerError, markers, require_markers, write_between_markers
from _machine import cpu_model, git_commit

RESULTS = Path(__file__).parent / "results"
ROOT = Path(__file__).resolve().parent.parent
# fresh seeds for the re-evaluation, far from both tuners' trial seeds (sb3-trust: 0.., RL Zoo: unseeded)
FRESH_SEED = 1_000_000
EVAL_OFFSET = 10_000
ENV = {**os.environ, "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1", "MPLBACKEND": "Agg"}
TUNERS = ("sb3-trust", "rl-zoo")
TABLE_BLOCK = "tuner-table"  # <!-- tuner-table:start --> ... <!-- tuner-table:end --> in README.md, docs/tuning.md


@dataclass(frozen=True)
class Task:
    algo: str
    env_id: str
    n_timesteps: int
    """Steps per trial, and per re-evaluation run."""
    n_trials: int = 10

    @property
    def name(self) -> str:
        return f"{self.algo}:{self.env_id}"


# about 4 hours in all on this 2-core machine (RL Zoo's studies and SB3's re-evaluation runs take most of it)
TASKS = (
    Task("ppo", "Pendulum-v1", 50_000),
    Task("ppo", "CartPole-v1", 50_000),
    Task("trpo", "Pendulum-v1", 50_000),
    Task("trpo", "CartPole-v1", 50_000),
    Task("ppo", "FetchReachDense-v4", 30_000),
    Task("ppo", "Hopper-v5", 100_000),
    Task("ppo", "LunarLanderContinuous-v3", 100_000),
)
TINY_TASKS = (Task("ppo", "Pendulum-v1", 2048, 2), Task("trpo", "CartPole-v1", 2048, 2))
COMPARE_COLUMNS = [
    "kind", "task", "algo", "env_id", "tuner", "start", "n_trials", "n_timesteps", "n_jobs", "n_evaluations",
    "wall_seconds", "best_objective", "n_complete", "n_pruned", "seed", "reevaluated_return", "success_rate",
    "train_seconds", "commit",
]  # fmt: skip
SEARCH_COLUMNS = [
    "env_id", "algo", "sampler", "pruner", "repeat", "n_trials", "n_timesteps", "wall_seconds", "best_objective",
    "n_complete", "n_pruned", "commit",
]  # fmt: skip


# --- CSV rows, written as each unit finishes ----------------------------------------------------------------


class Rows:
    """The CSV of finished units: read back with ``--append``, one row appended (and flushed) per unit."""

    def __init__(self, path: Path, columns: list[str], *, append: bool) -> None:
        self.path, self.columns = path, columns
        self.rows: list[dict[str, str]] = []
        if append and path.exists():
            with path.open(newline="") as file:
                reader = csv.DictReader(file)
                if reader.fieldnames != columns:
                    sys.exit(f"{path} has other columns than this script writes; move it away or drop --append")
                self.rows = list(reader)
        else:
            path.parent.mkdir(parents=True, exist_ok=True)
            with path.open("w", newline="") as file:
                csv.writer(file).writerow(columns)

    def find(self, **key: Any) -> list[dict[str, str]]:
        return [row for row in self.rows if all(row.get(name) == str(value) for name, value in key.items())]

    def add(self, row: Mapping[str, Any]) -> None:
        text = {column: "" if row.get(column) is None else str(row[column]) for column in self.columns}
        with self.path.open("a", newline="") as file:
            csv.writer(file).writerow([text[column] for column in self.columns])
        self.rows.append(text)


def run(command: list[str], *, cwd: Path | None = None) -> float:
    """Run a tuner; its wall time in seconds."""
    start = time.perf_counter()
    result = subprocess.run(command, env=ENV, capture_output=True, text=True, cwd=cwd)
    seconds = time.perf_counter() - start
    if result.returncode != 0:
        sys.exit(f"failed ({result.returncode}): {' '.join(command)}\n{result.stdout[-3000:]}\n{result.stderr[-4000:]}")
    return seconds


def study_counts(study: optuna.Study) -> tuple[int, int]:
    states = [trial.state for trial in study.get_trials(deepcopy=False)]
    return states.count(optuna.trial.TrialState.COMPLETE), states.count(optuna.trial.TrialState.PRUNED)


# --- starting points ----------------------------------------------------------------------------------------


def zoo_entry(algo: str, env_id: str) -> dict[str, Any] | None:
    import rl_zoo3

    entries = yaml.safe_load((Path(rl_zoo3.__file__).parent / "hyperparams" / f"{algo}.yml").read_text())
    return entries.get(env_id)


def sb3_trust_entry(algo: str, env_id: str) -> dict[str, Any] | None:
    entries = yaml.safe_load((ROOT / "zoo_configs" / f"{algo}.yml").read_text())
    return entries.get(env_id)


def both_ship_an_entry(task: Task) -> bool:
    return zoo_entry(task.algo, task.env_id) is not None and sb3_trust_entry(task.algo, task.env_id) is not None


def default_policy(env_id: str) -> str:
    from sb3_trust.training import default_policy as policy_of

    return policy_of(env_id)


# --- tuning -------------------------------------------------------------------------------------------------


def tune_sb3_trust(task: Task, args: argparse.Namespace, folder: Path) -> dict[str, Any]:
    output = folder / "sb3_trust"
    start = ["--config", str(ROOT / "zoo_configs" / f"{task.algo}.yml")] if both_ship_an_entry(task) else []
    command = [
        sys.executable, "-m", "sb3_trust.tuning", "--algo", task.algo, "--env", task.env_id, *start,
        "--n-trials", str(task.n_trials), "--n-timesteps", str(task.n_timesteps),
        "--n-evaluations", str(args.n_evaluations), "--n-eval-episodes", str(args.eval_episodes),
        "--n-jobs", str(args.n_jobs), "--output", str(output), "--study-name", "bench", "--no-progress-bar",
        "--device", "cpu",
    ]  # fmt: skip
    seconds = run(command)
    study = optuna.load_study(
        study_name="bench",
        storage=optuna.storages.JournalStorage(
            optuna.storages.journal.JournalFileBackend(str(output / "study.journal"))
        ),
    )
    complete, pruned = study_counts(study)
    return {
        "wall_seconds": seconds,
        "best_objective": study.best_value,
        "n_complete": complete,
        "n_pruned": pruned,
        "config": (output / "best.yml").read_text(),
        "trials": study.trials_dataframe().to_csv(index=False),
    }


def tune_rl_zoo(task: Task, args: argparse.Namespace, folder: Path) -> dict[str, Any]:
    from rl_zoo3.hyperparams_opt import HYPERPARAMS_CONVERTER

    storage = f"sqlite:///{folder / 'rl_zoo.db'}"
    entry = zoo_entry(task.algo, task.env_id) if both_ship_an_entry(task) else None
    if entry is None:  # library defaults: an entry that names only the policy
        entry = {"policy": default_policy(task.env_id), "n_timesteps": task.n_timesteps}
    conf = folder / "rl_zoo_entry.yml"
    conf.write_text(yaml.safe_dump({task.env_id: entry}))
    command = [
        sys.executable, "-m", "rl_zoo3.train", "--algo", task.algo, "--env", task.env_id, "-optimize",
        "--conf-file", str(conf), "--n-trials", str(task.n_trials), "--n-timesteps", str(task.n_timesteps),
        "--n-evaluations", str(args.n_evaluations), "--eval-episodes", str(args.eval_episodes),
        "--n-jobs", str(args.n_jobs), "--sampler", "tpe", "--pruner", "median", "--storage", storage,
        "--study-name", "bench", "-f", str(folder / "rl_zoo_logs"), "--device", "cpu", "--seed", "0",
        "--gym-packages", "gymnasium_robotics", "--vec-env", "dummy",
    ]  # fmt: skip
    seconds = run(command, cwd=folder)
    study = optuna.load_study(study_name="bench", storage=storage)
    complete, pruned = study_counts(study)
    hyperparameters = HYPERPARAMS_CONVERTER[task.algo](study.best_trial.params)
    return {
        "wall_seconds": seconds,
        "best_objective": study.best_value,
        "n_complete": complete,
        "n_pruned": pruned,
        "config": json.dumps({"entry": entry, "found": _jsonable(hyperparameters)}),
        "trials": study.trials_dataframe().to_csv(index=False),
    }


def _jsonable(hyperparameters: Mapping[str, Any]) -> dict[str, Any]:
    """RL Zoo's found hyperparameters with its classes by name (``nn.ReLU`` -> ``"nn.ReLU"``)."""

    def plain(value: Any) -> Any:
        if isinstance(value, Mapping):
            return {key: plain(item) for key, item in value.items()}
        if isinstance(value, list | tuple):
            return [plain(item) for item in value]
        if isinstance(value, type):
            return f"nn.{value.__name__}"
        return value

    return plain(hyperparameters)


# --- re-evaluation ------------------------------------------------------------------------------------------


def _one_thread() -> None:
    """A re-evaluation process: one torch thread and one BLAS thread, as the tuners' own workers."""
    from threadpoolctl import threadpool_limits

    th.set_num_threads(1)
    threadpool_limits(limits=1, user_api="blas")


def evaluate(model: Any, env: Any, n_episodes: int) -> tuple[float, float | None]:
    from sb3_trust.training import evaluate as evaluate_model

    result = evaluate_model(model, env, n_episodes=n_episodes, deterministic=True)
    return result.mean_reward, result.success_rate


def reevaluate_sb3_trust(task: Task, config: str, seed: int, episodes: int) -> tuple[float, float | None, float]:
    from sb3_trust.training import build_model, make_env, resolve_run_config

    with tempfile.TemporaryDirectory() as scratch:
        path = Path(scratch) / "best.yml"
        path.write_text(config)
        run_config = resolve_run_config(
            algo=task.algo, env_id=task.env_id, config_path=path, seed=seed, n_timesteps=task.n_timesteps
        )
    model = build_model(run_config, device="cpu")
    start = time.perf_counter()
    model.learn(task.n_timesteps)
    seconds = time.perf_counter() - start
    eval_env = make_env(
        task.env_id, seed=seed + EVAL_OFFSET, wrappers=run_config.env_wrappers, env_kwargs=run_config.env_kwargs
    )
    mean, success = evaluate(model, eval_env, episodes)
    eval_env.close()
    model.get_env().close()  # type: ignore[union-attr]
    return mean, success, seconds


def reevaluate_rl_zoo(task: Task, config: str, seed: int, episodes: int) -> tuple[float, float | None, float]:
    """RL Zoo's found config on top of its entry, trained with SB3's (or sb3-contrib's) algorithm as RL Zoo
    builds it: its ``n_envs``, ``normalize`` as a ``VecNormalize``, ``lin_<value>`` schedules."""
    import rl_zoo3  # noqa: F401 - registers its wrappers
    from sb3_contrib import TRPO
    from stable_baselines3 import A2C, PPO
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import VecNormalize

    import sb3_trust  # noqa: F401 - registers gymnasium-robotics
    from sb3_trust.config import linear_schedule, parse_policy_kwargs

    data = json.loads(config)
    entry, found = dict(data["entry"]), data["found"]
    n_envs = int(entry.pop("n_envs", 1))
    normalize = entry.pop("normalize", False)
    policy = entry.pop("policy", "MlpPolicy")
    for key in ("n_timesteps", "env_wrapper"):
        entry.pop(key, None)
    kwargs = {**entry, **found}
    for key, value in list(kwargs.items()):
        if isinstance(value, str) and value.startswith("lin_"):
            kwargs[key] = linear_schedule(float(value[4:]))
    if "policy_kwargs" in kwargs:
        kwargs["policy_kwargs"] = parse_policy_kwargs(kwargs["policy_kwargs"])
    env = make_vec_env(task.env_id, n_envs=n_envs, seed=seed)
    eval_env = make_vec_env(task.env_id, seed=seed + EVAL_OFFSET)
    if normalize:
        options = normalize if isinstance(normalize, dict) else {}
        env = VecNormalize(env, **options)
        eval_env = VecNormalize(eval_env, training=False, norm_reward=False)
    algorithm = {"ppo": PPO, "trpo": TRPO, "a2c": A2C}[task.algo]
    model = algorithm(policy, env, seed=seed, device="cpu", **kwargs)
    start = time.perf_counter()
    model.learn(task.n_timesteps)
    seconds = time.perf_counter() - start
    if normalize:
        eval_env.obs_rms = env.obs_rms  # type: ignore[attr-defined]
    mean, success = evaluate(model, eval_env, episodes)
    env.close()
    eval_env.close()
    return mean, success, seconds


def run_parallel(
    jobs: Mapping[Any, tuple[Any, Task, str, int]], n_jobs: int, episodes: int
) -> Iterable[tuple[Any, tuple[float, float | None, float]]]:
    """Run re-evaluations ``key: (function, task, config, seed)`` in ``n_jobs`` single-threaded processes;
    ``(key, result)`` as each finishes."""
    with ProcessPoolExecutor(n_jobs, mp_context=mp.get_context("spawn"), initializer=_one_thread) as pool:
        futures = {
            pool.submit(function, task, config, seed, episodes): key
            for key, (function, task, config, seed) in jobs.items()
        }
        for future in as_completed(futures):
            yield futures[future], future.result()


def bootstrap_difference(a: list[float], b: list[float], *, n: int = 10_000, seed: int = 0) -> tuple[float, float]:
    """95% percentile bootstrap interval of ``mean(a) - mean(b)``, the seeds of each side resampled."""
    rng = np.random.default_rng(seed)
    x, y = np.asarray(a), np.asarray(b)
    diffs = rng.choice(x, (n, len(x))).mean(axis=1) - rng.choice(y, (n, len(y))).mean(axis=1)
    low, high = np.percentile(diffs, [2.5, 97.5])
    return float(low), float(high)


def compare(args: argparse.Namespace) -> None:
    tasks = [task for task in TASKS if not args.tasks or task.name in args.tasks]
    if args.tiny:  # the same code paths at 2 trials of 2048 steps
        tasks = [Task(t.algo, t.env_id, 2048, 2) for t in tasks] if args.tasks else list(TINY_TASKS)
    rows = Rows(args.output / "tuner.csv", COMPARE_COLUMNS, append=args.append)
    configs = args.output / "tuner_configs"
    configs.mkdir(parents=True, exist_ok=True)
    commit = os.environ.get("SB3_TRUST_BENCH_COMMIT") or git_commit()  # a snapshot outside git names its commit
    seeds = [FRESH_SEED + k for k in range(args.seeds)]
    for task in tasks:
        start = "shipped entries" if both_ship_an_entry(task) else "library defaults"
        common = {"task": task.name, "algo": task.algo, "env_id": task.env_id, "start": start}
        budget = {"n_trials": task.n_trials, "n_timesteps": task.n_timesteps, "n_jobs": args.n_jobs}
        for tuner in args.tuners:
            config_file = configs / f"{task.algo}_{task.env_id}_{tuner}.txt"
            if not rows.find(kind="tune", task=task.name, tuner=tuner, **budget) or not config_file.exists():
                with tempfile.TemporaryDirectory() as scratch:
                    tune = tune_sb3_trust if tuner == "sb3-trust" else tune_rl_zoo
                    found = tune(task, args, Path(scratch))
                config_file.write_text(found.pop("config"))
                # every trial's parameters and value, for reading why a study found what it found
                config_file.with_name(f"{config_file.stem}_trials.csv").write_text(found.pop("trials"))
                rows.add(
                    {**common, **budget, **found, "kind": "tune", "tuner": tuner,
                     "n_evaluations": args.n_evaluations, "commit": commit}
                )  # fmt: skip
                print(f"{task.name} {tuner}: tuned in {found['wall_seconds']:.0f} s", flush=True)
        # the re-evaluations are single-threaded runs: both tuners' at once, --n-jobs at a time
        units = [
            (tuner, seed, (configs / f"{task.algo}_{task.env_id}_{tuner}.txt").read_text())
            for tuner in args.tuners
            for seed in seeds
            if not rows.find(kind="reevaluation", task=task.name, tuner=tuner, seed=seed, **budget)
        ]
        jobs = {
            (tuner, seed): (reevaluate_sb3_trust if tuner == "sb3-trust" else reevaluate_rl_zoo, task, config, seed)
            for tuner, seed, config in units
        }
        for (tuner, seed), (mean, success, seconds) in run_parallel(jobs, args.n_jobs, args.episodes):
            rows.add(
                {**common, **budget, "kind": "reevaluation", "tuner": tuner, "seed": seed,
                 "reevaluated_return": mean, "success_rate": success, "train_seconds": seconds, "commit": commit}
            )  # fmt: skip
            print(f"{task.name} {tuner} seed {seed}: {mean:.1f}", flush=True)
    table = compare_table(rows.rows, tasks)
    print(table)
    (args.output / "tuner.md").write_text(table + "\n")


def compare_table(rows: list[dict[str, str]], order: Iterable[Task]) -> str:
    lines = [
        f"commit {', '.join(dict.fromkeys(row['commit'] for row in rows)) or '?'}, {cpu_model()}",
        "",
        "| task | start | trials x steps | sb3-trust: re-evaluated (mean) | RL Zoo: re-evaluated (mean) | "
        "difference, 95% interval | success rate (sb3-trust / RL Zoo) | wall time, s (sb3-trust / RL Zoo) | "
        "best objective while tuning (sb3-trust / RL Zoo) |",
        "| --- | --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: |",
    ]
    for task in order:
        name = task.name
        tunes = {row["tuner"]: row for row in rows if row["kind"] == "tune" and row["task"] == name}
        returns = {
            tuner: [float(row["reevaluated_return"]) for row in rows
                    if row["kind"] == "reevaluation" and row["task"] == name and row["tuner"] == tuner]
            for tuner in TUNERS
        }  # fmt: skip
        successes = {
            tuner: [float(row["success_rate"]) for row in rows
                    if row["kind"] == "reevaluation" and row["task"] == name and row["tuner"] == tuner
                    and row["success_rate"]]
            for tuner in TUNERS
        }  # fmt: skip
        if not tunes:
            start = "shipped entries" if both_ship_an_entry(task) else "library defaults"
            budget = f"{task.n_trials} x {task.n_timesteps:,}"
            lines.append(f"| {name} | {start} | {budget} | pending | pending | pending | | pending | pending |")
            continue
        any_tune = next(iter(tunes.values()))
        budget = f"{any_tune['n_trials']} x {int(any_tune['n_timesteps']):,}"
        means = [f"{np.mean(returns[t]):.1f} ({len(returns[t])} seeds)" if returns[t] else "pending" for t in TUNERS]
        if returns["sb3-trust"] and returns["rl-zoo"] and len(returns["sb3-trust"]) > 1 and len(returns["rl-zoo"]) > 1:
            low, high = bootstrap_difference(returns["sb3-trust"], returns["rl-zoo"])
            difference = f"{np.mean(returns['sb3-trust']) - np.mean(returns['rl-zoo']):+.1f} [{low:+.1f}, {high:+.1f}]"
        else:
            difference = "pending"
        success = " / ".join(f"{np.mean(successes[t]):.2f}" if successes[t] else "-" for t in TUNERS)
        walls = " / ".join(f"{float(tunes[t]['wall_seconds']):.0f}" if t in tunes else "pending" for t in TUNERS)
        objectives = " / ".join(f"{float(tunes[t]['best_objective']):.1f}" if t in tunes else "pending" for t in TUNERS)
        lines.append(
            f"| {name} | {any_tune['start']} | {budget} | {means[0]} | {means[1]} | {difference} | {success} | "
            f"{walls} | {objectives} |"
        )
    return "\n".join(lines)


# --- ablation: which change decides a task -------------------------------------------------------------------

ABLATION_COLUMNS = [
    "task", "variant", "n_timesteps", "seed", "reevaluated_return", "success_rate", "train_seconds", "commit",
]  # fmt: skip


def ablation_config(task: Task, found: str, variant: str, folder: Path) -> str:
    """The config text a variant trains: ``entry`` is sb3-trust's shipped entry for the env (its trial 0),
    ``rl-zoo`` RL Zoo's found configuration trained by sb3-trust's algorithm; otherwise
    ``KEY=VALUE[,KEY=VALUE...]`` (YAML values) changes sb3-trust's found configuration."""
    from sb3_trust.config import format_python_literal, parse_policy_kwargs

    if variant == "rl-zoo":  # RL Zoo's found configuration, on top of its entry, trained by sb3-trust
        found_file = Path(folder) / f"{task.algo}_{task.env_id}_rl-zoo.txt"
        if not found_file.exists():
            sys.exit(f"ablate: no {found_file}: run compare for {task.name} first")
        data = json.loads(found_file.read_text())
        entry = {**data["entry"], **data["found"]}
        if "policy_kwargs" in entry:  # RL Zoo's mapping as the zoo's "dict(...)" string sb3-trust's configs hold
            entry["policy_kwargs"] = format_python_literal(parse_policy_kwargs(entry["policy_kwargs"]))
        return yaml.safe_dump({task.env_id: entry}, sort_keys=False)
    if variant == "entry":
        path = ROOT / "zoo_configs" / f"{task.algo}.yml"
        if task.env_id not in (yaml.safe_load(path.read_text()) or {}):
            sys.exit(f"ablate: {path.name} ships no entry for {task.env_id}; variants are KEY=VALUE,... there")
        return path.read_text()
    data = yaml.safe_load(found)
    entry = data[task.env_id]
    for pair in variant.split(","):
        key, sep, value = pair.partition("=")
        if not sep or key.strip() not in entry:
            sys.exit(
                f"ablate: variant {pair!r} must be KEY=VALUE with a KEY of the found config "
                f"({', '.join(sorted(entry))}), or 'entry' or 'rl-zoo'"
            )
        entry[key.strip()] = yaml.safe_load(value)
    return yaml.safe_dump(data, sort_keys=False)


def ablate(args: argparse.Namespace) -> None:
    if not args.tasks or not args.variants:
        sys.exit("ablate: name the task (--tasks ALGO:ENV, one or more) and --variants (entry or KEY=VALUE,...)")
    known = {task.name: task for task in TASKS}
    unknown = [name for name in args.tasks if name not in known]
    if unknown:
        sys.exit(f"ablate: unknown task {', '.join(unknown)}; the tasks are {', '.join(known)}")
    rows = Rows(args.output / "tuner_ablation.csv", ABLATION_COLUMNS, append=args.append)
    commit = os.environ.get("SB3_TRUST_BENCH_COMMIT") or git_commit()
    seeds = [FRESH_SEED + k for k in range(args.seeds)]  # the compare's re-evaluation seeds
    for name in args.tasks:
        task = known[name]
        found_file = args.output / "tuner_configs" / f"{task.algo}_{task.env_id}_sb3-trust.txt"
        if not found_file.exists():
            sys.exit(f"ablate: no {found_file}: run compare for {name} first")
        configs = {variant: ablation_config(task, found_file.read_text(), variant, found_file.parent)
                   for variant in args.variants}  # fmt: skip
        jobs = {
            (variant, seed): (reevaluate_sb3_trust, task, config, seed)
            for variant, config in configs.items()
            for seed in seeds
            if not rows.find(task=name, variant=variant, n_timesteps=task.n_timesteps, seed=seed)
        }
        for (variant, seed), (mean, success, seconds) in run_parallel(jobs, args.n_jobs, args.episodes):
            rows.add(
                {"task": name, "variant": variant, "n_timesteps": task.n_timesteps, "seed": seed,
                 "reevaluated_return": mean, "success_rate": success, "train_seconds": seconds, "commit": commit}
            )  # fmt: skip
            print(f"{name} {variant} seed {seed}: {mean:.1f}", flush=True)
    compare_rows = args.output / "tuner.csv"
    reference = Rows(compare_rows, COMPARE_COLUMNS, append=True).rows if compare_rows.exists() else []
    table = ablation_table(rows.rows, reference)
    print(table)
    (args.output / "tuner_ablation.md").write_text(table + "\n")


def ablation_table(rows: list[dict[str, str]], reference: list[dict[str, str]]) -> str:
    """Each variant's mean over seeds beside the compare's two found configurations on the same seeds."""
    lines = [
        "| task | variant | re-evaluated (mean) | minus sb3-trust's found config, 95% interval | "
        "minus RL Zoo's found config, 95% interval | seeds |",
        "| --- | --- | ---: | ---: | ---: | ---: |",
    ]
    for name in dict.fromkeys(row["task"] for row in rows):
        found = {
            tuner: [float(row["reevaluated_return"]) for row in reference
                    if row["kind"] == "reevaluation" and row["task"] == name and row["tuner"] == tuner]
            for tuner in TUNERS
        }  # fmt: skip
        if found["sb3-trust"]:
            lines.append(f"| {name} | sb3-trust's found config | {np.mean(found['sb3-trust']):.1f} | | | "
                         f"{len(found['sb3-trust'])} |")  # fmt: skip
        for variant in dict.fromkeys(row["variant"] for row in rows if row["task"] == name):
            values = [
                float(row["reevaluated_return"]) for row in rows if row["task"] == name and row["variant"] == variant
            ]
            cells = []
            for tuner in TUNERS:
                if len(values) > 1 and len(found[tuner]) > 1:
                    low, high = bootstrap_difference(values, found[tuner])
                    cells.append(f"{np.mean(values) - np.mean(found[tuner]):+.1f} [{low:+.1f}, {high:+.1f}]")
                else:
                    cells.append("-")
            lines.append(f"| {name} | {variant} | {np.mean(values):.1f} | {cells[0]} | {cells[1]} | {len(values)} |")
    return "\n".join(lines)


# --- sampler and pruner -------------------------------------------------------------------------------------

SEARCH_TASKS = (Task("ppo", "Pendulum-v1", 12_000, 12), Task("ppo", "CartPole-v1", 8_000, 12))
SEARCH_SETTINGS = (
    ("tpe", "median"),
    ("multivariate-tpe", "median"),
    ("random", "median"),
    ("multivariate-tpe", "halving"),
    ("multivariate-tpe", "hyperband"),
    ("multivariate-tpe", "none"),
)


def search(args: argparse.Namespace) -> None:
    rows = Rows(args.output / "tuner_search.csv", SEARCH_COLUMNS, append=args.append)
    commit = os.environ.get("SB3_TRUST_BENCH_COMMIT") or git_commit()
    for repeat in range(args.first_repeat, args.repeats):
        for task in SEARCH_TASKS:
            for sampler, pruner in SEARCH_SETTINGS:
                key = {"env_id": task.env_id, "sampler": sampler, "pruner": pruner, "repeat": repeat}
                if rows.find(**key, n_trials=task.n_trials, n_timesteps=task.n_timesteps):
                    continue
                with tempfile.TemporaryDirectory() as scratch:
                    output = Path(scratch) / "study"
                    command = [
                        sys.executable, "-m", "sb3_trust.tuning", "--algo", task.algo, "--env", task.env_id,
                        "--config", str(ROOT / "zoo_configs" / f"{task.algo}.yml"),
                        "--n-trials", str(task.n_trials), "--n-timesteps", str(task.n_timesteps),
                        "--n-evaluations", "4", "--n-eval-episodes", "3", "--n-jobs", str(args.n_jobs),
                        "--sampler", sampler, "--pruner", pruner, "--seed", str(1000 * (repeat + 1)),
                        "--output", str(output), "--study-name", "s", "--no-progress-bar", "--device", "cpu",
                    ]  # fmt: skip
                    seconds = run(command)
                    study = optuna.load_study(
                        study_name="s",
                        storage=optuna.storages.JournalStorage(
                            optuna.storages.journal.JournalFileBackend(str(output / "study.journal"))
                        ),
                    )
                    complete, pruned = study_counts(study)
                    rows.add(
                        {**key, "algo": task.algo, "n_trials": task.n_trials, "n_timesteps": task.n_timesteps,
                         "wall_seconds": seconds, "best_objective": study.best_value, "n_complete": complete,
                         "n_pruned": pruned, "commit": commit}
                    )  # fmt: skip
                    print(f"{task.env_id} {sampler}/{pruner} #{repeat}: {study.best_value:.1f} in {seconds:.0f} s")
    table = search_table(rows.rows)
    print(table)
    (args.output / "tuner_search.md").write_text(table + "\n")


def search_table(rows: list[dict[str, str]]) -> str:
    envs = sorted({row["env_id"] for row in rows})
    lines = [
        "| sampler | pruner | "
        + " | ".join(f"{env}: best objective (mean, min..max)" for env in envs)
        + " | wall time, s (mean over studies) | pruned trials (mean) |",
        "| --- | --- | " + " | ".join("---:" for _ in envs) + " | ---: | ---: |",
    ]
    for sampler, pruner in SEARCH_SETTINGS:
        mine = [row for row in rows if row["sampler"] == sampler and row["pruner"] == pruner]
        if not mine:
            continue
        cells = []
        for env in envs:
            values = [float(row["best_objective"]) for row in mine if row["env_id"] == env]
            cells.append(
                f"{np.mean(values):.1f} ({min(values):.1f}..{max(values):.1f}, n={len(values)})" if values else ""
            )
        wall = np.mean([float(row["wall_seconds"]) for row in mine])
        pruned = np.mean([float(row["n_pruned"]) for row in mine])
        lines.append(f"| {sampler} | {pruner} | " + " | ".join(cells) + f" | {wall:.0f} | {pruned:.1f} |")
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument(
        "mode",
        nargs="?",
        default="compare",
        choices=["compare", "search", "ablate", "table"],
        help="table: print from the CSVs",
    )
    parser.add_argument("--tasks", nargs="+", metavar="ALGO:ENV", help="compare (or ablate) only these tasks")
    parser.add_argument(
        "--variants",
        nargs="+",
        metavar="VARIANT",
        help="ablate: 'entry' (the shipped entry), 'rl-zoo' (RL Zoo's found config, trained by sb3-trust) or "
        "KEY=VALUE[,KEY=VALUE...] changes of sb3-trust's found config",
    )
    parser.add_argument(
        "--tiny", action="store_true", help="compare: 2 trials of 2048 steps, 2 seeds (of --tasks, or of 2 tasks)"
    )
    parser.add_argument("--n-evaluations", type=int, default=5, help="evaluations per trial (both tuners)")
    parser.add_argument("--eval-episodes", type=int, default=5, help="episodes per evaluation while tuning")
    parser.add_argument(
        "--tuners",
        nargs="+",
        choices=TUNERS,
        default=list(TUNERS),
        help="compare: run only these tuners' units (the table pairs them from the CSV, so the other's can run later)",
    )
    parser.add_argument("--n-jobs", type=int, default=2, help="sb3-trust: processes; RL Zoo: threads")
    parser.add_argument("--seeds", type=int, default=5, help="fresh seeds the found configs are retrained with")
    parser.add_argument("--episodes", type=int, default=10, help="deterministic episodes per re-evaluation")
    parser.add_argument("--repeats", type=int, default=2, help="search: studies per sampler and pruner and task")
    parser.add_argument("--first-repeat", type=int, default=0, help="search: start at this repeat")
    parser.add_argument("--output", type=Path, default=RESULTS)
    parser.add_argument("--append", action="store_true", help="keep the CSV's rows and skip their units")
    parser.add_argument(
        "--write", nargs="+", type=Path, metavar="FILE",
        help="table: also write the compare table between {} and {} in each FILE".format(*markers(TABLE_BLOCK)),
    )  # fmt: skip
    args = parser.parse_args()
    if args.tiny:
        args.seeds = min(args.seeds, 2)
        args.n_evaluations = 2
        args.eval_episodes = 2
        args.episodes = 2
    th.set_num_threads(1)
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    if args.mode == "table":
        tables(args)
    elif args.mode == "compare":
        compare(args)
    elif args.mode == "ablate":
        ablate(args)
    else:
        search(args)


def tables(args: argparse.Namespace) -> None:
    """The markdown tables of the rows finished so far (a run still going, or interrupted)."""
    for name, columns, make in (
        ("tuner.csv", COMPARE_COLUMNS, lambda rows: compare_table(rows, TASKS)),
        ("tuner_search.csv", SEARCH_COLUMNS, search_table),
    ):
        path = args.output / name
        if path.exists():
            print(make(Rows(path, columns, append=True).rows), end="\n\n")
    compare_rows = args.output / "tuner.csv"
    if args.write and not compare_rows.exists():
        sys.exit(f"--write: no {compare_rows} to make the table from")
    try:
        for target in args.write or ():  # every target checked before any is written
            require_markers(target, TABLE_BLOCK)
        for target in args.write or ():
            table = compare_table(Rows(compare_rows, COMPARE_COLUMNS, append=True).rows, TASKS)
            write_between_markers(target, TABLE_BLOCK, table)
            print(f"wrote the table into {target}")
    except MarkerError as error:
        sys.exit(f"--write: {error}")


if __name__ == "__main__":
    main()
