"""Loading a model zip without unpickling anything: no code from the file runs.

SB3's ``BaseAlgorithm.load`` unpickles the classes, spaces and schedules that ``save`` wrote as base64
cloudpickles into the zip's ``data`` entry, and unpickling runs whatever the file's author put there (SB3
issue #2281, pull request #2264). :func:`safe_load` rebuilds the model as SB3's ``load`` does (construct with
``_init_setup_model=False``, ``__dict__.update(data)``, ``_setup_model()``, ``set_parameters``) from values
read without pickle (:mod:`sb3_trust.common.serialization`):

- each pickled item of ``data`` from sb3-trust's JSON form of it, in the zip's ``sb3_trust_data.json`` entry
  (written by :meth:`SafeLoadMixin.save`, and bound to the item by a digest of its pickle), else from the
  readable fields SB3 writes beside the pickle: the policy class and rollout buffer class from an allowlist,
  by module and method names; spaces from their fields, exactly, or from the ``env`` passed in (checked to
  print as the zip's fields do) where SB3 prints them in part; schedules from ``ConstantSchedule(val=...)``,
  ``LinearSchedule(...)`` or RL Zoo's ``SimpleLinearSchedule(initial_value=...)``; ``policy_kwargs`` with
  classes by allowlisted name. A zip written elsewhere loses only what SB3 rebuilds anyway: its last
  observation (the env is reset before training, as SB3's ``load`` does with an env) and its episode-info
  buffers;
- the tensors (``policy.pth``, the optimizer states, ``pytorch_variables.pth``) with
  ``torch.load(weights_only=True)``;
- ``custom_objects`` replace items by name, as in SB3, without reading them.

What cannot be read this way (a custom policy class, a callable schedule, a space SB3 printed in part with no
``env`` to take it from) is refused with one line naming the item and the opt-out, ``trust_pickles=True``
(``--trust-pickles`` on the command line), which is SB3's ``load``.

Any :class:`~stable_baselines3.common.base_class.BaseAlgorithm` subclass gets this ``load`` (and the ``save``
that writes the JSON form) from :class:`SafeLoadMixin`, or calls :func:`safe_load` itself. The policy
classes a loaded zip may name are SB3's, sb3-contrib's and sb3-trust's policies, the values of the loading
class's ``policy_aliases``, and whatever was registered with :func:`register_safe_classes`. A new algorithm
registers its policies by listing them in ``policy_aliases`` (they are then allowed for its own ``load``); a
policy class meant to be passed by class, or to be loaded by other algorithms, is registered once, where it
is defined::

    # sb3_trust/a3c/policies.py
    from sb3_trust.common.safe_load import register_safe_classes

    class A3CPolicy(ActorCriticPolicy): ...

    register_safe_classes(A3CPolicy)

    # sb3_trust/a3c/a3c.py
    class A3C(SafeLoadMixin, BaseAlgorithm):
        policy_aliases = {"MlpPolicy": A3CPolicy}

Register only classes whose construction from a zip's JSON arguments runs library code.
"""

from __future__ import annotations

import copy
import hashlib
import importlib.util
import io
import json
import os
import pathlib
import re
import warnings
import zipfile
from collections.abc import Iterable, Iterator, Mapping
from typing import Any, TypeVar

import torch as th
from gymnasium import spaces
from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.save_util import open_path, recursive_setattr
from stable_baselines3.common.type_aliases import GymEnv
from stable_baselines3.common.utils import (
    ConstantSchedule,
    FloatSchedule,
    LinearSchedule,
    check_for_correct_spaces,
    get_device,
    get_system_info,
)
from stable_baselines3.common.vec_env.patch_gym import _convert_space

from sb3_trust.common.messages import first_line
from sb3_trust.common.model_zip import read_model_zip, resolve_model_path
from sb3_trust.common.serialization import (
    JSON_FORM_VERSION,
    SIMPLE_LINEAR_SCHEDULES,
    ReadSpace,
    SpaceTooLarge,
    Unreadable,
    class_name,
    class_object_from_readable,
    dict_from_readable,
    from_json_form,
    pickled_type,
    register_safe_classes,
    schedule_from_readable,
    space_from_readable,
    to_json_form,
)

SAFE_DATA_ENTRY = "sb3_trust_data.json"
OPT_OUT = "if you trust the file, load it with trust_pickles=True (--trust-pickles on the command line)"
SPACE_KEYS = ("observation_space", "action_space")
# pickled training progress that SB3 rebuilds: the env is reset before training (as SB3's load does when
# given an env) and the episode buffers start empty; left out of a zip that has no JSON form of them
TRANSIENT_KEYS = ("_last_obs", "_last_original_obs", "_last_episode_starts", "ep_info_buffer", "ep_success_buffer")
# schedules that _setup_model rebuilds from the attribute named here
DERIVED_KEYS = {"lr_schedule": "learning_rate", "critic_lr_schedule": "critic_learning_rate"}
_SCHEDULE_TYPES = {class_name(kind) for kind in (FloatSchedule, ConstantSchedule, LinearSchedule)} | {"function"}
_SCHEDULE_TYPES |= set(SIMPLE_LINEAR_SCHEDULES)
_FUNCTION_TYPES = ("function", "method", "functools.partial")
# the schedules that training calls and acting does not (with those DERIVED_KEYS rebuilds from them)
TRAINING_SCHEDULES = ("learning_rate", "clip_range", "clip_range_vf", "critic_learning_rate")

SelfSafeLoad = TypeVar("SelfSafeLoad", bound="SafeLoadMixin")
SelfAlgorithm = TypeVar("SelfAlgorithm", bound=BaseAlgorithm)


class SafeLoadError(ValueError):
    """An item of a model zip that the safe loader cannot read without unpickling it (one line: the file,
    the item, why, and the opt-out)."""


# --- reading -----------------------------------------------------------------------------------------------


def _digest(serialized: Any) -> str:
    return hashlib.sha256(str(serialized).encode()).hexdigest()


def _source(path: str | pathlib.Path | io.BufferedIOBase) -> tuple[bytes, str]:
    if isinstance(path, str | pathlib.Path):
        resolved = resolve_model_path(path)
        return resolved.read_bytes(), str(resolved)
    return path.read(), "the model file"


def _safe_items(archive: zipfile.ZipFile, label: str) -> dict[str, Any]:
    """The items of the zip's JSON form entry (none for a zip written by SB3 or sb3-contrib)."""
    if SAFE_DATA_ENTRY not in archive.namelist():
        return {}
    try:
        entry = json.loads(archive.read(SAFE_DATA_ENTRY))
    except (UnicodeDecodeError, json.JSONDecodeError, RecursionError) as error:
        raise ValueError(f"{label} is damaged: its {SAFE_DATA_ENTRY!r} entry is not JSON ({error})") from error
    if not isinstance(entry, dict) or entry.get("format") != JSON_FORM_VERSION:
        found = entry.get("format") if isinstance(entry, dict) else None
        raise ValueError(
            f"{label}: its {SAFE_DATA_ENTRY!r} entry is of format {found!r}; this sb3-trust reads format "
            f"{JSON_FORM_VERSION}"
        )
    items = entry.get("items")
    if not isinstance(items, dict) or not all(isinstance(item, dict) for item in items.values()):
        raise ValueError(f"{label} is damaged: its {SAFE_DATA_ENTRY!r} entry holds no items")
    return items


def _tensors(archive: zipfile.ZipFile, device: th.device, label: str) -> tuple[dict[str, Any], dict[str, Any] | None]:
    """The state dicts (by entry name without ``.pth``) and the PyTorch variables, read as tensors only."""
    params: dict[str, Any] = {}
    variables = None
    for name in archive.namelist():
        if os.path.splitext(name)[1] != ".pth":
            continue
        try:
            loaded = th.load(io.BytesIO(archive.read(name)), map_location=device, weights_only=True)
        except Exception as error:  # torch's weights-only unpickler refuses objects; a damaged file fails anyhow
            raise ValueError(
                f"{label}: its entry {name!r} is not a file of tensors only (torch.load(weights_only=True) "
                f"refused it: {first_line(error)})"
            ) from None
        if not isinstance(loaded, dict):
            raise ValueError(f"{label} is damaged: its entry {name!r} holds no dict of tensors")
        if name in ("pytorch_variables.pth", "tensors.pth"):  # "tensors.pth" before SB3 0.9 (its PR #138)
            variables = loaded
        else:
            params[os.path.splitext(name)[0]] = loaded
    return params, variables


def read_item(
    key: str,
    item: Mapping[str, Any],
    json_form: Mapping[str, Any] | None,
    *,
    classes: Iterable[type] = (),
    env_spaces: Mapping[str, spaces.Space] | None = None,
) -> Any:
    """One pickled item of ``data``, without unpickling it: from its JSON form when that was written for this
    pickle, else from SB3's readable fields (see the module's docstring).

    :param json_form: the item's entry in ``sb3_trust_data.json``, if any
    :param env_spaces: the spaces of the env passed to ``load``, used where the readable fields are inexact
    :raises Unreadable: saying what the item is
    """
    classes = tuple(classes)
    if json_form is not None and json_form.get("digest") == _digest(item.get(":serialized:")):
        try:
            return from_json_form(json_form.get("value"), classes=classes)
        except Unreadable:
            pass  # an object the JSON form could not express: SB3's readable fields may still describe it
    if key in TRANSIENT_KEYS:
        return None
    kind = pickled_type(item)
    if key in SPACE_KEYS or kind.startswith(("gymnasium.spaces.", "gym.spaces.")):
        return _space(key, space_from_readable(item), (env_spaces or {}).get(key))
    if kind in ("abc.ABCMeta", "type"):
        return class_object_from_readable(item, classes)
    if kind in _SCHEDULE_TYPES:
        return schedule_from_readable(item)
    if kind == "dict":
        return dict_from_readable(item, classes)
    raise Unreadable(f"an object of type {kind}, which only its pickle describes")


def _space(key: str, read: ReadSpace, env_space: spaces.Space | None) -> spaces.Space:
    if read.exact and read.space is not None:
        return read.space
    if env_space is not None:
        if read.matches(env_space):
            return copy.deepcopy(env_space)
        raise _SpaceMismatch(f"its {key!r} does not match the env's {env_space}")
    shape = "" if read.shape is None else f" of shape {read.shape}"
    raise _NeedsEnv(f"a {read.kind} space{shape} whose bounds SB3 writes only in part (cut short, or rounded)")


class _SpaceMismatch(Exception):
    pass


class _NeedsEnv(Unreadable):
    """A space the readable fields give only in part: the env passed to ``load`` can stand in for it."""


def read_data(
    data_json: Mapping[str, Any],
    json_items: Mapping[str, Any],
    *,
    label: str,
    custom_objects: Mapping[str, Any] | None = None,
    classes: Iterable[type] = (),
    env_spaces: Mapping[str, spaces.Space] | None = None,
    algo_class: type | None = None,
) -> dict[str, Any]:
    """The model's ``data``, as SB3's ``json_to_data`` gives it, without unpickling.

    :param json_items: the items of the zip's ``sb3_trust_data.json`` entry
    :param algo_class: the class loading it: a function saved in place of one of its methods (an instance's
        ``model.train = ...``) is left out with a warning, and the class's method is used
    :raises SafeLoadError: naming the first item that cannot be read so
    """
    classes = tuple(classes)
    data: dict[str, Any] = {}
    for key, item in data_json.items():
        if custom_objects is not None and key in custom_objects:
            data[key] = custom_objects[key]
            continue
        if not (isinstance(item, dict) and ":serialized:" in item):
            data[key] = item
            continue
        try:
            data[key] = read_item(key, item, json_items.get(key), classes=classes, env_spaces=env_spaces)
        except _SpaceMismatch as mismatch:
            raise ValueError(f"{label}: {mismatch}") from None
        except SpaceTooLarge as problem:
            raise _too_large(label, key, problem) from None
        except Unreadable as problem:
            if key in DERIVED_KEYS:  # rebuilt by _setup_model from DERIVED_KEYS[key]
                continue
            if pickled_type(item) in _FUNCTION_TYPES and callable(getattr(algo_class, key, None)):
                warnings.warn(
                    f"{label}: its {key!r} is a function saved in place of the method of that name, which only its "
                    f"pickle holds; {getattr(algo_class, '__name__', 'the class')}'s own {key} is used ({OPT_OUT} "
                    "to restore the function)",
                    stacklevel=3,
                )
                continue
            raise _refusal(label, key, item, str(problem), needs_env=isinstance(problem, _NeedsEnv)) from None
    return data


def _refusal(label: str, key: str, item: Mapping[str, Any], problem: str, *, needs_env: bool = False) -> ValueError:
    module = str(item.get("__module__", ""))
    top = module.partition(".")[0]
    if key == "policy_class" and re.fullmatch(r"[A-Za-z_][\w.]*", module) and _missing_module(top):
        # the policy's module is gone: a zip of another version of sb3-trust or SB3, not a question of trust
        # (the message SB3's unpickling would give, found without importing anything)
        return ValueError(
            f"{label} is from an incompatible version: its 'policy_class' (defined in {module}) cannot be loaded "
            f"here (ModuleNotFoundError: No module named {top!r})"
        )
    env = "the env to load (its spaces are checked against the zip's), or " if needs_env else ""
    return SafeLoadError(
        f"{label}: its {key!r} cannot be read without unpickling it: it is {problem}; pass {env}"
        f"custom_objects={{{key!r}: ...}}, or, {OPT_OUT}"
    )


def _too_large(label: str, key: str, problem: SpaceTooLarge) -> ValueError:
    # not a question of trust: SB3's load would allocate it too
    return ValueError(f"{label}: its {key!r} is refused: {problem}")


def _missing_module(name: str) -> bool:
    try:
        return importlib.util.find_spec(name) is None  # a top-level name: finding it imports nothing
    except (ImportError, ValueError):
        return True


def safe_load(
    algo_class: type[SelfAlgorithm],
    path: str | pathlib.Path | io.BufferedIOBase,
    env: GymEnv | None = None,
    device: th.device | str = "auto",
    custom_objects: dict[str, Any] | None = None,
    print_system_info: bool = False,
    force_reset: bool = True,
    **kwargs: Any,
) -> SelfAlgorithm:
    """Load a model of ``algo_class`` (any SB3 ``BaseAlgorithm`` subclass) from a zip without unpickling, as
    SB3's ``load`` does otherwise; the arguments are SB3's.

    :param algo_class: the algorithm class to build (``TRPO``, SB3's ``PPO``, ...)
    :param path: path to the file (or a file-like object) to load the model from
    :param env: the environment to run the loaded model on (can be ``None`` to only predict); its spaces must be
        the model's, and a space the zip prints only in part is taken from it
    :param device: torch device on which the model is loaded
    :param custom_objects: items of the zip's ``data`` to replace instead of reading them, e.g.
        ``{"learning_rate": 3e-4}``
    :param print_system_info: print the system information of the saved model beside this one's
    :param force_reset: reset ``env`` before the next ``learn`` (SB3's default; avoids unexpected behaviour)
    :param kwargs: attributes to set on the model after loading (SB3's ``load`` takes the same)
    :return: the loaded model
    :raises FileNotFoundError: for a missing file
    :raises SafeLoadError: for an item that cannot be read without unpickling (a :class:`ValueError`)
    :raises ValueError: for a file that is not a model zip, a damaged one, an entry of more than tensors, an env
        whose spaces differ from the model's
    """
    if custom_objects is not None and not isinstance(custom_objects, dict):
        raise ValueError("custom_objects argument must be a dict or None")
    raw, label = _source(path)
    if print_system_info:
        print("== CURRENT SYSTEM INFO ==")
        get_system_info()
    data_json, _ = read_model_zip(io.BytesIO(raw), name=label)
    with zipfile.ZipFile(io.BytesIO(raw)) as archive:
        if print_system_info:
            print("== SAVED MODEL SYSTEM INFO ==")
            if "system_info.txt" in archive.namelist():
                print(archive.read("system_info.txt").decode(errors="replace"))
        json_items = _safe_items(archive, label)
        params, pytorch_variables = _tensors(archive, get_device(device), label)

    verbose = (custom_objects or {}).get("verbose", data_json.get("verbose", 0))
    if env is not None:
        env = algo_class._wrap_env(env, verbose)
    env_spaces = None if env is None else {"observation_space": env.observation_space, "action_space": env.action_space}
    classes = tuple(getattr(algo_class, "policy_aliases", {}).values())
    data = read_data(
        data_json,
        json_items,
        label=label,
        custom_objects=custom_objects,
        classes=classes,
        env_spaces=env_spaces,
        algo_class=algo_class,
    )
    # SB3 never saves the env; one named in a file is not opened (gym.make imports the module an id names)
    data.pop("env", None)

    # from here on, SB3's BaseAlgorithm.load, step for step
    if "policy_kwargs" in data:
        if "device" in data["policy_kwargs"]:
            del data["policy_kwargs"]["device"]
        saved_net_arch = data["policy_kwargs"].get("net_arch")
        if saved_net_arch and isinstance(saved_net_arch, list) and isinstance(saved_net_arch[0], dict):
            data["policy_kwargs"]["net_arch"] = saved_net_arch[0]
    if "policy_kwargs" in kwargs and kwargs["policy_kwargs"] != data["policy_kwargs"]:
        raise ValueError(
            f"The specified policy kwargs do not equal the stored policy kwargs."
            f"Stored kwargs: {data['policy_kwargs']}, specified kwargs: {kwargs['policy_kwargs']}"
        )
    if "observation_space" not in data or "action_space" not in data:
        raise KeyError("The observation_space and action_space were not given, can't verify new environments")
    for key in SPACE_KEYS:
        data[key] = _convert_space(data[key])
    if env is not None:
        check_for_correct_spaces(env, data["observation_space"], data["action_space"])
        if force_reset:
            data["_last_obs"] = None  # SB3 issue #597: the env is reset before training
        data["n_envs"] = env.num_envs  # SB3 issue #1018

    model = algo_class(  # type: ignore[call-arg]
        policy=data["policy_class"], env=env, device=device, _init_setup_model=False
    )
    model.__dict__.update(data)
    model.__dict__.update(kwargs)
    model._setup_model()

    state_dict_names, variable_names = model._get_torch_save_params()
    unknown = sorted(set(params) - set(state_dict_names))
    if unknown:
        raise ValueError(f"{label}: its entry '{unknown[0]}.pth' is no part of a {algo_class.__name__} model")
    try:
        model.set_parameters(params, exact_match=True, device=device)
    except RuntimeError as error:
        # as SB3's load: an A2C/PPO policy saved by SB3 < 1.7.0 has no pi_features_extractor entries (SB3 issue
        # #1233); its parameters are loaded without exact matching, with SB3's warning
        if "pi_features_extractor" not in str(error) or "Missing key(s) in state_dict" not in str(error):
            raise
        model.set_parameters(params, exact_match=False, device=device)
        warnings.warn(
            f"{label}: an A2C/PPO policy saved by SB3 before 1.7.0 (no pi_features_extractor in its parameters, "
            "SB3 issue #1233): loaded without exact matching of the parameter names; save it again to avoid "
            f"this. Original error: {first_line(error)}",
            UserWarning,
            stacklevel=2,
        )
    for name, value in (pytorch_variables or {}).items():
        if value is None:  # SB3: a variable its algorithm does not use (SAC's fixed entropy coefficient)
            continue
        if name not in variable_names or not isinstance(value, th.Tensor):
            raise ValueError(
                f"{label}: its 'pytorch_variables.pth' holds {name!r}, which a {algo_class.__name__} lacks"
            )
        # the data attribute, so that optimizers keep their references (SB3 issue #391)
        recursive_setattr(model, f"{name}.data", value.data)
    if model.use_sde:
        model.policy.reset_noise()  # type: ignore[operator]
    return model


def _zip_items(path: str | pathlib.Path) -> tuple[str, dict[str, Any], dict[str, Any]]:
    """The zip's label, its ``data`` (JSON, not unpickled) and the items of its JSON form entry."""
    raw, label = _source(path)
    data_json, _ = read_model_zip(io.BytesIO(raw), name=label)
    with zipfile.ZipFile(io.BytesIO(raw)) as archive:
        json_items = _safe_items(archive, label)
    return label, data_json, json_items


def _pickled_items(data_json: Mapping[str, Any], keys: Iterable[str]) -> Iterator[tuple[str, Mapping[str, Any]]]:
    """``(key, item)`` of the items of ``keys`` that SB3 pickled into ``data``."""
    for key in keys:
        item = data_json.get(key)
        if isinstance(item, dict) and ":serialized:" in item:
            yield key, item


def env_spaces_for(path: str | pathlib.Path, env: GymEnv, algo_class: type[BaseAlgorithm]) -> dict[str, spaces.Space]:
    """The spaces of ``env`` for the zip's spaces that the safe loader cannot read exactly on their own, checked
    to print as the zip's readable fields do, as ``custom_objects`` for ``load(path, custom_objects=...)``:
    for loading a model to act in ``env`` without handing ``env`` to ``load`` (which reseeds it with the
    model's seed). Empty when the zip's spaces are exact.

    :raises ValueError: if a space of ``env`` does not match the zip's, or the zip is not a model zip
    """
    label, data_json, json_items = _zip_items(path)
    wrapped = algo_class._wrap_env(env, 0)
    found: dict[str, spaces.Space] = {}
    for key, item in _pickled_items(data_json, SPACE_KEYS):
        try:
            read_item(key, item, json_items.get(key))
        except SpaceTooLarge as problem:
            raise _too_large(label, key, problem) from None
        except _NeedsEnv:
            try:
                found[key] = read_item(key, item, json_items.get(key), env_spaces={key: getattr(wrapped, key)})
            except _SpaceMismatch as mismatch:
                raise ValueError(f"{label}: {mismatch}") from None
        except Unreadable:
            continue  # not a space that the env can stand in for: load says what it is
    return found


def evaluation_placeholders(path: str | pathlib.Path) -> dict[str, Any]:
    """``custom_objects`` for loading a model only to act (``predict``, ``sb3-trust eval``): a constant
    ``ConstantSchedule(0.0)`` in place of each schedule of :data:`TRAINING_SCHEDULES` that the safe loader cannot
    read without unpickling (a function, a schedule object of another library), as RL Zoo's ``enjoy`` does.
    Acting never calls them; a model loaded so trains with a learning rate (and clip range) of 0. Empty when
    every schedule can be read.

    :raises ValueError: if the zip is not a model zip
    """
    _, data_json, json_items = _zip_items(path)
    found: dict[str, Any] = {}
    for key, item in _pickled_items(data_json, TRAINING_SCHEDULES):
        try:
            read_item(key, item, json_items.get(key))
        except Unreadable:
            found[key] = ConstantSchedule(0.0)
    return found


# --- writing -----------------------------------------------------------------------------------------------


def add_json_form(model: BaseAlgorithm, buffer: io.BytesIO) -> None:
    """Add the JSON form of every item SB3 pickled into the ``data`` of the model zip in ``buffer`` (what
    ``model.save(buffer)`` wrote), as the entry ``sb3_trust_data.json``; a no-op if it is there already."""
    buffer.seek(0)
    with zipfile.ZipFile(buffer) as archive:
        if SAFE_DATA_ENTRY in archive.namelist():
            return
        data = json.loads(archive.read("data"))
    classes = tuple(getattr(model, "policy_aliases", {}).values())
    attributes = vars(model)
    items = {
        key: {"digest": _digest(item[":serialized:"]), "value": to_json_form(attributes.get(key), classes=classes)}
        for key, item in data.items()
        if isinstance(item, dict) and ":serialized:" in item and key in attributes
    }
    with zipfile.ZipFile(buffer, mode="a", compression=zipfile.ZIP_DEFLATED) as archive:
        archive.writestr(SAFE_DATA_ENTRY, json.dumps({"format": JSON_FORM_VERSION, "items": items}))


class SafeLoadMixin(BaseAlgorithm):
    """``load`` without unpickling (:func:`safe_load`) unless ``trust_pickles=True``, and a ``save`` that
    writes the JSON form the safe loader restores fully. Put it first among an algorithm's bases::

        class A3C(SafeLoadMixin, BaseAlgorithm): ...

    The policy classes of the algorithm's ``policy_aliases`` are allowed to its ``load``; see
    :mod:`sb3_trust.common.safe_load` for registering others.
    """

    @classmethod
    def load(
        cls: type[SelfSafeLoad],
        path: str | pathlib.Path | io.BufferedIOBase,
        env: GymEnv | None = None,
        device: th.device | str = "auto",
        custom_objects: dict[str, Any] | None = None,
        print_system_info: bool = False,
        force_reset: bool = True,
        *,
        trust_pickles: bool = False,
        **kwargs: Any,
    ) -> SelfSafeLoad:
        """Load a model from a zip. By default nothing in the file is unpickled (:func:`safe_load`): the file
        cannot run code here. ``trust_pickles=True`` is SB3's ``load``, which unpickles the classes, spaces and
        schedules in the zip: only for files you trust, when the safe path refuses one (a custom policy class,
        a callable schedule). The other arguments are SB3's.

        :param path: path to the file (or a file-like object) to load the model from
        :param env: the environment to run the loaded model on (can be ``None`` to only predict); its spaces must be
            the model's, and a space the zip prints only in part is taken from it
        :param device: torch device on which the model is loaded
        :param custom_objects: items of the zip's ``data`` to replace instead of reading them, e.g.
            ``{"learning_rate": 3e-4}``
        :param print_system_info: print the system information of the saved model beside this one's
        :param force_reset: reset ``env`` before the next ``learn`` (SB3's default; avoids unexpected behaviour)
        :param trust_pickles: unpickle as SB3's ``load`` does (only for files you trust)
        :param kwargs: attributes to set on the model after loading (SB3's ``load`` takes the same)
        :return: the loaded model
        :raises SafeLoadError: (a ``ValueError``) naming an item the safe path cannot read
        """
        if trust_pickles:
            return super().load(
                path,
                env=env,
                device=device,
                custom_objects=custom_objects,
                print_system_info=print_system_info,
                force_reset=force_reset,
                **kwargs,
            )
        return safe_load(
            cls,
            path,
            env=env,
            device=device,
            custom_objects=custom_objects,
            print_system_info=print_system_info,
            force_reset=force_reset,
            **kwargs,
        )

    def save(
        self,
        path: str | pathlib.Path | io.BufferedIOBase,
        exclude: Iterable[str] | None = None,
        include: Iterable[str] | None = None,
    ) -> None:
        """SB3's ``save``, plus the entry ``sb3_trust_data.json``: the JSON form of each item SB3 pickles."""
        buffer = io.BytesIO()
        super().save(buffer, exclude=exclude, include=include)
        add_json_form(self, buffer)
        file = open_path(path, "w", verbose=0, suffix="zip")  # SB3's handling of the path: suffix, folders
        try:
            file.write(buffer.getvalue())
        finally:
            if isinstance(path, str | pathlib.Path):
                file.close()


def load_model(
    algo_class: type[SelfAlgorithm],
    path: str | pathlib.Path | io.BufferedIOBase,
    *,
    trust_pickles: bool = False,
    **kwargs: Any,
) -> SelfAlgorithm:
    """``algo_class.load(path, **kwargs)`` on the safe path (or SB3's, ``trust_pickles=True``), also for
    algorithms that do not take ``trust_pickles`` (SB3's and sb3-contrib's own)."""
    if issubclass(algo_class, SafeLoadMixin):
        return algo_class.load(path, trust_pickles=trust_pickles, **kwargs)
    if trust_pickles:
        return algo_class.load(path, **kwargs)
    return safe_load(algo_class, path, **kwargs)


__all__ = [
    "OPT_OUT",
    "SAFE_DATA_ENTRY",
    "SafeLoadError",
    "SafeLoadMixin",
    "add_json_form",
    "env_spaces_for",
    "evaluation_placeholders",
    "load_model",
    "read_data",
    "read_item",
    "register_safe_classes",
    "safe_load",
]
