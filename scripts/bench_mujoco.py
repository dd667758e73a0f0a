"""The 1M-step benchmark: sb3-trust's shipped entries beside RL Zoo's own hyperparameters, 5 seeds each.

For TRPO and PPO on HalfCheetah-v5, Hopper-v5, Walker2d-v5 and Ant-v5 it trains two entries on the same seeds:

- ``sb3-trust``: the env's entry in ``zoo_configs/<algo>.yml``, resolved by ``sb3_trust.training`` (the path of
  ``sb3-trust train --config``);
- ``rl-zoo``: RL Zoo's tuned entry for the v4 env (the installed ``rl_zoo3``'s ``hyperparams/<algo>.yml``),
  trained by sb3-trust's algorithm set up to compute the reference's update (see :func:`rl_zoo_entry`).

Each run is a fresh process (``torch.set_num_threads(1)``) that evaluates its policy deterministically on a
separate environment at fixed step intervals and appends every evaluation to the CSV as it happens, with the
training clocks (wall and CPU, evaluations excluded), the load average, the commit and the configuration's
hash. ``--append`` resumes: finished runs are skipped, unfinished ones restart. ``--report-only`` rebuilds the
markdown report and the learning-curve PNGs from the CSV. Manipulation envs (FetchReach-v4, FetchPushDense-v4,
FetchPush-v4: success rate) run the sb3-trust entry (RL Zoo has no on-policy entry for them) beside
``never-moves``: zero actions, no training, evaluated at the sb3-trust entry's evaluation steps on the same
episodes, which shows the success rate reached without learning anything.

``python scripts/bench_mujoco.py --help`` gives the settings; the report's "Method" section the rules.
"""

from __future__ import annotations

import argparse
import contextlib
import csv
import ctypes
import fcntl
import hashlib
import inspect
import json
import math
import multiprocessing
import os
import shlex
import signal
import sys
import tempfile
import time
import traceback
from collections import Counter, defaultdict
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass, replace
from datetime import datetime, timezone
from pathlib import Path
from typing import Any

import numpy as np
import yaml
from _docs import MarkerError, markers, require_markers, write_between_markers  # scripts/, beside this script
from _machine import cpu_model, git_commit
from bench_learning import bootstrap_interval, fmt

ROOT = Path(__file__).resolve().parent.parent
DEFAULT_CSV = ROOT / "docs" / "benchmark.csv"
TABLE_BLOCK = "benchmark-table"  # <!-- benchmark-table:start --> ... <!-- benchmark-table:end --> (--write)
ALGOS = ["trpo", "ppo"]
# never-moves: zero actions, no training, on the manipulation envs' evaluation episodes: the success rate a policy
# reaches without touching anything (the object can start within the goal's tolerance), for reading the others
NEVER_MOVES = "never-moves"
ENTRIES = ["sb3-trust", "rl-zoo", NEVER_MOVES]
MUJOCO_ENVS = ["HalfCheetah-v5", "Hopper-v5", "Walker2d-v5", "Ant-v5"]
MANIPULATION_ENVS = ["FetchReach-v4", "FetchPushDense-v4", "FetchPush-v4"]
# RL Zoo's tuned entries are for the v4 envs (no on-policy entry for the Fetch tasks)
RL_ZOO_IDS = {env_id: env_id.replace("-v5", "-v4") for env_id in MUJOCO_ENVS}


def entry_applies(entry: str, env_id: str) -> bool:
    """RL Zoo's hyperparameters exist for the MuJoCo envs only; the never-moves reference is for manipulation."""
    if entry == "rl-zoo":
        return env_id in RL_ZOO_IDS
    if entry == NEVER_MOVES:
        return env_id in MANIPULATION_ENVS
    return True


# Benchmark seeds never overlap tuning seeds. A study's trial n trains seeds base + n * n_seeds + k
# (sb3_trust.tuning.objective.trial_seeds; base 0 unless --seed), its envs seed .. seed + n_envs - 1 and its
# evaluation env seed + EVAL_SEED_OFFSET. Benchmark seeds from 1,000,000 are clear of every seed of any study
# with base + n_trials * n_seeds + n_envs + 10,000 <= 1,000,000 (hundreds of thousands of trial seeds).
SEED_FLOOR = 1_000_000
BENCHMARK_SEEDS = [SEED_FLOOR + k for k in range(5)]
DEFAULT_BUDGET = 1_000_000
DEFAULT_EVAL_FREQ = 50_000
DEFAULT_EVAL_EPISODES = 10
THRESHOLDS = {env_id: 3000.0 for env_id in MUJOCO_ENVS}

# Published 1M-step results (MuJoCo v3 envs).
# RL Zoo benchmark.md ("Performance of trained agents"): one seed per entry, deterministic evaluation.
RL_ZOO_PUBLISHED = {
    ("trpo", "HalfCheetah-v5"): 1785.5,
    ("trpo", "Hopper-v5"): 3618.4,
    ("trpo", "Walker2d-v5"): 4933.1,
    ("trpo", "Ant-v5"): 4982.3,
    ("ppo", "HalfCheetah-v5"): 5819.1,
    ("ppo", "Hopper-v5"): 2410.4,
    ("ppo", "Walker2d-v5"): 3478.8,
    ("ppo", "Ant-v5"): 1327.2,
}
# sb3-contrib's TRPO documentation (Results): mean over 3 seeds
SB3_CONTRIB_TRPO_PUBLISHED = {"HalfCheetah-v5": 1803.0, "Hopper-v5": 3372.0, "Walker2d-v5": 4502.0, "Ant-v5": 3554.0}
# the goal: the best published on-policy result per env
BEST_PUBLISHED = {
    "HalfCheetah-v5": (5819.0, "PPO"),
    "Hopper-v5": (3618.0, "TRPO"),
    "Walker2d-v5": (4933.0, "TRPO"),
    "Ant-v5": (4982.0, "TRPO"),
}

CSV_FIELDS = [
    "env",
    "algo",
    "entry",
    "seed",
    "budget",  # the run's n_timesteps
    "step",  # num_timesteps at this evaluation
    "final",  # 1 on the evaluation after training ended
    "mean_return",
    "std_return",
    "success_rate",  # empty where the env reports no is_success
    "n_eval_episodes",
    "eval_freq",
    "train_wall_s",  # wall seconds inside learn() so far, evaluations excluded
    "train_cpu_s",  # CPU seconds of the run's process over the same spans
    "load1",  # the machine's 1-minute load average at this evaluation
    "commit",
    "config",  # hash of the resolved configuration (its text: <csv stem>_configs.yml)
    "machine_steps_per_s",  # the machine's speed when the run started (machine_speed); empty in rows before it
    "cpu",  # the CPU model the run trained on (/proc/cpuinfo); empty in rows before it
]
# the columns of older CSVs (before machine_steps_per_s; before cpu): upgraded in place, the new columns empty
LEGACY_CSV_LAYOUTS = (CSV_FIELDS[:-2], CSV_FIELDS[:-1])
# The machines differ: the same MuJoCo env has stepped 2.4x slower in one session than in another. Each run
# measures this fixed workload in its own process first, so that its clocks can be read against its machine.
SPEED_ENV = "HalfCheetah-v5"
SPEED_STEPS = 4000

# exit codes of a run's process besides 0 and 1
EXIT_BAD_INPUT = 2
EXIT_CLAIMED = 3  # another process is running this run
EXIT_CONFLICT = 4  # the CSV holds runs of this entry with another configuration


class BenchmarkError(Exception):
    """Bad input or a CSV this benchmark cannot continue; the message is one line."""


# --- entries ------------------------------------------------------------------------------------------------


def reference_class(algo: str) -> type:
    import sb3_contrib
    import stable_baselines3

    return {"trpo": sb3_contrib.TRPO, "ppo": stable_baselines3.PPO}[algo]


def reference_defaults(algo: str) -> dict[str, Any]:
    """The reference's (sb3-contrib's TRPO, SB3's PPO) default of every argument sb3-trust's algorithm shares
    with it, plus sb3-trust's own arguments pinned to the reference's behaviour: an RL Zoo entry leaves these
    out meaning the reference's defaults, which are not all sb3-trust's (SB3's PPO has ent_coef 0.0, sb3-trust's
    0.01)."""
    from sb3_trust.config import hyperparameter_names
    from sb3_trust.training import ALGORITHMS

    ours = set(hyperparameter_names(ALGORITHMS[algo])) - {"policy_kwargs"}
    defaults: dict[str, Any] = {}
    for name, parameter in inspect.signature(reference_class(algo)).parameters.items():
        if name not in ours:
            continue
        if not (parameter.default is None or isinstance(parameter.default, bool | int | float | str)):
            raise BenchmarkError(f"{reference_class(algo).__name__}'s default of {name} is not a plain value")
        defaults[name] = parameter.default
    if algo == "trpo":
        defaults.update(
            ent_coef=0.0,  # sb3-contrib's TRPO has no entropy term
            kl_action_reduction="mean",  # sb3-contrib bounds the KL averaged over action dimensions
        )
    else:
        defaults.update(desired_kl=None, critic_learning_rate=None)  # SB3: one learning rate, no adaptive schedule
    return defaults


def rl_zoo_hyperparams(algo: str) -> tuple[dict[str, Any], Path, str]:
    """rl_zoo3's hyperparameter file for ``algo`` (anchors and merges resolved), its path and rl_zoo3's version."""
    try:
        import rl_zoo3
    except ImportError as error:
        raise BenchmarkError("the rl-zoo entries need rl_zoo3 (pip install 'sb3-trust[dev]')") from error
    path = Path(rl_zoo3.__file__).parent / "hyperparams" / f"{algo}.yml"
    return yaml.safe_load(path.read_text(encoding="utf-8")), path, getattr(rl_zoo3, "__version__", "unknown")


def rl_zoo_entry(algo: str, env_id: str) -> tuple[dict[str, Any], dict[str, Any], str]:
    """RL Zoo's tuned entry for ``env_id``'s v4 env, as a zoo entry for sb3-trust that computes the reference's
    update:

    - every argument the entry leaves out at the reference's default (:func:`reference_defaults`);
    - ``net_arch`` pi/vf [64, 64], SB3's default, where the entry's ``policy_kwargs`` name none (sb3-trust's
      default network is the specification's 256-256);
    - PPO's ``normalize_advantage: true`` as ``"minibatch"``, SB3's scope (sb3-trust's ``True`` is the rollout);
    - ``normalize`` as sb3-trust's in-model normalization (sb3_trust.config.parse_normalize), ``n_envs`` and
      ``policy_kwargs`` (parsed without ``eval`` by sb3_trust.config.parse_policy_kwargs) as the entry says.

    :return: the zoo entry, RL Zoo's own entry (merges resolved) and a description of the source
    """
    from sb3_trust.config import format_python_literal, parse_policy_kwargs

    zoo_id = RL_ZOO_IDS.get(env_id)
    zoo, path, version = rl_zoo_hyperparams(algo)
    if zoo_id is None or zoo_id not in zoo:
        raise BenchmarkError(f"RL Zoo has no {algo} entry for {env_id} (rl_zoo3 {version}, {path.name})")
    original = dict(zoo[zoo_id])
    entry = {**reference_defaults(algo), **{key: value for key, value in original.items() if key != "policy_kwargs"}}
    if algo == "ppo" and entry.get("normalize_advantage") is True:
        entry["normalize_advantage"] = "minibatch"
    try:
        policy_kwargs = parse_policy_kwargs(original.get("policy_kwargs"))
    except ValueError as error:
        raise BenchmarkError(f"rl_zoo3 {path.name} {zoo_id}: {error}") from error
    policy_kwargs.setdefault("net_arch", {"pi": [64, 64], "vf": [64, 64]})
    entry["policy_kwargs"] = format_python_literal(policy_kwargs)
    return entry, original, f"rl_zoo3 {version} hyperparams/{algo}.yml {zoo_id}"


def resolve_run(
    algo: str, env_id: str, entry: str, *, seed: int, budget: int, zoo_configs: Path
) -> tuple[Any, dict[str, Any], str]:
    """The run's ``RunConfig`` (through ``sb3_trust.training.resolve_run_config``, as ``sb3-trust train
    --config``), its entry as the source gives it, and the source's description.

    :raises BenchmarkError: if the source has no entry for ``env_id`` or sb3-trust rejects it
    """
    from sb3_trust.config import BadInput, load_zoo_file
    from sb3_trust.training import resolve_run_config

    try:
        if entry in ("sb3-trust", NEVER_MOVES):  # never-moves evaluates on the sb3-trust entry's env (wrappers)
            path = zoo_configs / f"{algo}.yml"
            entries = load_zoo_file(path)
            if env_id not in entries:
                raise BenchmarkError(f"{path} has no entry for {env_id} (the benchmark runs an env's own entry)")
            run = resolve_run_config(algo=algo, env_id=env_id, config_path=path, n_timesteps=budget, seed=seed)
            if entry == NEVER_MOVES:
                return run, {"actions": "zeros", "training": "none"}, "zero actions, no training"
            return run, dict(entries[env_id]), f"{_relative(path)} {env_id}"
        zoo_entry, original, source = rl_zoo_entry(algo, env_id)
        with tempfile.TemporaryDirectory(prefix="bench_mujoco-") as folder:
            path = Path(folder) / f"rl_zoo_{algo}.yml"
            path.write_text(yaml.safe_dump({env_id: zoo_entry}, sort_keys=False))
            run = resolve_run_config(algo=algo, env_id=env_id, config_path=path, n_timesteps=budget, seed=seed)
        return run, original, source
    except BadInput as error:
        raise BenchmarkError(str(error)) from error


def _relative(path: Path) -> str:
    with contextlib.suppress(ValueError):
        return str(path.resolve().relative_to(ROOT))
    return str(path)


def config_text(run: Any, entry: str = "sb3-trust") -> dict[str, Any]:
    """The run's resolved configuration in the zoo format, without its seed (the same for every seed). For the
    never-moves reference only what it depends on: zero actions on the env as the entry wraps it."""
    from sb3_trust.config import to_zoo_entry

    resolved = to_zoo_entry(replace(run, seed=None))
    if entry == NEVER_MOVES:
        return {"actions": "zeros", "env_wrapper": resolved.get("env_wrapper"), "rollout": rollout_steps(run)}
    return resolved


def rollout_steps(run: Any) -> int:
    """Steps per rollout of the run (``n_steps * n_envs``, ``n_steps`` the algorithm's default if not given)."""
    import sb3_trust

    algo_class = {"trpo": sb3_trust.TRPO, "ppo": sb3_trust.PPO}[run.algo]
    n_steps = run.hyperparameters.get("n_steps", inspect.signature(algo_class).parameters["n_steps"].default)
    return int(n_steps) * run.n_envs


def evaluation_steps(rollout: int, budget: int, eval_freq: int) -> list[int]:
    """The steps at which a run with rollouts of ``rollout`` steps evaluates (:class:`PeriodicEvaluation` in
    :func:`run_one`): 0, the first rollout start at or after each multiple of ``eval_freq``, and the end."""
    steps, next_evaluation = [0], eval_freq
    start = rollout
    while start < budget:
        if start >= next_evaluation:
            steps.append(start)
            next_evaluation = (start // eval_freq + 1) * eval_freq
        start += rollout
    return [*steps, start]


def config_hash(algo: str, env_id: str, config: dict[str, Any]) -> str:
    """Names the configuration of ``algo`` on ``env_id`` (identical entries of two envs are two configurations)."""
    text = json.dumps({"algo": algo, "env": env_id, "config": config}, sort_keys=True, default=str)
    return hashlib.sha256(text.encode()).hexdigest()[:12]


# --- the CSV ----------------------------------------------------------------------------------------------

RunKey = tuple[str, str, str, int]  # (algo, env, entry, seed)


def _lock_dir(csv_path: Path) -> Path:
    """Locks live in the temp folder (one folder per CSV), not beside the CSV in docs/."""
    digest = hashlib.sha1(str(csv_path.resolve()).encode()).hexdigest()[:10]
    folder = Path(tempfile.gettempdir()) / f"bench_mujoco-{digest}"
    folder.mkdir(exist_ok=True)
    return folder


@contextlib.contextmanager
def csv_lock(csv_path: Path, *, shared: bool = False) -> Iterator[None]:
    """Serializes writers of one CSV (two benchmark processes may share it; readers take a shared lock)."""
    with (_lock_dir(csv_path) / "csv.lock").open("a") as file:
        fcntl.flock(file, fcntl.LOCK_SH if shared else fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(file, fcntl.LOCK_UN)


def _run_lock_path(csv_path: Path, key: RunKey) -> Path:
    algo, env_id, entry, seed = key
    return _lock_dir(csv_path) / f"{algo}_{env_id}_{entry}_{seed}.lock"


def claim_run(csv_path: Path, key: RunKey) -> Any:
    """An open file holding the run's exclusive lock for as long as this process lives, or None if another
    process holds it. The kernel releases it when the process ends, however it ends."""
    file = _run_lock_path(csv_path, key).open("a")
    try:
        fcntl.flock(file, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        file.close()
        return None
    return file


def run_is_running(csv_path: Path, key: RunKey) -> bool:
    claim = claim_run(csv_path, key)
    if claim is None:
        return True
    claim.close()
    return False


def read_header(csv_path: Path) -> list[str] | None:
    if not csv_path.is_file() or csv_path.stat().st_size == 0:
        return None
    with csv_path.open(newline="") as file:
        return next(csv.reader(file), None)


def check_header(csv_path: Path) -> None:
    """Refuse a CSV of other columns; upgrade one of :data:`LEGACY_CSV_LAYOUTS` (its rows: no machine speed or
    CPU)."""
    header = read_header(csv_path)
    if header in LEGACY_CSV_LAYOUTS:
        upgrade_csv(csv_path)
    elif header is not None and header != CSV_FIELDS:
        raise BenchmarkError(
            f"{csv_path} has other columns than this benchmark's ({', '.join(CSV_FIELDS)}): use another --csv"
        )


def upgrade_csv(csv_path: Path) -> None:
    """Rewrite a CSV of one of :data:`LEGACY_CSV_LAYOUTS` with every column, the new ones empty (atomically: a
    crash leaves the old file)."""
    with csv_lock(csv_path):
        if read_header(csv_path) not in LEGACY_CSV_LAYOUTS:
            return  # upgraded by another process meanwhile
        with csv_path.open(newline="") as file:
            rows = list(csv.DictReader(file))
        upgraded = csv_path.with_name(csv_path.name + ".upgrade")
        with upgraded.open("w", newline="") as file:
            writer = csv.DictWriter(file, fieldnames=CSV_FIELDS, restval="")
            writer.writeheader()
            writer.writerows(rows)
            file.flush()
            os.fsync(file.fileno())
        upgraded.replace(csv_path)


def machine_speed(steps: int = SPEED_STEPS) -> float:
    """Steps per second of raw :data:`SPEED_ENV`, random actions drawn beforehand (seeded), in this process:
    the speed of the machine as this run finds it (another run on the other core included)."""
    import gymnasium as gym

    env = gym.make(SPEED_ENV)
    env.reset(seed=0)
    env.action_space.seed(0)
    actions = [env.action_space.sample() for _ in range(steps)]
    start = time.perf_counter()
    for action in actions:
        _, _, terminated, truncated, _ = env.step(action)
        if terminated or truncated:
            env.reset()
    elapsed = time.perf_counter() - start
    env.close()
    return steps / elapsed


def _parse_row(row: dict[str, str]) -> dict[str, Any] | None:
    """A CSV row with typed values; None for a row cut short (a crash while writing it)."""
    try:
        parsed: dict[str, Any] = dict(row)
        for key in ("seed", "budget", "step", "final", "n_eval_episodes", "eval_freq"):
            parsed[key] = int(row[key])
        for key in ("mean_return", "std_return", "train_wall_s", "train_cpu_s", "load1"):
            parsed[key] = float(row[key])
        for key in ("success_rate", "machine_steps_per_s"):  # empty: none reported, or a row from before
            parsed[key] = float(row[key]) if row[key] not in ("", "nan") else None
        parsed["cpu"] = row["cpu"] or None
        return parsed
    except (KeyError, TypeError, ValueError):
        return None


def read_rows(csv_path: Path) -> list[dict[str, Any]]:
    """Every complete row of the CSV (none if it does not exist)."""
    if read_header(csv_path) is None:
        return []
    check_header(csv_path)
    with csv_lock(csv_path, shared=True), csv_path.open(newline="") as file:
        return [parsed for row in csv.DictReader(file) if (parsed := _parse_row(row)) is not None]


def row_key(row: dict[str, Any]) -> RunKey:
    return (row["algo"], row["env"], row["entry"], int(row["seed"]))


def append_row(csv_path: Path, row: dict[str, Any]) -> None:
    with csv_lock(csv_path):
        new = read_header(csv_path) is None
        with csv_path.open("a", newline="") as file:
            writer = csv.DictWriter(file, fieldnames=CSV_FIELDS)
            if new:
                writer.writeheader()
            writer.writerow({field: _csv_value(row[field]) for field in CSV_FIELDS})
            file.flush()
            os.fsync(file.fileno())


def _csv_value(value: Any) -> Any:
    if value is None:
        return ""
    if isinstance(value, float):
        return f"{value:.7g}" if math.isfinite(value) else "nan"
    return value


def drop_unfinished(csv_path: Path, key: RunKey) -> int:
    """Remove the rows of run ``key`` (which has no final row: it restarts), atomically; their number."""
    with csv_lock(csv_path):
        if read_header(csv_path) is None:
            return 0
        with csv_path.open(newline="") as file:
            lines = file.read().splitlines(keepends=True)
        kept = [lines[0]]
        dropped = 0
        for line in lines[1:]:
            values = next(csv.reader([line]), [])
            row = _parse_row(dict(zip(CSV_FIELDS, values, strict=False))) if len(values) == len(CSV_FIELDS) else None
            if row is None or row_key(row) == key:
                dropped += 1  # this run's rows, and rows cut short by a crash
                continue
            kept.append(line if line.endswith("\n") else line + "\n")
        if dropped:
            temporary = csv_path.with_name(csv_path.name + ".tmp")
            temporary.write_text("".join(kept))
            os.replace(temporary, csv_path)
        return dropped


def configs_path(csv_path: Path) -> Path:
    return csv_path.with_name(f"{csv_path.stem}_configs.yml")


def record_config(csv_path: Path, digest: str, record: dict[str, Any]) -> None:
    """Add a configuration's text to ``<csv stem>_configs.yml`` (keyed by the CSV's ``config`` hash)."""
    path = configs_path(csv_path)
    with csv_lock(csv_path):
        configs = yaml.safe_load(path.read_text()) if path.is_file() else None
        configs = configs or {}
        if digest not in configs:
            configs[digest] = record
            temporary = path.with_name(path.name + ".tmp")
            temporary.write_text(
                "# Configurations of the runs of scripts/bench_mujoco.py, keyed by the CSV's `config` column\n"
                + yaml.safe_dump(configs, sort_keys=False, width=120)
            )
            os.replace(temporary, path)


def read_configs(csv_path: Path) -> dict[str, Any]:
    path = configs_path(csv_path)
    if not path.is_file():
        return {}
    return yaml.safe_load(path.read_text()) or {}


def check_csv_against(csv_path: Path, *, key: RunKey, budget: int, episodes: int, freq: int, digest: str) -> None:
    """Refuse to add a run to a CSV whose runs of the same env differ in budget or evaluation, or whose runs of
    the same entry have another configuration.

    :raises BenchmarkError: naming the first conflict
    """
    algo, env_id, entry, _ = key
    for row in read_rows(csv_path):
        if row["env"] != env_id:
            continue
        if (row["budget"], row["n_eval_episodes"], row["eval_freq"]) != (budget, episodes, freq):
            raise BenchmarkError(
                f"{csv_path} holds {env_id} runs of {row['budget']:,} steps, {row['n_eval_episodes']} episodes every "
                f"{row['eval_freq']:,} steps, not {budget:,}, {episodes} every {freq:,}: the tables would mix "
                "budgets or evaluations; use another --csv"
            )
        if (row["algo"], row["entry"]) == (algo, entry) and row["config"] != digest:
            raise BenchmarkError(
                f"{csv_path} holds {algo} {entry} {env_id} runs of another configuration ({row['config']}, now "
                f"{digest}): use another --csv, or remove those rows to rerun the entry"
            )


# --- one run (in its own process) -----------------------------------------------------------------------


@dataclass(frozen=True)
class RunSpec:
    algo: str
    env_id: str
    entry: str
    seed: int
    budget: int
    eval_freq: int
    eval_episodes: int
    csv_path: Path
    zoo_configs: Path

    @property
    def key(self) -> RunKey:
        return (self.algo, self.env_id, self.entry, self.seed)

    @property
    def label(self) -> str:
        return f"{self.algo.upper()} {self.entry} {self.env_id} seed {self.seed}"


class ZeroActions:
    """The never-moves reference's policy for ``evaluate_policy``: the action nearest zero in the Box (zero for
    the Fetch tasks: the arm holds still)."""

    def __init__(self, action_space: Any) -> None:
        self.action = np.clip(np.zeros(action_space.shape), action_space.low, action_space.high).astype(np.float32)

    def predict(self, observation: Any, state: Any = None, episode_start: Any = None, deterministic: bool = True):
        first = next(iter(observation.values())) if isinstance(observation, dict) else observation
        return np.broadcast_to(self.action, (len(first), *self.action.shape)).copy(), None


class TrainingClock:
    """Wall and CPU seconds of this process while running, that is outside the paused spans (evaluations)."""

    def __init__(self) -> None:
        self.wall = self.cpu = 0.0
        self._started: tuple[float, float] | None = None

    def resume(self) -> None:
        self._started = (time.perf_counter(), time.process_time())

    def pause(self) -> None:
        if self._started is not None:
            self.wall += time.perf_counter() - self._started[0]
            self.cpu += time.process_time() - self._started[1]
            self._started = None


def _die_with_parent() -> None:
    """Ask Linux to send this process SIGTERM when the benchmark's main process dies (kill <PID> stops both)."""
    with contextlib.suppress(OSError, AttributeError):
        ctypes.CDLL("libc.so.6", use_errno=True).prctl(1, signal.SIGTERM)  # 1: PR_SET_PDEATHSIG


def run_main(spec: RunSpec) -> None:
    """A run's process: exit status 0 (done), EXIT_CLAIMED, EXIT_CONFLICT, EXIT_BAD_INPUT, or 1 (an error)."""
    _die_with_parent()
    try:
        code = run_one(spec)
    except BenchmarkError as error:
        print(f"bench_mujoco: error: {spec.label}: {error}", file=sys.stderr, flush=True)
        code = EXIT_BAD_INPUT
    except Exception:
        traceback.print_exc()
        code = 1
    sys.exit(code)


def run_one(spec: RunSpec) -> int:
    import torch as th

    th.set_num_threads(1)
    from stable_baselines3.common.callbacks import BaseCallback

    from sb3_trust.training import build_model, evaluate, evaluation_env

    claim = claim_run(spec.csv_path, spec.key)
    if claim is None:
        return EXIT_CLAIMED
    run, original, source = resolve_run(
        spec.algo, spec.env_id, spec.entry, seed=spec.seed, budget=spec.budget, zoo_configs=spec.zoo_configs
    )
    config = config_text(run, spec.entry)
    digest = config_hash(spec.algo, spec.env_id, config)
    try:
        check_csv_against(
            spec.csv_path,
            key=spec.key,
            budget=spec.budget,
            episodes=spec.eval_episodes,
            freq=spec.eval_freq,
            digest=digest,
        )
    except BenchmarkError as error:
        print(f"bench_mujoco: error: {spec.label}: {error}", file=sys.stderr, flush=True)
        return EXIT_CONFLICT
    if any(row["final"] and row_key(row) == spec.key for row in read_rows(spec.csv_path)):
        return 0  # finished by another process meanwhile
    dropped = drop_unfinished(spec.csv_path, spec.key)
    if dropped:
        print(f"{spec.label}: restarting (dropped {dropped} rows of its unfinished run)", file=sys.stderr, flush=True)
    record_config(
        spec.csv_path,
        digest,
        {
            "algo": spec.algo,
            "env": spec.env_id,
            "entry": spec.entry,
            "source": source,
            "entry_as_given": original,
            "resolved": config,
        },
    )
    commit = git_commit()
    # the machine's speed reads the clocks of training; the never-moves reference trains nothing
    speed = None if spec.entry == NEVER_MOVES else machine_speed()
    model = None if spec.entry == NEVER_MOVES else build_model(run, device="cpu")
    eval_env = evaluation_env(run, spec.seed)
    actor = ZeroActions(eval_env.action_space) if model is None else model
    clock = TrainingClock()

    def evaluate_now(step: int, final: bool) -> None:
        clock.pause()
        result = evaluate(actor, eval_env, n_episodes=spec.eval_episodes, deterministic=True)  # type: ignore[arg-type]
        row = {
            "env": spec.env_id,
            "algo": spec.algo,
            "entry": spec.entry,
            "seed": spec.seed,
            "budget": spec.budget,
            "step": step,
            "final": int(final),
            "mean_return": result.mean_reward,
            "std_return": result.std_reward,
            "success_rate": result.success_rate,
            "n_eval_episodes": spec.eval_episodes,
            "eval_freq": spec.eval_freq,
            "train_wall_s": clock.wall,
            "train_cpu_s": clock.cpu,
            "load1": os.getloadavg()[0],
            "commit": commit,
            "config": digest,
            "machine_steps_per_s": speed,
            "cpu": cpu_model(),
        }
        append_row(spec.csv_path, row)
        success = "" if result.success_rate is None else f", success {result.success_rate:.0%}"
        print(
            f"{spec.label}: step {step:>9,}: {result.mean_reward:9.1f} +/- {result.std_reward:.1f}"
            f"{success} (training {clock.wall:.0f} s wall, {clock.cpu:.0f} s CPU; load {row['load1']:.2f})"
            + (" final" if final else ""),
            file=sys.stderr,
            flush=True,
        )
        if model is not None:  # never-moves trains nothing: its clocks stay at 0
            clock.resume()

    class PeriodicEvaluation(BaseCallback):
        """Evaluates at step 0 and at the first rollout start at or after each multiple of ``eval_freq``: the
        policy then has been trained on every step counted (its parameters change only between rollouts)."""

        def __init__(self) -> None:
            super().__init__()
            self.next_evaluation = spec.eval_freq

        def _on_training_start(self) -> None:
            clock.resume()
            evaluate_now(self.num_timesteps, final=False)

        def _on_rollout_start(self) -> None:
            if self.num_timesteps >= self.next_evaluation:
                self.next_evaluation = (self.num_timesteps // spec.eval_freq + 1) * spec.eval_freq
                evaluate_now(self.num_timesteps, final=False)

        def _on_step(self) -> bool:
            return True

    try:
        if model is None:
            # the sb3-trust entry's evaluation schedule: each evaluation plays the same episodes of the same
            # evaluation env as the trained run of this seed (evaluate_policy resets the env n_episodes + 1 times
            # per evaluation whatever the actions do, and the Fetch tasks draw random numbers only at reset)
            *steps, end = evaluation_steps(rollout_steps(run), spec.budget, spec.eval_freq)
            for step in steps:
                evaluate_now(step, final=False)
            evaluate_now(end, final=True)
        else:
            model.learn(spec.budget, callback=PeriodicEvaluation())
            evaluate_now(model.num_timesteps, final=True)
    finally:
        clock.pause()
        if model is not None:
            model.get_env().close()  # type: ignore[union-attr]
        eval_env.close()
    claim.close()
    return 0


# --- the runs ----------------------------------------------------------------------------------------------


def run_specs(args: argparse.Namespace) -> list[RunSpec]:
    """Every run of the selection, in the order they are made: algorithm, seed, env, entry (both entries of an
    env adjacent in time, so they meet similar load)."""
    specs = []
    for algo in args.algos:
        for seed in args.seeds:
            for env_id in args.envs:
                for entry in args.entries:
                    if not entry_applies(entry, env_id):
                        continue
                    specs.append(
                        RunSpec(
                            algo=algo,
                            env_id=env_id,
                            entry=entry,
                            seed=seed,
                            budget=args.timesteps,
                            eval_freq=args.eval_freq,
                            eval_episodes=args.eval_episodes,
                            csv_path=args.csv,
                            zoo_configs=args.zoo_configs,
                        )
                    )
    return specs


def check_sb3_trust_source() -> None:
    """The CSV records this checkout's commit, so the runs must import this checkout's sb3_trust."""
    import sb3_trust

    package = Path(sb3_trust.__file__).resolve().parent
    if package != ROOT / "sb3_trust":
        raise BenchmarkError(f"sb3_trust is imported from {package}, not {ROOT / 'sb3_trust'}: set PYTHONPATH={ROOT}")


def train_all(args: argparse.Namespace) -> bool:
    """Make every run of the selection not yet finished in the CSV, one process each, one at a time; False if
    a run failed."""
    check_sb3_trust_source()
    check_header(args.csv)
    specs = run_specs(args)
    rows = read_rows(args.csv)
    if rows and not args.append:
        raise BenchmarkError(f"{args.csv} already holds runs: pass --append to resume, or choose another --csv")
    finished = {row_key(row) for row in rows if row["final"]}
    digests = {}
    for spec in specs:  # every conflict is reported before anything runs
        group = spec.key[:3]
        if group not in digests:
            run, _, source = resolve_run(
                spec.algo, spec.env_id, spec.entry, seed=spec.seed, budget=spec.budget, zoo_configs=spec.zoo_configs
            )
            digests[group] = config_hash(spec.algo, spec.env_id, config_text(run, spec.entry))
            print(f"{spec.algo.upper()} {spec.entry} {spec.env_id}: {source}, config {digests[group]}", file=sys.stderr)
        check_csv_against(
            args.csv,
            key=spec.key,
            budget=spec.budget,
            episodes=spec.eval_episodes,
            freq=spec.eval_freq,
            digest=digests[group],
        )
    todo = [spec for spec in specs if spec.key not in finished]
    print(f"{len(specs)} runs selected, {len(specs) - len(todo)} already finished in {args.csv}", file=sys.stderr)
    args.csv.parent.mkdir(parents=True, exist_ok=True)

    # One core per run: NumPy's BLAS (which sb3-trust's NumPy actor calls) must not start threads either. The
    # spawned runs are fresh interpreters that read these when NumPy loads.
    for variable in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
        os.environ.setdefault(variable, "1")
    context = multiprocessing.get_context("spawn")
    ok = True
    start = time.perf_counter()
    for number, spec in enumerate(todo, start=1):
        process = context.Process(target=run_main, args=(spec,), name=spec.label)
        process.start()
        try:
            process.join()
        except BaseException:  # SIGINT, SIGTERM: the run stops with the benchmark (its rows restart later)
            process.terminate()
            process.join(30)
            raise
        elapsed = time.perf_counter() - start
        code = process.exitcode
        status = {0: "done", EXIT_CLAIMED: "running in another process: skipped"}.get(code, f"FAILED (exit {code})")
        final = next((r for r in reversed(read_rows(args.csv)) if r["final"] and row_key(r) == spec.key), None)
        if code == 0 and final is not None:
            status = (
                f"final return {final['mean_return']:.1f} at {final['step']:,} steps, training "
                f"{final['train_wall_s']:.0f} s wall, {final['train_cpu_s']:.0f} s CPU"
            )
        ok = ok and code in (0, EXIT_CLAIMED)
        print(f"[{number}/{len(todo)}, {elapsed:.0f} s] {spec.label}: {status}", file=sys.stderr, flush=True)
        try:
            write_report(args)
        except Exception:  # the report must never stop the runs
            traceback.print_exc()
    return ok


# --- statistics ----------------------------------------------------------------------------------------------


def paired_difference_interval(
    ours: Sequence[float], reference: Sequence[float], resamples: int
) -> tuple[float, float]:
    """Percentile bootstrap 95% interval of the mean of the per-seed differences ``ours - reference`` (the same
    seeds on both sides, resampled together)."""
    return bootstrap_interval([a - b for a, b in zip(ours, reference, strict=True)], resamples)


def verdict(low: float, high: float) -> str:
    """The issue's criterion on the interval of sb3-trust - rl-zoo: at least as good unless it lies below 0."""
    if low > 0:
        return "better"
    if high < 0:
        return "worse"
    return "at least as good (contains 0)"


@dataclass
class RunRecord:
    key: RunKey
    rows: list[dict[str, Any]]
    running: bool

    @property
    def final(self) -> dict[str, Any] | None:
        return self.rows[-1] if self.rows and self.rows[-1]["final"] else None

    def first_at(self, threshold: float) -> dict[str, Any] | None:
        """The first evaluation whose mean return reaches ``threshold``."""
        return next((row for row in self.rows if row["mean_return"] >= threshold), None)


@dataclass
class EntrySummary:
    algo: str
    env_id: str
    entry: str
    seeds: list[int]
    runs: dict[int, RunRecord]
    resamples: int

    @property
    def finals(self) -> list[dict[str, Any]]:
        return [run.final for seed in self.seeds if (run := self.runs.get(seed)) and run.final]

    @property
    def complete(self) -> bool:
        return len(self.finals) == len(self.seeds)

    def returns(self) -> list[float]:
        return [row["mean_return"] for row in self.finals]

    @property
    def mean(self) -> float:
        return float(np.mean(self.returns())) if self.complete else math.nan

    def pending(self) -> str:
        running = sum(1 for seed in self.seeds if (run := self.runs.get(seed)) and run.running and not run.final)
        text = f"pending ({len(self.finals)}/{len(self.seeds)} seeds done"
        return text + (f", {running} running)" if running else ")")


def collect(rows: list[dict[str, Any]], csv_path: Path | None) -> dict[RunKey, RunRecord]:
    by_key: dict[RunKey, list[dict[str, Any]]] = defaultdict(list)
    for row in rows:
        by_key[row_key(row)].append(row)
    records = {}
    for key, runs in by_key.items():
        runs.sort(key=lambda row: (row["step"], row["final"]))
        finished = bool(runs[-1]["final"])
        records[key] = RunRecord(
            key, runs, running=not finished and csv_path is not None and run_is_running(csv_path, key)
        )
    return records


# --- report ---------------------------------------------------------------------------------------------------


def write_report(args: argparse.Namespace) -> Path:
    """docs/benchmark.md (beside the CSV, same stem) and one learning-curve PNG per env with rows."""
    rows = read_rows(args.csv)
    records = collect(rows, args.csv)
    configs = read_configs(args.csv)
    # every MuJoCo env, run or not: the goal's table (here and in --write's files) always lists all four
    envs = list(dict.fromkeys([*MUJOCO_ENVS, *args.envs, *(row["env"] for row in rows)]))
    summaries: dict[tuple[str, str, str], EntrySummary] = {}
    for env_id in envs:
        for algo in listed_algos(env_id, records):
            for entry in ENTRIES:
                if not entry_applies(entry, env_id):
                    continue
                runs = {key[3]: record for key, record in records.items() if key[:3] == (algo, env_id, entry)}
                summaries[(algo, env_id, entry)] = EntrySummary(algo, env_id, entry, args.seeds, runs, args.resamples)
    plots = plot_curves(records, args.csv, args.resamples)
    report = args.csv.with_suffix(".md")
    report.write_text("\n".join(report_lines(args, rows, records, summaries, configs, plots)) + "\n")
    goal_runs = [s for s in summaries.values() if s.env_id in BEST_PUBLISHED]
    finished = sum(len(s.finals) for s in goal_runs)
    csv_option = "" if args.csv == DEFAULT_CSV else f" --csv {_relative(args.csv)}"
    for target in args.write:
        source = (
            f"Means over {len(args.seeds)} seeds ({finished} of these {len(goal_runs) * len(args.seeds)} runs "
            f"finished); per seed, intervals, wall times, time to a threshold and curves in [the benchmark "
            f"report]({os.path.relpath(report, target.resolve().parent)}). Written by `python "
            f"scripts/bench_mujoco.py --report-only{csv_option} --write {_relative(target)}`."
        )
        try:
            write_between_markers(target, TABLE_BLOCK, "\n".join([*goal_table(args, rows, summaries), source]))
        except MarkerError as error:
            raise BenchmarkError(f"--write: {error}") from error
        print(f"wrote the goal table into {target}", file=sys.stderr)
    return report


def listed_algos(env_id: str, records: Mapping[RunKey, RunRecord]) -> list[str]:
    """The algorithms the report lists for an env: both on a MuJoCo env (the goal compares them); on a manipulation
    env only those with runs, once any has, since its rows are the best configuration found, whichever algorithm."""
    if env_id not in MANIPULATION_ENVS:
        return list(ALGOS)
    with_runs = [algo for algo in ALGOS if any(key[:2] == (algo, env_id) for key in records)]
    return with_runs or list(ALGOS)


def _budget(rows: list[dict[str, Any]], env_id: str, planned: int) -> int:
    budgets = {row["budget"] for row in rows if row["env"] == env_id}
    return budgets.pop() if len(budgets) == 1 else planned


def _seed_range(seeds: Sequence[int]) -> str:
    if list(seeds) == list(range(seeds[0], seeds[0] + len(seeds))):
        return f"{seeds[0]}-{seeds[-1]}" if len(seeds) > 1 else str(seeds[0])
    return ", ".join(map(str, seeds))


def report_lines(
    args: argparse.Namespace,
    rows: list[dict[str, Any]],
    records: dict[RunKey, RunRecord],
    summaries: dict[tuple[str, str, str], EntrySummary],
    configs: dict[str, Any],
    plots: dict[str, Path],
) -> list[str]:
    csv_name = _relative(args.csv)
    finished = sum(1 for record in records.values() if record.final)
    running = sum(1 for record in records.values() if record.running)
    lines = [
        "# sb3-trust at 1M steps: shipped entries beside RL Zoo's hyperparameters, 5 seeds",
        "",
        f"Built by `python scripts/bench_mujoco.py --report-only --csv {csv_name}` from `{csv_name}` alone "
        f"({len(rows):,} evaluation rows: {finished} runs finished, {running} running); every number below comes "
        f"from it. Configurations by hash: `{_relative(configs_path(args.csv))}`. "
        f"Report built {datetime.now(timezone.utc):%Y-%m-%d %H:%M} UTC.",
        "",
        "Entries: **sb3-trust** is the env's entry in `zoo_configs/<algo>.yml`; **rl-zoo** is RL Zoo's own tuned "
        "entry for the v4 env, trained by sb3-trust's algorithm set up to compute the reference's update (see "
        "Method); on the manipulation envs **never-moves** (zero actions, no training) is the reference instead. "
        "Tables show an entry's statistics once all its seeds are done; until then it is *pending*.",
        "",
        "## The goal",
        "",
        "On every MuJoCo env the better of sb3-trust's TRPO and PPO entries has a 5-seed mean at or above the best "
        "published on-policy result, and each sb3-trust entry is at least as good as RL Zoo's hyperparameters for "
        "the same algorithm on the same seeds (the bootstrap interval of the difference does not lie below 0).",
        "",
    ]
    lines += goal_table(args, rows, summaries)

    for env_id in dict.fromkeys(s.env_id for s in summaries.values()):
        lines += env_section(args, env_id, rows, summaries, plots)
    if not any(s.env_id in MANIPULATION_ENVS for s in summaries.values()):
        lines += [
            "## Manipulation",
            "",
            f"{', '.join(MANIPULATION_ENVS)} (success rate; sb3-trust entries, RL Zoo has no on-policy entry): "
            "not run yet, their entries are still to be chosen. `--envs "
            + " ".join(MANIPULATION_ENVS)
            + f" --entries sb3-trust {NEVER_MOVES} --timesteps N` runs them at a stated budget, beside the "
            f"{NEVER_MOVES} reference (zero actions, no training) on the same evaluation episodes.",
            "",
        ]
    lines += entries_section(summaries, configs, records)
    lines += method_lines(args)
    lines += runs_lines(args, rows)
    return lines


def goal_table(
    args: argparse.Namespace, rows: list[dict[str, Any]], summaries: dict[tuple[str, str, str], EntrySummary]
) -> list[str]:
    """The goal's table: per MuJoCo env the best published result, sb3-trust's two entries, whether the goal is
    reached, and each sb3-trust entry against RL Zoo's hyperparameters on the same seeds (README.md shows it too)."""
    lines = [
        "| env | best published on-policy (RL Zoo, 1 seed, v3) | sb3-trust TRPO | sb3-trust PPO | reached | "
        "TRPO: sb3-trust - rl-zoo | PPO: sb3-trust - rl-zoo |",
        "|---|---:|---:|---:|---|---|---|",
    ]
    for env_id in [env for env in dict.fromkeys(s.env_id for s in summaries.values()) if env in BEST_PUBLISHED]:
        goal, goal_algo = BEST_PUBLISHED[env_id]
        ours = {algo: summaries[(algo, env_id, "sb3-trust")] for algo in ALGOS}
        cells = [fmt(s.mean) if s.complete else s.pending() for s in ours.values()]
        reached = [s for s in ours.values() if s.complete and s.mean >= goal]
        budget = _budget(rows, env_id, args.timesteps)
        if budget != DEFAULT_BUDGET:
            status = f"n/a ({budget:,} steps per run, the goal is at {DEFAULT_BUDGET:,})"
        elif reached:
            status = "yes (" + ", ".join(s.algo.upper() for s in reached) + ")"
        elif all(s.complete for s in ours.values()):
            status = "no"
        else:
            status = "pending"
        differences = [_difference_cell(ours[algo], summaries[(algo, env_id, "rl-zoo")]) for algo in ALGOS]
        lines.append(
            f"| {env_id} | {fmt(goal, 0)} ({goal_algo}) | {cells[0]} | {cells[1]} | {status} | "
            f"{differences[0]} | {differences[1]} |"
        )
    return [*lines, ""]


def _difference(ours: EntrySummary, reference: EntrySummary) -> tuple[str, str]:
    """sb3-trust - rl-zoo on the same seeds (mean and interval) and its verdict, or pending."""
    if not (ours.complete and reference.complete):
        return "pending", "pending"
    if len(ours.seeds) < 2:
        return fmt(ours.mean - reference.mean), "n/a (one seed)"
    low, high = paired_difference_interval(ours.returns(), reference.returns(), ours.resamples)
    judged = verdict(low, high)
    if len({row["config"] for row in [*ours.finals, *reference.finals]}) == 1:
        judged += "; the entry is RL Zoo's configuration"  # the same seeds then train the same policies
    return f"{fmt(ours.mean - reference.mean)} [{fmt(low)}, {fmt(high)}]", judged


def _difference_cell(ours: EntrySummary, reference: EntrySummary) -> str:
    interval, judged = _difference(ours, reference)
    return "pending" if judged == "pending" else f"{interval}: {judged}"


def env_section(
    args: argparse.Namespace,
    env_id: str,
    rows: list[dict[str, Any]],
    summaries: dict[tuple[str, str, str], EntrySummary],
    plots: dict[str, Path],
) -> list[str]:
    budget = _budget(rows, env_id, args.timesteps)
    entries = [s for s in summaries.values() if s.env_id == env_id]
    threshold = THRESHOLDS.get(env_id)
    success = env_id in MANIPULATION_ENVS or any(
        row["success_rate"] is not None for row in rows if row["env"] == env_id
    )
    lines = [
        f"## {env_id}",
        "",
        f"{budget:,} steps per run; seeds {_seed_range(args.seeds)}; final return: the last deterministic evaluation "
        f"({args.eval_episodes} episodes) of each run. Wall and CPU seconds: training only, evaluations excluded.",
        "",
    ]
    header = "| algo | entry | final return, mean | 95% bootstrap CI | per-seed finals (seed order)"
    align = "|---|---|---:|---:|---"
    if success:
        header += " | success rate"
        align += "|---:"
    header += " | wall s/run | CPU s/run"
    align += "|---:|---:"
    if threshold is not None:
        header += f" | first return >= {fmt(threshold, 0)}: runs, median wall s (CPU s)"
        align += "|---"
    if env_id in RL_ZOO_IDS:
        header += " | sb3-trust - rl-zoo, same seeds, 95% CI | verdict"
        align += "|---:|---"
    lines += [header + " |", align + "|"]
    for summary in entries:
        lines.append(entry_row(summary, summaries, success=success, threshold=threshold))
    if env_id in RL_ZOO_IDS:
        lines += ["", "Published (MuJoCo v3 envs, 1M steps):", "", "| source | algo | return |", "|---|---|---:|"]
        for algo in ALGOS:
            lines.append(f"| RL Zoo benchmark.md, 1 seed | {algo.upper()} | {fmt(RL_ZOO_PUBLISHED[(algo, env_id)])} |")
        lines.append(
            f"| sb3-contrib TRPO documentation, 3 seeds | TRPO | {fmt(SB3_CONTRIB_TRPO_PUBLISHED[env_id], 0)} |"
        )
    else:
        lines += ["", "No on-policy result is published for this env: these rows are the anchor."]
        listed = sorted({s.algo for s in entries})
        if len(listed) < len(ALGOS):
            lines[-1] += f" Only {', '.join(a.upper() for a in listed)} has runs here: the best configuration found."
        if any(s.entry == NEVER_MOVES for s in entries):
            lines += [
                "",
                f"**{NEVER_MOVES}** trains nothing: zero actions (the arm holds still) on each seed's evaluation "
                "episodes, at the same evaluation steps. An entry whose success rate is no higher has not learned "
                "to move the object or reach the goal; a goal is sometimes met from the start (FetchPush: the object "
                "starts within the goal's tolerance).",
            ]
    lines += ["", *run_table(env_id, summaries, threshold=threshold, success=success)]
    if env_id in plots:
        lines += ["", f"![{env_id}]({plots[env_id].name})"]
    lines.append("")
    return lines


def entry_row(
    summary: EntrySummary,
    summaries: dict[tuple[str, str, str], EntrySummary],
    *,
    success: bool,
    threshold: float | None,
) -> str:
    per_seed = []
    for seed in summary.seeds:
        run = summary.runs.get(seed)
        if run is not None and run.final:
            per_seed.append(fmt(run.final["mean_return"]))
        else:
            per_seed.append("running" if run is not None and run.running else "pending")
    cells = [summary.algo.upper(), summary.entry]
    if summary.complete:
        low, high = bootstrap_interval(summary.returns(), summary.resamples)
        finals = summary.finals
        interval = f"[{fmt(low)}, {fmt(high)}]" if len(finals) > 1 else "- (one seed)"
        cells += [fmt(summary.mean), interval, "; ".join(per_seed)]
        if success:
            rates = [row["success_rate"] for row in finals]
            cells.append(f"{100 * np.mean(rates):.0f}%" if all(r is not None for r in rates) else "-")
        if summary.entry == NEVER_MOVES:
            cells += ["n/a", "n/a"]  # nothing trains
        else:
            cells += [fmt(float(np.mean([r["train_wall_s"] for r in finals])), 0)]
            cells += [fmt(float(np.mean([r["train_cpu_s"] for r in finals])), 0)]
        if threshold is not None:
            reached = [hit for seed in summary.seeds if (hit := summary.runs[seed].first_at(threshold))]
            cell = f"{len(reached)}/{len(summary.seeds)}"
            if reached:
                wall = float(np.median([hit["train_wall_s"] for hit in reached]))
                cpu = float(np.median([hit["train_cpu_s"] for hit in reached]))
                cell += f", {fmt(wall, 0)} ({fmt(cpu, 0)})"
            cells.append(cell)
    else:
        cells += [summary.pending(), "pending", "; ".join(per_seed)]
        cells += ["pending"] * (int(success) + 2 + int(threshold is not None))
    if summary.env_id in RL_ZOO_IDS:
        if summary.entry == "sb3-trust":
            reference = summaries[(summary.algo, summary.env_id, "rl-zoo")]
            cells += _difference(summary, reference)
        else:
            cells += ["", "(reference)"]
    return "| " + " | ".join(cells) + " |"


def run_table(
    env_id: str, summaries: dict[tuple[str, str, str], EntrySummary], *, threshold: float | None, success: bool
) -> list[str]:
    """Every run of the env: its final evaluation, clocks, load and commit, or how far it got."""
    header = "| algo | entry | seed | final return | steps | wall s | CPU s | mean load | "
    header += f"machine ({SPEED_ENV} steps/s, CPU)"
    align = "|---|---|---:|---:|---:|---:|---:|---:|---:"
    if success:
        header += " | success"
        align += "|---:"
    if threshold is not None:
        header += f" | first >= {fmt(threshold, 0)}: step, wall s, CPU s"
        align += "|---"
    lines = [header + " | commit |", align + "|---|"]
    for summary in (s for s in summaries.values() if s.env_id == env_id):
        for seed in summary.seeds:
            run = summary.runs.get(seed)
            cells = [summary.algo.upper(), summary.entry, str(seed)]
            if run is None or not run.final:
                if run is None:
                    state = "pending"
                else:
                    last = run.rows[-1]
                    state = "running" if run.running else "interrupted (restarts with --append)"
                    state += f", at step {last['step']:,}"
                cells += [state, *([""] * (5 + int(success) + int(threshold is not None))), ""]
                lines.append("| " + " | ".join(cells) + " |")
                continue
            final = run.final
            load = float(np.mean([row["load1"] for row in run.rows]))
            if summary.entry == NEVER_MOVES:  # nothing trains: no clocks, no machine speed measured
                clocks = ["n/a", "n/a", f"{load:.2f}", "n/a"]
            else:
                clocks = [
                    fmt(final["train_wall_s"], 0),
                    fmt(final["train_cpu_s"], 0),
                    f"{load:.2f}",
                    ("not measured" if final["machine_steps_per_s"] is None else fmt(final["machine_steps_per_s"], 0))
                    + ("" if final["cpu"] is None else f", {final['cpu']}"),
                ]
            cells += [fmt(final["mean_return"]), f"{final['step']:,}", *clocks]
            if success:
                cells.append("-" if final["success_rate"] is None else f"{100 * final['success_rate']:.0f}%")
            if threshold is not None:
                hit = run.first_at(threshold)
                cells.append(
                    "not reached"
                    if hit is None
                    else f"{hit['step']:,}, {fmt(hit['train_wall_s'], 0)}, {fmt(hit['train_cpu_s'], 0)}"
                )
            commits = sorted({row["commit"] for row in run.rows})
            cells.append(", ".join(commits))
            lines.append("| " + " | ".join(cells) + " |")
    return lines


def entries_section(
    summaries: dict[tuple[str, str, str], EntrySummary], configs: dict[str, Any], records: dict[RunKey, RunRecord]
) -> list[str]:
    lines = ["## Configurations", ""]
    seen = False
    for (algo, env_id, entry), _summary in summaries.items():
        digests = sorted(
            {
                row["config"]
                for key, record in records.items()
                if key[:3] == (algo, env_id, entry)
                for row in record.rows
            }
        )
        for digest in digests:
            seen = True
            record = configs.get(digest, {})
            given = record.get("entry_as_given")
            text = ", ".join(f"{key}: {value}" for key, value in given.items()) if isinstance(given, dict) else "-"
            lines.append(
                f"- {algo.upper()} {entry} {env_id}, config `{digest}` ({record.get('source', 'unknown')}): {text}"
            )
    if not seen:
        lines.append("No runs yet.")
    lines += [
        "",
        "The fully resolved hyperparameters of each configuration (every constructor argument) are in the "
        "configurations file named above, under `resolved`.",
        "",
    ]
    return lines


def method_lines(args: argparse.Namespace) -> list[str]:
    return [
        "## Method",
        "",
        "- **sb3-trust entries**: the env's own entry in `zoo_configs/<algo>.yml` (never `default`), resolved by "
        "`sb3_trust.training.resolve_run_config`, the code of `sb3-trust train --config`; its `n_timesteps` is "
        "replaced by the budget.",
        "- **rl-zoo entries**: RL Zoo's tuned entry for the v4 env (`hyperparams/<algo>.yml` of the installed "
        "`rl_zoo3`, anchors and merges resolved), on the v5 env, written as a zoo entry for sb3-trust and resolved "
        "by the same code. So that sb3-trust's algorithm computes the reference's update (sb3-trust's TRPO and its "
        "PPO with `normalize_advantage=\"minibatch\"` reproduce sb3-contrib's and SB3's training from the same "
        "random draws, `tests/test_trpo.py`, `tests/test_ppo.py`): every argument the entry leaves out is set to "
        "the reference's default (sb3-contrib's TRPO, SB3's PPO), not sb3-trust's, which differ where sb3-trust "
        "follows the specification (PPO's `ent_coef` 0.0 instead of 0.01; TRPO's entropy term off and its KL "
        'averaged over action dimensions, `kl_action_reduction="mean"`); `net_arch` pi/vf [64, 64], SB3\'s '
        "default, where the entry's `policy_kwargs` name none (sb3-trust's default is 256-256); PPO's "
        '`normalize_advantage: true` as `"minibatch"` (SB3 normalizes per minibatch, sb3-trust\'s `True` over '
        "the rollout); the entry's `n_envs`; `policy_kwargs` parsed without `eval` (`sb3_trust.config`); "
        "`normalize: true` as sb3-trust's in-model normalization of observations and rewards.",
        "- **In-model normalization against `VecNormalize`** (RL Zoo wraps the training env in "
        "`VecNormalize` with the entry's gamma, VecNormalize's default 0.99 where it names none, and evaluates with "
        "its statistics frozen). The same: "
        "observations normalized by running mean and variance (initial count 1e-4, epsilon 1e-8) and clipped to "
        "[-10, 10]; rewards divided by the running standard deviation of the discounted return (the algorithm's "
        "gamma, the same value; the return restarts at every episode end, truncations included; epsilon "
        "1e-8) and clipped to [-10, 10]; the final observation of a truncated episode normalized before its value "
        "bootstraps the return; evaluation on raw environment rewards with the statistics frozen. The difference is "
        "when statistics change: `VecNormalize` updates them at every step and stores each observation normalized "
        "with the statistics of its step, each reward scaled by the standard deviation of its step; sb3-trust "
        "updates them once per rollout, at its end (so collection uses the statistics of the previous rollouts and "
        "training normalizes the whole rollout with the updated ones, and one standard deviation scales the "
        "rollout's rewards). Both converge to the same statistics; early in training the scales differ by a "
        "rollout's worth of data.",
        f"- **Seeds**: {_seed_range(args.seeds)} (model seed; training envs seed .. seed + n_envs - 1; evaluation "
        "env seed + 10,000). A tuning study's trial n trains seeds base + n * n_seeds + k "
        "(`sb3_trust.tuning.objective.trial_seeds`, base 0 unless `sb3-trust tune --seed`), with envs and evaluation "
        "envs offset the same way, so no seed of the benchmark is a seed of any study with "
        f"base + n_trials * n_seeds + n_envs + 10,000 <= {SEED_FLOOR:,}. Rule: studies for the entries keep their "
        f"seeds below {SEED_FLOOR - 10_000:,}; benchmark seeds are {SEED_FLOOR:,} and up (the script refuses lower "
        "ones).",
        "- **Runs**: each a fresh process, `torch.set_num_threads(1)` and one BLAS thread, in the order algorithm, "
        "seed, env, entry, on a shared 2-core machine: several benchmark processes can share the CSV (each claims "
        "a run before it starts it), and other work may run beside them; the load column gives the load at each "
        "evaluation, the machine column the machine's speed when the run started and its CPU model (not recorded "
        "in rows from before 2026-12-24: a row of another CPU or older training code can train another run from "
        "the same seed, so a table's rows should share both).",
        "- **Superseded rows**: runs of an entry since replaced, and reference runs made with older training code, "
        "are moved to `benchmark_superseded.csv` beside the CSV (the report does not read it): the CSV holds one "
        "configuration per entry, each seed's run once.",
        f"- **Evaluation**: {args.eval_episodes} deterministic episodes (SB3's `evaluate_policy` through "
        "`sb3_trust.training.evaluate`) on a separate env, at step 0, at the first rollout start at or after every "
        f"multiple of {args.eval_freq:,} steps (the policy has then trained on every step counted) and after "
        "training; each evaluation is a CSV row as it happens. Final return: the evaluation after training "
        "(a run ends with its last full rollout, at or just past the budget).",
        f"- **{NEVER_MOVES}** (manipulation envs): no model and no training; zero actions on the evaluation env of "
        "each seed, at the steps where the sb3-trust entry's run of that seed evaluates (its rollout size), so every "
        "evaluation plays the same episodes as that run's. The rows repeat under each algorithm (same seeds, same "
        "episodes: the same numbers), and their clocks and machine speed are *n/a*.",
        "- **Clocks**: wall seconds inside `learn()` without the evaluations, and the run process's CPU seconds "
        "(`time.process_time`) over the same spans. The machine is shared: when it is busy the wall clock "
        "overstates the time a run needs on a quiet core, and CPU seconds are close to it. The load average at each "
        "evaluation is in the CSV (mean per run in the tables). The machines differ too (one session's stepped "
        f"MuJoCo 2.4x slower than another's), so each run first measures raw {SPEED_ENV} with random actions drawn "
        f"beforehand ({SPEED_STEPS:,} steps, in its own process, beside whatever runs on the other core): "
        "*machine* in the tables. Compare clocks of runs only where it agrees; runs from before the column have "
        "none (*not measured*).",
        "- **Time to a return**: the first evaluation whose mean return reaches the threshold (3,000 on all four "
        "MuJoCo envs), with its training clocks; resolved to the evaluation interval. The summary gives how many "
        "runs reached it and the median over those runs.",
        f"- **Statistics**: the mean of the 5 final returns and its percentile bootstrap 95% interval "
        f"({args.resamples:,} resamples of the seeds); sb3-trust - rl-zoo: the mean of the per-seed differences on "
        "the same seeds and its percentile bootstrap interval (seeds resampled together). Verdict: *better* if the "
        "interval lies above 0, *worse* if below, otherwise *at least as good (contains 0)*: the issue's criterion "
        "is met unless it says *worse*. With 5 seeds a percentile bootstrap has few distinct resamples and its "
        "intervals are too narrow: read them as evidence about these seeds, not as tests at the 5% level.",
        "- **Published numbers** are MuJoCo v3 results at 1M steps (RL Zoo `benchmark.md`: one seed; sb3-contrib's "
        "TRPO documentation: 3 seeds); these runs use the v5 envs, whose details differ (Gymnasium's MuJoCo "
        "version notes), so they are a guide, not a same-task comparison.",
        "",
    ]


def runs_lines(args: argparse.Namespace, rows: list[dict[str, Any]]) -> list[str]:
    lines = ["## Runs and commands", ""]
    if rows:
        by_commit: dict[str, int] = defaultdict(int)
        for row in rows:
            if row["final"]:
                by_commit[row["commit"]] += 1
        loads = [row["load1"] for row in rows]
        lines.append(
            "Finished runs by sb3-trust commit: "
            + (", ".join(f"{commit}: {n}" for commit, n in sorted(by_commit.items())) or "none")
            + f". Load average at the evaluations: {min(loads):.2f} to {max(loads):.2f} (median "
            f"{float(np.median(loads)):.2f}). CPUs of the finished runs: "
            + ", ".join(
                f"{cpu or 'not recorded'}: {n}"
                for cpu, n in sorted(Counter(row["cpu"] for row in rows if row["final"]).items(), key=lambda x: -x[1])
            )
            + "."
        )
        speeds = sorted({row["machine_steps_per_s"] for row in rows if row["machine_steps_per_s"] is not None})
        if speeds:
            lines[-1] += (
                f" Machine speed at the runs' starts ({SPEED_ENV} raw steps/s): {fmt(speeds[0], 0)} to "
                f"{fmt(speeds[-1], 0)} ({len(speeds)} runs measured)."
            )
        lines.append("")
    csv_name = _relative(args.csv)
    lines += [
        "```bash",
        "# the rl-zoo entries (independent of the tuner), TRPO first; resumable",
        f"PYTHONPATH=$PWD nohup nice -n 10 python scripts/bench_mujoco.py --entries rl-zoo --append --csv {csv_name} "
        "> bench1m.log 2>&1 &",
        "# the sb3-trust entries, once the tuned entries are in zoo_configs/",
        "PYTHONPATH=$PWD nohup nice -n 10 python scripts/bench_mujoco.py --entries sb3-trust --append "
        f"--csv {csv_name} > bench1m-trust.log 2>&1 &",
        "# this report and the plots, from the CSV",
        f"python scripts/bench_mujoco.py --report-only --csv {csv_name}",
        "```",
    ]
    return lines


def plot_curves(records: dict[RunKey, RunRecord], csv_path: Path, resamples: int) -> dict[str, Path]:
    """``<csv stem>_<env>.png``: mean evaluation return over seeds (and success rate where reported) per algo and
    entry, with its 95% bootstrap band, the best published on-policy result and the threshold."""
    if not records:
        return {}
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    by_env: dict[str, dict[tuple[str, str], list[RunRecord]]] = defaultdict(lambda: defaultdict(list))
    for key, record in sorted(records.items()):
        by_env[key[1]][(key[0], key[2])].append(record)
    colors = {"trpo": "tab:blue", "ppo": "tab:orange"}
    styles = {"sb3-trust": "-", "rl-zoo": "--", NEVER_MOVES: ":"}
    paths = {}
    for env_id, groups in by_env.items():
        success = any(row["success_rate"] is not None for rs in groups.values() for r in rs for row in r.rows)
        keys = ["mean_return", "success_rate"] if success else ["mean_return"]
        figure, axes = plt.subplots(1, len(keys), figsize=(7 * len(keys), 4.5), squeeze=False)
        for (algo, entry), runs in sorted(groups.items()):
            by_step: dict[int, list[dict[str, Any]]] = defaultdict(list)
            for run in runs:
                for row in run.rows:
                    by_step[row["step"]].append(row)
            steps = sorted(by_step)
            finished = sum(1 for run in runs if run.final)
            for axis, key in zip(axes[0], keys, strict=True):
                scale = 100.0 if key == "success_rate" else 1.0
                values = [[scale * (row[key] or 0.0) for row in by_step[step]] for step in steps]
                mean = [float(np.mean(v)) for v in values]
                (line,) = axis.plot(
                    steps,
                    mean,
                    styles[entry],
                    color=colors[algo],
                    label=f"{algo.upper()} {entry} ({finished}/{len(runs)} runs done)",
                )
                bands = np.array([bootstrap_interval(v, resamples) for v in values])
                axis.fill_between(steps, bands[:, 0], bands[:, 1], color=line.get_color(), alpha=0.12, linewidth=0)
        axis = axes[0][0]
        if env_id in BEST_PUBLISHED:
            goal, algo = BEST_PUBLISHED[env_id]
            axis.axhline(
                goal, color="black", linestyle="-.", linewidth=1, label=f"best published ({algo}, v3): {goal:,.0f}"
            )
        if env_id in THRESHOLDS:
            axis.axhline(
                THRESHOLDS[env_id],
                color="gray",
                linestyle=":",
                linewidth=1,
                label=f"{THRESHOLDS[env_id]:,.0f} (time-to-return threshold)",
            )
        axis.set_ylabel("mean evaluation return (deterministic)")
        if success:
            axes[0][1].set_ylabel("success rate (%)")
        for axis in axes[0]:
            axis.set_xlabel("environment steps")
            axis.grid(alpha=0.3)
            axis.legend(loc="best", fontsize=8)
        figure.suptitle(f"{env_id}: mean over seeds, shaded 95% bootstrap interval")
        figure.tight_layout()
        path = csv_path.with_name(f"{csv_path.stem}_{env_id}.png")
        figure.savefig(path, dpi=110)
        plt.close(figure)
        paths[env_id] = path
    return paths


# --- command line ----------------------------------------------------------------------------------------------


class _Formatter(argparse.ArgumentDefaultsHelpFormatter, argparse.RawDescriptionHelpFormatter):
    pass


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(
        description="1M-step benchmark: sb3-trust's shipped entries and RL Zoo's hyperparameters (trained by "
        "sb3-trust's algorithms) on the same seeds; deterministic evaluations at fixed intervals into a CSV, a "
        "markdown report and learning-curve PNGs beside it.",
        formatter_class=_Formatter,
        epilog="examples:\n"
        "  PYTHONPATH=$PWD nice -n 10 python scripts/bench_mujoco.py --entries rl-zoo --append\n"
        "  python scripts/bench_mujoco.py --report-only\n"
        "  PYTHONPATH=$PWD python scripts/bench_mujoco.py --envs Hopper-v5 --seeds 1000000 --timesteps 20000 "
        "--eval-freq 5000 --csv /tmp/smoke.csv   # smoke test",
    )
    parser.add_argument("--algos", nargs="+", choices=ALGOS, default=ALGOS, help="algorithms, in run order")
    parser.add_argument(
        "--envs",
        nargs="+",
        choices=MUJOCO_ENVS + MANIPULATION_ENVS,
        default=MUJOCO_ENVS,
        metavar="ENV_ID",
        help=f"envs: {', '.join(MUJOCO_ENVS)}, or the manipulation envs {', '.join(MANIPULATION_ENVS)} (sb3-trust "
        f"entries and {NEVER_MOVES}, success rate)",
    )
    parser.add_argument(
        "--entries",
        nargs="+",
        choices=ENTRIES,
        default=ENTRIES,
        help=f"entries to run (rl-zoo: MuJoCo envs only; {NEVER_MOVES}: zero actions, manipulation envs only)",
    )
    parser.add_argument(
        "--seeds", nargs="+", type=int, default=BENCHMARK_SEEDS, help=f"benchmark seeds (>= {SEED_FLOOR:,})"
    )
    parser.add_argument("--timesteps", type=int, default=DEFAULT_BUDGET, help="environment steps per run")
    parser.add_argument("--eval-freq", type=int, default=DEFAULT_EVAL_FREQ, help="evaluate every this many steps")
    parser.add_argument(
        "--eval-episodes", type=int, default=DEFAULT_EVAL_EPISODES, help="deterministic episodes per evaluation"
    )
    parser.add_argument(
        "--csv",
        type=Path,
        default=DEFAULT_CSV,
        help="CSV of every evaluation; the report (.md), the PNGs and the configurations (_configs.yml) go beside it",
    )
    parser.add_argument(
        "--zoo-configs", type=Path, default=ROOT / "zoo_configs", help="folder of the sb3-trust entries (<algo>.yml)"
    )
    parser.add_argument(
        "--append",
        action="store_true",
        help="continue the runs in --csv: runs with a final row are skipped, unfinished ones restart",
    )
    parser.add_argument("--report-only", action="store_true", help="train nothing: rebuild the report from --csv")
    parser.add_argument("--resamples", type=int, default=10_000, help="bootstrap resamples")
    parser.add_argument(
        "--write",
        nargs="+",
        type=Path,
        default=[],
        metavar="FILE",
        help="also write the goal's table between {} and {} in each FILE (README.md)".format(*markers(TABLE_BLOCK)),
    )
    args = parser.parse_args(argv)
    for name in ("timesteps", "eval_freq", "eval_episodes", "resamples"):
        if getattr(args, name) < 1:
            parser.error(f"--{name.replace('_', '-')} must be at least 1, got {getattr(args, name)}")
    low = [seed for seed in args.seeds if not SEED_FLOOR <= seed < 2**32 - 20_000]
    if low:
        parser.error(
            f"--seeds {low[0]}: benchmark seeds are {SEED_FLOOR:,} and up (below 2**32 - 20,000), apart from every "
            "tuning seed (see the report's Method)"
        )
    for name in ("algos", "envs", "entries", "seeds"):
        setattr(args, name, list(dict.fromkeys(getattr(args, name))))
    args.csv = args.csv.resolve()
    return args


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    command = "python " + shlex.join(sys.argv if argv is None else [sys.argv[0], *argv])
    print(f"$ {command}", file=sys.stderr, flush=True)
    ok = True
    try:
        check_header(args.csv)
        for target in args.write:
            try:
                require_markers(target, TABLE_BLOCK)
            except MarkerError as error:
                raise BenchmarkError(f"--write: {error}") from error
        if not args.report_only:
            ok = train_all(args)
        report = write_report(args)
    except BenchmarkError as error:
        print(f"bench_mujoco: error: {error}", file=sys.stderr)
        return EXIT_BAD_INPUT
    print(f"report: {report}", file=sys.stderr)
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
