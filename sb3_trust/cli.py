"""The ``sb3-trust`` command line: parse, print, exit codes (the work is done in :mod:`sb3_trust.training`).

Exit status: 0 success, 2 bad input (one line on stderr, no traceback), 1 anything else; a run stopped by a
signal exits as the shell reports a process ended by it, 128 + the signal's number (130 SIGINT, 143 SIGTERM),
after saving a checkpoint, with one line on stderr saying how to resume.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import os
import shlex
import signal
import sys
from collections.abc import Sequence
from dataclasses import asdict

import torch as th
from threadpoolctl import threadpool_limits

from sb3_trust.arguments import (
    Parser,
    add_overrides_argument,
    add_trust_pickles_argument,
    non_empty,
    positive_int,
    seed,
    torch_device,
)
from sb3_trust.common.checkpoints import read_checkpoint_state
from sb3_trust.common.non_finite import NonFiniteError
from sb3_trust.config import BadInput
from sb3_trust.presets import PRESETS
from sb3_trust.training import (
    ALGORITHMS,
    DEFAULT_KEEP_CHECKPOINTS,
    DEFAULT_N_EVAL_EPISODES,
    DEFAULT_N_TIMESTEPS,
    VEC_ENVS,
    RunInterrupted,
    TrainResult,
    evaluate_zip,
    resolve_run_config,
    resume,
    train,
)
from sb3_trust.tuning.cli import add_tune_arguments, run_tune

PROG = "sb3-trust"


def build_parser() -> argparse.ArgumentParser:
    parser = Parser(prog=PROG, description="Train and evaluate sb3-trust's TRPO, PPO, A2C and A3C.")
    commands = parser.add_subparsers(dest="command", required=True, parser_class=Parser, metavar="COMMAND")

    train_parser = commands.add_parser(
        "train",
        help="train a model",
        description=(
            "Train a model. Hyperparameters, lowest precedence first: the algorithm's defaults, --preset, the "
            "--config entry for the env (or its 'default'), -p overrides. Writes model.zip, config.yml (the "
            "resolved hyperparameters; pass it to --config to reproduce the run), command.txt, progress.csv, "
            "episodes.csv, learning_curve.png and evaluation.json into --output. With --checkpoint-every, "
            "checkpoints/ too. SIGINT (Ctrl-C) and SIGTERM save a checkpoint and exit (status 130 / 143); "
            "--resume DIR continues a run from its newest complete checkpoint."
        ),
    )
    train_parser.add_argument("--algo", choices=list(ALGORITHMS), help="the algorithm (required)")
    train_parser.add_argument("--env", metavar="ENV_ID", help="gymnasium environment id (required)")
    train_parser.add_argument("--preset", choices=list(PRESETS), help="a hyperparameter preset of the specification")
    train_parser.add_argument(
        "--config", type=non_empty, metavar="FILE", help="RL Zoo-format YAML file of hyperparameters"
    )
    train_parser.add_argument(
        "--n-timesteps",
        type=positive_int,
        metavar="N",
        help=f"total environment steps (default: the config entry's n_timesteps, else {DEFAULT_N_TIMESTEPS})",
    )
    train_parser.add_argument("--seed", type=seed, metavar="S", help="random seed (default: drawn and recorded)")
    train_parser.add_argument(
        "--n-envs",
        type=positive_int,
        metavar="K",
        help="environments stepped together (a3c: in each worker; default: the config's, else 1)",
    )
    train_parser.add_argument(
        "--n-workers",
        type=positive_int,
        metavar="K",
        help="a3c: worker processes, each with its --n-envs environments (the hyperparameter n_workers; default 2)",
    )
    train_parser.add_argument(
        "--vec-env", choices=list(VEC_ENVS), help="step the environments in one process or many (default: dummy)"
    )
    train_parser.add_argument(
        "--output",
        type=non_empty,
        metavar="DIR",
        help="output folder (default: runs/<algo>_<env>_<seed or timestamp>)",
    )
    add_overrides_argument(
        train_parser,
        help="override a hyperparameter (values in YAML: 64, 3e-4, lin_3e-4, true, 'dict(net_arch=[64, 64])')",
    )
    train_parser.add_argument(
        "--n-eval-episodes",
        type=positive_int,
        metavar="N",
        help=f"episodes of the final evaluation (default: {DEFAULT_N_EVAL_EPISODES}, or the resumed run's)",
    )
    train_parser.add_argument(
        "--checkpoint-every",
        type=positive_int,
        metavar="N",
        help="write a checkpoint into DIR/checkpoints/ every N steps (at the next update) and at the end",
    )
    train_parser.add_argument(
        "--keep-checkpoints",
        type=positive_int,
        metavar="K",
        help=f"keep the K newest checkpoints (default: {DEFAULT_KEEP_CHECKPOINTS}, or the resumed run's)",
    )
    train_parser.add_argument(
        "--resume",
        metavar="DIR",
        help=(
            "continue the run in DIR (a train --output folder) from its newest complete checkpoint, to the step "
            "count it was given; its settings are read from DIR"
        ),
    )
    train_parser.add_argument("--device", default="auto", type=torch_device, help="torch device (cpu, cuda, auto)")
    add_trust_pickles_argument(train_parser, reads="--resume's checkpoint or model.zip")
    train_parser.add_argument("--no-progress-bar", action="store_true", help="no progress bar")
    train_parser.add_argument("--log-stdout", action="store_true", help="print SB3's log table after each update")
    train_parser.set_defaults(handler=_train)

    eval_parser = commands.add_parser(
        "eval",
        help="evaluate a saved model",
        description="Evaluate a model zip of sb3-trust's, SB3's or sb3-contrib's TRPO, PPO or A2C.",
    )
    eval_parser.add_argument("model", type=non_empty, metavar="MODEL_ZIP", help="a zip written by model.save()")
    eval_parser.add_argument("--env", metavar="ENV_ID", help="environment id (default: from config.yml beside it)")
    eval_parser.add_argument("--n-episodes", type=positive_int, default=10, metavar="N", help="episodes")
    eval_parser.add_argument("--seed", type=seed, metavar="S", help="seed of the evaluation environment")
    mode = eval_parser.add_mutually_exclusive_group()
    mode.add_argument(
        "--deterministic", dest="deterministic", action="store_true", default=True, help="mean actions (default)"
    )
    mode.add_argument("--stochastic", dest="deterministic", action="store_false", help="sampled actions")
    eval_parser.add_argument("--json", action="store_true", help="print one JSON object")
    eval_parser.add_argument(
        "--algo", choices=list(ALGORITHMS), help="the zip's algorithm, when it cannot be told from the zip"
    )
    eval_parser.add_argument("--device", default="auto", type=torch_device, help="torch device (cpu, cuda, auto)")
    add_trust_pickles_argument(eval_parser, reads="MODEL_ZIP")
    eval_parser.set_defaults(handler=_eval)

    tune_parser = commands.add_parser(
        "tune",
        help="search hyperparameters with Optuna, starting from a preset",
        description=(
            "Tune hyperparameters with Optuna. The preset is trial 0; trials train through the same code as "
            "'train'. Writes best.yml (loadable by 'train --config'), trials.csv, plots and the study storage "
            "into --output; the same command again resumes the study."
        ),
    )
    add_tune_arguments(tune_parser)
    tune_parser.set_defaults(handler=_tune)
    return parser


def _tune(args: argparse.Namespace, argv: Sequence[str]) -> int:
    return run_tune(args)


# options that describe a new run: --resume takes them from the run it continues
_RUN_OPTIONS = {
    "algo": "--algo",
    "env": "--env",
    "preset": "--preset",
    "config": "--config",
    "n_timesteps": "--n-timesteps",
    "seed": "--seed",
    "n_envs": "--n-envs",
    "n_workers": "--n-workers",
    "vec_env": "--vec-env",
    "output": "--output",
    "overrides": "-p",
}


def _train(args: argparse.Namespace, argv: Sequence[str]) -> int:
    command = shlex.join([PROG, *argv])
    try:
        if args.resume is not None:
            given = [option for name, option in _RUN_OPTIONS.items() if getattr(args, name) not in (None, [])]
            if given:
                raise BadInput(
                    f"--resume continues the run recorded in {args.resume} with its own settings; drop {given[0]}"
                )
            result = resume(
                args.resume,
                command=command,
                device=args.device,
                progress_bar=not args.no_progress_bar,
                log_stdout=args.log_stdout,
                n_eval_episodes=args.n_eval_episodes,
                checkpoint_every=args.checkpoint_every,
                keep_checkpoints=args.keep_checkpoints,
                trust_pickles=args.trust_pickles,
            )
        else:
            missing = [option for option in ("--algo", "--env") if getattr(args, option[2:]) is None]
            if missing:
                raise BadInput(f"the following arguments are required: {', '.join(missing)} (or --resume DIR)")
            overrides = list(args.overrides or [])
            if args.n_workers is not None:
                if args.algo != "a3c":
                    raise BadInput(f"--n-workers is for --algo a3c (--algo {args.algo} steps --n-envs environments)")
                overrides.append(f"n_workers={args.n_workers}")
            run = resolve_run_config(
                algo=args.algo,
                env_id=args.env,
                preset=args.preset,
                config_path=args.config,
                overrides=overrides,
                n_timesteps=args.n_timesteps,
                n_envs=args.n_envs,
                seed=args.seed,
                vec_env=args.vec_env or "dummy",
            )
            result = train(
                run,
                output=args.output,
                command=command,
                device=args.device,
                progress_bar=not args.no_progress_bar,
                log_stdout=args.log_stdout,
                n_eval_episodes=args.n_eval_episodes or DEFAULT_N_EVAL_EPISODES,
                checkpoint_every=args.checkpoint_every,
                keep_checkpoints=args.keep_checkpoints or DEFAULT_KEEP_CHECKPOINTS,
            )
    except RunInterrupted as interruption:
        print(f"{PROG}: {_interruption_message(interruption)}", file=sys.stderr)
        return interruption.exit_status
    except NonFiniteError as error:  # NaN or inf from the environment or in the updates: not bad input
        print(f"{PROG}: training stopped: {error}", file=sys.stderr)
        return 1
    _print_train_result(result)
    return 0


def _interruption_message(interruption: RunInterrupted) -> str:
    folder = interruption.folder
    again = f"{PROG} train --resume {shlex.quote(str(folder))}"
    if interruption.checkpoint is not None:
        with contextlib.suppress(ValueError, OSError):
            steps = read_checkpoint_state(interruption.checkpoint)["num_timesteps"]
            return (
                f"interrupted by {interruption.signal_name}; saved the state after step {steps} to "
                f"{interruption.checkpoint}; resume with: {again}"
            )
    if interruption.resumable:
        return f"interrupted by {interruption.signal_name}; resume with: {again}"
    return f"interrupted by {interruption.signal_name} before the first checkpoint; nothing to resume in {folder}"


def _print_train_result(result: TrainResult) -> None:
    run, evaluation = result.run, result.evaluation
    if result.already_finished:
        print(
            f"nothing to resume: {result.output} finished training at {result.n_timesteps} steps and wrote all its "
            "outputs"
        )
        return
    if result.outputs_only:
        print(f"training had finished at {result.n_timesteps} steps; wrote the outputs missing from {result.output}")
    else:
        if result.resumed_from is not None:
            print(f"resumed from {result.resumed_from} (step {result.resumed_at})")
        print(
            f"trained {run.algo.upper()} on {run.env_id}: {result.n_timesteps} steps in {result.seconds:.1f} s "
            f"({result.steps_per_second:.0f} steps/s), seed {result.run.seed}"
        )
    success = "" if evaluation.success_rate is None else f", success rate {evaluation.success_rate:.2f}"
    print(
        f"final evaluation ({_episodes(evaluation.n_episodes)}, deterministic): return "
        f"{evaluation.mean_reward:.2f} +/- {evaluation.std_reward:.2f}{success}"
    )
    print(f"files in {result.output}/: {', '.join(result.files)}")


def _eval(args: argparse.Namespace, argv: Sequence[str]) -> int:
    report = evaluate_zip(
        args.model,
        env_id=args.env,
        algo=args.algo,
        n_episodes=args.n_episodes,
        seed=args.seed,
        deterministic=args.deterministic,
        device=args.device,
        trust_pickles=args.trust_pickles,
    )
    result = report.result
    if args.json:
        fields = {"model": str(report.model), "algo": report.algo, "env_id": report.env_id}
        print(json.dumps({**asdict(result), **fields, "deterministic": report.deterministic}))
        return 0
    mode = "deterministic" if report.deterministic else "stochastic"
    print(f"{report.algo.upper()} {report.model} on {report.env_id}, {_episodes(result.n_episodes)}, {mode}")
    print(
        f"return {result.mean_reward:.2f} +/- {result.std_reward:.2f} (mean +/- std), length {result.mean_length:.1f}"
    )
    if result.success_rate is not None:
        print(f"success rate {result.success_rate:.2f}")
    return 0


def _episodes(count: int) -> str:
    return f"{count} episode" if count == 1 else f"{count} episodes"


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``sb3-trust`` console script; returns the exit status."""
    argv = list(sys.argv[1:] if argv is None else argv)
    try:
        args = build_parser().parse_args(argv)
        # The networks of on-policy robotics agents are small: one intra-op thread is faster than several
        # (measured here: with the default two threads on a busy 2-core machine a 256-unit layer took ~3 ms
        # instead of ~0.05 ms), and parallel runs or tuner workers then do not fight over cores.
        # NumPy's BLAS (sb3-trust's NumPy actor multiplies with it during rollouts) likewise: A2C with 16
        # HalfCheetah-v5 environments ran at 6,519 steps/s with one BLAS thread and 5,961 with two here.
        # Set OMP_NUM_THREADS (OPENBLAS_NUM_THREADS, MKL_NUM_THREADS for BLAS alone) to choose another number.
        if "OMP_NUM_THREADS" not in os.environ:
            th.set_num_threads(1)
            if not {"OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"} & set(os.environ):
                threadpool_limits(limits=1, user_api="blas")
        return args.handler(args, argv)
    except BadInput as error:
        print(f"{PROG}: error: {error}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:  # Ctrl-C outside a training run (while importing, parsing, evaluating)
        print(f"{PROG}: interrupted", file=sys.stderr)
        return 128 + signal.SIGINT


if __name__ == "__main__":
    raise SystemExit(main())
