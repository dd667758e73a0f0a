"""Learning benchmark: sb3-trust against the reference implementations at equal environment steps.

TRPO against ``sb3_contrib.TRPO``, PPO against ``stable_baselines3.PPO`` (and optionally A2C against
``stable_baselines3.A2C``), identical hyperparameters and network on both sides, several seeds per environment.
Every run (one implementation, algorithm, environment and seed) is a fresh process with
``torch.set_num_threads(1)``; during ``learn()`` a callback evaluates the policy with SB3's
``evaluate_policy`` (deterministic episodes on a separate, separately seeded environment) every
``--eval-freq`` steps and at the end.

Run ``python scripts/bench_learning.py --help`` for the settings, the method and the verdict rule. Output:
``scripts/results/learning.csv`` (one row per evaluation point), one learning-curve PNG per algorithm and
environment, and a markdown report (printed and written next to the CSV, ``learning.md``).
"""

from __future__ import annotations

import argparse
import concurrent.futures
import copy
import csv
import inspect
import math
import multiprocessing
import os
import platform
import shlex
import sys
import time
import traceback
from collections import Counter, defaultdict
from dataclasses import dataclass
from datetime import datetime, timezone
from pathlib import Path
from typing import Any

import numpy as np
from _machine import cpu_model, git_commit  # scripts/_machine.py, beside this script

RESULTS_DIR = Path(__file__).resolve().parent / "results"
DEFAULT_ENVS = ["HalfCheetah-v5", "Hopper-v5", "Walker2d-v5"]
ALGOS = ["trpo", "ppo", "a2c"]
IMPLS = ["ours", "reference"]
REFERENCE_NAMES = {"trpo": "sb3-contrib TRPO", "ppo": "SB3 PPO", "a2c": "SB3 A2C"}
EVAL_SEED_OFFSET = 10_000
BASE_TARGET_KL = 0.01
CSV_FIELDS = [
    "impl",
    "algo",
    "env",
    "seed",
    "timesteps",
    "mean_return",
    "success_rate",
    "wall_seconds_so_far",
    "std_return",
    "eval_seconds_so_far",
    "final",
    "target_kl",
    "cg_damping",
    "normalize",
    "net",
    "commit",  # sb3-trust's commit the run was made at (a CSV without this column reads as "unknown")
]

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

# PPO: sb3-trust's defaults are the specification's; SB3's PPO is configured to the same values and network
SB3_PPO_SPEC: dict[str, Any] = dict(ent_coef=0.01, n_steps=2048, batch_size=64, n_epochs=10)
PPO_NET = [256, 256]

# A2C: identical hyperparameters on both (as scripts/bench_throughput.py), separate 256-256 ReLU networks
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
A2C_NET = [256, 256]


def trpo_defaults() -> dict[str, Any]:
    import sb3_contrib

    signature = inspect.signature(sb3_contrib.TRPO.__init__).parameters
    return {key: signature[key].default for key in _TRPO_KEYS}


# --- one run (in its own process) -------------------------------------------------------------------------


@dataclass(frozen=True)
class RunSpec:
    impl: str  # "ours" or "reference"
    algo: str
    env_id: str
    seed: int
    timesteps: int
    eval_freq: int
    eval_episodes: int
    normalize: bool
    trpo_kl: str
    trpo_net: int
    torch_threads: int

    @property
    def label(self) -> str:
        name = f"sb3-trust {self.algo.upper()}" if self.impl == "ours" else REFERENCE_NAMES[self.algo]
        return f"{name} {self.env_id} seed {self.seed}"


def kl_dimensions(action_space: Any) -> int:
    """The number of per-dimension KL terms that sb3-contrib averages and sb3-trust sums (SB3's
    ``kl_divergence`` returns one per action dimension for Gaussian and Bernoulli distributions; Categorical
    and MultiCategorical KLs are already joint)."""
    from gymnasium import spaces

    if isinstance(action_space, (spaces.Box, spaces.MultiBinary)):
        return int(np.prod(action_space.shape))
    return 1


def trpo_kl_settings(trpo_kl: str, d: int) -> dict[str, dict[str, Any]]:
    """``target_kl``, ``cg_damping`` (and sb3-trust's ``kl_action_reduction``) of each side for --trpo-kl."""
    damping = trpo_defaults()["cg_damping"]
    reference: dict[str, Any] = {"target_kl": BASE_TARGET_KL, "cg_damping": damping}
    if trpo_kl == "same":
        ours: dict[str, Any] = {**reference, "kl_action_reduction": "mean"}
    elif trpo_kl == "matched":
        ours = {"target_kl": BASE_TARGET_KL * d, "cg_damping": damping, "kl_action_reduction": "sum"}
    else:  # exact
        ours = {"target_kl": BASE_TARGET_KL * d, "cg_damping": damping * d, "kl_action_reduction": "sum"}
    return {"ours": ours, "reference": reference}


def build_model(spec: RunSpec) -> tuple[Any, Any, Any]:
    """(model, training env, evaluation env) for one run."""
    import sb3_contrib
    import stable_baselines3
    import torch as th
    from gymnasium import spaces
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

    import sb3_trust

    env = make_vec_env(spec.env_id, n_envs=1, seed=spec.seed, vec_env_cls=DummyVecEnv)
    eval_env = make_vec_env(spec.env_id, n_envs=1, seed=EVAL_SEED_OFFSET + spec.seed, vec_env_cls=DummyVecEnv)
    policy = "MultiInputPolicy" if isinstance(env.observation_space, spaces.Dict) else "MlpPolicy"
    ours = spec.impl == "ours"
    policy_kwargs: dict[str, Any] = {}
    if spec.normalize:
        if ours:
            policy_kwargs["normalize_observations"] = True
        else:
            env = VecNormalize(env, norm_obs=True, norm_reward=False)
            eval_env = VecNormalize(eval_env, training=False, norm_obs=True, norm_reward=False)
    common: dict[str, Any] = dict(seed=spec.seed, device="cpu", verbose=0)

    model: Any
    if spec.algo == "ppo":
        if ours:
            model = sb3_trust.PPO(policy, env, policy_kwargs=policy_kwargs or None, **common)
        else:
            policy_kwargs.update(net_arch=dict(pi=PPO_NET, vf=PPO_NET), activation_fn=th.nn.Tanh)
            model = stable_baselines3.PPO(policy, env, policy_kwargs=policy_kwargs, **SB3_PPO_SPEC, **common)
    elif spec.algo == "trpo":
        net = [spec.trpo_net, spec.trpo_net]
        policy_kwargs.update(net_arch=dict(pi=net, vf=net), activation_fn=th.nn.Tanh)
        kwargs = {**trpo_defaults(), **trpo_kl_settings(spec.trpo_kl, kl_dimensions(env.action_space))[spec.impl]}
        cls = sb3_trust.TRPO if ours else sb3_contrib.TRPO
        model = cls(policy, env, policy_kwargs=policy_kwargs, **kwargs, **common)
    elif spec.algo == "a2c":
        policy_kwargs.update(net_arch=dict(pi=A2C_NET, vf=A2C_NET), activation_fn=th.nn.ReLU)
        if ours:
            model = sb3_trust.A2C(policy, env, policy_kwargs=policy_kwargs, **A2C_COMMON, **common)
        else:
            model = stable_baselines3.A2C(
                policy, env, policy_kwargs=policy_kwargs, use_rms_prop=False, **A2C_COMMON, **common
            )
    else:
        raise ValueError(f"unknown algorithm {spec.algo!r}")
    return model, env, eval_env


def make_eval_callback(spec: RunSpec, train_env: Any, eval_env: Any) -> Any:
    """An EvalCallback-like callback recording (timesteps, mean return, success rate) at step 0, every
    ``eval_freq`` steps and (via :meth:`evaluate`) at the end; evaluation time is kept off the wall clock."""
    from stable_baselines3.common.callbacks import BaseCallback
    from stable_baselines3.common.evaluation import evaluate_policy
    from stable_baselines3.common.vec_env import VecNormalize

    class LearningCurveCallback(BaseCallback):
        def __init__(self) -> None:
            super().__init__()
            self.rows: list[dict[str, Any]] = []
            self.next_eval = spec.eval_freq
            self.start = 0.0
            self.eval_seconds = 0.0

        def _on_training_start(self) -> None:
            self.start = time.perf_counter()
            self.evaluate()

        def _on_step(self) -> bool:
            if self.num_timesteps >= self.next_eval:
                while self.next_eval <= self.num_timesteps:
                    self.next_eval += spec.eval_freq
                self.evaluate()
            return True

        def training_seconds(self) -> float:
            return time.perf_counter() - self.start - self.eval_seconds

        def evaluate(self) -> None:
            timesteps = self.model.num_timesteps
            if self.rows and self.rows[-1]["timesteps"] == timesteps:
                return
            wall = self.training_seconds()
            start = time.perf_counter()
            if isinstance(train_env, VecNormalize) and isinstance(eval_env, VecNormalize):
                eval_env.obs_rms = copy.deepcopy(train_env.obs_rms)  # the training statistics, frozen
            successes: list[float] = []

            def log_success(locals_: dict[str, Any], globals_: dict[str, Any]) -> None:
                if locals_["done"]:
                    success = locals_["info"].get("is_success")
                    if success is not None:
                        successes.append(float(success))

            returns, _ = evaluate_policy(
                self.model,
                eval_env,
                n_eval_episodes=spec.eval_episodes,
                deterministic=True,
                return_episode_rewards=True,
                callback=log_success,
                warn=False,
            )
            self.eval_seconds += time.perf_counter() - start
            self.rows.append(
                dict(
                    timesteps=timesteps,
                    mean_return=float(np.mean(returns)),
                    std_return=float(np.std(returns)),
                    success_rate=float(np.mean(successes)) if successes else float("nan"),
                    wall_seconds_so_far=wall,
                    eval_seconds_so_far=self.eval_seconds,
                    final=0,
                )
            )

    return LearningCurveCallback()


def run_one(spec: RunSpec) -> dict[str, Any]:
    """Train and evaluate one run; returns its CSV rows and timings. Runs in a worker process."""
    import torch as th

    th.set_num_threads(spec.torch_threads)
    model, env, eval_env = build_model(spec)
    callback = make_eval_callback(spec, env, eval_env)
    try:
        model.learn(spec.timesteps, callback=callback)
        callback.evaluate()  # at the end (learn() completes its last rollout: num_timesteps >= timesteps)
        wall = callback.training_seconds()
        callback.rows[-1]["final"] = 1
    finally:
        env.close()
        eval_env.close()
    settings: dict[str, Any] = {"target_kl": "", "cg_damping": "", "net": ""}
    if spec.algo == "trpo":
        settings.update(target_kl=model.target_kl, cg_damping=model.cg_damping, net=f"{spec.trpo_net}x2 Tanh")
    elif spec.algo == "ppo":
        settings["net"] = "256x2 Tanh"
    else:
        settings["net"] = "256x2 ReLU"
    rows = [
        dict(
            impl=spec.impl,
            algo=spec.algo,
            env=spec.env_id,
            seed=spec.seed,
            normalize=int(spec.normalize),
            **settings,
            **row,
        )
        for row in callback.rows
    ]
    return {"rows": rows, "wall_seconds": wall, "eval_seconds": callback.eval_seconds}


# --- statistics and verdict -------------------------------------------------------------------------------


def bootstrap_interval(values: list[float], resamples: int, seed: int = 0) -> tuple[float, float]:
    """Percentile bootstrap 95% interval of the mean (``resamples`` resamples with replacement)."""
    data = np.asarray(values, dtype=float)
    if len(data) == 0:
        return float("nan"), float("nan")
    if len(data) == 1:
        return float(data[0]), float(data[0])
    rng = np.random.default_rng(seed)
    means = data[rng.integers(0, len(data), size=(resamples, len(data)))].mean(axis=1)
    low, high = np.percentile(means, [2.5, 97.5])
    return float(low), float(high)


def bootstrap_difference(
    ours: list[float], reference: list[float], resamples: int, seed: int = 0
) -> tuple[float, float]:
    """Percentile bootstrap 95% interval of ``mean(ours) - mean(reference)``, each side's seeds resampled
    with replacement independently (``resamples`` times)."""
    a, b = np.asarray(ours, dtype=float), np.asarray(reference, dtype=float)
    rng = np.random.default_rng(seed)
    ours_means = a[rng.integers(0, len(a), size=(resamples, len(a)))].mean(axis=1)
    reference_means = b[rng.integers(0, len(b), size=(resamples, len(b)))].mean(axis=1)
    differences = ours_means - reference_means
    low, high = np.percentile(differences, [2.5, 97.5])
    return float(low), float(high)


def verdict(ours: dict[str, Any], ref: dict[str, Any], margin: float) -> str:
    """Ours against the reference from the bootstrap interval of the difference of mean final returns; see the
    'verdict' section of --help. ``ours``/``ref``: :func:`summarize`'s statistics (``diff_low``/``diff_high`` on
    ours); ``margin``: the tolerated shortfall as a fraction of the reference's mean (in absolute value)."""
    if ours["n"] < 2 or ref["n"] < 2:
        return "n/a (fewer than 2 seeds on a side)"
    low, high = ours["diff_low"], ours["diff_high"]
    if not all(math.isfinite(v) for v in (low, high, ref["mean"])):
        return "n/a (missing results)"
    tolerated = margin * abs(ref["mean"])
    if low > 0:
        return "better"
    if high < 0:
        return "worse" if low < -tolerated else f"worse, by less than {margin:.0%}"
    if low >= -tolerated:
        return f"at least as good (within {margin:.0%})"
    return "not shown (the interval is too wide)"


# --- report -----------------------------------------------------------------------------------------------


def read_csv(path: Path) -> list[dict[str, Any]]:
    rows = []
    with path.open(newline="") as f:
        for row in csv.DictReader(f):
            parsed: dict[str, Any] = dict(row)
            parsed["seed"] = int(row["seed"])
            parsed["timesteps"] = int(row["timesteps"])
            parsed["final"] = int(row["final"])
            parsed["commit"] = row.get("commit") or "unknown"
            for key in ("mean_return", "success_rate", "wall_seconds_so_far"):
                parsed[key] = float(row[key]) if row[key] not in ("", "nan") else float("nan")
            rows.append(parsed)
    return rows


def fmt(value: float, digits: int | None = None) -> str:
    """``value`` with ``digits`` decimals; by default 1, or 3 for values under 10 in magnitude (FetchReach's
    returns are around -1)."""
    if not math.isfinite(value):
        return "-"
    if digits is None:
        digits = 3 if abs(value) < 10 else 1
    return f"{value:,.{digits}f}"


def summarize(rows: list[dict[str, Any]], resamples: int) -> dict[tuple[str, str], dict[str, dict[str, Any]]]:
    """(algo, env) -> impl -> statistics of the final evaluations over seeds."""
    finals: dict[tuple[str, str, str], dict[int, dict[str, Any]]] = defaultdict(dict)
    for row in rows:
        if row["final"]:
            finals[(row["algo"], row["env"], row["impl"])][row["seed"]] = row
    out: dict[tuple[str, str], dict[str, dict[str, Any]]] = defaultdict(dict)
    for (algo, env, impl), by_seed in sorted(finals.items()):
        seeds = sorted(by_seed)
        returns = [by_seed[s]["mean_return"] for s in seeds]
        successes = [by_seed[s]["success_rate"] for s in seeds]
        low, high = bootstrap_interval(returns, resamples)
        out[(algo, env)][impl] = dict(
            n=len(seeds),
            seeds=seeds,
            returns=returns,
            mean=float(np.mean(returns)),
            low=low,
            high=high,
            success=float(np.mean(successes)) if all(math.isfinite(s) for s in successes) else float("nan"),
            wall=float(np.mean([by_seed[s]["wall_seconds_so_far"] for s in seeds])),
            timesteps=sorted({by_seed[s]["timesteps"] for s in seeds}),
        )
    for impls in out.values():
        if "ours" in impls and "reference" in impls:
            ours = impls["ours"]
            ours["diff_low"], ours["diff_high"] = bootstrap_difference(
                ours["returns"], impls["reference"]["returns"], resamples
            )
    return out


def report_tables(rows: list[dict[str, Any]], resamples: int, margin: float) -> list[str]:
    lines: list[str] = []
    for (algo, env), impls in summarize(rows, resamples).items():
        has_success = any(math.isfinite(s["success"]) for s in impls.values())
        steps = sorted({t for s in impls.values() for t in s["timesteps"]})
        lines += [
            f"### {algo.upper()} on {env} ({', '.join(f'{t:,}' for t in steps)} steps per run)",
            "",
            "| impl | final mean return | 95% bootstrap CI | per-seed finals"
            + (" | success rate" if has_success else "")
            + " | wall s/run | ours - reference, 95% CI | verdict |",
            "|---|---:|---:|---" + ("|---:" if has_success else "") + "|---:|---:|---|",
        ]
        for impl in IMPLS:
            if impl not in impls:
                continue
            s = impls[impl]
            name = "sb3-trust" if impl == "ours" else REFERENCE_NAMES[algo]
            per_seed = ", ".join(f"{seed}: {fmt(r)}" for seed, r in zip(s["seeds"], s["returns"], strict=True))
            difference = ""
            if impl == "ours" and "reference" in impls:
                judged = verdict(s, impls["reference"], margin)
                gap = s["mean"] - impls["reference"]["mean"]
                difference = f"{fmt(gap)} [{fmt(s['diff_low'])}, {fmt(s['diff_high'])}]"
            else:
                judged = "n/a (no reference runs)" if impl == "ours" else "(reference)"
            success = f" | {fmt(100 * s['success'], 0)}%" if has_success else ""
            lines.append(
                f"| {name} | {fmt(s['mean'])} | [{fmt(s['low'])}, {fmt(s['high'])}] | {per_seed}{success} | "
                f"{fmt(s['wall'], 0)} | {difference} | {judged} |"
            )
        if "ours" in impls and "reference" in impls and impls["ours"]["seeds"] != impls["reference"]["seeds"]:
            lines.append("")
            lines.append(
                f"Note: different seeds finished ({impls['ours']['seeds']} against {impls['reference']['seeds']})."
            )
        lines.append("")
    return lines


def plot_curves(rows: list[dict[str, Any]], out_dir: Path, resamples: int) -> list[Path]:
    """One PNG per (algo, env): mean evaluation return over seeds and its 95% bootstrap band, both impls."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    curves: dict[tuple[str, str], dict[str, dict[int, dict[int, dict[str, Any]]]]] = defaultdict(
        lambda: defaultdict(lambda: defaultdict(dict))
    )
    for row in rows:
        curves[(row["algo"], row["env"])][row["impl"]][row["timesteps"]][row["seed"]] = row
    paths = []
    for (algo, env), impls in sorted(curves.items()):
        has_success = any(
            math.isfinite(r["success_rate"]) for by_t in impls.values() for by_s in by_t.values() for r in by_s.values()
        )
        n_axes = 2 if has_success else 1
        fig, axes = plt.subplots(1, n_axes, figsize=(6.5 * n_axes, 4.2), squeeze=False)
        for impl in IMPLS:
            if impl not in impls:
                continue
            name = "sb3-trust" if impl == "ours" else REFERENCE_NAMES[algo]
            by_t = impls[impl]
            # points every seed reached (the same schedule on every run)
            n_seeds = len({s for by_s in by_t.values() for s in by_s})
            ts = [t for t in sorted(by_t) if len(by_t[t]) == n_seeds]
            keys = ["mean_return", "success_rate"] if has_success else ["mean_return"]
            for ax, key in zip(axes[0], keys, strict=True):
                values = [[by_t[t][s][key] for s in sorted(by_t[t])] for t in ts]
                scale = 100.0 if key == "success_rate" else 1.0
                mean = np.array([scale * np.mean(v) for v in values])
                bands = np.array([bootstrap_interval([scale * x for x in v], resamples) for v in values])
                (line,) = ax.plot(ts, mean, label=f"{name} ({n_seeds} seeds)")
                if len(bands):
                    ax.fill_between(ts, bands[:, 0], bands[:, 1], color=line.get_color(), alpha=0.2, linewidth=0)
        axes[0][0].set_ylabel("mean evaluation return (deterministic)")
        if has_success:
            axes[0][1].set_ylabel("success rate (%)")
        for ax in axes[0]:
            ax.set_xlabel("environment steps")
            ax.grid(alpha=0.3)
            ax.legend(loc="best")
        fig.suptitle(f"{algo.upper()} on {env}: mean over seeds, shaded 95% bootstrap interval")
        fig.tight_layout()
        path = out_dir / f"learning_{algo}_{env}.png"
        fig.savefig(path, dpi=120)
        plt.close(fig)
        paths.append(path)
    return paths


# --- machine --------------------------------------------------------------------------------------------------


def machine_lines(threads: int) -> list[str]:
    import gymnasium as gym
    import mujoco
    import sb3_contrib
    import stable_baselines3
    import torch as th

    import sb3_trust

    load = ", ".join(f"{x:.2f}" for x in os.getloadavg())
    return [
        f"- CPU: {cpu_model()} ({os.cpu_count()} logical cores visible), load average at start: {load}",
        f"- {platform.platform()}, Python {platform.python_version()}",
        f"- torch {th.__version__} ({threads} thread per run), stable-baselines3 {stable_baselines3.__version__}, "
        f"sb3-contrib {sb3_contrib.__version__}, sb3-trust {sb3_trust.__version__} @ {git_commit()}",
        f"- gymnasium {gym.__version__}, mujoco {mujoco.__version__}, numpy {np.__version__}",
    ]


def settings_lines(args: argparse.Namespace) -> list[str]:
    import gymnasium as gym

    import sb3_trust  # noqa: F401  (registers the Fetch environments)

    lines = [
        f"- algorithms {', '.join(a.upper() for a in args.algos)}; seeds {args.seeds}; {args.timesteps:,} steps per "
        f"run (learn() completes its last rollout); evaluation every {args.eval_freq:,} steps, at step 0 and at "
        f"the end, {args.eval_episodes} deterministic episodes on a separate env seeded {EVAL_SEED_OFFSET} + seed",
        f"- observation normalization: {'on' if args.normalize else 'off'}"
        + (
            " (sb3-trust: policy_kwargs normalize_observations=True; reference: VecNormalize(norm_reward=False), "
            "evaluated with its training statistics frozen)"
            if args.normalize
            else ""
        ),
    ]
    if "trpo" in args.algos:
        lines.append(
            f"- TRPO: sb3-contrib's defaults on both, net pi/vf [{args.trpo_net}, {args.trpo_net}] Tanh; "
            f"--trpo-kl {args.trpo_kl}:"
        )
        for env_id in args.envs:
            env = gym.make(env_id)
            d = kl_dimensions(env.action_space)
            env.close()
            kl = trpo_kl_settings(args.trpo_kl, d)
            lines.append(
                f"  - {env_id} (d={d}): sb3-contrib target_kl={kl['reference']['target_kl']:g} on the KL averaged "
                f"over action dimensions, cg_damping={kl['reference']['cg_damping']:g}; sb3-trust "
                f"target_kl={kl['ours']['target_kl']:g} on the KL "
                f"{'summed' if kl['ours']['kl_action_reduction'] == 'sum' else 'averaged'} over "
                f"them, cg_damping={kl['ours']['cg_damping']:g}"
            )
    return lines


# --- command line -----------------------------------------------------------------------------------------


class _Formatter(argparse.ArgumentDefaultsHelpFormatter, argparse.RawDescriptionHelpFormatter):
    pass


EPILOG = f"""\
algorithms (identical hyperparameters and network on both sides):
  ppo   sb3_trust.PPO(policy, env) at its (the specification's) defaults against stable_baselines3.PPO with
        ent_coef=0.01, n_steps=2048, batch_size=64, n_epochs=10, policy_kwargs net_arch pi/vf [256, 256],
        activation_fn Tanh (the other values are already equal: lr 3e-4, gamma 0.99, GAE 0.95, clip 0.2,
        vf_coef 0.5, max_grad_norm 0.5, Adam eps 1e-5). sb3-trust normalizes advantages over the rollout,
        SB3 per minibatch.
  trpo  sb3_trust.TRPO against sb3_contrib.TRPO, both with sb3-contrib's default hyperparameters passed
        explicitly and net_arch pi/vf [--trpo-net]x2, Tanh.
  a2c   sb3_trust.A2C against stable_baselines3.A2C(use_rms_prop=False) (both Adam): n_steps=5,
        learning_rate=1e-3, gamma=0.99, gae_lambda=1.0, ent_coef=0, vf_coef=0.5, max_grad_norm=0.5, both with
        separate pi/vf [256, 256] ReLU networks (as scripts/bench_throughput.py's a2c-spec).
  "MultiInputPolicy" on Dict observation spaces (FetchReachDense-v4: the success-rate column and plot appear
  when the env reports info["is_success"]), "MlpPolicy" otherwise.

TRPO's trust region (--trpo-kl):
  sb3-contrib bounds the KL averaged over batch and action dimensions, as sb3-trust does by default
  (kl_action_reduction="mean"); with kl_action_reduction="sum" sb3-trust bounds the joint distribution's KL,
  d times larger (d: the action dimension; 6 on HalfCheetah and Walker2d, 3 on Hopper, 4 on FetchReach).
  same     default arguments on both (target_kl={BASE_TARGET_KL}, the same constraint): the same update
  matched  sb3-trust with kl_action_reduction="sum" and target_kl={BASE_TARGET_KL}*d: the same constraint on the KL;
           the same cg_damping on both, which relative to the d-times-larger Fisher matrix is d times weaker,
           so the step directions differ
  exact    as matched, and cg_damping*d for sb3-trust: the same update as sb3-contrib's, up to rounding
  The values used are printed per environment and stored in the CSV.

method:
  One fresh process per run (impl, algo, env, seed), spawned, torch.set_num_threads(--torch-threads); runs
  go in the order env, seed, algo, implementation (the two implementations adjacent in time, their order
  alternating with the seed), --jobs at a time. Training env: make_vec_env(env, n_envs=1, seed=seed) and
  model seed=seed. A BaseCallback evaluates with stable_baselines3's evaluate_policy, deterministic, on a
  separate make_vec_env env seeded {EVAL_SEED_OFFSET} + seed (the same evaluation episodes for both
  implementations at every evaluation point), at step 0, whenever num_timesteps crosses a multiple of
  --eval-freq, and at the end. wall_seconds_so_far and 'wall s/run' are training time, evaluations excluded.
  Final return of a run: its last evaluation. Table: mean of the final returns over seeds, its percentile
  bootstrap 95% interval ({{resamples}} resamples of the seeds, numpy), the per-seed finals, the mean
  training wall time per run.

verdict (on sb3-trust's row), from the percentile bootstrap 95% interval of the difference of mean final
returns, ours - reference (each side's seeds resampled independently, {{resamples}} resamples), and a margin
m = --margin x |reference mean| (default 10%):
  better                           the interval lies above 0
  at least as good (within 10%)    the interval contains 0 and lies above -m: any shortfall is smaller than m
  not shown (the interval is too wide)
                                   the interval contains 0 and reaches below -m: these seeds cannot tell
  worse, by less than 10%          the interval lies below 0 and above -m
  worse                            the interval lies below 0 and reaches below -m
  Fewer than 2 seeds on a side: n/a. With 3 seeds per side the bootstrap has few distinct resamples and
  undercovers (the interval is too narrow), so read "at least as good" as "no sign of a shortfall larger
  than the margin in these seeds", not as a test at the 5% level.

examples:
  python scripts/bench_learning.py                      # TRPO and PPO on 3 MuJoCo envs, 3 seeds, 500k steps
  python scripts/bench_learning.py --envs HalfCheetah-v5 --timesteps 100000 --algos trpo ppo --jobs 2
  python scripts/bench_learning.py --envs FetchReachDense-v4 --normalize --timesteps 200000
  python scripts/bench_learning.py --report-only        # table and plots again from the CSV
  python scripts/bench_learning.py --envs Pendulum-v1 --seeds 0 1 --timesteps 4096 --eval-freq 2048  # smoke
"""


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(
        description="Learning quality of sb3-trust against SB3 / sb3-contrib at equal environment steps: "
        "several seeds, deterministic evaluation on separate environments, mean and 95% bootstrap interval "
        "of the final return, learning-curve PNGs, a CSV of every evaluation point.",
        epilog=EPILOG.replace("{resamples}", "--bootstrap-resamples"),
        formatter_class=_Formatter,
    )
    parser.add_argument("--algos", nargs="+", choices=ALGOS, default=["trpo", "ppo"], help="algorithms to compare")
    parser.add_argument(
        "--impls", nargs="+", choices=IMPLS, default=IMPLS, help="implementations to run (ours: sb3-trust)"
    )
    parser.add_argument("--envs", nargs="+", default=DEFAULT_ENVS, metavar="ENV_ID", help="gymnasium env ids")
    parser.add_argument("--seeds", nargs="+", type=int, default=[0, 1, 2], help="seeds of the runs")
    parser.add_argument("--timesteps", type=int, default=500_000, help="environment steps per run")
    parser.add_argument("--eval-freq", type=int, default=25_000, help="evaluate every this many environment steps")
    parser.add_argument("--eval-episodes", type=int, default=10, help="deterministic episodes per evaluation")
    parser.add_argument(
        "--trpo-kl",
        choices=["same", "matched", "exact"],
        default="same",
        help="how TRPO's target_kl (and cg_damping) is set on each side; see 'TRPO's trust region' below",
    )
    parser.add_argument(
        "--trpo-net", type=int, choices=[64, 256], default=64, help="TRPO's hidden width (pi and vf, 2 layers)"
    )
    parser.add_argument(
        "--normalize",
        action="store_true",
        help="observation normalization: policy_kwargs normalize_observations=True for sb3-trust, "
        "VecNormalize(norm_obs=True, norm_reward=False) for the reference (evaluated through a separate "
        "VecNormalize(training=False) holding a copy of the training statistics)",
    )
    parser.add_argument("--jobs", type=int, default=1, help="runs in parallel (one process each)")
    parser.add_argument("--torch-threads", type=int, default=1, help="torch.set_num_threads in each run")
    parser.add_argument("--bootstrap-resamples", type=int, default=10_000, help="resamples of the bootstrap intervals")
    parser.add_argument(
        "--margin",
        type=float,
        default=0.1,
        help="the verdict's tolerated shortfall, as a fraction of the reference's mean final return",
    )
    parser.add_argument(
        "--csv",
        type=Path,
        default=RESULTS_DIR / "learning.csv",
        help="CSV of every evaluation point (overwritten unless --append; the PNGs and the .md report go in its "
        "directory)",
    )
    parser.add_argument(
        "--append",
        action="store_true",
        help="keep the runs already in --csv and add the new ones (the report covers all); a run whose "
        "implementation, algorithm, env and seed already has a final row is skipped, so an interrupted benchmark "
        "resumes where it stopped",
    )
    parser.add_argument(
        "--report-only", action="store_true", help="train nothing: rebuild the tables and plots from --csv"
    )
    args = parser.parse_args(argv)
    for name in ("timesteps", "eval_freq", "eval_episodes", "jobs", "torch_threads", "bootstrap_resamples"):
        if getattr(args, name) < 1:
            parser.error(f"--{name.replace('_', '-')} must be at least 1")
    if not 0 <= args.margin < math.inf:
        parser.error(f"--margin must be a finite fraction >= 0, got {args.margin}")
    args.algos = list(dict.fromkeys(args.algos))
    args.impls = list(dict.fromkeys(args.impls))
    args.envs = list(dict.fromkeys(args.envs))
    args.seeds = list(dict.fromkeys(args.seeds))
    return args


def run_specs(args: argparse.Namespace) -> list[RunSpec]:
    specs = []
    for env_id in args.envs:
        for i, seed in enumerate(args.seeds):
            for algo in args.algos:
                impls = args.impls if i % 2 == 0 else list(reversed(args.impls))
                for impl in impls:
                    specs.append(
                        RunSpec(
                            impl=impl,
                            algo=algo,
                            env_id=env_id,
                            seed=seed,
                            timesteps=args.timesteps,
                            eval_freq=args.eval_freq,
                            eval_episodes=args.eval_episodes,
                            normalize=args.normalize,
                            trpo_kl=args.trpo_kl,
                            trpo_net=args.trpo_net,
                            torch_threads=args.torch_threads,
                        )
                    )
    return specs


def csv_value(value: Any) -> Any:
    if isinstance(value, float):
        return "nan" if not math.isfinite(value) else f"{value:.6g}"
    return value


def finished_runs(path: Path) -> dict[tuple[str, str, str, int], int]:
    """(impl, algo, env, seed) -> final step count of every run with a final row in the CSV at ``path``; exits
    with a one-line message if the file is not a CSV this script wrote."""
    with path.open(newline="") as f:
        header = next(csv.reader(f), [])
    if header != CSV_FIELDS:
        sys.exit(f"--append: {path} is not a CSV of this benchmark (its columns are not {', '.join(CSV_FIELDS)})")
    return {(r["impl"], r["algo"], r["env"], r["seed"]): r["timesteps"] for r in read_csv(path) if r["final"]}


def train_all(args: argparse.Namespace) -> bool:
    """Run every spec, appending each finished run's rows to the CSV; returns False if a run failed."""
    specs = run_specs(args)
    commit = git_commit()
    args.csv.parent.mkdir(parents=True, exist_ok=True)
    if args.append and args.csv.exists():
        done_before = finished_runs(args.csv)
        # learn() completes its last rollout, so a run of this budget ends at or a rollout past it
        requested = {(s.algo, s.env_id) for s in specs}
        shorter = {key: steps for key, steps in done_before.items() if key[1:3] in requested and steps < args.timesteps}
        if shorter:
            (impl, algo, env_id, seed), steps = next(iter(shorter.items()))
            sys.exit(
                f"--append: {args.csv} holds runs of fewer steps than --timesteps {args.timesteps:,} (e.g. {impl} "
                f"{algo} {env_id} seed {seed}: {steps:,}); their tables would mix budgets: use another --csv"
            )
        skipped = [s for s in specs if (s.impl, s.algo, s.env_id, s.seed) in done_before]
        specs = [s for s in specs if s not in skipped]
        for spec in skipped:
            print(f"{spec.label}: already in {args.csv}, skipped", file=sys.stderr)
    else:
        with args.csv.open("w", newline="") as f:
            csv.DictWriter(f, fieldnames=CSV_FIELDS).writeheader()
    ok = True
    start = time.perf_counter()
    context = multiprocessing.get_context("spawn")
    with concurrent.futures.ProcessPoolExecutor(
        max_workers=args.jobs, mp_context=context, max_tasks_per_child=1
    ) as pool:
        futures = {pool.submit(run_one, spec): spec for spec in specs}
        for done, future in enumerate(concurrent.futures.as_completed(futures), start=1):
            spec = futures[future]
            elapsed = time.perf_counter() - start
            try:
                result = future.result()
            except Exception:
                traceback.print_exc()
                ok = False
                print(f"[{done}/{len(specs)}, {elapsed:6.0f} s] {spec.label}: FAILED", file=sys.stderr, flush=True)
                continue
            with args.csv.open("a", newline="") as f:
                writer = csv.DictWriter(f, fieldnames=CSV_FIELDS)
                for row in result["rows"]:
                    writer.writerow({k: csv_value(row[k]) for k in CSV_FIELDS if k != "commit"} | {"commit": commit})
            final = result["rows"][-1]
            success = "" if not math.isfinite(final["success_rate"]) else f", success {final['success_rate']:.0%}"
            print(
                f"[{done}/{len(specs)}, {elapsed:6.0f} s] {spec.label}: final return {final['mean_return']:.1f}"
                f"{success} at {final['timesteps']:,} steps (training {result['wall_seconds']:.0f} s, "
                f"evaluation {result['eval_seconds']:.0f} s)",
                file=sys.stderr,
                flush=True,
            )
    return ok


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    command = "python " + shlex.join(sys.argv if argv is None else [sys.argv[0], *argv])
    header = [f"$ {command}", "", f"Learning benchmark, {datetime.now(timezone.utc):%Y-%m-%d %H:%M} UTC"]
    header += machine_lines(args.torch_threads)
    if args.report_only:  # machine_lines names the commit of this report, not of the runs
        header.append("- report only: the runs' commits are listed under the tables")
    if not args.report_only:
        header += settings_lines(args)
    header.append("")
    print("\n".join(header), flush=True)

    ok = True
    wall_start = time.perf_counter()
    if not args.report_only:
        ok = train_all(args)
    if not args.csv.exists():
        print(f"no results: {args.csv} does not exist", file=sys.stderr)
        return 1
    rows = read_csv(args.csv)
    load = ", ".join(f"{x:.2f}" for x in os.getloadavg())
    footer = report_tables(rows, args.bootstrap_resamples, args.margin)
    footer.append(
        "Final return: last deterministic evaluation of each run; CI: percentile bootstrap 95% interval of the "
        f"mean over seeds ({args.bootstrap_resamples:,} resamples); wall s/run: training time per run, "
        "evaluations excluded. Verdict rule: see --help."
    )
    commits = Counter(row["commit"] for row in rows if row["final"])
    footer.append("Runs by sb3-trust commit: " + ", ".join(f"{c}: {n}" for c, n in sorted(commits.items())) + ".")
    if not args.report_only:
        footer.append(f"Total wall time {time.perf_counter() - wall_start:.0f} s; load average at end: {load}.")
    print("\n".join(footer), flush=True)
    plots = plot_curves(rows, args.csv.parent, args.bootstrap_resamples)
    report = args.csv.with_suffix(".md")
    report.write_text("\n".join(header + footer) + "\n")
    print(f"\nCSV: {args.csv}\nreport: {report}", file=sys.stderr)
    for path in plots:
        print(f"plot: {path}", file=sys.stderr)
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
