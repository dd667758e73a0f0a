"""Argument checks that raise :class:`ArgumentError` (a ``ValueError``) naming the argument, its value and what
is allowed (one line)."""

from __future__ import annotations

import inspect
import math
import numbers
import operator
import os
import warnings
from collections.abc import Callable, Mapping
from typing import Any

import numpy as np
import torch as th
from gymnasium import spaces
from stable_baselines3.common.policies import ActorCriticPolicy
from stable_baselines3.common.preprocessing import get_action_dim
from stable_baselines3.common.torch_layers import BaseFeaturesExtractor, CombinedExtractor
from torch import nn

from sb3_trust.common.messages import first_line

# SB3's RolloutBuffer keeps, per step and environment, the observation and the action plus six float32 scalars
# (reward, return, episode start, value, log-probability, advantage)
_ROLLOUT_SCALARS = 6
_FLOAT32_BYTES = 4
# the networks and rollouts compute in float32: a larger hyperparameter is infinite there
FLOAT32_MAX = float(np.finfo(np.float32).max)
# np.random.seed's range, which SB3's set_random_seed passes the seed to
MAX_SEED = 2**32 - 1
DEVICE_TYPES = ("cpu", "cuda", "mps")
# the rollout buffer's arguments that SB3's OnPolicyAlgorithm._setup_model passes itself
ROLLOUT_BUFFER_ARGUMENTS = (
    "buffer_size",
    "observation_space",
    "action_space",
    "device",
    "gamma",
    "gae_lambda",
    "n_envs",
)
# boolean and numeric arguments of SB3's ActorCriticPolicy and sb3-trust's policies
_POLICY_FLAGS = (
    "ortho_init",
    "full_std",
    "use_expln",
    "squash_output",
    "share_features_extractor",
    "normalize_images",
    "normalize_observations",
    "normalize_rewards",
)


class ArgumentError(ValueError, AssertionError):
    """An invalid argument of an algorithm or a policy: a ``ValueError`` with one line naming the argument, its
    value and what is allowed.

    It is an ``AssertionError`` too because SB3 checks the same arguments with ``assert``, and code written for
    SB3 catches that (its own tests, with ``pytest.raises(AssertionError)``; a tuner that prunes a trial on it),
    so such code keeps working with sb3-trust's algorithms.
    """


def check_number(
    name: str,
    value: Any,
    *,
    low: float | None = None,
    high: float | None = None,
    low_open: bool = False,
    high_open: bool = False,
    integer: bool = False,
    allow_none: bool = False,
    schedule: bool = False,
    python_number: bool = False,
) -> None:
    """Check that ``value`` is a finite number in the interval given by ``low``/``high``.

    ``low_open``/``high_open`` exclude the bound itself. NaN, infinities and (but for integers) numbers beyond
    float32's range are rejected (``None`` is how an optional argument is switched off). With ``schedule``, a
    callable of the progress remaining (1 to 0) is accepted too, if its value at progress 1 is in the interval.
    With ``python_number`` (implied by ``schedule``: SB3's schedules take Python numbers only), NumPy scalars that
    are not Python ``int``/``float`` subclasses (``np.float32``, ``np.int64``) are rejected.
    """
    if value is None and allow_none:
        return
    kind = "an integer" if integer else "a number" if low is not None or high is not None else "a finite number"
    allowed = kind + _interval(low, high, low_open, high_open) + (" or a schedule" if schedule else "")
    allowed += " or None" if allow_none else ""
    if schedule and callable(value):
        try:
            start = value(1.0)
        except Exception as error:  # a user's function: any failure means it is not a schedule
            raise ArgumentError(f"{name} must be {allowed}; its schedule failed at progress 1: {error!r}") from None
        if not _in_interval(start, low, high, low_open, high_open, integer=integer):
            raise ArgumentError(f"{name} must be {allowed}; its schedule gives {start!r} at the start of training")
        return
    if (python_number or schedule) and isinstance(value, numbers.Real) and not isinstance(value, int | float):
        raise ArgumentError(f"{name} must be {allowed} as a Python {'int' if integer else 'float'}, got {value!r}")
    if not _in_interval(value, low, high, low_open, high_open, integer=integer):
        beyond = "" if integer or not _beyond_float32(value) else f" (beyond float32's {FLOAT32_MAX:.3g})"
        raise ArgumentError(f"{name} must be {allowed}, got {value!r}{beyond}")


def _beyond_float32(value: Any) -> bool:
    """A finite number too large for float32 (infinities are rejected as such)."""
    try:
        return isinstance(value, numbers.Real) and FLOAT32_MAX < abs(float(value)) < math.inf
    except OverflowError:  # an int beyond float64 too
        return True


def _in_interval(
    value: Any, low: float | None, high: float | None, low_open: bool, high_open: bool, *, integer: bool
) -> bool:
    if isinstance(value, bool | np.bool_) or not isinstance(value, numbers.Integral if integer else numbers.Real):
        return False
    if not integer and _beyond_float32(value):
        return False
    # Python's ints compare exactly at any size (float() of 10**400 overflows)
    number: float = operator.index(value) if isinstance(value, numbers.Integral) else float(value)
    return (
        (isinstance(number, int) or math.isfinite(number))
        and (low is None or (number > low if low_open else number >= low))
        and (high is None or (number < high if high_open else number <= high))
    )


def _interval(low: float | None, high: float | None, low_open: bool, high_open: bool) -> str:
    if low is None and high is None:
        return ""
    left = "(" if low_open or low is None else "["
    right = ")" if high_open or high is None else "]"
    lo = "-inf" if low is None else _bound(low)
    hi = "inf" if high is None else _bound(high)
    return f" in {left}{lo}, {hi}{right}"


def _bound(value: float) -> str:
    return str(value) if isinstance(value, int) else f"{value:g}"


def warn_truncated_minibatch(batch_size: int, n_steps: int, n_envs: int) -> None:
    """SB3's warning when the rollout (``n_steps * n_envs``) is not a multiple of ``batch_size``: each epoch then
    ends with a smaller minibatch (the whole rollout, when ``batch_size`` is larger than it)."""
    rollout = n_steps * n_envs
    if rollout % batch_size:
        warnings.warn(
            f"batch_size={batch_size} does not divide the rollout of n_steps * n_envs = {n_steps} * {n_envs} = "
            f"{rollout}: after every {rollout // batch_size} untruncated mini-batches, there will be a truncated "
            f"mini-batch of size {rollout % batch_size}. A batch_size that divides n_steps * n_envs avoids it.",
            UserWarning,
            stacklevel=4,
        )


def check_choice(name: str, value: Any, choices: tuple[Any, ...]) -> None:
    if not any(isinstance(value, type(choice)) and value == choice for choice in choices):
        raise ArgumentError(f"{name} must be one of {', '.join(map(repr, choices))}, got {value!r}")


def check_bool(name: str, value: Any) -> None:
    if not isinstance(value, bool | np.bool_):
        raise ArgumentError(f"{name} must be True or False, got {value!r}")


def check_class(name: str, value: Any, base: type, *, allow_none: bool = False) -> None:
    """Check that ``value`` is ``base`` or a subclass of it (or None, with ``allow_none``)."""
    if value is None and allow_none:
        return
    if not (isinstance(value, type) and issubclass(value, base)):
        none = " or None" if allow_none else ""
        raise ArgumentError(f"{name} must be a subclass of {base.__module__}.{base.__qualname__}{none}, got {value!r}")


def accepted_keywords(target: Callable[..., Any]) -> frozenset[str] | None:
    """The keyword arguments ``target`` (a class or a function) takes; None if it takes any (``**kwargs`` that
    no class in its method resolution order closes)."""
    owners = (
        [vars(klass)["__init__"] for klass in target.__mro__ if "__init__" in vars(klass)]
        if isinstance(target, type)
        else [target]
    )
    names: set[str] = set()
    for function in owners:
        try:
            parameters = inspect.signature(function).parameters.values()
        except (TypeError, ValueError):  # a builtin without a signature
            return None
        names.update(
            p.name for p in parameters if p.kind in (p.POSITIONAL_OR_KEYWORD, p.KEYWORD_ONLY) and p.name != "self"
        )
        if not any(p.kind is p.VAR_KEYWORD for p in parameters):
            return frozenset(names)
    return None


def check_keywords(
    name: str, value: Any, target: Callable[..., Any], *, reserved: Mapping[str, str] | None = None
) -> None:
    """Check that ``value`` is None or a mapping of keyword arguments that ``target`` takes.

    :param reserved: keywords the caller passes itself, with what sets them instead
    """
    if value is None:
        return
    target_name = getattr(target, "__qualname__", repr(target))
    if not isinstance(value, Mapping):
        raise ArgumentError(f"{name} must be a mapping of keyword arguments of {target_name} or None, got {value!r}")
    for key in value:
        if reserved and key in reserved:
            raise ArgumentError(f"{name}: {key!r} is set by {reserved[key]}, not here")
    accepted = accepted_keywords(target)
    unknown = [key for key in value if accepted is not None and key not in accepted]
    if unknown:
        valid = sorted(accepted - set(reserved or ())) if accepted is not None else []
        takes = f"it takes {', '.join(valid)}" if valid else "it takes none beyond those the algorithm passes"
        raise ArgumentError(f"{name}: {target_name} takes no argument {unknown[0]!r}; {takes}")


def check_device(name: str, value: Any) -> None:
    """A torch device SB3 can use: ``auto``, ``cpu``, ``cuda`` (``cuda:N``; SB3 falls back to the CPU when CUDA
    is missing) or ``mps`` (where available)."""
    allowed = f"{name} must be 'auto' or a torch device of type {', '.join(DEVICE_TYPES)}"
    if isinstance(value, str) and value == "auto":
        return
    if not isinstance(value, str | th.device):
        raise ArgumentError(f"{allowed}, got {value!r}")
    try:
        device = th.device(value)
    except (RuntimeError, TypeError, ValueError):
        raise ArgumentError(f"{allowed}, got {value!r}") from None
    if device.type not in DEVICE_TYPES:
        raise ArgumentError(f"{allowed}, got {value!r}")
    if device.type == "mps" and not th.backends.mps.is_available():
        raise ArgumentError(f"{name} {value!r}: MPS is not available on this machine")


def physical_memory_bytes() -> int | None:
    """This machine's physical memory (None where the OS does not tell, as on Windows)."""
    try:
        return os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    except (AttributeError, OSError, ValueError):
        return None


def check_fits_in_memory(what: str, n_bytes: int) -> None:
    """Reject what can never be allocated: more bytes than the machine's physical memory (a lower bound of
    ``n_bytes`` is enough; NumPy and torch would fail late, or get the process killed)."""
    memory = physical_memory_bytes()
    if memory is not None and n_bytes > memory:
        raise ArgumentError(
            f"{what} needs at least {_gigabytes(n_bytes)} of memory, more than this machine's {_gigabytes(memory)}"
        )


def _gigabytes(n_bytes: int) -> str:
    return f"{n_bytes / 2**30:.3g} GB"


def _flat_size(space: spaces.Space | None) -> int:
    """Floats per observation in SB3's buffers (1 where the space is unknown: a lower bound)."""
    if isinstance(space, spaces.Dict):
        return sum(_flat_size(subspace) for subspace in space.spaces.values())
    if isinstance(space, spaces.Space) and space.shape is not None:
        return max(1, math.prod(space.shape))
    return 1


def check_rollout_size(
    n_steps: int, n_envs: int, observation_space: spaces.Space | None = None, action_space: spaces.Space | None = None
) -> None:
    """Check that a rollout buffer of ``n_steps * n_envs`` rows can be allocated (with unknown spaces, one float
    per observation and action: a lower bound)."""
    rows = n_steps * n_envs
    action_floats = get_action_dim(action_space) if isinstance(action_space, spaces.Space) else 1
    row_bytes = (_flat_size(observation_space) + action_floats + _ROLLOUT_SCALARS) * _FLOAT32_BYTES
    check_fits_in_memory(f"a rollout of n_steps * n_envs = {n_steps} * {n_envs} = {rows} steps", rows * row_bytes)


def check_policy(
    policy_class: Any, policy_kwargs: Any, *, use_sde: bool, observation_space: spaces.Space | None = None
) -> None:
    """Check the policy class against the observations, and ``policy_kwargs`` against the policy class: known
    keywords, and the values of SB3's and sb3-trust's policy arguments (``net_arch``, ``activation_fn``, the
    optimizer, the features extractor, the flags)."""
    given = policy_kwargs.get("features_extractor_class") if isinstance(policy_kwargs, Mapping) else None
    extractor = given or _default(policy_class, "features_extractor_class")
    dict_observations = observation_space is None or isinstance(observation_space, spaces.Dict)
    if extractor is CombinedExtractor and not dict_observations:
        name = getattr(policy_class, "__name__", policy_class)
        what = (
            "policy_kwargs features_extractor_class CombinedExtractor"
            if given
            else f"policy {name} (its features extractor is CombinedExtractor)"
        )
        raise ArgumentError(f"{what} takes Dict observations, got {observation_space}; use MlpPolicy")
    check_keywords(
        "policy_kwargs",
        policy_kwargs,
        policy_class,
        reserved={
            "observation_space": "the environment",
            "action_space": "the environment",
            "lr_schedule": "the algorithm's learning_rate",
            "use_sde": "the algorithm's use_sde argument",
        },
    )
    kwargs = dict(policy_kwargs or {})
    if "net_arch" in kwargs:
        _check_net_arch(kwargs["net_arch"], observation_space)
    if kwargs.get("activation_fn") is not None:
        _check_activation(kwargs["activation_fn"])
    for flag in _POLICY_FLAGS:
        if flag in kwargs:
            check_bool(f"policy_kwargs {flag}", kwargs[flag])
    if kwargs.get("squash_output") and not use_sde:
        raise ArgumentError("policy_kwargs squash_output=True needs use_sde=True (SB3 squashes gSDE actions only)")
    if "log_std_init" in kwargs:
        check_number("policy_kwargs log_std_init", kwargs["log_std_init"])
    if "clip_observations" in kwargs:
        check_number("policy_kwargs clip_observations", kwargs["clip_observations"], low=0.0, low_open=True)
    if "features_extractor_class" in kwargs:
        check_class("policy_kwargs features_extractor_class", kwargs["features_extractor_class"], BaseFeaturesExtractor)
    if kwargs.get("features_extractor_kwargs") is not None and isinstance(extractor, type):
        check_keywords(
            "policy_kwargs features_extractor_kwargs",
            kwargs["features_extractor_kwargs"],
            extractor,
            reserved={"observation_space": "the environment"},
        )
    optimizer = kwargs.get("optimizer_class", th.optim.Adam)
    if "optimizer_class" in kwargs:
        check_class("policy_kwargs optimizer_class", optimizer, th.optim.Optimizer)
        closure = inspect.signature(optimizer.step).parameters.get("closure")
        if closure is not None and closure.default is inspect.Parameter.empty:
            raise ArgumentError(
                f"policy_kwargs optimizer_class {optimizer.__name__} needs a closure in step(), which SB3 does not "
                "pass; choose another (Adam, RMSprop, SGD)"
            )
    _check_optimizer_kwargs(optimizer, kwargs.get("optimizer_kwargs"))


def _default(policy_class: Any, name: str) -> Any:
    for klass in getattr(policy_class, "__mro__", ()):
        if "__init__" in vars(klass):
            parameter = inspect.signature(vars(klass)["__init__"]).parameters.get(name)
            if parameter is not None and parameter.default is not inspect.Parameter.empty:
                return parameter.default
    return None


def _check_net_arch(net_arch: Any, observation_space: spaces.Space | None) -> None:
    allowed = "a list of layer widths (positive integers), dict(pi=[...], vf=[...]) or None"
    if net_arch is None:
        return
    if isinstance(net_arch, list) and len(net_arch) == 1 and isinstance(net_arch[0], Mapping):
        # SB3's format before 1.8 (with shared layers, since removed): SB3's policy warns and takes the dict
        net_arch = net_arch[0]
    if isinstance(net_arch, Mapping):
        unknown = [key for key in net_arch if key not in ("pi", "vf")]
        if unknown:
            raise ArgumentError(f"policy_kwargs net_arch must be {allowed}; unknown key {unknown[0]!r}")
        chains = list(net_arch.values())
    else:
        chains = [net_arch]
    for widths in chains:
        if not isinstance(widths, list | tuple) or not all(
            _in_interval(w, 1, None, False, False, integer=True) for w in widths
        ):
            raise ArgumentError(f"policy_kwargs net_arch must be {allowed}, got {net_arch!r}")
    # the weights alone (float32), from the flattened observation through each chain of layers
    n_weights = sum(
        sum(a * b for a, b in zip([_flat_size(observation_space), *widths], widths, strict=False)) for widths in chains
    )
    check_fits_in_memory(f"policy_kwargs net_arch {net_arch!r}", n_weights * _FLOAT32_BYTES)


def _check_activation(activation: Any) -> None:
    check_class("policy_kwargs activation_fn", activation, nn.Module)
    try:
        activation()
    except TypeError as error:
        raise ArgumentError(
            f"policy_kwargs activation_fn must be an activation class that takes no arguments (nn.Tanh, nn.ReLU), "
            f"got {activation!r} ({error})"
        ) from None


def _check_optimizer_kwargs(optimizer: Any, optimizer_kwargs: Any) -> None:
    if optimizer_kwargs is None:
        return
    if not isinstance(optimizer_kwargs, Mapping):
        raise ArgumentError(f"policy_kwargs optimizer_kwargs must be a mapping or None, got {optimizer_kwargs!r}")
    for key, source in (("params", "the policy"), ("lr", "the algorithm's learning_rate")):
        if key in optimizer_kwargs:
            raise ArgumentError(f"policy_kwargs optimizer_kwargs: {key!r} is set by {source}, not here")
    # the optimizer checks its own arguments when it is made: make one on a throw-away parameter
    try:
        optimizer([nn.Parameter(th.zeros(1))], lr=1e-3, **optimizer_kwargs)
    except (TypeError, ValueError, RuntimeError) as error:
        raise ArgumentError(f"policy_kwargs optimizer_kwargs {dict(optimizer_kwargs)!r}: {first_line(error)}") from None


def check_base_arguments(
    policy: Any,
    policy_aliases: Mapping[str, Any],
    env: Any,
    *,
    use_sde: Any,
    verbose: Any,
    device: Any,
    rollout_buffer_kwargs: Any,
) -> None:
    """SB3's ``BaseAlgorithm`` and ``OnPolicyAlgorithm`` arguments that their ``__init__`` act on at once
    (checked before they see them)."""
    if not (rollout_buffer_kwargs is None or isinstance(rollout_buffer_kwargs, Mapping)):  # SB3 takes its truth
        raise ArgumentError(f"rollout_buffer_kwargs must be a mapping or None, got {rollout_buffer_kwargs!r}")
    if isinstance(policy, str):
        check_choice("policy", policy, tuple(policy_aliases))
    else:
        check_class("policy", policy, ActorCriticPolicy)
    check_bool("use_sde", use_sde)
    action_space = getattr(env, "action_space", None)  # None for an env id, which SB3 makes (and checks) itself
    if use_sde and isinstance(action_space, spaces.Space) and not isinstance(action_space, spaces.Box):
        raise ArgumentError(f"use_sde=True needs continuous (Box) actions, got an action space {action_space}")
    check_number("verbose", verbose, low=0, integer=True)
    check_device("device", device)


__all__ = [
    "MAX_SEED",
    "ROLLOUT_BUFFER_ARGUMENTS",
    "accepted_keywords",
    "check_base_arguments",
    "check_bool",
    "check_choice",
    "check_class",
    "check_device",
    "check_fits_in_memory",
    "check_keywords",
    "check_number",
    "check_policy",
    "check_rollout_size",
]
