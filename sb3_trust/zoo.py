"""RL Zoo's own ``train`` with sb3-trust's algorithms registered (``pip install 'sb3-trust[zoo]'``).

    python -m sb3_trust.zoo --algo trust_trpo --env Pendulum-v1 --conf-file zoo_configs/trpo.yml

takes every argument of ``python -m rl_zoo3.train`` (``-n``, ``--seed``, ``-f``, ``--hyperparams``,
``-optimize``...) and runs rl_zoo3's ``train`` after :func:`register` has added

- ``trust_trpo``, ``trust_ppo`` and ``trust_a2c`` to rl_zoo3's ``ALGOS`` (sb3-trust's TRPO, PPO and A2C). The zoo's
  own ``trpo``, ``ppo`` and ``a2c`` (sb3-contrib's and SB3's) stay as they are, so the reference and sb3-trust can
  be run side by side by the same command, into separate ``logs/<algo>/`` folders;
- their tuning samplers to ``HYPERPARAMS_SAMPLER`` (the task search of ``sb3-trust tune``, its default, from
  :mod:`sb3_trust.tuning.spaces`, so every sampled name is a constructor argument) and the matching
  ``HYPERPARAMS_CONVERTER`` entries (``--trial-id`` reads a trial's parameters back).

For the ``trust_*`` algorithms the ``--conf-file`` entry of the environment (or its ``default``) is read as
``sb3-trust train --config`` reads it, then handed to rl_zoo3 as a one-entry file, translated:

- ``normalize`` becomes sb3-trust's in-model normalization (``policy_kwargs`` ``normalize_observations`` /
  ``normalize_rewards``) instead of rl_zoo3's ``VecNormalize``, so the zip holds its normalization and
  ``TRPO.load(zip)`` evaluates with no ``vecnormalize.pkl`` (as with ``sb3-trust train``);
- ``policy_kwargs`` is parsed without ``eval`` (activation functions by name allowed) and written back as the
  zoo's ``"dict(...)"`` string; every value is type-checked against the constructor first, so a bad entry stops
  with one line (exit status 2) before rl_zoo3 starts;
- a missing ``policy`` becomes ``MultiInputPolicy`` for Dict observations (``MlpPolicy`` otherwise), a missing
  ``n_timesteps`` sb3-trust's default.

``--conf-file`` defaults to the repository's ``zoo_configs/<trpo|ppo|a2c>.yml`` when it is there. rl_zoo3 applies
``--hyperparams`` after the file, untranslated (``--hyperparams normalize:True`` means ``VecNormalize`` there).
The model is saved by rl_zoo3 as ``<log folder>/<algo>/<env>_<run>/<env>.zip`` and loads with sb3-trust's class.
"""

from __future__ import annotations

import argparse
import importlib
import sys
import tempfile
from collections.abc import Callable, Mapping, Sequence
from functools import partial
from pathlib import Path
from typing import Any, cast

import optuna
from stable_baselines3.common.utils import LinearSchedule

from sb3_trust.config import BadInput, RunConfig, load_zoo_file, parse_entry, select_entry, to_zoo_entry, zoo_yaml
from sb3_trust.training import DEFAULT_N_TIMESTEPS, a3c_envs_per_worker, algorithm_class, check_env_id, default_policy
from sb3_trust.tuning.spaces import TASK_SPACES, SearchSpace, SpaceContext

PROG = "python -m sb3_trust.zoo"
# rl_zoo3's names of sb3-trust's algorithms -> sb3-trust's own
ZOO_ALGOS: Mapping[str, str] = {"trust_trpo": "trpo", "trust_ppo": "ppo", "trust_a2c": "a2c", "trust_a3c": "a3c"}
# the only arguments rl_zoo3 turns ``lin_<value>`` strings into schedules for (ExperimentManager._preprocess_schedules)
ZOO_SCHEDULE_KEYS = frozenset({"learning_rate", "clip_range", "clip_range_vf"})
REPO_ZOO_CONFIGS = Path(__file__).resolve().parent.parent / "zoo_configs"

Sampler = Callable[[optuna.Trial, int, int, dict[str, Any]], dict[str, Any]]
Converter = Callable[[dict[str, Any]], dict[str, Any]]


def zoo_space(algo: str, *, n_envs: int = 1, box_actions: bool = True) -> SearchSpace:
    """``algo``'s task search (``sb3-trust tune --search task``) for rl_zoo3's tuner: rollouts of ``n_steps *
    n_envs`` steps, gSDE only for Box actions. rl_zoo3 tells a sampler neither the trial's steps nor its config, so
    rollouts go up to 8192 steps and the space is made around no base."""
    context = SpaceContext(n_envs=n_envs, box_actions=box_actions)
    return SearchSpace(algo, TASK_SPACES[algo](context), mode="task", n_envs=n_envs)


def sample_hyperparameters(
    algo: str, trial: optuna.Trial, n_actions: int, n_envs: int, additional_args: dict[str, Any]
) -> dict[str, Any]:
    """rl_zoo3's sampler signature over sb3-trust's task search of ``algo`` (:func:`zoo_space`): constructor
    arguments, the network, activation and normalization under ``policy_kwargs``; the values by argument name are
    the trial's user attributes.

    :param n_actions: the size of a Box action space, 0 for other spaces (rl_zoo3 sets it for action noise): gSDE
        and ``log_std_init`` are searched only for Box actions
    :param n_envs: environments of a trial: a minibatch divides the rollout of ``n_steps * n_envs`` steps
    :param additional_args: unused (rl_zoo3's HER settings)
    """
    return zoo_space(algo, n_envs=n_envs, box_actions=n_actions > 0).suggest(trial)


def convert_parameters(algo: str, parameters: Mapping[str, Any]) -> dict[str, Any]:
    """A trial's Optuna parameters as the sampler's constructor arguments (``one_minus_gamma`` -> ``gamma``, the
    network's label -> ``policy_kwargs``; ``--trial-id`` reads a trial back through it).

    rl_zoo3 passes no ``n_envs`` here, so the minibatch is fitted to ``n_steps`` alone: the trial's own with one
    environment; with several, a divisor of ``n_steps`` (it divides the rollout too) that may be smaller than the
    minibatch the trial fitted to ``n_steps * n_envs``.
    """
    space = zoo_space(algo)
    values = {
        dimension.name: dimension.from_parameter(parameters[dimension.parameter])
        for dimension in space.dimensions
        if dimension.parameter in parameters
    }
    return space.arguments(values)


def register() -> None:
    """Add sb3-trust's algorithms, samplers and converters to rl_zoo3's registries (idempotent).

    :raises BadInput: if rl_zoo3 is not installed
    """
    try:
        from rl_zoo3 import hyperparams_opt, utils
    except ImportError as error:
        raise BadInput(f"rl_zoo3 is not installed ({error}); pip install 'sb3-trust[zoo]'") from error
    # the registries are plain dicts of functions of these signatures (mypy infers their first function's type)
    samplers = cast(dict[str, Sampler], hyperparams_opt.HYPERPARAMS_SAMPLER)
    converters = cast(dict[str, Converter], hyperparams_opt.HYPERPARAMS_CONVERTER)
    for zoo_name, algo in ZOO_ALGOS.items():
        utils.ALGOS[zoo_name] = algorithm_class(algo)
        samplers[zoo_name] = partial(sample_hyperparameters, algo)
        converters[zoo_name] = partial(convert_parameters, algo)


def translate_entry(path: str | Path, *, algo: str, env_id: str) -> dict[str, Any]:
    """The ``path`` entry of ``env_id`` (or ``default``), checked and translated for rl_zoo3 (see the module doc).

    :raises BadInput: for a missing or malformed file, an entry ``sb3-trust train --config`` would reject, or a
        schedule rl_zoo3 cannot read
    """
    algo_class = algorithm_class(algo)
    key, raw = select_entry(load_zoo_file(path), env_id, source=str(path))
    entry = parse_entry(raw, algo_class=algo_class, source=f"{path} entry {key}")
    for name, value in entry.hyperparameters.items():
        if isinstance(value, LinearSchedule) and name not in ZOO_SCHEDULE_KEYS:
            raise BadInput(
                f"{path} entry {key}: rl_zoo3 reads lin_<value> schedules only for "
                f"{', '.join(sorted(ZOO_SCHEDULE_KEYS))}, not {name}"
            )
    wrappers = entry.env_wrappers or ()
    hyperparameters = {**entry.hyperparameters, "policy_kwargs": entry.policy_kwargs}
    n_envs = entry.n_envs or 1
    if algo == "a3c" and n_envs != 1:
        # rl_zoo3 would make a VecEnv of n_envs, which A3C refuses: as for sb3-trust train, it is envs_per_worker
        try:
            hyperparameters["envs_per_worker"] = a3c_envs_per_worker(n_envs, hyperparameters.get("envs_per_worker"))
        except BadInput as error:
            raise BadInput(f"{path} entry {key}: {error}") from error
        n_envs = 1
    run = RunConfig(
        algo=algo,
        env_id=env_id,
        policy=entry.policy or default_policy(env_id, wrappers, entry.env_kwargs),
        n_timesteps=entry.n_timesteps or DEFAULT_N_TIMESTEPS,
        n_envs=n_envs,
        hyperparameters=hyperparameters,
        env_wrappers=wrappers,
        env_kwargs=entry.env_kwargs,
    )
    try:
        return to_zoo_entry(run)
    except ValueError as error:
        raise BadInput(f"{path} entry {key}: {error}") from error


def _pre_parser() -> argparse.ArgumentParser:
    """The few of rl_zoo3's train arguments this module reads (same spellings and defaults); the rest pass on."""
    parser = argparse.ArgumentParser(add_help=False)
    parser.add_argument("--algo", default="ppo")
    parser.add_argument("--env", default="CartPole-v1")
    parser.add_argument("-conf", "--conf-file", default=None)
    # imported here too: they may register the environment (rl_zoo3 imports them after this module has run)
    parser.add_argument("--gym-packages", nargs="+", default=[])
    return parser


def zoo_argv(argv: Sequence[str], folder: Path) -> list[str]:
    """rl_zoo3's train arguments for ``argv``: for a ``trust_*`` algorithm, ``--conf-file`` replaced by its entry
    translated into ``folder``; for any other algorithm, ``argv`` unchanged.

    :raises BadInput: for a ``trust_*`` run whose config cannot be read or translated
    """
    known, rest = _pre_parser().parse_known_args(argv)
    if known.algo not in ZOO_ALGOS or "-h" in rest or "--help" in rest:
        return list(argv)
    algo = ZOO_ALGOS[known.algo]
    for package in known.gym_packages:
        importlib.import_module(package)
    check_env_id(known.env)
    conf_file = known.conf_file
    if conf_file is None:
        conf_file = REPO_ZOO_CONFIGS / f"{algo}.yml"
        if not conf_file.is_file():
            raise BadInput(f"--algo {known.algo} needs --conf-file (an sb3-trust zoo_configs/{algo}.yml)")
    entry = translate_entry(conf_file, algo=algo, env_id=known.env)
    translated = folder / f"{algo}.yml"
    header = f"{known.env} entry of {conf_file}, translated for rl_zoo3 by sb3_trust.zoo"
    translated.write_text(zoo_yaml({known.env: entry}, header=header))
    packages = ["--gym-packages", *known.gym_packages] if known.gym_packages else []
    return ["--algo", known.algo, "--env", known.env, "--conf-file", str(translated), *packages, *rest]


def main(argv: Sequence[str] | None = None) -> int:
    """Run rl_zoo3's ``train`` with sb3-trust's algorithms registered; returns the exit status (2: bad input)."""
    argv = list(sys.argv[1:] if argv is None else argv)
    try:
        register()
        from rl_zoo3.train import train

        with tempfile.TemporaryDirectory(prefix="sb3_trust_zoo_") as folder:
            zoo_args = zoo_argv(argv, Path(folder))
            # rl_zoo3's train() parses sys.argv; its command.txt records sys.orig_argv, the command as typed
            saved_argv = sys.argv
            sys.argv = [PROG, *zoo_args]
            try:
                train()
            finally:
                sys.argv = saved_argv
    except BadInput as error:
        print(f"{PROG}: error: {error}", file=sys.stderr)
        return 2
    return 0


__all__ = [
    "ZOO_ALGOS",
    "convert_parameters",
    "main",
    "register",
    "sample_hyperparameters",
    "translate_entry",
    "zoo_argv",
    "zoo_space",
]


if __name__ == "__main__":
    raise SystemExit(main())
