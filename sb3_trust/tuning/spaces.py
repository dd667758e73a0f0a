"""Search spaces, one registry entry per algorithm and mode.

Three modes (``sb3-trust tune --search``):

- ``task`` (the default): every hyperparameter that decides learning, on the scale that suits it (rollout length,
  minibatch, epochs, learning rate and its schedule, discount, GAE, clipping, entropy, loss weights, gradient
  clipping, the network and its activation, ``log_std_init``, in-model normalization, gSDE). One function per
  algorithm (:data:`TASK_SPACES`) declares its dimensions for a :class:`SpaceContext` (action space, ``n_envs``,
  budget), so that adding an algorithm is one entry.
- ``spec``: the specification's "typical range" column (:data:`SPEC_SPACES`).
- ``narrow``: the ``spec`` ranges cut to half their width (on the sampling scale), centred on the base.

Every dimension is named by what it sets: a constructor argument (``gamma``, ``batch_size``) or a key of
``policy_kwargs`` (``net_arch``, ``activation_fn``, ``normalize_observations``); only the learning rate's schedule
(``learning_rate_schedule``: ``constant`` or ``linear``, written ``lin_<value>`` in configs) is a choice about an
argument rather than an argument. Optuna's samplers know only their own scales, so a dimension sampled on
``log(1 - value)`` is an Optuna parameter ``one_minus_<name>``; every trial also stores the values it ran under
their real names in its user attributes, and the exports (``best.yml``, ``trials.csv``'s ``user_attrs_*``, the
plots, the summary table) are built from those.

Constraints hold by construction, so that no trial is spent on arguments the algorithm rejects: a minibatch is
the largest divisor of the rollout (``n_steps * n_envs``) not above the sampled ``batch_size``, so it divides the
rollout and fits in it (with ``--fixed batch_size``, the searched rollouts are multiples of the base's minibatch
instead); gSDE, ``sde_sample_freq`` and ``log_std_init`` exist only for Box action spaces; rollouts are at most a
quarter of a trial's steps, so that every trial makes at least four updates.

A space is made around a *base* (the preset, possibly with a config file and overrides on top): every range is
widened to contain the base's value, except the task search's ``n_steps`` and ``batch_size``, which keep their
constraints (a base rollout outside them is not a choice). The base is trial 0 all the same: it is enqueued with
the nearest point of the space and trains exactly the base's hyperparameters (see :meth:`SearchSpace.base_values`).
A fixed ``learning_rate`` fixes its schedule too; a schedule that is not searched is the base's kind.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field, replace
from typing import Any, Literal

import optuna
import torch as th
from stable_baselines3.common.utils import LinearSchedule
from torch import nn

from sb3_trust.config import linear_schedule

SearchMode = Literal["task", "spec", "narrow"]
SEARCH_MODES: tuple[SearchMode, ...] = ("task", "spec", "narrow")
# narrow search: the base's value +- this fraction of the full range's width, on the sampling scale
NARROW_FRACTION = 0.25
ONE_MINUS_PREFIX = "one_minus_"
SCHEDULE_DIMENSION = "learning_rate_schedule"
# the task search's rollout and minibatch: never widened beyond their choices' range (see search_space)
ROLLOUT_DIMENSIONS = ("n_steps", "batch_size")
# task search: rollouts (n_steps * n_envs) between these, and at most a quarter of a trial's steps
MIN_ROLLOUT, MAX_ROLLOUT, MIN_UPDATES = 64, 8192, 4
# A2C takes one gradient step per rollout: its rollouts are short (A3C's 5 steps up to RL Zoo's 2048)
A2C_N_STEPS = (5, 8, 16, 32, 64, 128, 256, 512, 1024, 2048)
BATCH_SIZES = (32, 64, 128, 256, 512, 1024, 2048, 4096)
# the specification's 256-256 among smaller and deeper networks
NET_ARCHS = ("64-64", "128-128", "256-256", "400-300", "256-256-256")
# RMSprop as SB3's A2C sets it (alpha 0.99, eps 1e-5), the other optimizer A2C is known to train well with
RMSPROP_KWARGS: Mapping[str, Any] = {"alpha": 0.99, "eps": 1e-5, "weight_decay": 0}

Target = Literal["argument", "policy"]


@dataclass(frozen=True, kw_only=True)
class Dimension:
    """One searched hyperparameter and its range."""

    name: str
    """The constructor argument (or, for ``target="policy"``, the ``policy_kwargs`` key) it sets."""
    kind: Literal["float", "int", "categorical"]
    low: float = 0.0
    high: float = 0.0
    log: bool = False
    """Sample on a log scale (of ``1 - value`` when :attr:`one_minus`)."""
    one_minus: bool = False
    """Sample ``1 - value`` (on a log scale: ``gamma``); ``low``/``high`` are still bounds of the value."""
    zero_below: float | None = None
    """Float dimensions on a log scale: sampled values below this one give 0 (``ent_coef``: 0 stays reachable,
    with the probability of the range's lowest part)."""
    choices: tuple[Any, ...] = ()
    """Categorical: the Optuna choices (numbers, booleans or labels such as ``"256-256"``)."""
    values: tuple[Any, ...] = ()
    """Categorical with labels: the value each choice stands for (same order); empty: the choices themselves."""
    target: Target = "argument"
    when: tuple[str, Any] | None = None
    """Searched only when the dimension named first has the value second (``sde_sample_freq`` with gSDE)."""
    canonical: Callable[[Any], Any] | None = None
    """Labelled choices: the form of the choices' values that an argument takes before it is compared with them
    (:func:`separate_net_arch`: a list ``net_arch`` of PPO is the ``dict(pi=..., vf=...)`` SB3 builds from it)."""

    @property
    def parameter(self) -> str:
        """The Optuna parameter's name: the dimension's, except ``one_minus_<name>`` for :attr:`one_minus`."""
        return ONE_MINUS_PREFIX + self.name if self.one_minus else self.name

    @property
    def labelled(self) -> bool:
        return bool(self.values)

    def to_parameter(self, value: Any) -> Any:
        """The Optuna parameter value that gives ``value`` (a label for labelled choices); a value outside the
        range (``ent_coef=0``, an A2C ``max_grad_norm`` of None) gives the nearest end."""
        if self.kind == "categorical":
            return value
        if value is None or isinstance(value, bool) or not isinstance(value, int | float):
            return self.high if self.kind == "float" else int(self.high)
        if self.zero_below is not None and value < self.zero_below:
            return self.low
        parameter = 1.0 - value if self.one_minus else value
        low, high = sorted((self.to_scale_bound(self.low), self.to_scale_bound(self.high)))
        return min(max(parameter, low), high)

    def to_scale_bound(self, bound: float) -> float:
        return 1.0 - bound if self.one_minus else bound

    def from_parameter(self, parameter: Any) -> Any:
        """The dimension's value of the Optuna parameter value ``parameter``."""
        if self.kind == "categorical":
            return parameter
        if self.zero_below is not None and parameter < self.zero_below:
            return 0.0
        return 1.0 - parameter if self.one_minus else parameter

    def argument(self, value: Any) -> Any:
        """What the dimension's value sets: the labelled choice's value (``"256-256"`` -> a ``net_arch``)."""
        if self.labelled:
            return self.values[self.choices.index(value)]
        return value

    def label(self, argument: Any) -> Any:
        """The inverse of :meth:`argument`: the choice that stands for ``argument`` (``None`` if none does)."""
        if not self.labelled:
            return argument
        if self.canonical is not None:
            argument = self.canonical(argument)
        for choice, value in zip(self.choices, self.values, strict=True):
            if _same(value, argument):
                return choice
        return None

    def suggest(self, trial: optuna.Trial) -> Any:
        """Sample (or, for an enqueued trial, read) the dimension's value."""
        if self.kind == "categorical":
            return trial.suggest_categorical(self.parameter, list(self.choices))
        if self.kind == "int":
            return trial.suggest_int(self.parameter, int(self.low), int(self.high), log=self.log)
        low, high = sorted((self.to_scale_bound(self.low), self.to_scale_bound(self.high)))
        return self.from_parameter(trial.suggest_float(self.parameter, low, high, log=self.log))

    def distribution(self) -> optuna.distributions.BaseDistribution:
        """The distribution of the dimension's *values* (not its Optuna parameter): what the plots show."""
        numbers = [c for c in self.choices if isinstance(c, int) and not isinstance(c, bool) and c > 0]
        if self.kind == "categorical" and len(numbers) == len(self.choices) > 1:
            # rollouts and minibatches on a log axis (a fitted minibatch is not among the choices)
            return optuna.distributions.IntDistribution(1, max(numbers), log=True)
        if self.kind == "categorical":
            return optuna.distributions.CategoricalDistribution([_plain(choice) for choice in self.choices])
        if self.kind == "int":
            return optuna.distributions.IntDistribution(int(self.low), int(self.high), log=self.log)
        low = 0.0 if self.zero_below is not None else self.low
        log = self.log and not self.one_minus and low > 0
        return optuna.distributions.FloatDistribution(low, self.high, log=log)

    def contains(self, value: Any) -> bool:
        if self.kind == "categorical":
            return value in self.choices
        if isinstance(value, bool) or not isinstance(value, int | float):  # '--enqueue gamma=x' is not in range
            return False
        if self.kind == "int" and not float(value).is_integer():
            return False
        if self.zero_below is not None and value == 0:
            return True
        return self.low <= value <= self.high

    def around(self, value: Any, *, mode: SearchMode) -> Dimension:
        """This dimension widened to contain ``value`` and, for ``narrow``, cut to a window centred on it.

        For ``task``, a value the dimension cannot hold (``None``, a schedule) leaves it as it is: the base trial
        still trains it, and the sampler records the nearest point (:meth:`to_parameter`).

        :raises ValueError: (``spec``, ``narrow``) if ``value`` cannot be placed on the dimension's scale
        """
        if self.kind == "categorical":
            if self.labelled:
                if self.label(value) is not None:
                    return self
                if self.canonical is not None:
                    value = self.canonical(value)
                return self._with_choice(_label_of(self.name, value, taken=self.choices), value)
            if value in self.choices:
                choices = list(self.choices)
            elif isinstance(value, bool | int | float | str) and value is not None:
                choices = sorted({*self.choices, value}, key=_order)
            else:
                return self
            if mode == "narrow":
                index = choices.index(value)
                choices = choices[max(index - 1, 0) : index + 2]
            return replace(self, choices=tuple(choices))
        if not isinstance(value, int | float) or isinstance(value, bool) or not math.isfinite(value):
            if mode == "task":
                return self
            raise ValueError(f"{self.name}: the base value {value!r} is not a number, so it cannot be searched")
        if self.zero_below is not None and value == 0:
            return self
        low, high = min(self.low, value), max(self.high, value)
        if self.log and self.to_scale_bound(value) <= 0:
            if mode == "task":
                return self
            scale = f"1 - {self.name}" if self.one_minus else self.name
            raise ValueError(f"{self.name}={value!r} cannot be searched: {scale} is sampled on a log scale")
        if mode == "narrow":
            forward, backward = self._scale()
            center = forward(value)
            half = NARROW_FRACTION * abs(forward(high) - forward(low))
            ends = sorted(backward(center + sign * half) for sign in (-1, 1))
            low, high = max(low, ends[0]), min(high, ends[1])
        if self.kind == "int":
            low, high = math.ceil(low - 1e-9), math.floor(high + 1e-9)
        return replace(self, low=low, high=high)

    def _with_choice(self, label: str, value: Any) -> Dimension:
        return replace(self, choices=(*self.choices, label), values=(*self.values, value))

    def _scale(self) -> tuple[Any, Any]:
        """The sampling scale as functions of the value (to the scale, and back)."""
        if not self.log:
            return (lambda x: x), (lambda y: y)
        if self.one_minus:
            return (lambda x: math.log(1.0 - x)), (lambda y: 1.0 - math.exp(y))
        return math.log, math.exp

    def describe(self) -> str:
        """``learning_rate: 1e-05..0.001 (log)``, ``gamma: 0.95..0.999 (log of 1 - gamma)``, ``batch_size: 32|64``."""
        condition = f" (when {self.when[0]}={self.when[1]})" if self.when else ""
        where = "policy_kwargs." if self.target == "policy" else ""
        if self.kind == "categorical":
            return f"{where}{self.name}: {'|'.join(str(choice) for choice in self.choices)}{condition}"
        scale = f" (log of 1 - {self.name})" if self.one_minus else " (log)" if self.log else ""
        zero = f"0 or {self.zero_below:.4g}.." if self.zero_below is not None else f"{self.low:.4g}.."
        return f"{where}{self.name}: {zero}{self.high:.4g}{scale}{condition}"


def _same(a: Any, b: Any) -> bool:
    """Equality that tells ``True`` from ``1`` (choices of booleans and numbers)."""
    return type(a) is type(b) and a == b if isinstance(a, bool) or isinstance(b, bool) else a == b


def _order(value: Any) -> tuple[int, Any]:
    return (0, value) if isinstance(value, int | float) else (1, str(value))


def _plain(value: Any) -> Any:
    return value if value is None or isinstance(value, bool | int | float | str) else str(value)


def _label_of(name: str, value: Any, *, taken: Sequence[Any] = ()) -> str:
    """A label for a base value that is not among a labelled dimension's choices, none of ``taken`` (a shared
    trunk's ``256-256`` and A2C's ``dict(pi=[256, 256], vf=[256, 256])`` are different networks)."""
    if name == "net_arch":
        label = net_arch_label(value)
        if label in taken and isinstance(value, Mapping):
            label = f"pi:{net_arch_label(value.get('pi', []))},vf:{net_arch_label(value.get('vf', []))}"
    elif isinstance(value, type):
        label = value.__name__.lower()
    else:
        label = str(value)
    unique, number = label, 1
    while unique in taken:
        number += 1
        unique = f"{label}#{number}"
    return unique


def separate_net_arch(net_arch: Any) -> Any:
    """``net_arch`` of a policy with separate actor and critic networks (PPO, TRPO) as ``dict(pi=..., vf=...)``:
    a list gives each network those layers, as SB3's ``ActorCriticPolicy`` builds it."""
    if isinstance(net_arch, Mapping):
        return {"pi": list(net_arch.get("pi", [])), "vf": list(net_arch.get("vf", []))}
    if isinstance(net_arch, Sequence) and not isinstance(net_arch, str):
        return {"pi": list(net_arch), "vf": list(net_arch)}
    return net_arch


def net_arch_label(net_arch: Any) -> str:
    """``[64, 64]`` and ``dict(pi=[64, 64], vf=[64, 64])`` -> ``64-64``; ``dict(pi=[64], vf=[256])`` ->
    ``pi:64,vf:256``."""
    if isinstance(net_arch, Mapping):
        pi, vf = list(net_arch.get("pi", [])), list(net_arch.get("vf", []))
        if pi == vf:
            return net_arch_label(pi)
        return f"pi:{net_arch_label(pi)},vf:{net_arch_label(vf)}"
    if isinstance(net_arch, Sequence) and not isinstance(net_arch, str):
        return "-".join(str(width) for width in net_arch) or "none"
    return str(net_arch)


@dataclass(frozen=True)
class SearchSpace:
    """The dimensions searched for one algorithm, around one base."""

    algo: str
    dimensions: tuple[Dimension, ...]
    mode: SearchMode = "spec"
    n_envs: int = 1
    """Environments stepped together: a rollout is ``n_steps * n_envs`` steps (``task``: the minibatch divides it)."""
    base: Mapping[str, Any] = field(default_factory=dict)
    """The base hyperparameters (resolved constructor arguments) the space was made around."""
    policy_defaults: Mapping[str, Any] = field(default_factory=dict)
    """The policy's own values of searched ``policy_kwargs`` keys that the base leaves out."""

    @property
    def names(self) -> list[str]:
        """The searched dimensions (constructor arguments and ``policy_kwargs`` keys)."""
        return [dimension.name for dimension in self.dimensions]

    def dimension(self, name: str) -> Dimension:
        return next(dimension for dimension in self.dimensions if dimension.name == name)

    def suggest(self, trial: optuna.Trial) -> dict[str, Any]:
        """The trial's hyperparameters (constructor arguments; searched ``policy_kwargs`` under that key), with
        their values by dimension name stored as the trial's user attributes."""
        values: dict[str, Any] = {}
        for dimension in self.dimensions:
            if dimension.when is None or _same(values.get(dimension.when[0]), dimension.when[1]):
                values[dimension.name] = dimension.suggest(trial)
        arguments = self.arguments(values)
        self.record(trial, self.values(arguments))
        return arguments

    def record(self, trial: optuna.Trial, values: Mapping[str, Any]) -> None:
        for name, value in values.items():
            trial.set_user_attr(name, _plain(value))

    def arguments(self, values: Mapping[str, Any]) -> dict[str, Any]:
        """Constructor arguments from dimension values: labels resolved, the schedule applied, the minibatch fitted
        to the rollout (``task``), searched ``policy_kwargs`` keys gathered under ``policy_kwargs``."""
        arguments: dict[str, Any] = {}
        policy_kwargs: dict[str, Any] = {}
        for dimension in self.dimensions:
            if dimension.name not in values or dimension.name == SCHEDULE_DIMENSION:
                continue
            value = dimension.argument(values[dimension.name])
            (policy_kwargs if dimension.target == "policy" else arguments)[dimension.name] = value
        # a schedule that is not searched (--fixed learning_rate_schedule; TRPO's critic) is the base's kind
        searched = SCHEDULE_DIMENSION in self.names
        kind = values.get(SCHEDULE_DIMENSION) if searched else _schedule_kind(self.base.get("learning_rate"))
        if kind == "linear" and isinstance(arguments.get("learning_rate"), float):
            arguments["learning_rate"] = linear_schedule(arguments["learning_rate"])
        if self.mode == "task" and "batch_size" in arguments:
            n_steps = int(arguments.get("n_steps", self.base.get("n_steps", 0)))
            arguments["batch_size"] = fit_batch_size(int(arguments["batch_size"]), n_steps * self.n_envs)
        if "optimizer_class" in policy_kwargs:  # its own settings, not those of the base's optimizer
            optimizer = policy_kwargs["optimizer_class"]
            policy_kwargs["optimizer_kwargs"] = dict(RMSPROP_KWARGS) if optimizer is th.optim.RMSprop else None
        if policy_kwargs:
            arguments["policy_kwargs"] = policy_kwargs
        return arguments

    def values(self, hyperparameters: Mapping[str, Any]) -> dict[str, Any]:
        """Dimension values of (resolved, or trial) hyperparameters: what a trial records and the plots show.
        Searched keys of ``policy_kwargs`` it leaves out take the policy's defaults."""
        hyperparameters = {**self.base, **hyperparameters}
        policy_kwargs = {
            **self.policy_defaults,
            **(self.base.get("policy_kwargs") or {}),
            **(hyperparameters.get("policy_kwargs") or {}),
        }
        values: dict[str, Any] = {}
        for dimension in self.dimensions:
            if dimension.when is not None and not _same(values.get(dimension.when[0]), dimension.when[1]):
                continue
            if dimension.name == SCHEDULE_DIMENSION:
                values[dimension.name] = _schedule_kind(hyperparameters.get("learning_rate"))
                continue
            source = policy_kwargs if dimension.target == "policy" else hyperparameters
            value = source.get(dimension.name)
            if isinstance(value, LinearSchedule):
                value = float(value.start)
            label = dimension.label(value)
            values[dimension.name] = label if label is not None else _plain(value)
        return values

    def base_values(self) -> dict[str, Any]:
        """The base's dimension values (trial 0 trains the base itself, and records these)."""
        return self.values({})

    def parameters(self, values: Mapping[str, Any]) -> dict[str, Any]:
        """Optuna parameters (for ``study.enqueue_trial``) of dimension values ``values``."""
        parameters = {}
        for dimension in self.dimensions:
            if dimension.name not in values:
                continue
            value = values[dimension.name]
            if dimension.kind == "categorical" and value not in dimension.choices:
                value = _nearest_choice(dimension.choices, value)  # trial 0 still trains the base itself
            parameters[dimension.parameter] = dimension.to_parameter(value)
        return parameters

    def describe(self) -> list[str]:
        return [dimension.describe() for dimension in self.dimensions]


def _nearest_choice(choices: Sequence[Any], value: Any) -> Any:
    """The choice nearest to a base value no choice holds: on a log scale among positive numbers (an ``n_steps``
    of 7 -> 32), else the first."""
    if _positive_number(value) and all(_positive_number(choice) for choice in choices):
        return min(choices, key=lambda choice: abs(math.log(choice / value)))
    return choices[0]


def _positive_number(value: Any) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool) and value > 0


def _schedule_kind(learning_rate: Any) -> str:
    return "linear" if isinstance(learning_rate, LinearSchedule) else "constant"


def fit_batch_size(batch_size: int, rollout: int) -> int:
    """The largest divisor of ``rollout`` that is at most ``batch_size`` (a minibatch that divides the rollout)."""
    if rollout <= 0:
        return batch_size
    for size in range(min(batch_size, rollout), 0, -1):
        if rollout % size == 0:
            return size
    return 1  # pragma: no cover - 1 divides every rollout


# --- building dimensions ------------------------------------------------------------------------------------


def _float(
    name: str,
    low: float,
    high: float,
    *,
    log: bool = False,
    one_minus: bool = False,
    zero_below: float | None = None,
    target: Target = "argument",
    when: tuple[str, Any] | None = None,
) -> Dimension:
    return Dimension(
        name=name,
        kind="float",
        low=low,
        high=high,
        log=log,
        one_minus=one_minus,
        zero_below=zero_below,
        target=target,
        when=when,
    )


def _int(name: str, low: int, high: int, *, log: bool = False) -> Dimension:
    return Dimension(name=name, kind="int", low=low, high=high, log=log)


def _choice(
    name: str,
    choices: Sequence[Any],
    *,
    values: Sequence[Any] = (),
    target: Target = "argument",
    when: tuple[str, Any] | None = None,
) -> Dimension:
    return Dimension(
        name=name, kind="categorical", choices=tuple(choices), values=tuple(values), target=target, when=when
    )


# --- the specification's ranges (--search spec, narrow) -----------------------------------------------------

LEARNING_RATE = _float("learning_rate", 1e-5, 1e-3, log=True)
GAMMA = _float("gamma", 0.95, 0.999, log=True, one_minus=True)
GAE_LAMBDA = _float("gae_lambda", 0.9, 0.98)
# powers of two, so that a minibatch divides the (usually power-of-two) rollout
BATCH_SIZE = _choice("batch_size", (32, 64, 128))


def a3c_dimensions() -> tuple[Dimension, ...]:
    """A3C's search: A2C's dimensions (its workers compute A2C's update), with rollouts of at most 32 steps (a
    worker's update waits for its whole rollout)."""
    return (
        LEARNING_RATE,
        GAMMA,
        GAE_LAMBDA,
        _choice("n_steps", (5, 8, 16, 32)),
        _float("ent_coef", 0.0, 0.1),
    )


SPEC_SPACES: Mapping[str, tuple[Dimension, ...]] = {
    "ppo": (
        LEARNING_RATE,
        _float("clip_range", 0.1, 0.3),
        GAMMA,
        GAE_LAMBDA,
        _int("n_epochs", 3, 15),
        BATCH_SIZE,
    ),
    "trpo": (
        LEARNING_RATE,  # the critic's (the actor takes natural-gradient steps)
        GAMMA,
        GAE_LAMBDA,
        _int("n_critic_updates", 3, 15),  # the preset's n_epochs becomes TRPO's critic epochs
        BATCH_SIZE,  # the critic's minibatch
        _float("target_kl", 1e-3, 0.1, log=True),
        _float("cg_damping", 1e-3, 0.5, log=True),
    ),
    "a2c": (
        LEARNING_RATE,
        GAMMA,
        GAE_LAMBDA,
        _choice("n_steps", (5, 8, 16, 32, 64, 128)),
        # linear, not log: 0 (A2C's default and the specification's) must stay reachable
        _float("ent_coef", 0.0, 0.1),
    ),
    "a3c": a3c_dimensions(),
}


# --- the task search (--search task) ------------------------------------------------------------------------


@dataclass(frozen=True, kw_only=True)
class SpaceContext:
    """What a task space depends on besides the algorithm."""

    n_envs: int = 1
    box_actions: bool = False
    """Whether the action space is a Box (gSDE and ``log_std_init`` apply)."""
    n_timesteps: int | None = None
    """Steps of a trial (per seed): rollouts are at most a quarter of it."""
    batch_size: int | None = None
    """A minibatch that is not searched (``--fixed batch_size``): every rollout is a multiple of it."""
    separate_networks: bool = True
    """Whether ``net_arch`` is the actor's and the critic's (PPO, TRPO) or a shared trunk (A2C)."""


def rollout_n_steps(context: SpaceContext) -> tuple[int, ...]:
    """Powers of two ``n_steps`` whose rollouts (``n_steps * n_envs``) lie in 64..8192 steps and fit four times
    into a trial; with a fixed minibatch (:attr:`SpaceContext.batch_size`), its smallest multiple ``q`` such that
    ``q * n_envs`` is a multiple of the minibatch, times powers of two, so that the minibatch divides every rollout
    and fits in it.

    :raises ValueError: if no rollout in range is a multiple of the fixed minibatch
    """
    top = MAX_ROLLOUT if context.n_timesteps is None else min(MAX_ROLLOUT, context.n_timesteps // MIN_UPDATES)
    top = max(top, MIN_ROLLOUT)
    batch_size = context.batch_size
    step = 1 if batch_size is None else batch_size // math.gcd(batch_size, context.n_envs)
    choices = tuple(step * 2**k for k in range(14) if MIN_ROLLOUT <= step * 2**k * context.n_envs <= top)
    if batch_size is None:
        return choices or (max(1, MIN_ROLLOUT // context.n_envs),)
    if not choices:
        raise ValueError(
            f"--fixed batch_size: no rollout (n_steps * n_envs, n_envs={context.n_envs}) of {MIN_ROLLOUT}..{top} "
            f"steps is a multiple of batch_size {batch_size}; fix n_steps too, or give a batch_size dividing one"
        )
    return choices


def _rollout_batch_sizes(context: SpaceContext, n_steps: Sequence[int]) -> tuple[int, ...]:
    return tuple(size for size in BATCH_SIZES if size <= max(n_steps) * context.n_envs) or (BATCH_SIZES[0],)


def _network(context: SpaceContext) -> tuple[Dimension, Dimension]:
    def arch(label: str) -> Any:
        widths = [int(width) for width in label.split("-")]
        return {"pi": widths, "vf": list(widths)} if context.separate_networks else widths

    net_arch = _choice("net_arch", NET_ARCHS, values=[arch(label) for label in NET_ARCHS], target="policy")
    return (
        replace(net_arch, canonical=separate_net_arch) if context.separate_networks else net_arch,
        _choice("activation_fn", ("tanh", "relu"), values=(nn.Tanh, nn.ReLU), target="policy"),
    )


def _normalization() -> tuple[Dimension, Dimension]:
    return (
        _choice("normalize_observations", (False, True), target="policy"),
        _choice("normalize_rewards", (False, True), target="policy"),
    )


def _gsde(context: SpaceContext, *, log_std: bool = True) -> tuple[Dimension, ...]:
    if not context.box_actions:
        return ()
    dimensions = [
        _choice("use_sde", (False, True)),
        _choice("sde_sample_freq", (-1, 4, 8, 16, 64), when=("use_sde", True)),
    ]
    if log_std:
        dimensions.append(_float("log_std_init", -3.0, 1.0, target="policy"))
    return tuple(dimensions)


def _learning_rate() -> tuple[Dimension, Dimension]:
    return (
        _float("learning_rate", 1e-5, 3e-3, log=True),
        _choice(SCHEDULE_DIMENSION, ("constant", "linear")),
    )


TASK_GAMMA = _float("gamma", 0.8, 0.9999, log=True, one_minus=True)
TASK_GAE_LAMBDA = _float("gae_lambda", 0.8, 1.0)
# log from 1e-6 to 0.1; the lowest decade (below 1e-5) is 0: no entropy bonus, the default of A2C and TRPO
ENT_COEF = _float("ent_coef", 1e-6, 0.1, log=True, zero_below=1e-5)
VF_COEF = _float("vf_coef", 0.1, 1.0)
MAX_GRAD_NORM = _float("max_grad_norm", 0.3, 5.0, log=True)


def ppo_task_space(context: SpaceContext) -> tuple[Dimension, ...]:
    """PPO: rollout, minibatch, epochs, learning rate and schedule, discount, GAE, clip range, entropy, value
    weight, gradient clipping, network, activation, normalization, and for Box actions gSDE and ``log_std_init``."""
    n_steps = rollout_n_steps(context)
    return (
        _choice("n_steps", n_steps),
        _choice("batch_size", _rollout_batch_sizes(context, n_steps)),
        _int("n_epochs", 1, 20, log=True),
        *_learning_rate(),
        TASK_GAMMA,
        TASK_GAE_LAMBDA,
        _float("clip_range", 0.1, 0.4),
        ENT_COEF,
        VF_COEF,
        MAX_GRAD_NORM,
        *_network(context),
        *_normalization(),
        *_gsde(context),
    )


def trpo_task_space(context: SpaceContext) -> tuple[Dimension, ...]:
    """TRPO: rollout, the critic's minibatch, learning rate and epochs, discount, GAE, trust region, conjugate
    gradient damping, network, activation, normalization, and for Box actions gSDE."""
    n_steps = rollout_n_steps(context)
    return (
        _choice("n_steps", n_steps),
        _choice("batch_size", _rollout_batch_sizes(context, n_steps)),  # the critic's minibatch
        _float("learning_rate", 1e-5, 3e-3, log=True),  # the critic's (the actor takes natural-gradient steps)
        _int("n_critic_updates", 1, 30, log=True),
        TASK_GAMMA,
        TASK_GAE_LAMBDA,
        _float("target_kl", 1e-3, 0.1, log=True),
        _float("cg_damping", 1e-3, 0.5, log=True),
        *_network(context),
        *_normalization(),
        *_gsde(context, log_std=False),
    )


def a2c_task_space(context: SpaceContext) -> tuple[Dimension, ...]:
    """A2C: rollout, learning rate and schedule, discount, GAE, entropy, value weight, gradient clipping, the
    optimizer (Adam or RMSprop), the shared network, activation, normalization, and for Box actions gSDE."""
    top = None if context.n_timesteps is None else context.n_timesteps // MIN_UPDATES
    n_steps = [n for n in A2C_N_STEPS if top is None or n * context.n_envs <= top] or [A2C_N_STEPS[0]]
    return (
        _choice("n_steps", n_steps),
        *_learning_rate(),
        TASK_GAMMA,
        TASK_GAE_LAMBDA,
        ENT_COEF,
        VF_COEF,
        MAX_GRAD_NORM,
        _choice("optimizer_class", ("Adam", "RMSprop"), values=(th.optim.Adam, th.optim.RMSprop), target="policy"),
        *_network(replace(context, separate_networks=False)),
        *_normalization(),
        *_gsde(context),
    )


A3C_N_STEPS = (5, 8, 16, 32)  # a worker's update waits for its whole rollout: short ones


def a3c_task_space(context: SpaceContext) -> tuple[Dimension, ...]:
    """A3C: A2C's task search (its workers compute A2C's update) with rollouts of at most 32 steps, and the
    shared optimizer (RMSprop, as in the paper, or Adam) as A3C's own ``use_rms_prop`` argument."""
    a2c = [d for d in a2c_task_space(context) if d.name not in ("n_steps", "optimizer_class")]
    top = None if context.n_timesteps is None else context.n_timesteps // MIN_UPDATES
    # a worker's update takes n_steps steps of each of its environments (--n-envs: envs_per_worker)
    n_steps = [n for n in A3C_N_STEPS if top is None or n * context.n_envs <= top] or [A3C_N_STEPS[0]]
    return (_choice("n_steps", n_steps), *a2c, _choice("use_rms_prop", (True, False)))


TaskSpace = Callable[[SpaceContext], tuple[Dimension, ...]]
TASK_SPACES: dict[str, TaskSpace] = {
    "ppo": ppo_task_space,
    "trpo": trpo_task_space,
    "a2c": a2c_task_space,
    "a3c": a3c_task_space,
}
"""The task search of each algorithm: adding an algorithm is one entry (its function of the context)."""


def dimensions_of(algo: str, mode: SearchMode, context: SpaceContext | None = None) -> tuple[Dimension, ...]:
    """The dimensions of ``algo``'s ``mode`` search before they are fitted to a base.

    :raises ValueError: for an unknown algorithm or mode
    """
    if mode not in SEARCH_MODES:
        raise ValueError(f"unknown search mode {mode!r}: choose one of {', '.join(SEARCH_MODES)}")
    registry: Mapping[str, Any] = TASK_SPACES if mode == "task" else SPEC_SPACES
    if algo not in registry:
        raise ValueError(f"unknown algorithm {algo!r} for --search {mode}: choose one of {', '.join(registry)}")
    if mode == "task":
        return tuple(TASK_SPACES[algo](context or SpaceContext()))
    return tuple(SPEC_SPACES[algo])


def policy_defaults(algo: str, policy: str = "MlpPolicy") -> dict[str, Any]:
    """The policy's values of the ``policy_kwargs`` keys the task search sets, when a config leaves them out."""
    from sb3_trust.training import algorithm_class

    policy_class = getattr(algorithm_class(algo), "policy_aliases", {}).get(policy)
    return {
        "net_arch": getattr(policy_class, "default_net_arch", None),
        "activation_fn": getattr(policy_class, "default_activation_fn", nn.Tanh),
        "normalize_observations": False,
        "normalize_rewards": False,
        "log_std_init": 0.0,
        "optimizer_class": th.optim.Adam,
    }


_NO_DEFAULT = object()


def constructor_default(algo: str, name: str) -> Any:
    """The default of ``algo``'s constructor argument ``name`` (``_NO_DEFAULT`` if it has none or no such
    argument)."""
    import inspect

    from sb3_trust.training import ALGORITHMS  # here: the training layer imports this module

    parameter = inspect.signature(ALGORITHMS[algo].__init__).parameters.get(name)
    if parameter is None or parameter.default is inspect.Parameter.empty:
        return _NO_DEFAULT
    return parameter.default


def search_space(
    algo: str,
    base: Mapping[str, Any],
    *,
    mode: SearchMode = "task",
    n_envs: int = 1,
    box_actions: bool = False,
    n_timesteps: int | None = None,
    policy: str = "MlpPolicy",
    fixed: Sequence[str] = (),
) -> SearchSpace:
    """The search space of ``algo`` around the base hyperparameters ``base`` (resolved constructor arguments).

    :param mode: ``task``, ``spec`` or ``narrow`` (see the module's docstring)
    :param n_envs: environments stepped together; ``task`` rollouts are ``n_steps * n_envs`` steps, and minibatch
        sizes larger than a rollout are left out
    :param box_actions: whether the action space is a Box (``task``: gSDE and ``log_std_init`` are searched)
    :param n_timesteps: steps of a trial (``task``: rollouts are at most a quarter of it)
    :param policy: the policy alias (its defaults are the base's values of ``policy_kwargs`` keys it leaves out)
    :param fixed: dimensions not to search (the base's value is kept)
    :raises ValueError: for an unknown algorithm or mode, a ``fixed`` name that is not a dimension, or a base value
        that cannot be searched
    """
    context = SpaceContext(n_envs=n_envs, box_actions=box_actions, n_timesteps=n_timesteps)
    names = [dimension.name for dimension in dimensions_of(algo, mode, context)]
    unknown = [name for name in fixed if name not in names]
    if unknown:
        raise ValueError(f"{algo}'s {mode} search has no dimension {unknown[0]!r}; its dimensions: {', '.join(names)}")
    if mode == "task" and "batch_size" in fixed and "n_steps" not in fixed:
        # the base's minibatch, kept: the searched rollouts are multiples of it
        context = replace(context, batch_size=int(_argument(algo, base, "batch_size")))
    template = dimensions_of(algo, mode, context)
    defaults = policy_defaults(algo, policy) if mode == "task" else {}
    policy_kwargs = {**defaults, **(base.get("policy_kwargs") or {})}
    dimensions = []
    for dimension in template:
        if dimension.name in fixed:
            continue
        if dimension.name == SCHEDULE_DIMENSION:
            if "learning_rate" not in fixed:  # a fixed learning rate keeps its schedule too: the base's, exactly
                dimensions.append(dimension)
            continue
        if dimension.target == "policy":
            value = policy_kwargs.get(dimension.name)
        else:
            value = _argument(algo, base, dimension.name)
        if isinstance(value, LinearSchedule) and mode == "task":
            value = float(value.start)
        if dimension.name == "batch_size" and mode != "task":
            rollout = int(base["n_steps"]) * n_envs
            dimension = replace(dimension, choices=tuple(c for c in dimension.choices if c <= rollout))
        condition = dimension.when
        if condition is not None and not _same(_base_value(base, policy_kwargs, condition[0]), condition[1]):
            dimensions.append(dimension)  # conditional on a choice the base does not make: nothing to widen
            continue
        if mode == "task" and dimension.name in ROLLOUT_DIMENSIONS and not _rollout_allows(dimension, value, context):
            # the constraints come first: trial 0 still trains the base's own value, the sampler records the nearest
            dimensions.append(dimension)
            continue
        dimensions.append(dimension.around(value, mode=mode))
    space = SearchSpace(algo, tuple(dimensions), mode=mode, n_envs=n_envs, base=dict(base), policy_defaults=defaults)
    return space


def _argument(algo: str, base: Mapping[str, Any], name: str) -> Any:
    """The base's value of the constructor argument ``name``, or the algorithm's default where the base leaves it
    out (A3C's ``use_rms_prop``).

    :raises ValueError: if ``algo`` has no such argument
    """
    if name in base:
        return base[name]
    if (found := constructor_default(algo, name)) is not _NO_DEFAULT:
        return found
    raise ValueError(f"{algo} has no argument {name!r} to search")


def _rollout_allows(dimension: Dimension, value: Any, context: SpaceContext) -> bool:
    """Whether the task search may widen its ``n_steps`` or ``batch_size`` choices to the base's ``value``: only
    inside the range of its own choices (the rollouts' bounds), and for ``n_steps`` with a fixed minibatch, only
    to a rollout that is a multiple of it."""
    if isinstance(value, bool) or not isinstance(value, int) or not dimension.choices:
        return False
    if not min(dimension.choices) <= value <= max(dimension.choices):
        return False
    return dimension.name != "n_steps" or context.batch_size is None or value * context.n_envs % context.batch_size == 0


def _base_value(base: Mapping[str, Any], policy_kwargs: Mapping[str, Any], name: str) -> Any:
    return base[name] if name in base else policy_kwargs.get(name)


def describe_modes(algo: str, context: SpaceContext | None = None) -> dict[str, list[str]]:
    """Each mode's dimensions and ranges for ``algo`` before they are widened to a base (``--help``, README)."""
    described = {}
    for mode in ("task", "spec"):
        described[mode] = [dimension.describe() for dimension in dimensions_of(algo, mode, context)]
    return described


__all__ = [
    "SEARCH_MODES",
    "SPEC_SPACES",
    "TASK_SPACES",
    "Dimension",
    "SearchMode",
    "SearchSpace",
    "SpaceContext",
    "a2c_task_space",
    "describe_modes",
    "dimensions_of",
    "fit_batch_size",
    "net_arch_label",
    "policy_defaults",
    "ppo_task_space",
    "search_space",
    "separate_net_arch",
    "trpo_task_space",
]
