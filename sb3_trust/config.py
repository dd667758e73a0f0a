"""Run configs, and RL Zoo's hyperparameter YAML in and out, without ``eval``.

A zoo file maps environment ids (and ``default``) to entries; an entry holds ``n_timesteps``, ``n_envs``,
``policy``, ``normalize``, ``env_wrapper``, ``env_kwargs``, ``policy_kwargs`` and the algorithm's constructor arguments,
e.g.::

    default: &default
      n_timesteps: !!float 1e6
      learning_rate: lin_3e-4
      policy_kwargs: "dict(net_arch=dict(pi=[64, 64], vf=[64, 64]), activation_fn=nn.Tanh)"
    CartPole-v1:
      <<: *default
      normalize: true

Values are parsed into typed values: ``lin_<value>`` into a linear schedule, the zoo's ``"dict(...)"`` strings
with :mod:`ast` (literals, ``dict(...)`` calls and ``nn.X`` / ``th.optim.X`` names only), activation functions by
name (``tanh``, ``nn.ReLU``), and each constructor argument checked against its annotation. ``normalize: true``
turns on sb3-trust's in-model normalization (``policy_kwargs`` ``normalize_observations`` and
``normalize_rewards``), which is saved with the model instead of in a separate ``VecNormalize`` file.
"""

from __future__ import annotations

import ast
import importlib
import importlib.util
import inspect
import math
import sys
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import gymnasium as gym
import torch as th
import yaml
from stable_baselines3.common.utils import LinearSchedule
from torch import nn

from sb3_trust.common.messages import first_line

SCHEDULE_PREFIX = "lin_"
DEFAULT_ENTRY = "default"
# entry keys that are not constructor arguments (RL Zoo's names)
META_KEYS = ("n_timesteps", "n_envs", "policy", "normalize", "env_wrapper", "env_kwargs", "policy_kwargs")
# constructor arguments set by the command line or the run itself, never by a config entry
NOT_HYPERPARAMETERS = frozenset(
    {"self", "policy", "env", "seed", "verbose", "tensorboard_log", "device", "_init_setup_model"}
)

ACTIVATIONS: Mapping[str, type[nn.Module]] = {
    "tanh": nn.Tanh,
    "relu": nn.ReLU,
    "elu": nn.ELU,
    "leaky_relu": nn.LeakyReLU,
    "gelu": nn.GELU,
    "silu": nn.SiLU,
    "selu": nn.SELU,
    "sigmoid": nn.Sigmoid,
    "identity": nn.Identity,
}
# RL Zoo's spelling of VecNormalize's arguments -> the policy's in-model normalization arguments
_NORMALIZE_KEYS = {
    "norm_obs": "normalize_observations",
    "norm_reward": "normalize_rewards",
    "clip_obs": "clip_observations",
}
# module prefixes a "dict(...)" string may name classes from
_MODULES: Mapping[str, Any] = {"nn": nn, "th.nn": nn, "torch.nn": nn, "th.optim": th.optim, "torch.optim": th.optim}


class BadInput(ValueError):
    """A user's input is wrong (the command line maps it to exit status 2 and one line on stderr)."""


# the libraries whose wrappers a config that came with a model (``config.yml`` beside a zip, or in a run folder
# that ``train --resume`` reads) may name: gymnasium's own (gymnasium.wrappers), SB3's, sb3-trust's, RL Zoo's
# and gymnasium-robotics's; any other module would run code of the model's author on import
LIBRARY_WRAPPER_MODULES = (
    "gymnasium",
    "stable_baselines3.common",
    "sb3_trust",
    "rl_zoo3.wrappers",
    "gymnasium_robotics",
)

WrapperSpec = tuple[str, dict[str, Any]]
"""An ``env_wrapper`` item: the wrapper's import path and its keyword arguments."""


@dataclass(frozen=True, kw_only=True)
class RunConfig:
    """Everything that decides a training run; ``config.yml`` is this, written in the zoo format."""

    algo: str
    """Algorithm name: ``trpo``, ``ppo``, ``a2c`` or ``a3c``."""
    env_id: str
    """Gymnasium environment id (gymnasium, its MuJoCo environments and gymnasium-robotics)."""
    policy: str
    """Policy alias of the algorithm: ``MlpPolicy`` or ``MultiInputPolicy`` (Dict observations)."""
    n_timesteps: int
    """Total environment steps of training, summed over the environments."""
    n_envs: int = 1
    """Number of environments stepped together."""
    hyperparameters: dict[str, Any] = field(default_factory=dict)
    """The algorithm's constructor arguments (every one, resolved), ``policy_kwargs`` included."""
    env_wrappers: tuple[WrapperSpec, ...] = ()
    """Gymnasium wrappers applied to each environment, innermost first."""
    env_kwargs: dict[str, Any] = field(default_factory=dict)
    """Keyword arguments of ``gym.make`` for every environment, training's and evaluation's (RL Zoo's
    ``env_kwargs``), e.g. ``{"include_cfrc_ext_in_observation": False}`` for MuJoCo's Ant-v5."""
    seed: int | None = None
    """Seed of the environments and of the algorithm's random generators."""
    vec_env: str = "dummy"
    """``dummy`` (one process) or ``subproc`` (one process per environment)."""


@dataclass(frozen=True, kw_only=True)
class ZooEntry:
    """One entry of a zoo file, parsed and checked against an algorithm's constructor; ``None``: not given."""

    n_timesteps: int | None = None
    n_envs: int | None = None
    policy: str | None = None
    env_wrappers: tuple[WrapperSpec, ...] | None = None
    env_kwargs: dict[str, Any] = field(default_factory=dict)
    policy_kwargs: dict[str, Any] = field(default_factory=dict)
    hyperparameters: dict[str, Any] = field(default_factory=dict)

    def over(self, lower: ZooEntry) -> ZooEntry:
        """This entry on top of ``lower``: its values win, ``env_kwargs`` and ``policy_kwargs`` are merged key by
        key."""
        return ZooEntry(
            n_timesteps=_first(self.n_timesteps, lower.n_timesteps),
            n_envs=_first(self.n_envs, lower.n_envs),
            policy=_first(self.policy, lower.policy),
            env_wrappers=_first(self.env_wrappers, lower.env_wrappers),
            env_kwargs={**lower.env_kwargs, **self.env_kwargs},
            policy_kwargs={**lower.policy_kwargs, **self.policy_kwargs},
            hyperparameters={**lower.hyperparameters, **self.hyperparameters},
        )


def _first(value: Any, fallback: Any) -> Any:
    return fallback if value is None else value


# --- reading ----------------------------------------------------------------------------------------------


def load_zoo_file(path: str | Path) -> dict[str, Any]:
    """Read a zoo YAML file (``yaml.safe_load``: anchors and merges work, no Python objects).

    :raises BadInput: if the file is missing, is not valid YAML (with the line), or is not a mapping of entries
    """
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as error:
        raise BadInput(f"cannot read config file {path}: {error.strerror or error}") from error
    except UnicodeDecodeError as error:
        raise BadInput(f"{path} is not a YAML text file (not UTF-8 at byte {error.start})") from error
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as error:
        mark = getattr(error, "problem_mark", None) or getattr(error, "context_mark", None)
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark is not None else ""
        problem = getattr(error, "problem", None) or str(error).splitlines()[0]
        raise BadInput(f"malformed YAML in {path}{where}: {problem}") from error
    if not isinstance(data, dict) or not all(isinstance(value, dict) for value in data.values()):
        raise BadInput(f"{path} is not a zoo config: expected a mapping of env ids (and 'default') to entries")
    return {str(key): value for key, value in data.items()}


def select_entry(zoo: Mapping[str, Any], env_id: str, *, source: str) -> tuple[str, dict[str, Any]]:
    """The entry for ``env_id``, else the ``default`` entry (RL Zoo's rule: the two are not merged).

    :return: the entry's key and its raw values
    """
    for key in (env_id, DEFAULT_ENTRY):
        if key in zoo:
            return key, dict(zoo[key])
    raise BadInput(f"{source} has no entry for {env_id} and no '{DEFAULT_ENTRY}' entry (it has: {', '.join(zoo)})")


def hyperparameter_names(algo_class: type) -> list[str]:
    """The constructor arguments a config entry may set, in the constructor's order."""
    parameters = inspect.signature(algo_class).parameters
    return [name for name in parameters if name not in NOT_HYPERPARAMETERS]


def parse_entry(raw: Mapping[str, Any], *, algo_class: type, source: str) -> ZooEntry:
    """Parse and type-check one zoo entry for ``algo_class``.

    :param source: names the entry in error messages (``"config.yml entry CartPole-v1"``)
    :raises BadInput: for an unknown key, a value of the wrong type, or an unparsable value
    """
    names = hyperparameter_names(algo_class)
    unknown = [key for key in raw if key not in names and key not in META_KEYS]
    if unknown:
        algo = algo_class.__name__
        zoo_keys = [key for key in META_KEYS if key not in names]
        raise BadInput(
            f"{source}: unknown hyperparameter {unknown[0]!r} for {algo}; valid: {', '.join(names)} "
            f"(and the zoo's {', '.join(zoo_keys)})"
        )
    try:
        kinds = _parameter_kinds(algo_class)
        hyperparameters = {
            key: coerce(key, value, kinds[key])
            for key, value in raw.items()
            if key not in META_KEYS and key != "policy_kwargs"
        }
        policy_kwargs = {
            **parse_normalize(raw.get("normalize", False)),
            **parse_policy_kwargs(raw.get("policy_kwargs")),
        }
        policy = raw.get("policy")
        aliases = getattr(algo_class, "policy_aliases", {})
        if policy is not None and policy not in aliases:
            raise ValueError(f"policy must be one of {', '.join(aliases)}, got {policy!r}")
        return ZooEntry(
            n_timesteps=_optional_count("n_timesteps", raw.get("n_timesteps")),
            n_envs=_optional_count("n_envs", raw.get("n_envs")),
            policy=policy,
            env_wrappers=None if raw.get("env_wrapper") is None else parse_env_wrappers(raw["env_wrapper"]),
            env_kwargs=parse_env_kwargs(raw.get("env_kwargs")),
            policy_kwargs=policy_kwargs,
            hyperparameters=hyperparameters,
        )
    except BadInput as error:
        raise BadInput(f"{source}: {error}") from error
    except ValueError as error:
        raise BadInput(f"{source}: {error}") from error


def _optional_count(name: str, value: Any) -> int | None:
    if value is None:
        return None
    count = coerce(name, value, frozenset({"int"}))
    if count < 1:
        raise ValueError(f"{name} must be a positive integer, got {value!r}")
    return int(count)


# --- values -----------------------------------------------------------------------------------------------


def linear_schedule(initial_value: float) -> LinearSchedule:
    """RL Zoo's ``lin_<value>``: ``progress_remaining * initial_value`` (from the value to 0 over training)."""
    return LinearSchedule(start=initial_value, end=0.0, end_fraction=1.0)


def _kinds_of_annotation(annotation: Any) -> frozenset[str]:
    """Value kinds an annotation admits: int, float, bool, str, none, dict, schedule, class; other: anything."""
    text = annotation if isinstance(annotation, str) else inspect.formatannotation(annotation)
    try:
        tree = ast.parse(text, mode="eval").body
    except SyntaxError:
        return frozenset({"any"})
    kinds: set[str] = set()

    def visit(node: ast.expr) -> None:
        if isinstance(node, ast.BinOp) and isinstance(node.op, ast.BitOr):
            visit(node.left)
            visit(node.right)
            return
        if isinstance(node, ast.Subscript):
            node = node.value
        name = ast.unparse(node).rsplit(".", 1)[-1]
        kinds.add(
            {
                "int": "int",
                "float": "float",
                "bool": "bool",
                "str": "str",
                "None": "none",
                "NoneType": "none",
                "dict": "dict",
                "Mapping": "dict",
                "Schedule": "schedule",
                "Callable": "schedule",
                "type": "class",
                "device": "str",
            }.get(name, "any")
        )

    visit(tree)
    return frozenset(kinds)


def _parameter_kinds(algo_class: type) -> dict[str, frozenset[str]]:
    kinds = {}
    for name, parameter in inspect.signature(algo_class).parameters.items():
        if parameter.annotation is inspect.Parameter.empty:
            kinds[name] = frozenset({"any"})
        else:
            kinds[name] = _kinds_of_annotation(parameter.annotation)
    return kinds


_KIND_WORDS = {
    "int": "an integer",
    "float": "a number",
    "bool": "true or false",
    "str": "a string",
    "none": "null",
    "dict": "a mapping",
    "schedule": f"a schedule {SCHEDULE_PREFIX}<value>",
    "class": "a class",
}


def coerce(name: str, value: Any, kinds: frozenset[str]) -> Any:
    """``value`` as the type its argument takes (numbers written as strings, ``lin_<value>`` schedules).

    :raises ValueError: naming the argument, what it takes and the value
    """
    if "any" in kinds:
        return value
    if value is None and "none" in kinds:
        return None
    if isinstance(value, bool):
        if "bool" in kinds:
            return value
    elif isinstance(value, int):
        if "int" in kinds:
            return value
        if "float" in kinds:
            return float(value)
    elif isinstance(value, float):
        if "float" in kinds:
            return value
        if "int" in kinds and value.is_integer():
            return int(value)
    elif isinstance(value, str):
        parsed = _parse_string(value, kinds)
        if parsed is not None:
            return parsed
    elif isinstance(value, Mapping):
        if "dict" in kinds:
            return dict(value)
    elif callable(value) and "schedule" in kinds:
        return value
    allowed = " or ".join(_KIND_WORDS[kind] for kind in sorted(kinds, key=list(_KIND_WORDS).index))
    raise ValueError(f"{name} must be {allowed}, got {value!r}")


def _parse_string(value: str, kinds: frozenset[str]) -> Any:
    """A string as a schedule, a number (YAML 1.1 reads ``3e-4`` as a string) or itself; ``None``: none fits."""
    if "schedule" in kinds and value.startswith(SCHEDULE_PREFIX):
        initial = _number(value[len(SCHEDULE_PREFIX) :])
        return None if initial is None else linear_schedule(initial)
    number = _number(value)
    if number is not None:
        if "float" in kinds:
            return number
        if "int" in kinds and number.is_integer():
            return int(number)
    return value if "str" in kinds else None


def _number(text: str) -> float | None:
    try:
        number = float(text)
    except ValueError:
        return None
    return number if math.isfinite(number) else None


def parse_policy_kwargs(value: Any) -> dict[str, Any]:
    """``policy_kwargs`` given as a mapping or as the zoo's ``"dict(...)"`` string; activation functions and
    optimizers may be named (``tanh``, ``"nn.ReLU"``, ``adam``).

    :raises ValueError: for anything but literals, ``dict(...)``, and classes of ``torch.nn`` / ``torch.optim``
    """
    if value is None:
        return {}
    if isinstance(value, str):
        value = parse_python_literal(value, what="policy_kwargs")
    if not isinstance(value, Mapping):
        raise ValueError(f"policy_kwargs must be a mapping or a 'dict(...)' string, got {value!r}")
    kwargs = dict(value)
    try:
        if isinstance(kwargs.get("activation_fn"), str):
            kwargs["activation_fn"] = activation_class(kwargs["activation_fn"])
        if isinstance(kwargs.get("optimizer_class"), str):
            kwargs["optimizer_class"] = optimizer_class(kwargs["optimizer_class"])
    except ValueError as error:
        raise ValueError(f"policy_kwargs: {error}") from error
    return kwargs


def parse_env_kwargs(value: Any) -> dict[str, Any]:
    """RL Zoo's ``env_kwargs``: a mapping of ``gym.make`` keyword arguments to plain values (numbers, strings,
    booleans, null, lists and mappings of them), or the same as a ``"dict(...)"`` string.

    :raises ValueError: for anything else (a class, a name that is not an identifier)
    """
    if value is None:
        return {}
    if isinstance(value, str):
        value = parse_python_literal(value, what="env_kwargs")
    if not isinstance(value, Mapping) or not all(isinstance(key, str) and key.isidentifier() for key in value):
        raise ValueError(f"env_kwargs must map argument names to values (or be a 'dict(...)' string), got {value!r}")

    def plain(item: Any) -> bool:
        if isinstance(item, list | tuple):
            return all(plain(inner) for inner in item)
        if isinstance(item, Mapping):
            return all(isinstance(key, str) and plain(inner) for key, inner in item.items())
        return item is None or isinstance(item, bool | int | float | str)

    for key, item in value.items():
        if not plain(item):
            raise ValueError(
                f"env_kwargs {key}: {item!r} is not a plain value (number, string, boolean, list, mapping)"
            )
    return dict(value)


def parse_normalize(value: Any) -> dict[str, Any]:
    """RL Zoo's ``normalize`` as policy arguments of sb3-trust's in-model normalization.

    ``true`` normalizes observations and rewards (as ``VecNormalize()``); a mapping or the zoo's
    ``"dict(norm_obs=True, norm_reward=False)"`` string chooses; ``false`` or absent: none.
    """
    if isinstance(value, bool):
        return {"normalize_observations": True, "normalize_rewards": True} if value else {}
    if isinstance(value, str):
        value = parse_python_literal(value, what="normalize")
    if not isinstance(value, Mapping):
        raise ValueError(f"normalize must be true, false or a mapping, got {value!r}")
    unknown = [key for key in value if key not in _NORMALIZE_KEYS]
    if unknown:
        raise ValueError(f"normalize: unsupported key {unknown[0]!r}; supported: {', '.join(_NORMALIZE_KEYS)}")
    kwargs = {"normalize_observations": True, "normalize_rewards": True}  # VecNormalize's defaults
    kwargs.update({_NORMALIZE_KEYS[key]: item for key, item in value.items()})
    return kwargs


def activation_class(name: str) -> type[nn.Module]:
    """An activation function by name: ``tanh``, ``ReLU``, ``nn.ELU``, ``torch.nn.GELU``..."""
    short = name.rsplit(".", 1)[-1]
    found = ACTIVATIONS.get(short.lower()) or getattr(nn, short, None)
    if not (isinstance(found, type) and issubclass(found, nn.Module)):
        raise ValueError(f"unknown activation function {name!r}; choose one of {', '.join(ACTIVATIONS)} (or nn.X)")
    return found


def optimizer_class(name: str) -> type[th.optim.Optimizer]:
    """An optimizer by name: ``Adam``, ``th.optim.RMSprop``, or SB3's ``RMSpropTFLike``."""
    short = name.rsplit(".", 1)[-1]
    if short == "RMSpropTFLike":
        from stable_baselines3.common.sb2_compat.rmsprop_tf_like import RMSpropTFLike

        return RMSpropTFLike
    found = next((getattr(th.optim, n) for n in dir(th.optim) if n.lower() == short.lower()), None)
    if not (isinstance(found, type) and issubclass(found, th.optim.Optimizer)):
        raise ValueError(f"unknown optimizer {name!r}; name a class of torch.optim")
    return found


def parse_python_literal(text: str, *, what: str) -> Any:
    """Evaluate the zoo's Python-syntax strings safely: literals, ``dict(k=v)`` and ``nn.X`` names only."""
    try:
        tree = ast.parse(text.strip(), mode="eval")
        return _literal(tree.body)
    except SyntaxError as error:
        raise ValueError(f"{what}: not a Python expression: {text!r}") from error
    except ValueError as error:
        raise ValueError(f"{what}: {error} in {text!r}") from error


def _literal(node: ast.expr) -> Any:
    if isinstance(node, ast.Constant):
        return node.value
    if isinstance(node, ast.List | ast.Tuple):
        return [_literal(item) for item in node.elts]
    if isinstance(node, ast.Dict):
        if any(key is None for key in node.keys):
            raise ValueError("'**' is not supported")
        return {_literal(key): _literal(value) for key, value in zip(node.keys, node.values, strict=True)}  # type: ignore[arg-type]
    if isinstance(node, ast.UnaryOp) and isinstance(node.op, ast.USub | ast.UAdd):
        operand = _literal(node.operand)
        if isinstance(operand, int | float) and not isinstance(operand, bool):
            return -operand if isinstance(node.op, ast.USub) else operand
    if isinstance(node, ast.Call) and isinstance(node.func, ast.Name) and node.func.id == "dict" and not node.args:
        if any(keyword.arg is None for keyword in node.keywords):
            raise ValueError("'**' is not supported")
        return {keyword.arg: _literal(keyword.value) for keyword in node.keywords}
    if isinstance(node, ast.Attribute):
        module = _MODULES.get(ast.unparse(node.value))
        found = getattr(module, node.attr, None) if module is not None else None
        if isinstance(found, type):
            return found
    if isinstance(node, ast.Name) and node.id == "RMSpropTFLike":
        return optimizer_class(node.id)
    raise ValueError(f"unsupported expression {ast.unparse(node)!r} (literals, dict(...) and nn.X only)")


def parse_env_wrappers(value: Any) -> tuple[WrapperSpec, ...]:
    """RL Zoo's ``env_wrapper``: an import path, or a list of paths and ``{path: kwargs}`` mappings.

    :raises ValueError: if an item is malformed or does not name a ``gymnasium.Wrapper`` subclass
    """
    wrappers = wrapper_items(value)
    for path, _ in wrappers:
        wrapper_class(path)
    return wrappers


def wrapper_items(value: Any) -> tuple[WrapperSpec, ...]:
    """The items of RL Zoo's ``env_wrapper`` (paths and arguments), read without importing anything.

    :raises ValueError: if an item is malformed
    """
    items = value if isinstance(value, list) else [value]
    wrappers: list[WrapperSpec] = []
    for item in items:
        kwargs: dict[str, Any]
        if isinstance(item, str):
            path, kwargs = item, {}
        elif isinstance(item, Mapping) and len(item) == 1 and isinstance(next(iter(item)), str):
            path, kwargs = next(iter(item.items()))
            if not isinstance(kwargs, Mapping | None) or not all(isinstance(key, str) for key in kwargs or {}):
                raise ValueError(
                    f"env_wrapper {path!r}: its arguments must be a mapping of names to values, got {kwargs!r}"
                )
            kwargs = dict(kwargs or {})
        else:
            raise ValueError(
                f"env_wrapper items must be 'module.Class' or {{'module.Class': {{kwargs}}}}, got {item!r}"
            )
        wrappers.append((path, kwargs))
    return tuple(wrappers)


def check_model_config(
    entry: Mapping[str, Any], env_id: str, *, source: str, hint: str, folders: Sequence[Path] = ()
) -> None:
    """Refuse the entry of a config that came with a model (``config.yml`` beside a zip, in a run folder) if
    using it would import a module the file chose: an env id with a module prefix (``module:Env``, which
    ``gym.make`` imports) or an ``env_wrapper`` outside the libraries of :data:`LIBRARY_WRAPPER_MODULES`
    (``importlib``). Nothing is imported here. A config the user passes (``train --config``) is not checked.

    :param hint: what to do instead, ending the message (``pass --env explicitly, or --trust-pickles ...``)
    :param folders: where the model's files lie: a library found there (a file beside the model shadowing an
        installed package) is refused too
    :raises BadInput: one line naming the entry
    """
    module, colon, _ = env_id.partition(":")
    if colon:
        raise BadInput(
            f"{source}: its environment id {env_id!r} names a module ({module}) that gym.make would import, and a "
            f"config that came with a model imports none; {hint}"
        )
    try:
        wrappers = wrapper_items(entry["env_wrapper"]) if entry.get("env_wrapper") is not None else ()
    except ValueError as error:
        raise BadInput(f"{source}: {error}") from error
    libraries = ", ".join(LIBRARY_WRAPPER_MODULES)
    for path, _ in wrappers:
        module_name = path.rpartition(".")[0]
        if not any(module_name == name or module_name.startswith(name + ".") for name in LIBRARY_WRAPPER_MODULES):
            raise BadInput(
                f"{source}: its env_wrapper {path!r} would import {module_name or path!r}, which is not a module of "
                f"the libraries a config that came with a model may name ({libraries}); {hint}"
            )
        origin = _library_origin(module_name.partition(".")[0])
        if origin is not None and any(origin.is_relative_to(folder.resolve()) for folder in (Path.cwd(), *folders)):
            raise BadInput(
                f"{source}: its env_wrapper {path!r} would import {origin}, a file in the model's folder or the "
                f"working directory, not the installed library; {hint}"
            )


def _library_origin(top: str) -> Path | None:
    """Where the top-level package ``top`` would be imported from, found without importing it (``None``: it is
    imported already, or not found, which its import then reports)."""
    if top in sys.modules:
        return None
    try:
        spec = importlib.util.find_spec(top)
    except (ImportError, ValueError):
        return None
    if spec is None:
        return None
    locations = [spec.origin] if spec.origin else list(spec.submodule_search_locations or [])
    return Path(locations[0]).resolve() if locations and locations[0] else None


def wrapper_class(path: str) -> type[gym.Wrapper]:
    """Import a gymnasium wrapper class from ``package.module.Class``."""
    module_name, _, name = path.rpartition(".")
    try:
        found = getattr(importlib.import_module(module_name), name, None) if module_name else None
    except (ImportError, TypeError, ValueError) as error:  # TypeError: a relative name ("..x")
        raise ValueError(f"env_wrapper {path!r}: cannot import {module_name} ({error})") from error
    if not (isinstance(found, type) and issubclass(found, gym.Wrapper)):
        raise ValueError(f"env_wrapper {path!r} is not a gymnasium.Wrapper class")
    return found


def wrap_env(env: gym.Env, wrappers: tuple[WrapperSpec, ...]) -> gym.Env:
    """Apply ``wrappers`` to ``env``, innermost first.

    :raises BadInput: if a wrapper rejects its arguments or the environment
    """
    for path, kwargs in wrappers:
        try:
            env = wrapper_class(path)(env, **kwargs)
        # how wrappers reject arguments: a wrong keyword (TypeError), gymnasium's own errors, and (gymnasium's
        # wrappers check the environment's spaces with assert) AssertionError
        except (TypeError, ValueError, AssertionError, gym.error.Error) as error:
            env.close()
            raise BadInput(f"env_wrapper {path} with arguments {kwargs}: {first_line(error)}") from error
    return env


# --- writing ----------------------------------------------------------------------------------------------


def to_zoo_entry(run: RunConfig) -> dict[str, Any]:
    """``run`` as a zoo entry: plain YAML values, schedules as ``lin_<value>``, ``policy_kwargs`` as the zoo's
    ``"dict(...)"`` string (readable by sb3-trust and by RL Zoo alike).

    :raises ValueError: for a value the zoo format cannot hold (a schedule other than linear, a custom class)
    """
    entry: dict[str, Any] = {"n_timesteps": run.n_timesteps, "n_envs": run.n_envs, "policy": run.policy}
    if run.env_wrappers:
        entry["env_wrapper"] = [path if not kwargs else {path: kwargs} for path, kwargs in run.env_wrappers]
    if run.env_kwargs:
        entry["env_kwargs"] = {key: _plain(f"env_kwargs {key}", value) for key, value in run.env_kwargs.items()}
    for key, value in run.hyperparameters.items():
        if key == "policy_kwargs":
            entry[key] = format_python_literal(value or {})
        else:
            entry[key] = _plain(key, value)
    return entry


def _plain(key: str, value: Any) -> Any:
    if value is None or isinstance(value, bool | int | float | str):
        return value
    if isinstance(value, LinearSchedule) and value.end == 0.0 and value.end_fraction == 1.0:
        return f"{SCHEDULE_PREFIX}{value.start!r}"
    if isinstance(value, list | tuple):
        return [_plain(key, item) for item in value]
    if isinstance(value, Mapping):
        return {str(k): _plain(key, item) for k, item in value.items()}
    raise ValueError(f"{key}: {value!r} cannot be written in the zoo format")


def format_python_literal(value: Any) -> str:
    """The inverse of :func:`parse_python_literal`: ``dict(net_arch=[64, 64], activation_fn=nn.Tanh)``."""
    if isinstance(value, Mapping):
        if all(isinstance(key, str) and key.isidentifier() for key in value):
            return "dict(" + ", ".join(f"{key}={format_python_literal(item)}" for key, item in value.items()) + ")"
        return "{" + ", ".join(f"{key!r}: {format_python_literal(item)}" for key, item in value.items()) + "}"
    if isinstance(value, list | tuple):
        return "[" + ", ".join(format_python_literal(item) for item in value) + "]"
    if value is None or isinstance(value, bool | int | float | str):
        return repr(value)
    if isinstance(value, type):
        module, name = value.__module__, value.__name__
        if module.startswith("torch.nn") and getattr(nn, name, None) is value:
            return f"nn.{name}"
        if module.startswith("torch.optim") and getattr(th.optim, name, None) is value:
            return f"th.optim.{name}"
        if name == "RMSpropTFLike":
            return name
    raise ValueError(f"policy_kwargs: {value!r} cannot be written in the zoo format")


def zoo_yaml(entries: Mapping[str, Mapping[str, Any]], *, header: str = "") -> str:
    """Zoo entries as YAML text (keys in the given order), with ``header`` as leading comment lines."""
    comment = "".join(f"# {line}".rstrip() + "\n" for line in header.splitlines())
    body = yaml.safe_dump({key: dict(entry) for key, entry in entries.items()}, sort_keys=False, width=120)
    return comment + body


__all__ = [
    "ACTIVATIONS",
    "DEFAULT_ENTRY",
    "LIBRARY_WRAPPER_MODULES",
    "META_KEYS",
    "BadInput",
    "RunConfig",
    "WrapperSpec",
    "ZooEntry",
    "check_model_config",
    "first_line",
    "format_python_literal",
    "hyperparameter_names",
    "linear_schedule",
    "load_zoo_file",
    "parse_entry",
    "parse_env_wrappers",
    "parse_normalize",
    "parse_policy_kwargs",
    "parse_python_literal",
    "select_entry",
    "to_zoo_entry",
    "wrap_env",
    "wrapper_items",
    "zoo_yaml",
]
