"""The ``tune`` command's arguments: :func:`add_tune_arguments` fills a parser (``sb3-trust tune``), and
:func:`run_tune` runs what it parsed. ``python -m sb3_trust.tuning`` is the same command on its own.

Exit status: 0 success, 2 bad input (one line on stderr, raised as :class:`~sb3_trust.config.BadInput` by
:func:`run_tune`, printed by :func:`main`), 1 anything else (no trial completed, a worker process crashed).
"""

from __future__ import annotations

import argparse
import shlex
import sys
import textwrap
from collections.abc import Sequence

from rich.console import Console

from sb3_trust.arguments import (
    Parser,
    add_overrides_argument,
    add_trust_pickles_argument,
    non_empty,
    non_negative_int,
    positive_int,
    positive_seconds,
    seed,
    torch_device,
)
from sb3_trust.config import BadInput
from sb3_trust.presets import PRESETS
from sb3_trust.training import ALGORITHMS
from sb3_trust.tuning.objective import OBJECTIVES
from sb3_trust.tuning.report import BEST_FILE
from sb3_trust.tuning.spaces import SEARCH_MODES, SpaceContext, describe_modes
from sb3_trust.tuning.study import DEFAULT_PRUNER, DEFAULT_SAMPLER, JOURNAL_FILE, PRUNERS, SAMPLERS
from sb3_trust.tuning.tuner import TuneSettings, tune

PROG = "sb3-trust tune"


def add_tune_arguments(parser: argparse.ArgumentParser) -> None:
    """The ``tune`` command's options, added to ``parser``."""
    parser.description = textwrap.fill(
        "Tune hyperparameters with Optuna, starting from a preset or a --config entry (trial 0 of a new study, "
        "trained exactly as given). Each trial trains --n-seeds seeds for --n-timesteps steps, evaluates them "
        "deterministically --n-evaluations times (reported to the pruner), and scores the best (or, with "
        f"--objective last, the last) of the per-evaluation means over seeds. Writes {BEST_FILE} (RL Zoo format, "
        f"constructor argument names: sb3-trust train --config DIR/{BEST_FILE}), trials.csv and PNG plots into "
        f"--output; the study lives in DIR/{JOURNAL_FILE} unless --storage says otherwise, so the same command "
        "again resumes it, and workers on many machines share one study through an RDB --storage URL.",
        width=100,
    )
    parser.formatter_class = argparse.RawDescriptionHelpFormatter
    parser.epilog = search_modes_text()
    parser.add_argument("--algo", required=True, choices=list(ALGORITHMS), help="the algorithm")
    parser.add_argument(
        "--env",
        required=True,
        nargs="+",
        metavar="ENV_ID",
        help="gymnasium environment id; several: each trial trains on all and scores the mean normalized return",
    )
    parser.add_argument(
        "--preset",
        choices=list(PRESETS),
        help="the preset the search starts from (default: 'default' without --config; with --config none, so that "
        "trial 0 is the config entry as 'sb3-trust train --config' trains it)",
    )
    parser.add_argument("--n-trials", required=True, type=positive_int, metavar="N", help="trials this command runs")
    parser.add_argument(
        "--n-timesteps", required=True, type=positive_int, metavar="N", help="training steps per seed of a trial"
    )
    parser.add_argument(
        "--search",
        default="task",
        choices=list(SEARCH_MODES),
        help="task: every hyperparameter that decides learning; spec: the specification's ranges; narrow: the "
        "specification's, half as wide, centred on the preset (default: task; the dimensions are listed below)",
    )
    parser.add_argument(
        "--fixed",
        nargs="+",
        default=[],
        metavar="NAME",
        help="dimensions of the search not to search (the preset's, config's or -p value is kept), e.g. n_steps; "
        "with batch_size, the searched rollouts are multiples of it; learning_rate keeps its schedule too",
    )
    parser.add_argument(
        "--config",
        type=non_empty,
        metavar="FILE",
        help="RL Zoo-format YAML (on top of --preset, if given): its entry is the base (fixed values)",
    )
    add_overrides_argument(
        parser,
        help="fixed hyperparameter on top of preset and config, e.g. n_steps=512 'policy_kwargs=dict(net_arch=[64])'",
    )
    parser.add_argument("--n-envs", type=positive_int, metavar="K", help="environments stepped together")
    parser.add_argument(
        "--storage",
        type=non_empty,
        metavar="URL",
        help=f"Optuna RDB URL (postgresql://...) or journal file path (default: DIR/{JOURNAL_FILE})",
    )
    parser.add_argument(
        "--study-name", type=non_empty, metavar="NAME", help="default: <algo>-<env>-<preset or 'config'>-<search>"
    )
    parser.add_argument(
        "--output", type=non_empty, metavar="DIR", help="output folder (default: runs/tune_<study name>)"
    )
    parser.add_argument("--n-jobs", type=positive_int, default=1, metavar="J", help="worker processes (default 1)")
    parser.add_argument("--n-seeds", type=positive_int, default=1, metavar="K", help="seeds per trial (default 1)")
    parser.add_argument(
        "--n-evaluations", type=positive_int, default=5, metavar="E", help="evaluations per trial (default 5)"
    )
    parser.add_argument(
        "--n-eval-episodes", type=positive_int, default=5, metavar="N", help="episodes per evaluation (default 5)"
    )
    parser.add_argument(
        "--objective",
        default="best",
        choices=list(OBJECTIVES),
        help="a trial's value: the best of its evaluations, or the last one, RL Zoo's (default: best)",
    )
    parser.add_argument(
        "--pruner",
        default=DEFAULT_PRUNER,
        choices=list(PRUNERS),
        help=f"stops bad trials at an evaluation: median, successive halving, hyperband (default: {DEFAULT_PRUNER})",
    )
    parser.add_argument(
        "--sampler",
        default=DEFAULT_SAMPLER,
        choices=list(SAMPLERS),
        help=f"tpe (independent), multivariate-tpe (one joint model), random (default: {DEFAULT_SAMPLER})",
    )
    parser.add_argument(
        "--n-startup-trials",
        type=non_negative_int,
        default=5,
        metavar="N",
        help="random trials before TPE, and finished trials before the median pruner prunes (default 5)",
    )
    parser.add_argument("--timeout", type=positive_seconds, metavar="SECONDS", help="no trial starts after this time")
    parser.add_argument(
        "--max-trials",
        type=positive_int,
        metavar="N",
        help="stop every worker (on any host) once the study holds N complete or pruned trials",
    )
    parser.add_argument(
        "--enqueue",
        action="append",
        default=[],
        metavar="KEY=VALUE,...",
        help="a trial to run next: changes of searched hyperparameters from the base (queued once per study)",
    )
    parser.add_argument(
        "--reference-return",
        action="append",
        default=[],
        metavar="ENV_ID=RETURN",
        help="with several --env: the return scored 1 (default: the env's reward_threshold); random scores 0",
    )
    parser.add_argument("--seed", type=seed, default=0, metavar="S", help="base of trial and sampler seeds")
    parser.add_argument(
        "--same-seeds",
        action="store_true",
        help="every trial trains seeds S..S+K-1, the same ones (paired comparisons of enqueued points; default: "
        "trial k trains S+k*K..S+k*K+K-1)",
    )
    parser.add_argument(
        "--heartbeat-interval",
        type=positive_int,
        default=60,
        metavar="SECONDS",
        help="a running trial's heartbeat; one silent for 3 intervals (its worker died) is retried (default 60)",
    )
    parser.add_argument("--device", default="auto", type=torch_device, help="torch device (cpu, cuda, auto)")
    # the command-line contract: every command that could read a model zip takes the opt-out. The tuner reads
    # none today (each trial trains from scratch through sb3_trust.training); a warm start from a zip would
    # pass args.trust_pickles to sb3_trust.common.safe_load.load_model
    add_trust_pickles_argument(parser, reads="any model zip (the tuner reads none: its trials train from scratch)")
    parser.add_argument("--no-progress-bar", action="store_true", help="no progress bar")


def search_modes_text() -> str:
    """Each algorithm's dimensions and ranges in the task and spec modes (``--help``'s epilog)."""
    lines = [
        "search spaces (ranges are widened to hold the preset's or config's value; 'log' is a log scale):",
        "  task: the rollout n_steps * n_envs is 64..8192 steps and at most a quarter of --n-timesteps; batch_size",
        "  is fitted to the largest divisor of the rollout not above it; use_sde, sde_sample_freq and log_std_init",
        "  only for Box actions; policy_kwargs.X are keys of policy_kwargs; ent_coef's lowest decade is 0.",
        "  narrow: the spec ranges, a quarter of their width either side of the preset's value.",
    ]
    context = SpaceContext(box_actions=True)
    for algo in ALGORITHMS:
        for mode, dimensions in describe_modes(algo, context).items():
            lines.append(f"  {algo} --search {mode}:")
            lines += textwrap.wrap("; ".join(dimensions), width=100, initial_indent="    ", subsequent_indent="    ")
    return "\n".join(lines)


def settings_from_args(args: argparse.Namespace, *, command: str = "") -> TuneSettings:
    return TuneSettings(
        algo=args.algo,
        env_ids=tuple(args.env),
        n_trials=args.n_trials,
        n_timesteps=args.n_timesteps,
        preset=args.preset,
        config_path=args.config,
        overrides=tuple(args.overrides),
        n_envs=args.n_envs,
        search=args.search,
        fixed=tuple(args.fixed),
        storage=args.storage,
        study_name=args.study_name,
        output=args.output,
        n_jobs=args.n_jobs,
        n_seeds=args.n_seeds,
        n_evaluations=args.n_evaluations,
        n_eval_episodes=args.n_eval_episodes,
        objective=args.objective,
        pruner=args.pruner,
        sampler=args.sampler,
        n_startup_trials=args.n_startup_trials,
        timeout=args.timeout,
        max_trials=args.max_trials,
        enqueue=tuple(args.enqueue),
        reference_returns=tuple(args.reference_return),
        seed=args.seed,
        same_seeds=args.same_seeds,
        heartbeat_interval=args.heartbeat_interval,
        device=args.device,
        progress_bar=not args.no_progress_bar,
        command=command,
    )


def canonical_command(args: argparse.Namespace) -> str:
    """The command line that reproduces ``args``, every option spelled out (recorded in the study)."""
    words = ["sb3-trust", "tune", "--algo", args.algo, "--env", *args.env]
    words += ["--preset", args.preset] if args.preset else []
    words += ["--n-trials", str(args.n_trials), "--n-timesteps", str(args.n_timesteps), "--search", args.search]
    optional = {
        "--config": args.config,
        "--n-envs": args.n_envs,
        "--storage": args.storage,
        "--study-name": args.study_name,
        "--output": args.output,
        "--timeout": args.timeout,
        "--max-trials": args.max_trials,
    }
    words += [item for key, value in optional.items() if value is not None for item in (key, str(value))]
    for flag, value in (
        ("--n-jobs", args.n_jobs),
        ("--n-seeds", args.n_seeds),
        ("--n-evaluations", args.n_evaluations),
        ("--n-eval-episodes", args.n_eval_episodes),
        ("--objective", args.objective),
        ("--pruner", args.pruner),
        ("--sampler", args.sampler),
        ("--n-startup-trials", args.n_startup_trials),
        ("--seed", args.seed),
    ):
        words += [flag, str(value)]
    if args.same_seeds:
        words += ["--same-seeds"]
    if args.fixed:
        words += ["--fixed", *args.fixed]
    for item in args.enqueue:
        words += ["--enqueue", item]
    for item in args.reference_return:
        words += ["--reference-return", item]
    if args.overrides:
        words += ["-p", *args.overrides]
    return shlex.join(words)


def run_tune(args: argparse.Namespace) -> int:
    """Run the ``tune`` command parsed by a parser that :func:`add_tune_arguments` filled.

    :return: 0 if ``best.yml`` was written and every worker exited cleanly, else 1
    :raises BadInput: for bad input, before anything is written
    """
    if args.reference_return and len(args.env) == 1:
        raise BadInput("--reference-return needs several --env ids (it normalizes their returns for one score)")
    console = Console()
    if not console.is_terminal:  # a log file: the whole table rather than rich's default 80 columns
        console = Console(width=200)
    result = tune(settings_from_args(args, command=canonical_command(args)), console=console)
    resumed = "created" if result.created else "resumed"
    print(f"study {result.study.study_name!r} {resumed}: {len(result.study.trials)} trials in total")
    for note in result.notes:
        print(f"note: {note}")
    print(f"files in {result.output}/: {', '.join(result.files)}")
    if result.worker_crashes:
        crashes = result.worker_crashes
        print(f"{PROG}: error: {len(crashes)} worker process(es) exited with status {crashes}", file=sys.stderr)
        return 1
    if result.n_complete == 0:
        print(f"{PROG}: error: no trial completed; see fail_reason in {result.output}/trials.csv", file=sys.stderr)
        return 1
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m sb3_trust.tuning ...``; returns the exit status."""
    parser = Parser(prog="python -m sb3_trust.tuning")
    add_tune_arguments(parser)
    try:
        return run_tune(parser.parse_args(list(sys.argv[1:] if argv is None else argv)))
    except BadInput as error:
        print(f"{PROG}: error: {error}", file=sys.stderr)
        return 2


__all__ = ["add_tune_arguments", "canonical_command", "main", "run_tune", "search_modes_text", "settings_from_args"]
