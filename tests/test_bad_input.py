"""Bad input, tried in bulk (issue 7): Hypothesis feeds the constructors and the command line random and malformed
hyperparameters, configs, env ids and options.

What is promised, and checked on every example:

- ``TRPO/PPO/A2C(policy, env, **kwargs)``: a wrong value or type of a known argument raises ``ValueError`` whose
  message is one line naming the argument (and what it allows); an unknown keyword raises Python's own
  ``TypeError`` (``got an unexpected keyword argument``), as for any Python function. Valid values, drawn from the
  same table, are accepted.
- ``sb3-trust train|eval|tune`` (called in-process through ``sb3_trust.cli.main``, and a few times as the real
  console script): exit status 2, exactly one non-empty line on stderr (``sb3-trust: error: ...``; argparse's usage
  errors included: sb3-trust's parser prints no usage block, only that line, which ends by pointing to ``--help``),
  nothing on stdout, no ``Traceback`` anywhere, and the output folder absent (or, when it existed empty, still
  empty).

No example trains: each command line carries one field that is invalid by construction, the rest tiny and valid
(if an "invalid" value were accepted, the run would train a few dozen steps and the test would fail on its exit
status). Hypothesis runs derandomized, so CI sees the same examples on every run; to explore further, raise
``EXAMPLES`` (or pass ``derandomize=False``) locally.
"""

from __future__ import annotations

import contextlib
import inspect
import io
import itertools
import json
import math
import os
import random
import re
import string
import subprocess
import sys
import zipfile
from collections.abc import Iterator
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import pytest
import torch as th
import yaml
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st
from stable_baselines3 import PPO as SB3PPO
from stable_baselines3.common.buffers import RolloutBuffer
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.torch_layers import CombinedExtractor, FlattenExtractor
from torch import nn

from sb3_trust import A2C, PPO, TRPO
from sb3_trust.cli import main
from sb3_trust.common.policies import TrustActorCriticPolicy
from sb3_trust.common.safe_load import SAFE_DATA_ENTRY
from sb3_trust.common.validation import FLOAT32_MAX, MAX_SEED, accepted_keywords
from sb3_trust.config import ACTIVATIONS, META_KEYS, NOT_HYPERPARAMETERS, format_python_literal, linear_schedule
from sb3_trust.presets import PRESETS
from sb3_trust.tuning.spaces import SEARCH_MODES
from sb3_trust.tuning.study import PRUNERS, SAMPLERS

ALGOS = {"trpo": TRPO, "ppo": PPO, "a2c": A2C}
EXAMPLES = 1  # multiplier of every test's max_examples


def bulk(max_examples: int) -> settings:
    """Hypothesis settings of these tests: reproducible (derandomized, no example database), no deadline (the
    machine is shared), fixtures reused across examples."""
    return settings(
        max_examples=max_examples * EXAMPLES,
        deadline=None,
        derandomize=True,
        database=None,
        suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture, HealthCheck.data_too_large],
    )


# --- the arguments, and what each allows ----------------------------------------------------------------------

# the constructor examples' rollout: n_steps * n_envs = 64 * 1; the command line examples': 16 * 1
N_STEPS = 64
CLI_ROLLOUT = 16
HUGE_INT = 10**30  # as a rollout length, beyond any machine's memory
# widths whose weights alone (float32) need petabytes
HUGE_NET_ARCH = [10**7, 10**7]


@dataclass(frozen=True)
class Number:
    low: float | None = None
    high: float | None = None
    low_open: bool = False
    high_open: bool = False
    integer: bool = False
    optional: bool = False
    schedule: bool = False
    valid_high: int | None = None
    """The largest valid value drawn (sizes that cost time or memory); invalid draws ignore it."""
    huge_is_invalid: bool = False
    """Values far beyond ``valid_high`` cannot fit in memory (n_steps): drawn as invalid."""
    python_number: bool = False
    """Only Python's int and float, no NumPy scalars (the seed; implied by ``schedule``)."""
    within_rollout: bool = False
    """At most the rollout's length, ``n_steps * n_envs`` (``batch_size``, ``sub_sampling_factor``)."""

    @property
    def numpy_ok(self) -> bool:
        return not (self.python_number or self.schedule)


@dataclass(frozen=True)
class Flag:
    pass


@dataclass(frozen=True)
class Choice:
    choices: tuple[str, ...]


@dataclass(frozen=True)
class FlagOrChoice:
    """True, False or one of ``choices`` (PPO's ``normalize_advantage``)."""

    choices: tuple[str, ...]


@dataclass(frozen=True)
class Class:
    """A class: ``base`` or a subclass of it, or None."""

    base: type


@dataclass(frozen=True)
class Keywords:
    """A mapping of keyword arguments for ``target`` (``rollout_buffer_kwargs``)."""

    target: type
    reserved: tuple[str, ...]


@dataclass(frozen=True)
class Special:
    """Arguments with hand-written strategies (``policy``, ``policy_kwargs``, ``device``, ``tensorboard_log``)."""

    name: str


Spec = Number | Flag | Choice | FlagOrChoice | Class | Keywords | Special

COMMON: dict[str, Spec] = {
    "policy": Special("policy"),
    "learning_rate": Number(low=0.0, low_open=True, schedule=True),
    "n_steps": Number(low=1, integer=True, valid_high=128, huge_is_invalid=True),
    "gamma": Number(low=0.0, high=1.0),
    "gae_lambda": Number(low=0.0, high=1.0),
    "normalize_advantage": Flag(),
    "use_sde": Flag(),
    "sde_sample_freq": Number(low=-1, integer=True),
    "rollout_buffer_class": Class(RolloutBuffer),
    "non_finite": Choice(("raise", "skip")),
    "rollout_buffer_kwargs": Keywords(
        RolloutBuffer, ("buffer_size", "observation_space", "action_space", "device", "gamma", "gae_lambda", "n_envs")
    ),
    "stats_window_size": Number(low=1, high=sys.maxsize, integer=True),
    "tensorboard_log": Special("tensorboard_log"),
    "policy_kwargs": Special("policy_kwargs"),
    "verbose": Number(low=0, integer=True, valid_high=0),  # verbose=1 prints "Using cpu device"
    "seed": Number(low=0, high=MAX_SEED, integer=True, optional=True, python_number=True),
    "device": Special("device"),
}
ARGUMENTS: dict[str, dict[str, Spec]] = {
    "ppo": {
        **COMMON,
        "normalize_advantage": FlagOrChoice(("rollout", "minibatch")),
        "batch_size": Number(low=1, integer=True, valid_high=4 * N_STEPS),  # beyond the rollout: SB3's warning
        "n_epochs": Number(low=1, integer=True),
        "clip_range": Number(low=0.0, low_open=True, schedule=True),
        "clip_range_vf": Number(low=0.0, low_open=True, optional=True, schedule=True),
        "ent_coef": Number(),
        "vf_coef": Number(low=0.0),
        "max_grad_norm": Number(low=0.0, low_open=True, optional=True),
        "target_kl": Number(low=0.0, low_open=True, optional=True),
        "desired_kl": Number(low=0.0, low_open=True, optional=True),
        "critic_learning_rate": Number(low=0.0, low_open=True, optional=True, schedule=True),
    },
    "trpo": {
        **COMMON,
        "batch_size": Number(low=1, integer=True, valid_high=4 * N_STEPS),  # beyond the rollout: SB3's warning
        "cg_max_steps": Number(low=1, integer=True),
        "cg_damping": Number(low=0.0),
        "line_search_shrinking_factor": Number(low=0.0, high=1.0, low_open=True, high_open=True),
        "line_search_max_iter": Number(low=1, integer=True),
        "n_critic_updates": Number(low=0, integer=True),
        "target_kl": Number(low=0.0, low_open=True),
        "sub_sampling_factor": Number(low=1, integer=True, within_rollout=True),
        "ent_coef": Number(low=0.0),
        "kl_action_reduction": Choice(("mean", "sum")),
        "fisher_vector_product": Choice(("analytic", "double_backprop")),
    },
    "a2c": {
        **COMMON,
        "ent_coef": Number(),
        "vf_coef": Number(low=0.0),
        "max_grad_norm": Number(low=0.0, low_open=True, optional=True),
    },
}
# what every example starts from: tiny and valid (the rollout of 64 steps bounds batch_size)
BASE: dict[str, dict[str, Any]] = {
    "ppo": {"n_steps": N_STEPS, "batch_size": 32, "policy_kwargs": {"net_arch": [8]}},
    "trpo": {"n_steps": N_STEPS, "batch_size": 32, "policy_kwargs": {"net_arch": [8]}},
    "a2c": {"n_steps": N_STEPS, "policy_kwargs": {"net_arch": [8]}},
}


def test_the_table_covers_every_constructor_argument():
    """A new constructor argument must be added to ARGUMENTS (and so be tried with bad values)."""
    for algo, algo_class in ALGOS.items():
        signature = set(inspect_parameters(algo_class)) - {"env", "_init_setup_model"}
        assert signature == set(ARGUMENTS[algo]), algo


def inspect_parameters(algo_class: type) -> list[str]:
    return list(inspect.signature(algo_class).parameters)


# --- strategies -------------------------------------------------------------------------------------------


def _not_a_number(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return True
    return False


# text the config layer cannot read as a number or a schedule either
words = st.text(min_size=1, max_size=8).filter(lambda t: _not_a_number(t) and not t.startswith("lin_"))
plain_junk = st.one_of(
    words,
    st.lists(st.integers(-3, 3), min_size=1, max_size=3),
    st.dictionaries(st.sampled_from(["a", "b", "x"]), st.integers(0, 3), min_size=1, max_size=2),
)
# values only Python can pass (the command line cannot write them)
python_junk = st.sampled_from([object(), b"bytes", 1j, (1, 2), frozenset({1}), np.array([0.1, 0.2]), type])


def _finite_floats(low: float | None, high: float | None, low_open: bool, high_open: bool) -> st.SearchStrategy:
    return st.floats(
        min_value=-1e30 if low is None else low,
        max_value=1e30 if high is None else high,
        exclude_min=low_open and low is not None,
        exclude_max=high_open and high is not None,
        allow_nan=False,
        allow_infinity=False,
    )


def valid_values(spec: Spec, *, n_steps: int = N_STEPS, box_actions: bool = True) -> st.SearchStrategy:
    """Values ``spec`` accepts, for a rollout of ``n_steps`` steps (and continuous actions, with ``box_actions``)."""
    if isinstance(spec, Number):
        spec = replace(spec, high=n_steps) if spec.within_rollout else spec
        high = spec.high
        if spec.integer:
            low = int(spec.low) if spec.low is not None else -(10**6)
            top = spec.valid_high if spec.valid_high is not None else int(high) if high is not None else HUGE_INT
            values: st.SearchStrategy = st.integers(low, top)
            values = st.one_of(values, values.map(np.int64)) if top < 2**63 and spec.numpy_ok else values
        else:
            floats = _finite_floats(spec.low, high, spec.low_open, spec.high_open)
            as_float32 = floats.map(np.float32).filter(lambda x: spec_contains(spec, float(x)))
            values = st.one_of(floats, as_float32) if spec.numpy_ok else floats
            if spec.schedule:
                values = st.one_of(values, floats.map(linear_schedule))
        return st.one_of(st.none(), values) if spec.optional else values
    if isinstance(spec, Flag):
        return st.one_of(st.booleans(), st.booleans().map(np.bool_))
    if isinstance(spec, Choice):
        return st.sampled_from(spec.choices)
    if isinstance(spec, FlagOrChoice):
        return st.one_of(valid_values(Flag()), st.sampled_from(spec.choices))
    if isinstance(spec, Class):
        return st.sampled_from([None, RolloutBuffer])
    if isinstance(spec, Keywords):
        return st.sampled_from([None, {}])
    if spec.name == "policy":
        return st.sampled_from(["MlpPolicy", TrustActorCriticPolicy])
    if spec.name == "policy_kwargs":
        return valid_policy_kwargs(box_actions=box_actions)
    if spec.name == "device":
        return st.sampled_from(["auto", "cpu", th.device("cpu"), "cuda"])  # SB3 falls back to the CPU without CUDA
    if spec.name == "tensorboard_log":
        return st.sampled_from([None, "runs/never_written", Path("runs/never_written")])
    raise AssertionError(spec)


def spec_contains(spec: Number, value: float) -> bool:
    return (
        (isinstance(value, int) or math.isfinite(value))
        and (spec.low is None or (value > spec.low if spec.low_open else value >= spec.low))
        and (spec.high is None or (value < spec.high if spec.high_open else value <= spec.high))
    )


def invalid_values(spec: Spec, *, command_line: bool = False) -> st.SearchStrategy:
    """Values ``spec`` rejects; with ``command_line``, only values that YAML can write (``-p key=value``), for
    the command line examples' rollout."""
    junk = plain_junk if command_line else st.one_of(plain_junk, python_junk)
    if isinstance(spec, Number):
        if spec.within_rollout:
            spec = replace(spec, high=CLI_ROLLOUT if command_line else N_STEPS)
        wrong = [junk, st.booleans(), st.sampled_from([math.nan, math.inf, -math.inf])]
        if not spec.optional:
            wrong.append(st.none())
        if spec.integer:  # integer bounds are closed
            wrong += [] if spec.low is None else [st.integers(max_value=int(spec.low) - 1)]
            wrong += [] if spec.high is None else [st.integers(min_value=int(spec.high) + 1)]
        else:
            if spec.low is not None:
                wrong.append(st.floats(max_value=spec.low, exclude_max=not spec.low_open, allow_nan=False))
            if spec.high is not None:
                wrong.append(st.floats(min_value=spec.high, exclude_min=not spec.high_open, allow_nan=False))
        if spec.integer:
            wrong.append(st.floats(-100, 100).map(lambda x: math.floor(x) + 0.5))  # not whole
        else:
            wrong.append(st.floats(min_value=FLOAT32_MAX * 2, allow_infinity=False))  # beyond float32
        if spec.huge_is_invalid:
            wrong.append(st.integers(10**15, HUGE_INT))
        if not spec.numpy_ok and not command_line:
            wrong.append(valid_values(replace(spec, python_number=False, schedule=False)).map(_as_numpy))
        if spec.schedule and command_line:
            wrong.append(st.sampled_from(["lin_x", "lin_nan", "lin_-1", "lin_"]))
        if spec.schedule and not command_line:
            bad_start = st.one_of(st.sampled_from([math.nan, -1.0, 0.0, "x"]), st.floats(max_value=-1e-9))
            wrong.append(bad_start.map(lambda start: lambda _progress: start))
        return st.one_of(wrong).filter(lambda v: not _valid_number(spec, v))
    if isinstance(spec, Flag):
        return st.one_of(junk, st.none(), st.integers(), st.floats(allow_nan=False))
    if isinstance(spec, Choice | FlagOrChoice):
        wrong = [junk, st.none(), st.integers()] + (
            [st.floats(allow_nan=False)] if isinstance(spec, FlagOrChoice) else []
        )
        return st.one_of(wrong).filter(lambda v: not (isinstance(v, str) and v in spec.choices))
    if isinstance(spec, Class):
        if command_line:
            return st.one_of(junk, st.booleans(), st.integers())
        return st.one_of(junk, st.sampled_from([int, dict, nn.Module, RolloutBuffer.__init__]), st.integers())
    if isinstance(spec, Keywords):
        names = st.text(string.ascii_lowercase + "_", min_size=1, max_size=10).filter(
            lambda name: name not in (accepted_keywords(spec.target) or ())
        )
        return st.one_of(
            st.dictionaries(st.one_of(names, st.sampled_from(spec.reserved)), st.integers(), min_size=1, max_size=2),
            *([] if command_line else [python_junk]),
            words,
            st.lists(st.integers(), min_size=1, max_size=2),
        )
    if spec.name == "policy":
        classes = st.sampled_from([nn.Module, int, FlattenExtractor]) if not command_line else st.nothing()
        return st.one_of(words.filter(lambda t: t not in ("MlpPolicy", "MultiInputPolicy")), classes, st.integers())
    if spec.name == "policy_kwargs":
        return invalid_policy_kwargs(command_line=command_line)
    if spec.name == "device":
        return st.one_of(
            words.filter(lambda t: not _usable_device(t)),
            st.sampled_from(["meta", "xla", "cuda:x", "cpu:-1", "", None, 0, True]),
        )
    if spec.name == "tensorboard_log":
        return st.one_of(st.integers(), st.booleans(), st.lists(st.integers(), min_size=1), python_junk)
    raise AssertionError(spec)


def _as_numpy(value: Any) -> Any:
    return value if value is None else np.int64(value) if isinstance(value, int) else np.float32(value)


def _usable_device(text: str) -> bool:
    try:
        return text == "auto" or th.device(text).type in ("cpu", "cuda", "mps")
    except (RuntimeError, ValueError):
        return False


def _valid_number(spec: Number, value: Any) -> bool:
    if value is None:
        return spec.optional
    if callable(value) or isinstance(value, bool) or not isinstance(value, int | float):
        return False  # the schedules drawn as invalid start outside the interval
    if spec.integer and not isinstance(value, int):
        return False
    if spec.huge_is_invalid and value >= 10**15:
        return False
    if not spec.integer and abs(value) > FLOAT32_MAX:
        return False
    return spec_contains(spec, value)


def valid_policy_kwargs(*, box_actions: bool) -> st.SearchStrategy:
    widths = st.lists(st.integers(1, 16), max_size=3)
    return st.fixed_dictionaries(
        {},
        optional={
            "net_arch": st.one_of(st.none(), widths, st.fixed_dictionaries({}, optional={"pi": widths, "vf": widths})),
            "activation_fn": st.sampled_from(sorted(set(ACTIVATIONS.values()), key=lambda c: c.__name__)),
            "ortho_init": st.booleans(),
            "log_std_init": st.floats(-5, 5),
            "full_std": st.booleans(),
            "use_expln": st.booleans(),
            "share_features_extractor": st.booleans(),
            "normalize_images": st.booleans(),
            "normalize_observations": st.booleans(),
            "normalize_rewards": st.booleans(),
            "clip_observations": st.floats(0.1, 100.0),
            "optimizer_class": st.sampled_from([th.optim.Adam, th.optim.AdamW, th.optim.SGD, th.optim.RMSprop]),
            "optimizer_kwargs": st.fixed_dictionaries({}, optional={"weight_decay": st.floats(0.0, 0.1)}),
            **({"squash_output": st.booleans()} if box_actions else {}),
        },
    )


POLICY_FLAGS = (
    "ortho_init",
    "full_std",
    "use_expln",
    "squash_output",
    "share_features_extractor",
    "normalize_images",
    "normalize_observations",
    "normalize_rewards",
)


def invalid_policy_kwargs(*, command_line: bool = False) -> st.SearchStrategy:
    """``policy_kwargs`` that are wrong in one place; with ``command_line``, only what a ``dict(...)`` string can
    write."""
    unknown_keys = st.text(string.ascii_lowercase + "_", min_size=1, max_size=12).filter(
        lambda name: name not in (accepted_keywords(TrustActorCriticPolicy) or ())
    )
    bad_width = st.one_of(st.integers(max_value=0), st.floats(0.5, 100.5).filter(lambda x: x != int(x)), words)
    bad_widths = st.one_of(
        st.lists(st.integers(1, 8), max_size=2).flatmap(lambda w: bad_width.map(lambda b: [*w, b])),
        st.just(HUGE_NET_ARCH),
        st.lists(st.lists(st.integers(1, 3), min_size=1), min_size=1, max_size=2),  # nested lists
    )
    one_wrong = st.one_of(
        st.builds(dict, net_arch=st.one_of(bad_widths, words, st.integers(), bad_widths.map(lambda w: {"pi": w}))),
        st.builds(
            dict, net_arch=st.dictionaries(words.filter(lambda k: k not in ("pi", "vf")), st.just([8]), min_size=1)
        ),
        st.builds(dict, activation_fn=st.one_of(words, st.integers(), st.sampled_from([nn.Linear, nn.Conv1d]))),
        st.tuples(st.sampled_from(POLICY_FLAGS), st.one_of(words, st.integers(2, 5), st.floats(0.5, 2))).map(
            lambda kv: {kv[0]: kv[1]}
        ),
        st.builds(dict, log_std_init=st.one_of(st.sampled_from([math.nan, math.inf, -math.inf]), words)),
        st.builds(dict, clip_observations=st.one_of(st.floats(max_value=0.0), st.just(math.nan), words)),
        st.builds(dict, optimizer_class=st.one_of(words, st.sampled_from([nn.Tanh, th.optim.LBFGS]))),
        st.builds(
            dict,
            optimizer_kwargs=st.one_of(
                st.lists(st.integers(), min_size=1),
                st.sampled_from([{"lr": 0.1}, {"params": []}, {"eps": -1.0}, {"betas": [2.0, 0.5]}]),
                st.dictionaries(st.sampled_from(["foo", "momentum_x"]), st.integers(), min_size=1),
            ),
        ),
        st.builds(dict, features_extractor_class=st.one_of(words, st.sampled_from([nn.Linear, CombinedExtractor]))),
        st.builds(dict, features_extractor_kwargs=st.just({"features_dimension": 3})),
        st.just({"squash_output": True}),  # needs use_sde=True, and no example sets it
        st.dictionaries(unknown_keys, st.integers(), min_size=1, max_size=1),
        st.sampled_from([{"use_sde": True}, {"lr_schedule": 0.1}, {"observation_space": None}]),
    )
    if command_line:  # nn classes are written as nn.X; the rest must be literals
        one_wrong = one_wrong.filter(_writable)
        return st.one_of(one_wrong.map(format_python_literal), st.integers(), st.lists(st.integers(), min_size=1))
    not_mappings = st.one_of(words, st.lists(st.integers(), min_size=1, max_size=3), python_junk)
    return st.one_of(one_wrong, not_mappings, st.integers(), st.floats())


def _writable(value: Any) -> bool:
    try:
        format_python_literal(value)
    except ValueError:
        return False
    return not any(isinstance(v, float) and not math.isfinite(v) for v in _leaves(value))


def _leaves(value: Any) -> Iterator[Any]:
    if isinstance(value, dict):
        for item in value.values():
            yield from _leaves(item)
    elif isinstance(value, list):
        for item in value:
            yield from _leaves(item)
    else:
        yield value


# --- the constructors -------------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def envs():
    """One continuous (Pendulum) and one discrete (CartPole) environment, for every constructor of the module."""
    made = {"box": make_vec_env("Pendulum-v1", n_envs=1), "discrete": make_vec_env("CartPole-v1", n_envs=1)}
    yield made
    for env in made.values():
        env.close()


def check_one_line(error: ValueError) -> None:
    message = str(error)
    assert message.strip(), repr(message)
    assert "\n" not in message, repr(message)


@bulk(400)
@given(data=st.data(), algo=st.sampled_from(list(ALGOS)))
def test_constructors_reject_a_bad_value_of_any_argument(envs, data, algo):
    name = data.draw(st.sampled_from(sorted(ARGUMENTS[algo])), label="argument")
    value = data.draw(invalid_values(ARGUMENTS[algo][name]), label="value")
    kwargs = {**BASE[algo], name: value}
    policy = kwargs.pop("policy", "MlpPolicy")
    with pytest.raises(ValueError, match=re.escape(name)) as raised:
        ALGOS[algo](policy, envs["box"], **kwargs)
    check_one_line(raised.value)


@bulk(200)
@given(algo=st.sampled_from(list(ALGOS)), policy_kwargs=invalid_policy_kwargs())
def test_constructors_reject_bad_policy_kwargs(envs, algo, policy_kwargs):
    with pytest.raises(ValueError, match="policy_kwargs") as raised:
        ALGOS[algo]("MlpPolicy", envs["box"], **{**BASE[algo], "policy_kwargs": policy_kwargs})
    check_one_line(raised.value)


@bulk(120)
@given(data=st.data(), algo=st.sampled_from(list(ALGOS)), action_space=st.sampled_from(["box", "discrete"]))
def test_constructors_accept_valid_values(envs, data, algo, action_space):
    """Every argument drawn from its valid values at once (each example a different subset); no training."""
    box = action_space == "box"
    n_steps = data.draw(st.integers(2, 128), label="n_steps")
    names = data.draw(st.sets(st.sampled_from(sorted(set(ARGUMENTS[algo]) - {"n_steps"}))), label="arguments given")
    kwargs = {
        name: data.draw(valid_values(ARGUMENTS[algo][name], n_steps=n_steps, box_actions=box), label=name)
        for name in sorted(names)
    }
    kwargs["n_steps"] = n_steps
    if not box:
        kwargs["use_sde"] = False  # gSDE needs continuous actions
    policy_kwargs = kwargs.setdefault("policy_kwargs", {"net_arch": [8]}) or {}
    if policy_kwargs.get("squash_output"):
        kwargs["use_sde"] = True
    if algo != "a2c":
        kwargs.setdefault("batch_size", min(32, n_steps))
    policy = kwargs.pop("policy", "MlpPolicy")
    model = ALGOS[algo](policy, envs[action_space], **kwargs)
    assert model.n_steps == n_steps


@bulk(30)
@given(algo=st.sampled_from(list(ALGOS)), name=st.text(string.ascii_lowercase + "_", min_size=1, max_size=12))
def test_an_unknown_keyword_is_pythons_type_error(envs, algo, name):
    """Decided: an unknown keyword raises the TypeError Python raises for any function, not a ValueError."""
    assume(name not in [*inspect_parameters(ALGOS[algo]), "self"])  # self: "got multiple values"
    with pytest.raises(TypeError, match=f"unexpected keyword argument '{name}'"):
        ALGOS[algo]("MlpPolicy", envs["box"], **{name: 1})


@pytest.mark.parametrize(
    ("algo", "kwargs", "env", "name"),
    [
        ("ppo", {"use_sde": True}, "discrete", "use_sde"),  # gSDE needs continuous actions
        ("trpo", {"policy": "MultiInputPolicy"}, "box", "policy"),  # Box observations
        ("a2c", {"policy_kwargs": {"features_extractor_class": CombinedExtractor}}, "box", "policy"),
        ("ppo", {"n_steps": 1, "batch_size": 1, "normalize_advantage": True}, "box", "normalize_advantage"),
        ("trpo", {"rollout_buffer_kwargs": {"gamma": 0.5}}, "box", "gamma"),  # set by the algorithm's gamma
    ],
)
def test_constructors_reject_inconsistent_arguments(envs, algo, kwargs, env, name):
    kwargs = {**BASE[algo], **kwargs}
    with pytest.raises(ValueError, match=re.escape(name)) as raised:
        ALGOS[algo](kwargs.pop("policy", "MlpPolicy"), envs[env], **kwargs)
    check_one_line(raised.value)


# --- the command line, in this process ----------------------------------------------------------------------

_example = itertools.count()


@pytest.fixture(scope="module")
def workdir(tmp_path_factory) -> Path:
    """Files the examples point at: configs, model zips (one PPO on CartPole, with the config.yml beside it)."""
    root = tmp_path_factory.mktemp("bad_input")
    model = PPO("MlpPolicy", "CartPole-v1", n_steps=16, batch_size=16, policy_kwargs={"net_arch": [8]})
    (root / "model").mkdir()
    model.save(root / "model" / "model.zip")
    (root / "model" / "config.yml").write_text("CartPole-v1:\n  n_steps: 16\n")
    # a zip of SB3's PPO, after some training (its data pickles the last observation, the episode buffers): the
    # safe path reads it from SB3's readable fields alone
    (root / "sb3_model").mkdir()
    foreign = SB3PPO("MlpPolicy", "CartPole-v1", n_steps=16, batch_size=16, policy_kwargs={"activation_fn": nn.ReLU})
    foreign.learn(32).save(root / "sb3_model" / "model.zip")
    (root / "empty.zip").write_bytes(b"")
    (root / "folder.zip").mkdir()
    return root


def fresh_output(workdir: Path, *, exists: bool = False) -> Path:
    output = workdir / "out" / str(next(_example))
    if exists:
        output.mkdir(parents=True)
    return output


def run_main(argv: list[str]) -> tuple[int, str, str]:
    """``sb3_trust.cli.main(argv)`` with stdout and stderr captured; an exception escapes (the test fails)."""
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            status = main(argv)
        except SystemExit as exit_:  # argparse's --help; an error path must not use it
            status = exit_.code if isinstance(exit_.code, int) else 1
    return status, out.getvalue(), err.getvalue()


def check_rejected(argv: list[str], output: Path | None, *, contains: str | None = None) -> str:
    """Exit status 2, one line on stderr, nothing on stdout, no traceback, the output folder as it was."""
    existed = output is not None and output.exists()
    status, out, err = run_main([str(arg) for arg in argv])
    lines = err.splitlines()
    assert status == 2, (argv, status, err)
    assert len(lines) == 1, lines
    assert lines[0].startswith("sb3-trust: error: ")
    assert lines[0].strip() != "sb3-trust: error:"
    assert "Traceback" not in err + out
    assert out == "", out
    if contains is not None:
        assert contains in lines[0], (contains, lines[0])
    if output is not None:
        assert (output.is_dir() and not any(output.iterdir())) if existed else not output.exists(), output
    return lines[0]


def as_yaml(value: Any) -> str:
    """``value`` as the text of ``-p key=<text>`` (a YAML scalar, list or mapping on one line)."""
    text = yaml.safe_dump(value, default_flow_style=True, width=10**6, allow_unicode=True)
    return text.removesuffix("...\n").rstrip("\n")


def tiny(algo: str) -> dict[str, Any]:
    """The hyperparameters that keep a command line example's run tiny (a rollout of 16 steps)."""
    minibatch = {"batch_size": CLI_ROLLOUT} if algo != "a2c" else {}
    return {"n_steps": CLI_ROLLOUT, "policy_kwargs": "dict(net_arch=[8])", **minibatch}


def train_argv(algo: str, output: Path, *overrides: str, env: str = "CartPole-v1", base: bool = True) -> list[str]:
    """A tiny valid run (64 steps) with ``overrides`` after the base ones (a later -p of a key wins); without
    ``base``, the tiny hyperparameters must come from elsewhere (a config)."""
    everything = [*([f"{key}={value}" for key, value in tiny(algo).items()] if base else []), *overrides]
    return ["train", "--algo", algo, "--env", env, "--n-timesteps", "64", "--n-eval-episodes", "1",
            "--no-progress-bar", "--output", str(output), *(["-p", *everything] if everything else [])]  # fmt: skip


def test_the_base_command_lines_are_valid(workdir):
    """The control: without their one invalid field, the examples' command lines run (so each rejection below
    comes from the field drawn)."""
    output = fresh_output(workdir)
    status, _, err = run_main(train_argv("a2c", output))
    assert status == 0, err
    assert (output / "model.zip").is_file()
    status, out, err = run_main(["eval", str(workdir / "model" / "model.zip"), "--n-episodes", "1", "--json"])
    assert status == 0, err
    assert json.loads(out)["env_id"] == "CartPole-v1"  # from the config.yml beside the zip
    output = fresh_output(workdir)
    status, _, err = run_main(tune_argv(output, "--n-evaluations", "1"))
    assert status == 0, err
    assert (output / "best.yml").is_file()


# -p can set every hyperparameter (not seed, verbose, device, tensorboard_log: options or fixed by the run) and
# the zoo's keys
META: dict[str, Spec | str] = {  # null in a zoo entry means "not given"
    "n_timesteps": Number(low=1, integer=True, optional=True),
    "n_envs": Number(low=1, integer=True, optional=True, huge_is_invalid=True),
    "policy": Special("policy"),
    "normalize": "normalize",
    "env_wrapper": "env_wrapper",
    "env_kwargs": "env_kwargs",
}


CARTPOLE_KWARGS = {"render_mode", "sutton_barto_reward"}  # what CartPole-v1's constructor takes


def cli_invalid(algo: str, key: str) -> st.SearchStrategy:
    """Values of ``-p key=value`` (or a config entry's key) that ``train --algo algo`` rejects."""
    if key == "normalize":
        return st.one_of(
            st.integers(), words, st.dictionaries(st.sampled_from(["gamma", "x"]), st.booleans(), min_size=1),
            st.builds(dict, norm_obs=st.one_of(st.integers(2, 9), words)),
        )  # fmt: skip
    if key == "env_wrapper":
        return st.one_of(
            st.sampled_from([
                "no_such_module.Wrapper", "os.path", "gymnasium.wrappers.TimeLimit", "..", "gymnasium.Env",
                [{"gymnasium.wrappers.TimeLimit": {"max_episode_steps": -1}}],
                [{"gymnasium.wrappers.TimeLimit": {"steps": 5}}],
                [{"gymnasium.wrappers.ClipAction": None}],  # CartPole's actions are discrete
                [{"a": 1, "b": 2}], [3], 3,
            ]),
            words.map(lambda w: f"gymnasium.wrappers.{w}"),
        )  # fmt: skip
    if key == "env_kwargs":  # not a mapping of names, not plain values, or arguments CartPole-v1 does not take
        return st.one_of(
            st.sampled_from([[1, 2], 3, "text", {"1x": 2}, "dict(x=nn.ReLU)", "dict("]),
            st.dictionaries(words.filter(lambda w: w.isidentifier() and w not in CARTPOLE_KWARGS), st.integers(),
                            min_size=1),
        )  # fmt: skip
    spec = META.get(key) or ARGUMENTS[algo][key]
    assert not isinstance(spec, str)
    return invalid_values(spec, command_line=True)


def _cli_keys(algo: str) -> list[str]:
    return sorted((set(ARGUMENTS[algo]) - NOT_HYPERPARAMETERS) | set(META_KEYS))


@bulk(200)
@given(data=st.data(), algo=st.sampled_from(list(ALGOS)), output_exists=st.booleans())
def test_train_rejects_a_bad_override(workdir, data, algo, output_exists):
    key = data.draw(st.sampled_from(_cli_keys(algo)), label="key")
    value = data.draw(cli_invalid(algo, key), label="value")
    output = fresh_output(workdir, exists=output_exists)
    check_rejected(train_argv(algo, output, f"{key}={as_yaml(value)}"), output, contains=key)


# configs: valid YAML of random shapes, text that is not YAML, and well-shaped entries with one wrong key
yaml_values = st.recursive(
    st.one_of(st.none(), st.booleans(), st.integers(), st.floats(allow_nan=False), words),
    lambda children: st.one_of(
        st.lists(children, max_size=3), st.dictionaries(st.one_of(words, st.integers()), children, max_size=3)
    ),
    max_leaves=8,
)
not_yaml = st.sampled_from(
    [
        "CartPole-v1:\n  n_steps: [1\n",
        "a: b: c\n",
        "CartPole-v1:\n\tn_steps: 3\n",
        "{{{",
        "- a\nb: c\n",
        "x: &a\n  <<: *b\n",
    ]
)


@bulk(80)
@given(data=st.data(), algo=st.sampled_from(list(ALGOS)), kind=st.sampled_from(["shape", "not yaml", "entry", "bytes"]))
def test_train_rejects_a_bad_config(workdir, data, algo, kind):
    config = workdir / f"config_{next(_example)}.yml"
    contains = str(config)
    if kind == "shape":
        # whatever shape it has, the run also carries n_steps=0: if the config were valid, -p would still fail
        config.write_text(yaml.safe_dump(data.draw(yaml_values, label="config")))
        contains = None
    elif kind == "not yaml":
        config.write_text(data.draw(not_yaml, label="config"))
    elif kind == "bytes":
        config.write_bytes(data.draw(st.binary(min_size=1, max_size=64).filter(_not_utf8), label="config"))
    else:
        key = data.draw(st.sampled_from(_cli_keys(algo)), label="key")
        value = data.draw(cli_invalid(algo, key), label="value")
        env_key = data.draw(st.sampled_from(["CartPole-v1", "default"]), label="entry")
        # the tiny base in the config itself (a -p of the same key would win over the bad value); strings as
        # JSON: one line, and valid YAML
        bad = json.dumps(value) if isinstance(value, str) else as_yaml(value)
        entry = {**{k: as_yaml(v) for k, v in tiny(algo).items()}, key: bad}
        config.write_text(f"{env_key}:\n" + "".join(f"  {k}: {v}\n" for k, v in entry.items()))
        contains = key
    output = fresh_output(workdir)
    argv = train_argv(algo, output, *(["n_steps=0"] if kind == "shape" else []), base=kind != "entry")
    check_rejected([*argv, "--config", config], output, contains=contains)


def _not_utf8(data: bytes) -> bool:
    try:
        data.decode("utf-8")
    except UnicodeDecodeError:
        return True
    return False


def test_train_rejects_a_config_for_another_env(workdir):
    config = workdir / "pendulum.yml"
    config.write_text("Pendulum-v1:\n  n_steps: 16\n")
    output = fresh_output(workdir)
    check_rejected([*train_argv("ppo", output), "--config", config], output, contains="has no entry for CartPole-v1")


env_ids = st.one_of(
    st.text(max_size=20),
    st.sampled_from(
        ["", " ", "CartPole", "cartpole-v1", "CartPole-v99", "CartPole-v1 ", "ns/", "/", "-v1", "\u00e9-v0"]
    ),
    st.sampled_from(sorted(gym.registry)).flatmap(
        lambda env_id: st.integers(0, len(env_id) - 1).map(lambda i: env_id[:i] + "\u2603" + env_id[i + 1 :])
    ),
).filter(lambda env_id: env_id not in gym.registry and not env_id.startswith("-"))


@bulk(60)
@given(env_id=env_ids, command=st.sampled_from(["train", "eval", "tune"]))
def test_unknown_env_ids_are_rejected(workdir, env_id, command):
    output = fresh_output(workdir)
    if command == "train":
        argv = train_argv("ppo", output, env=env_id)
    elif command == "eval":
        argv = ["eval", workdir / "model" / "model.zip", "--env", env_id]
    else:
        argv = tune_argv(output, "--env", env_id)
    check_rejected(argv, output, contains="unknown environment id")


def test_an_env_that_cannot_be_made_here_is_bad_input(workdir):
    """A registered id whose module is missing (as gymnasium's Box2D or jax envs without their extras)."""
    env_id = "BadInputTest/MissingModule-v0"
    gym.register(env_id, entry_point="sb3_trust_no_such_module:Env")
    try:
        output = fresh_output(workdir)
        check_rejected(train_argv("ppo", output, env=env_id), output, contains=f"cannot make environment '{env_id}'")
        check_rejected(["eval", workdir / "model" / "model.zip", "--env", env_id], None, contains="cannot make")
    finally:
        del gym.registry[env_id]


def _invalid_int_text(low: int, high: int | None = None) -> st.SearchStrategy:
    too_big = [] if high is None else [st.integers(high + 1, high * 10**6).map(str)]
    return st.one_of(
        st.integers(max_value=low - 1).map(str), words, st.sampled_from(["1.5", "1e3", "", "0x10", "nan"]), *too_big
    )


TRAIN_OPTIONS: dict[str, st.SearchStrategy] = {
    "--algo": words.filter(lambda t: t not in ALGOS),
    "--preset": words.filter(lambda t: t not in PRESETS),
    "--n-timesteps": _invalid_int_text(1),
    "--n-envs": _invalid_int_text(1),
    "--seed": _invalid_int_text(0, MAX_SEED),
    "--n-eval-episodes": _invalid_int_text(1),
    "--vec-env": words.filter(lambda t: t not in ("dummy", "subproc")),
    "--device": st.sampled_from(["gpu", "cuda:x", "meta", "xla", "", "cpu:-1", "auto "]),
    "--output": st.sampled_from(["", " "]),
    "--config": st.sampled_from(["", "{workdir}/absent.yml", "{workdir}/folder.zip", "{workdir}/empty.zip"]),
    "--checkpoint-every": _invalid_int_text(1),
    "--keep-checkpoints": _invalid_int_text(1),
    "--resume": st.sampled_from(["{workdir}/absent", "{workdir}/empty.zip", "{workdir}/model", " "]),  # no run
}


@bulk(60)
@given(data=st.data(), option=st.sampled_from(sorted(TRAIN_OPTIONS)))
def test_train_rejects_bad_options(workdir, data, option):
    value = data.draw(TRAIN_OPTIONS[option], label="value").replace("{workdir}", str(workdir))
    output = fresh_output(workdir)
    argv = train_argv("ppo", output)
    index = argv.index(option) if option in argv else None
    if index is not None:
        argv[index + 1] = value
    else:
        argv += [option, value]
    check_rejected(argv, output if option != "--output" else None, contains=None)


no_help = words.filter(lambda word: word != "-h" and not word.startswith("--h"))  # --he is --help


@bulk(20)
@given(
    argv=st.lists(st.one_of(no_help, st.sampled_from(["train", "eval", "tune", "--json", "-p", "--foo"])), max_size=4)
)
def test_malformed_command_lines_are_one_line(argv):
    """Random words where a command line goes: argparse's errors are one line too (no usage block)."""
    check_rejected(argv, None)


# --- eval ---------------------------------------------------------------------------------------------------


def damaged_zip(source: Path, target: Path, how: str, rng: random.Random) -> None:
    data = source.read_bytes()
    if how == "truncate":
        target.write_bytes(data[: rng.randrange(len(data))])
    elif how == "overwrite bytes":
        damaged = bytearray(data)
        for _ in range(rng.randint(1, 16)):
            damaged[rng.randrange(len(damaged))] = rng.randrange(256)
        target.write_bytes(bytes(damaged))
    else:
        with zipfile.ZipFile(source) as archive:
            entries = {name: archive.read(name) for name in archive.namelist()}
        name = rng.choice(sorted(entries))
        if how == "drop an entry":
            del entries[name]
        elif how == "garble an entry":
            entries[name] = bytes(rng.randrange(256) for _ in range(rng.randint(0, 64)))
        else:  # a field of the data JSON replaced by junk
            fields = json.loads(entries["data"])
            key = rng.choice(sorted(fields))
            fields[key] = rng.choice([None, "junk", -1, 0, [1, 2], {"a": 1}, 10**6, 1.5, True])
            entries["data"] = json.dumps(fields).encode()
        with zipfile.ZipFile(target, "w") as archive:
            for entry, content in entries.items():
                archive.writestr(entry, content)


@bulk(40)
@given(
    how=st.sampled_from(["truncate", "overwrite bytes", "drop an entry", "garble an entry", "junk data field"]),
    seed=st.integers(0, 2**32 - 1),
)
def test_eval_of_a_damaged_zip_fails_cleanly_or_works(workdir, how, seed):
    """A damaged zip is either still loadable (a flipped byte in a comment, say) or bad input; never a traceback or
    exit status 1."""
    target = workdir / f"damaged_{next(_example)}.zip"
    damaged_zip(workdir / "model" / "model.zip", target, how, random.Random(seed))
    status, out, err = run_main(["eval", str(target), "--env", "CartPole-v1", "--n-episodes", "1", "--json"])
    assert "Traceback" not in out + err
    if status == 0:
        assert json.loads(out)["n_episodes"] == 1
        assert err == ""
    else:
        assert status == 2, err
        lines = err.splitlines()
        assert len(lines) == 1, lines
        assert lines[0].startswith("sb3-trust: error: ")
        assert out == ""


# what the safe loader reads in place of the pickles: sb3-trust's JSON form of each pickled item, and SB3's readable
# fields beside it; junk in either must give a loaded model or one line, as any other damage
JUNK_FORMS = [
    None, "junk", 3, {}, {"value": [1]}, {"class": "os.system"}, {"class": "builtins.eval"}, {"tuple": 5},
    {"array": {"dtype": "|O", "shape": [1], "data": ""}}, {"array": {"dtype": "<f4", "shape": [10**9], "data": ""}},
    {"scalar": {"dtype": "<f8", "shape": [], "data": "AAAA"}}, {"space": {"type": "Box", "low": None}},
    {"space": {"type": "Tuple", "np_random": None}}, {"schedule": {"type": "function"}}, {"dict": [[1]]},
    {"object": {"class": "os.system", "state": {"value": 1}}}, {"deque": {"items": [], "maxlen": "x"}},
    {"generator": {"bit_generator": "Evil"}}, {"unsupported": "a function (evil)"}, {"list": [{"class": "x.Y"}]},
]  # fmt: skip
JUNK_FIELDS = [
    None, "junk", -1, 0, [1, 2], [10**12], {"a": 1}, 10**6, 1.5, True, "[1. 2.]", "[-1. ... 1.]", "float99", "O",
    "<class 'os.system'>", "<function Evil.run at 0x1>", "ConstantSchedule(val=__import__('os'))", "{'a': <class 'x'>}",
    "LinearSchedule(start=1, end=0)", "{'observation': Box(-inf, inf, (3,), float64)", "Dict('a': Discrete(2))",
]  # fmt: skip


def damaged_for_the_safe_path(source: Path, target: Path, how: str, rng: random.Random) -> None:
    with zipfile.ZipFile(source) as archive:
        entries = {name: archive.read(name) for name in archive.namelist()}
    data = json.loads(entries["data"])
    key = rng.choice(sorted(k for k, item in data.items() if isinstance(item, dict) and ":serialized:" in item))
    if how == "garble the JSON form" and SAFE_DATA_ENTRY in entries:
        form = json.loads(entries[SAFE_DATA_ENTRY])
        form["items"][key]["value"] = rng.choice(JUNK_FORMS)  # its digest still names the pickle
        entries[SAFE_DATA_ENTRY] = json.dumps(form).encode()
    else:  # a readable field, with the JSON form gone (as in a zip written by SB3)
        entries.pop(SAFE_DATA_ENTRY, None)
        field = rng.choice(sorted(name for name in data[key] if name != ":serialized:"))
        data[key][field] = rng.choice(JUNK_FIELDS)
        entries["data"] = json.dumps(data).encode()
    with zipfile.ZipFile(target, "w") as archive:
        for entry, content in entries.items():
            archive.writestr(entry, content)


@bulk(60)
@given(
    how=st.sampled_from(["garble the JSON form", "junk readable field"]),
    source=st.sampled_from(["model", "sb3_model"]),
    seed=st.integers(0, 2**32 - 1),
)
def test_junk_where_the_safe_loader_reads_fails_cleanly_or_works(workdir, how, source, seed):
    """In Python: a model or a one-line ValueError (never another exception); on the command line: exit status 0,
    or 2 with one line."""
    target = workdir / f"damaged_{next(_example)}.zip"
    damaged_for_the_safe_path(workdir / source / "model.zip", target, how, random.Random(seed))
    message = None
    try:
        PPO.load(target)
    except ValueError as error:
        message = str(error)
    if message is not None:
        assert "\n" not in message
        assert message.startswith(str(target)), message
    status, out, err = run_main(["eval", str(target), "--env", "CartPole-v1", "--n-episodes", "1", "--json"])
    assert "Traceback" not in out + err
    if status == 0:
        assert json.loads(out)["n_episodes"] == 1
    else:
        assert status == 2, err
        assert len(err.splitlines()) == 1, err
        assert err.startswith("sb3-trust: error: ")


EVAL_OPTIONS: dict[str, st.SearchStrategy] = {
    "MODEL_ZIP": st.sampled_from(["{workdir}/absent.zip", "{workdir}/empty.zip", "{workdir}/folder.zip", "", " "]),
    "--n-episodes": _invalid_int_text(1),
    "--seed": _invalid_int_text(0, MAX_SEED),
    "--algo": st.one_of(words.filter(lambda t: t not in ALGOS), st.sampled_from(["trpo", "a2c"])),  # zip is PPO
    "--device": st.sampled_from(["gpu", "cuda:x", "meta", ""]),
    "--env": st.sampled_from(["Pendulum-v1", "MountainCarContinuous-v0"]),  # spaces of another env
}


@bulk(40)
@given(data=st.data(), option=st.sampled_from(sorted(EVAL_OPTIONS)))
def test_eval_rejects_bad_options(workdir, data, option):
    value = data.draw(EVAL_OPTIONS[option], label="value").replace("{workdir}", str(workdir))
    model = str(workdir / "model" / "model.zip")
    argv = ["eval", value if option == "MODEL_ZIP" else model, "--n-episodes", "1"]
    if option != "MODEL_ZIP":
        argv += [option, value]
    check_rejected(argv, None)


# --- tune ---------------------------------------------------------------------------------------------------


def tune_argv(output: Path, *extra: str) -> list[str]:
    """A tiny valid study (1 trial of 64 steps) with ``extra`` options after the base ones (later ones win)."""
    return ["tune", "--algo", "ppo", "--env", "CartPole-v1", "--n-trials", "1", "--n-timesteps", "64",
            "--n-eval-episodes", "1", "--no-progress-bar", "--output", str(output),
            "-p", "n_steps=16", "batch_size=16", "policy_kwargs=dict(net_arch=[8])", *extra]  # fmt: skip


TUNE_OPTIONS: dict[str, st.SearchStrategy] = {
    **{option: _invalid_int_text(1) for option in ("--n-trials", "--n-timesteps", "--n-jobs", "--n-seeds")},
    **{option: _invalid_int_text(1) for option in ("--n-evaluations", "--max-trials", "--heartbeat-interval")},
    "--n-startup-trials": _invalid_int_text(0),
    "--seed": _invalid_int_text(0, MAX_SEED),
    "--timeout": st.one_of(words, st.sampled_from(["0", "-1", "nan", "inf", "-inf", ""])),
    "--pruner": words.filter(lambda t: t not in PRUNERS),
    "--sampler": words.filter(lambda t: t not in SAMPLERS),
    "--search": words.filter(lambda t: t not in SEARCH_MODES),
    "--preset": words.filter(lambda t: t not in PRESETS),
    "--storage": st.sampled_from(
        ["foo://bar", "sqlite:////no-such-folder-sb3/x.db", "{workdir}", "{workdir}/no/x.j", ""]
    ),
    "--study-name": st.sampled_from(["", " ", "\t"]),
    "--enqueue": st.one_of(words, st.sampled_from(["gamma=2", "gamma=x", "n_epochs=1.5", "batch_size=7", "=", ","])),
    "--reference-return": st.one_of(words, st.just("CartPole-v1=100")),  # with one env it means nothing
    "--device": st.sampled_from(["gpu", "cuda:x", "meta"]),
    "--config": st.sampled_from(["{workdir}/absent.yml", "{workdir}/empty.zip"]),
}


@bulk(80)
@given(data=st.data(), option=st.sampled_from(sorted(TUNE_OPTIONS)))
def test_tune_rejects_bad_options(workdir, data, option):
    value = data.draw(TUNE_OPTIONS[option], label="value").replace("{workdir}", str(workdir))
    output = fresh_output(workdir)
    check_rejected(tune_argv(output, option, value), output)


@bulk(40)
@given(data=st.data())
def test_tune_rejects_a_bad_override(workdir, data):
    key = data.draw(st.sampled_from(_cli_keys("ppo")), label="key")
    value = data.draw(cli_invalid("ppo", key), label="value")
    output = fresh_output(workdir)
    check_rejected(tune_argv(output, "-p", f"{key}={as_yaml(value)}"), output, contains=key)


def test_tune_rejects_several_env_ids_with_a_bad_reference_return(workdir):
    output = fresh_output(workdir)
    argv = tune_argv(output, "--env", "CartPole-v1", "Acrobot-v1", "--reference-return", "CartPole-v1=x")
    check_rejected(argv, output, contains="--reference-return 'CartPole-v1=x'")


# --- the console script, in subprocesses (a few: each start costs seconds of imports) ---------------------------

SCRIPT = Path(sys.executable).parent / "sb3-trust"


def test_no_traceback_escapes_the_console_script(workdir):
    """Through the real entry point (and, for the wrapper, subprocess environments): bad input in four places."""
    damaged = workdir / "truncated.zip"
    damaged.write_bytes((workdir / "model" / "model.zip").read_bytes()[:900])
    wrapper = workdir / "wrapper.yml"
    wrapper.write_text("CartPole-v1:\n  env_wrapper:\n    - gymnasium.wrappers.TimeLimit: {max_episode_steps: 1.5}\n")
    outputs = [fresh_output(workdir) for _ in range(4)]
    cases = [
        (["eval", damaged, "--env", "CartPole-v1"], None, "truncated.zip"),
        ([*train_argv("a2c", outputs[0]), "--config", wrapper, "--vec-env", "subproc", "--n-envs", "2"],
         outputs[0], "env_wrapper gymnasium.wrappers.TimeLimit"),
        ([*train_argv("trpo", outputs[1]), "--device", "gpu"], outputs[1], "argument --device"),
        (tune_argv(outputs[2], "--storage", "foo://bar"), outputs[2], "cannot open storage foo://bar"),
    ]  # fmt: skip
    environment = {**os.environ, "OMP_NUM_THREADS": "1", "MPLBACKEND": "Agg"}

    def run(case: tuple[list[Any], Path | None, str]) -> subprocess.CompletedProcess[str]:
        return subprocess.run(
            [str(SCRIPT), *map(str, case[0])], capture_output=True, text=True, env=environment, timeout=300, check=False
        )

    assert SCRIPT.is_file(), f"{SCRIPT} is missing: run `pip install -e .` first"
    with ThreadPoolExecutor(max_workers=4) as pool:
        results = list(pool.map(run, cases))
    for (_, output, expected), result in zip(cases, results, strict=True):
        assert result.returncode == 2, result.stderr
        assert "Traceback" not in result.stderr + result.stdout
        lines = result.stderr.splitlines()
        assert len(lines) == 1, lines
        assert lines[0].startswith("sb3-trust: error: ")
        assert expected in lines[0]
        assert output is None or not output.exists()
