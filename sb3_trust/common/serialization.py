"""The values of a model zip's ``data`` without pickle: sb3-trust's JSON form, and SB3's own readable form.

SB3's ``save`` writes every attribute that JSON cannot hold (a class, a space, a schedule, an array) as a
base64 cloudpickle, and beside it "readable" fields for humans: a space's ``dtype``, ``_shape`` and bounds as
NumPy's text, a class's ``__module__`` and the qualified names of its methods, a schedule's repr.
Unpickling runs whatever code the file's author chose, so the safe loader (:mod:`sb3_trust.common.safe_load`)
reads these values in one of two ways, neither of which runs code from the file:

- :func:`to_json_form` / :func:`from_json_form`: an exact JSON form, written by sb3-trust's ``save`` into an
  extra entry beside SB3's (classes by dotted name from an allowlist, arrays as dtype, shape and base64 bytes,
  spaces, schedules, deques, NumPy scalars). Anything it cannot express is recorded as unsupported, by type.
- :func:`from_readable`: SB3's readable fields, for zips that SB3, sb3-contrib or an older sb3-trust wrote.
  A class is taken from the allowlist by its module and its methods' owner; a space is rebuilt from its
  fields and told exact or not (NumPy prints at most 8 digits, and ``...`` in place of the middle of an
  array of more than 1000 numbers); a schedule from ``ConstantSchedule(val=...)`` or
  ``LinearSchedule(...)``; a ``policy_kwargs`` dict from its items (classes as ``<class 'torch.nn....'>``).

Classes are never imported by a name read from a file: they are looked up among those registered with
:func:`register_safe_classes` (SB3's, sb3-contrib's and sb3-trust's policies, SB3's rollout buffers and
feature extractors, ``torch.nn`` activations, ``torch.optim`` optimizers and SB3's ``RMSpropTFLike``) and
those a caller adds for one load (an algorithm's ``policy_aliases``).
"""

from __future__ import annotations

import ast
import base64
import contextlib
import importlib
import math
import re
from collections import OrderedDict, deque
from collections.abc import Iterable, Iterator, Mapping
from contextvars import ContextVar
from dataclasses import dataclass
from decimal import Decimal
from typing import Any

import numpy as np
from gymnasium import spaces
from gymnasium.spaces.box import array_short_repr
from stable_baselines3.common import buffers, policies, torch_layers
from stable_baselines3.common.running_mean_std import RunningMeanStd
from stable_baselines3.common.sb2_compat.rmsprop_tf_like import RMSpropTFLike
from stable_baselines3.common.utils import ConstantSchedule, FloatSchedule, LinearSchedule
from torch import nn, optim

from sb3_trust.common import policies as trust_policies
from sb3_trust.common.messages import first_line

JSON_FORM_VERSION = 1
# more elements than any space a policy takes (the numbers of its arrays, and the categories of its discrete
# parts, which a policy's action head or one-hot encoding allocates): a bound on what a damaged or hostile
# file makes the loader allocate; the total of a Dict space's parts counts
MAX_SPACE_SIZE = 10**8
# NumPy's default print precision: SB3's readable bounds are str(array) under the saving process's print
# options, assumed to be NumPy's defaults (an element printed with fewer digits is its shortest repr)
_PRINT_PRECISION = 8
_ARRAY_KINDS = "biuf"  # bool, signed and unsigned integers, floats: never object or structured dtypes
_BIT_GENERATORS = ("PCG64", "PCG64DXSM", "MT19937", "Philox", "SFC64")


class Unreadable(Exception):
    """A value that cannot be rebuilt without unpickling; ``str`` says what it is, for the loader's message."""


class SpaceTooLarge(ValueError):
    """A space of more than :data:`MAX_SPACE_SIZE` elements, refused before it is allocated; ``str`` says how
    large and the limit."""


# the elements of the space being rebuilt so far (its parts, for a Dict space): see _charge
_BUDGET: ContextVar[list[int] | None] = ContextVar("sb3_trust_space_budget", default=None)


@contextlib.contextmanager
def _space_budget() -> Iterator[None]:
    """Count the elements of the spaces rebuilt inside against one :data:`MAX_SPACE_SIZE` (a budget already
    counting, for an enclosing space, goes on)."""
    if _BUDGET.get() is not None:
        yield
        return
    token = _BUDGET.set([0])
    try:
        yield
    finally:
        _BUDGET.reset(token)


def _charge(count: int, what: str) -> None:
    """Count ``count`` more elements of the space being rebuilt, before they are allocated.

    :raises SpaceTooLarge: past :data:`MAX_SPACE_SIZE`
    """
    budget = _BUDGET.get()
    total = count + (budget[0] if budget is not None else 0)
    if total > MAX_SPACE_SIZE:
        raise SpaceTooLarge(
            f"{what} makes it a space of {total} elements, more than the {MAX_SPACE_SIZE} (10**8) elements the "
            "safe loader rebuilds (the numbers of a space's arrays and the categories of its discrete parts): a "
            "damaged file, or one made to exhaust memory"
        )
    if budget is not None:
        budget[0] = total


class SimpleLinearSchedule:
    """RL Zoo's ``SimpleLinearSchedule`` (``rl_zoo3.utils``, RL Zoo's ``lin_<value>`` schedules), as the safe
    loader rebuilds it from a zip without importing RL Zoo: ``progress_remaining * initial_value``, with RL Zoo's
    repr (which SB3 writes beside the pickle, and which this class reads back)."""

    def __init__(self, initial_value: float | str) -> None:
        self.initial_value = float(initial_value)

    def __call__(self, progress_remaining: float) -> float:
        return progress_remaining * self.initial_value

    def __repr__(self) -> str:
        return f"SimpleLinearSchedule(initial_value={self.initial_value})"


# RL Zoo's class and this stand-in for it, by name (RL Zoo is never imported for it)
SIMPLE_LINEAR_SCHEDULES = ("rl_zoo3.utils.SimpleLinearSchedule", f"{__name__}.SimpleLinearSchedule")
# the schedules the JSON form and the readable fields hold (SB3's, and RL Zoo's by name)
_SCHEDULE_CLASSES = (FloatSchedule, ConstantSchedule, LinearSchedule)


def _is_schedule(value: Any) -> bool:
    return type(value) in _SCHEDULE_CLASSES or class_name(type(value)) in SIMPLE_LINEAR_SCHEDULES


# --- the allowlist of classes ------------------------------------------------------------------------------

_SAFE_CLASSES: dict[str, type] = {}
# classes of optional libraries, imported (by these fixed names, never by a name from a file) when looked up
_OPTIONAL_CLASSES = (
    "sb3_contrib.common.maskable.policies.MaskableActorCriticPolicy",
    "sb3_contrib.common.maskable.policies.MaskableActorCriticCnnPolicy",
    "sb3_contrib.common.maskable.policies.MaskableMultiInputActorCriticPolicy",
    "sb3_contrib.common.recurrent.policies.RecurrentActorCriticPolicy",
    "sb3_contrib.common.recurrent.policies.RecurrentActorCriticCnnPolicy",
    "sb3_contrib.common.recurrent.policies.RecurrentMultiInputActorCriticPolicy",
)


def class_name(cls: type) -> str:
    """``module.QualifiedName``: how the JSON form names a class."""
    return f"{cls.__module__}.{cls.__qualname__}"


def register_safe_classes(*classes: type) -> None:
    """Let the safe loader rebuild these classes (policies, feature extractors, activations...) from a zip.

    Only classes whose construction from saved arguments runs library code are safe to list: the loader calls
    them with the zip's (JSON) arguments.

    :param classes: the classes to add to the allowlist, e.g. ``register_safe_classes(MyPolicy)``
    :raises TypeError: for something that is not a class
    """
    for cls in classes:
        if not isinstance(cls, type):
            raise TypeError(f"register_safe_classes takes classes, got {cls!r}")
        _SAFE_CLASSES[class_name(cls)] = cls


def safe_class(name: str, extra: Iterable[type] = ()) -> type | None:
    """The allowlisted class called ``name`` (``module.QualifiedName``), or ``None``.

    :param extra: classes allowed for this lookup only (an algorithm's own policies)
    """
    found = _SAFE_CLASSES.get(name)
    if found is not None:
        return found
    for cls in extra:
        if class_name(cls) == name:
            return cls
    if name in _OPTIONAL_CLASSES:
        module_name, _, attribute = name.rpartition(".")
        try:
            found = getattr(importlib.import_module(module_name), attribute, None)
        except ImportError:  # sb3-contrib not installed
            return None
        return found if isinstance(found, type) else None
    return None


def _own_classes(module: Any, base: type) -> list[type]:
    return [
        value
        for value in vars(module).values()
        if isinstance(value, type) and issubclass(value, base) and value.__module__ == module.__name__
    ]


register_safe_classes(
    policies.ActorCriticPolicy,
    policies.ActorCriticCnnPolicy,
    policies.MultiInputActorCriticPolicy,
    # every policy of sb3-trust, including those added later to its policies module
    *_own_classes(trust_policies, policies.BasePolicy),
    buffers.RolloutBuffer,
    buffers.DictRolloutBuffer,
    buffers.ReplayBuffer,
    buffers.DictReplayBuffer,
    torch_layers.FlattenExtractor,
    torch_layers.NatureCNN,
    torch_layers.CombinedExtractor,
    nn.Identity,
    *_own_classes(nn.modules.activation, nn.Module),
    *[cls for cls in vars(optim).values() if isinstance(cls, type) and issubclass(cls, optim.Optimizer)],
    # SB3's port of TensorFlow's RMSprop, the optimizer of RL Zoo's A2C configs for Atari
    RMSpropTFLike,
)
# classes whose instances are rebuilt from their attributes (``__new__``, then the attributes): plain state
_STATE_CLASSES: dict[str, type[Any]] = {class_name(RunningMeanStd): RunningMeanStd}


# --- sb3-trust's JSON form ---------------------------------------------------------------------------------


def to_json_form(value: Any, *, classes: Iterable[type] = ()) -> dict[str, Any]:
    """``value`` as a JSON value that :func:`from_json_form` turns back into an equal value, exactly (types
    included: a tuple stays a tuple, a ``np.float32`` a ``np.float32``).

    What it cannot express (a function, an object of an unknown class, a class outside the allowlist)
    becomes ``{"unsupported": "<what it is>"}``, which :func:`from_json_form` refuses with that text.

    :param classes: classes allowed besides the allowlist (an algorithm's policies)
    """
    classes = tuple(classes)
    try:
        return _encode(value, classes)
    except Unreadable as problem:
        return {"unsupported": str(problem)}


def _encode(value: Any, classes: tuple[type, ...]) -> dict[str, Any]:
    kind = type(value)
    if value is None or kind in (bool, int, float, str):
        return {"value": value}
    if kind in (list, tuple):
        return {kind.__name__: [_encode(item, classes) for item in value]}
    if kind in (dict, OrderedDict):
        pairs = [[_encode(key, classes), _encode(item, classes)] for key, item in value.items()]
        return {"dict" if kind is dict else "ordered_dict": pairs}
    if kind is deque:
        return {"deque": {"items": [_encode(item, classes) for item in value], "maxlen": value.maxlen}}
    if isinstance(value, np.generic) and kind is not np.object_:
        return {"scalar": _encode_array(np.asarray(value))}
    if kind is np.ndarray:
        return {"array": _encode_array(value)}
    if isinstance(value, type):
        name = class_name(value)
        if safe_class(name, classes) is not value:
            raise Unreadable(f"the class {name}, which is not one the safe loader knows")
        return {"class": name}
    if isinstance(value, spaces.Space):
        return {"space": _encode_space(value)}
    if _is_schedule(value):
        return {"schedule": _encode_schedule(value, classes)}
    if kind is np.random.Generator:
        return {"generator": _encode_generator(value)}
    if class_name(kind) in _STATE_CLASSES:
        return {"object": {"class": class_name(kind), "state": _encode(dict(vars(value)), classes)}}
    raise Unreadable(_describe(value))


def _describe(value: Any) -> str:
    if callable(value) and not isinstance(value, type):
        return f"a function ({getattr(value, '__qualname__', type(value).__name__)})"
    return f"an object of type {class_name(type(value))}"


def _encode_array(array: np.ndarray) -> dict[str, Any]:
    if array.dtype.kind not in _ARRAY_KINDS:
        raise Unreadable(f"an array of dtype {array.dtype}")
    return {
        "dtype": array.dtype.str,
        "shape": list(array.shape),
        "data": base64.b64encode(np.ascontiguousarray(array).tobytes()).decode(),
    }


def _encode_generator(generator: np.random.Generator) -> dict[str, Any]:
    state = generator.bit_generator.state
    if state.get("bit_generator") not in _BIT_GENERATORS:
        raise Unreadable(f"a random generator of {state.get('bit_generator')}")
    return _plain_json(state)


def _plain_json(value: Any) -> Any:
    """``value`` if it is made of JSON types only (dicts with string keys, lists, numbers, strings)."""
    if value is None or type(value) in (bool, int, float, str):
        return value
    if type(value) is dict and all(type(key) is str for key in value):
        return {key: _plain_json(item) for key, item in value.items()}
    if type(value) is list:
        return [_plain_json(item) for item in value]
    raise Unreadable(_describe(value))


_SPACE_TYPES = (spaces.Box, spaces.Discrete, spaces.MultiDiscrete, spaces.MultiBinary, spaces.Dict)


def _encode_space(space: spaces.Space) -> dict[str, Any]:
    if type(space) not in _SPACE_TYPES:  # a subclass may hold more than these fields
        raise Unreadable(f"a space of type {class_name(type(space))}")
    np_random = space._np_random
    form: dict[str, Any] = {"np_random": None if np_random is None else _encode_generator(np_random)}
    if isinstance(space, spaces.Box):
        form.update(
            type="Box",
            low=_encode_array(space.low),
            high=_encode_array(space.high),
            shape=list(space.shape),
            dtype=space.dtype.str,
        )
    elif isinstance(space, spaces.Discrete):
        form.update(type="Discrete", n=int(space.n), start=int(space.start), dtype=space.dtype.str)
    elif isinstance(space, spaces.MultiDiscrete):
        form.update(type="MultiDiscrete", nvec=_encode_array(space.nvec), start=_encode_array(space.start))
        form["dtype"] = space.dtype.str
    elif isinstance(space, spaces.MultiBinary):
        form.update(type="MultiBinary", n=_plain_json(space.n if isinstance(space.n, int) else list(space.shape)))
    elif isinstance(space, spaces.Dict):
        form.update(
            type="Dict",
            spaces=[[key, _encode_space(sub)] for key, sub in space.spaces.items()],
            sort_keys=bool(getattr(space, "sort_keys", True)),
        )
    return form


def _encode_schedule(schedule: Any, classes: tuple[type, ...]) -> dict[str, Any]:
    if type(schedule) is FloatSchedule:
        inner = schedule.value_schedule
        if type(inner) is FloatSchedule or not _is_schedule(inner):
            raise Unreadable(f"a schedule wrapping {_describe(inner)}")
        return {"type": "FloatSchedule", "value_schedule": _encode_schedule(inner, classes)}
    if class_name(type(schedule)) in SIMPLE_LINEAR_SCHEDULES:
        return {"type": "SimpleLinearSchedule", "initial_value": _encode(float(schedule.initial_value), classes)}
    if type(schedule) is ConstantSchedule:
        return {"type": "ConstantSchedule", "val": _encode(schedule.val, classes)}
    return {
        "type": "LinearSchedule",
        **{name: _encode(getattr(schedule, name), classes) for name in ("start", "end", "end_fraction")},
    }


def from_json_form(node: Any, *, classes: Iterable[type] = ()) -> Any:
    """The value :func:`to_json_form` wrote.

    :param classes: classes allowed besides the allowlist
    :raises Unreadable: for an unsupported value, a class outside the allowlist, or a malformed form
    """
    classes = tuple(classes)
    try:
        with _space_budget():
            return _decode(node, classes)
    except (Unreadable, SpaceTooLarge):
        raise
    except (KeyError, TypeError, ValueError, IndexError, AttributeError, OverflowError, RecursionError) as error:
        raise Unreadable(f"a malformed value ({type(error).__name__}: {first_line(error)})") from None


def _decode(node: Any, classes: tuple[type, ...]) -> Any:
    if not (isinstance(node, dict) and len(node) == 1):
        raise ValueError(f"not a tagged value: {str(node)[:60]}")
    (tag, content), *_ = node.items()
    if tag == "value":
        if not (content is None or type(content) in (bool, int, float, str)):
            raise ValueError("a plain value that is not a JSON scalar")
        return content
    if tag == "list":
        return [_decode(item, classes) for item in content]
    if tag == "tuple":
        return tuple(_decode(item, classes) for item in content)
    if tag == "dict":
        return {_decode(key, classes): _decode(item, classes) for key, item in content}
    if tag == "ordered_dict":
        return OrderedDict((_decode(key, classes), _decode(item, classes)) for key, item in content)
    if tag == "deque":
        maxlen = content["maxlen"]
        if maxlen is not None and type(maxlen) is not int:
            raise ValueError("a deque's maxlen is not an integer")
        return deque((_decode(item, classes) for item in content["items"]), maxlen=maxlen)
    if tag == "scalar":
        return _decode_array(content)[()]
    if tag == "array":
        return _decode_array(content)
    if tag == "class":
        found = safe_class(str(content), classes)
        if found is None:
            raise Unreadable(f"the class {content}, which is not one the safe loader knows")
        return found
    if tag == "space":
        return _decode_space(content)
    if tag == "schedule":
        return _decode_schedule(content, classes)
    if tag == "generator":
        return _decode_generator(content)
    if tag == "object":
        cls = _STATE_CLASSES.get(content["class"])
        if cls is None:
            raise Unreadable(f"an object of type {content['class']}")
        state = _decode(content["state"], classes)
        if not (isinstance(state, dict) and all(type(key) is str for key in state)):
            raise ValueError("an object's state is not a dict of attributes")
        instance = object.__new__(cls)  # plain state: no __init__ to run, as unpickling does
        vars(instance).update(state)
        return instance
    if tag == "unsupported":
        raise Unreadable(str(content))
    raise ValueError(f"unknown tag {tag!r}")


def _decode_array(form: Mapping[str, Any]) -> np.ndarray:
    dtype = _dtype(form["dtype"], what="an array")
    shape = _shape(form["shape"], charge=False)
    raw = base64.b64decode(str(form["data"]).encode(), validate=True)
    return np.frombuffer(raw, dtype=dtype).reshape(shape).copy()


def _decode_generator(state: Any) -> np.random.Generator:
    name = state.get("bit_generator") if isinstance(state, dict) else None
    if name not in _BIT_GENERATORS:
        raise ValueError(f"a random generator of {name!r}")
    generator = np.random.Generator(getattr(np.random, name)())
    generator.bit_generator.state = state
    return generator


def _decode_space(form: Mapping[str, Any]) -> spaces.Space:
    kind = form["type"]
    space: spaces.Space
    if kind == "Box":
        shape = _shape(form["shape"])  # counted before the bounds are allocated
        if _shape(form["low"]["shape"], charge=False) != shape or _shape(form["high"]["shape"], charge=False) != shape:
            raise ValueError("a Box whose bounds do not have its shape")
        low, high = _decode_array(form["low"]), _decode_array(form["high"])
        space = spaces.Box(low=low, high=high, shape=shape, dtype=_dtype(form["dtype"]))
    elif kind == "Discrete":
        space = _discrete(form["n"], form["start"], _dtype(form["dtype"]))
    elif kind == "MultiDiscrete":
        shape = _shape(form["nvec"]["shape"])
        if _shape(form["start"]["shape"], charge=False) != shape:
            raise ValueError("a MultiDiscrete whose start does not have its shape")
        space = _multi_discrete(_decode_array(form["nvec"]), _decode_array(form["start"]), _dtype(form["dtype"]))
    elif kind == "MultiBinary":
        space = _multi_binary(form["n"])
    elif kind == "Dict":
        space = spaces.Dict([(str(key), _decode_space(sub)) for key, sub in form["spaces"]])
        space.sort_keys = bool(form["sort_keys"])
    else:
        raise Unreadable(f"a space of type {kind}")
    if form["np_random"] is not None:
        space._np_random = _decode_generator(form["np_random"])
    return space


def _dtype(text: Any, *, what: str = "a space", kinds: str = _ARRAY_KINDS) -> np.dtype:
    """The dtype named ``text``, if it is of one of ``kinds`` (never an object or structured dtype)."""
    dtype = np.dtype(str(text))
    if dtype.kind not in kinds:
        raise ValueError(f"{what} of dtype {dtype}")
    return dtype


def _space_dtype(text: Any) -> np.dtype:
    """A dtype of SB3's readable fields: integers or floats (the dtypes whose bounds those fields print)."""
    return _dtype(text, kinds="iuf")


def _discrete(n: Any, start: Any, dtype: np.dtype) -> spaces.Discrete:
    """A Discrete space, its ``n`` categories counted first (a policy allocates one output each)."""
    categories = _int(n)
    _charge(categories, f"Discrete n={categories}")
    return spaces.Discrete(categories, start=_int(start), dtype=dtype)


def _multi_discrete(nvec: np.ndarray, start: np.ndarray | None, dtype: np.dtype | None) -> spaces.MultiDiscrete:
    """A MultiDiscrete space (its arrays counted already, by their shape), its categories counted."""
    categories = int(np.sum(nvec, dtype=np.float64)) if nvec.size else 0
    _charge(categories, f"a MultiDiscrete of {categories} categories (the sum of nvec)")
    if dtype is None:
        return spaces.MultiDiscrete(nvec, start=start)
    return spaces.MultiDiscrete(nvec, dtype=dtype, start=start)


def _multi_binary(n: Any) -> spaces.MultiBinary:
    """A MultiBinary space (``n``: a count or a shape), its elements counted first."""
    if type(n) is int:
        _shape([n])
        return spaces.MultiBinary(n)
    return spaces.MultiBinary(list(_shape([_int(k) for k in n])))


def _decode_schedule(form: Mapping[str, Any], classes: tuple[type, ...]) -> Any:
    kind = form["type"]
    if kind == "FloatSchedule":
        return FloatSchedule(_decode_schedule(form["value_schedule"], classes))
    if kind == "ConstantSchedule":
        return ConstantSchedule(_number(_decode(form["val"], classes)))
    if kind == "LinearSchedule":
        start, end, fraction = (_number(_decode(form[name], classes)) for name in ("start", "end", "end_fraction"))
        return LinearSchedule(start, end, fraction)
    if kind == "SimpleLinearSchedule":
        return SimpleLinearSchedule(_number(_decode(form["initial_value"], classes)))
    raise ValueError(f"unknown schedule {kind!r}")


def _number(value: Any) -> Any:
    if isinstance(value, bool) or not isinstance(value, int | float | np.integer | np.floating):
        raise ValueError(f"a schedule of a non-number {value!r}")
    return value


# --- SB3's readable form -----------------------------------------------------------------------------------

_FUNCTION = re.compile(r"<function ([\w.<>]+) at 0x[0-9a-fA-F]+>")
_CLASS = re.compile(r"<class '([\w.]+)'>")
_NUMBER = re.compile(r"([+-]?)(\d+)(?:\.(\d*))?(?:[eE]([+-]?\d+))?")
_NUMPY_SCALAR = re.compile(r"np\.(float16|float32|float64|int8|int16|int32|int64|uint8|uint16|uint32|uint64)\((.+)\)")


def pickled_type(item: Mapping[str, Any]) -> str:
    """The type SB3 recorded beside a pickle, as ``module.Name`` (from ``"<class 'module.Name'>"``)."""
    match = _CLASS.fullmatch(str(item.get(":type:", "")))
    return match[1] if match else str(item.get(":type:", "an unknown type"))


@dataclass(frozen=True)
class ReadSpace:
    """A space rebuilt from SB3's readable fields.

    ``exact`` is False where the fields print it only in part (NumPy's 8 digits, or ``...`` in place of the
    middle of a large array); ``space`` is then the nearest reading, or ``None`` when there is none, and
    :meth:`matches` tells whether another space prints as this one was printed.
    """

    space: spaces.Space | None
    exact: bool
    kind: str
    shape: tuple[int, ...] | None = None
    dtype: np.dtype | None = None
    bounds: tuple[str, str] | None = None
    """A Box's bounds as printed, and how: ``str`` of the arrays, or gymnasium's short repr (in a Dict)."""
    short_bounds: bool = False
    parts: tuple[tuple[str, ReadSpace], ...] = ()
    """A Dict's subspaces, in order."""

    def matches(self, other: spaces.Space) -> bool:
        """Whether ``other`` is of this space's type, shape and dtype, and prints as this one was printed."""
        if type(other).__name__ != self.kind:
            return False
        if isinstance(other, spaces.Dict):
            keys = [key for key, _ in self.parts]
            return keys == list(other.spaces) and all(part.matches(other.spaces[key]) for key, part in self.parts)
        if isinstance(other, spaces.Box):
            if other.shape != self.shape or other.dtype != self.dtype or self.bounds is None:
                return False
            printer = array_short_repr if self.short_bounds else str
            # NumPy's default print options, under which the readable form is assumed to be written
            with np.printoptions(
                precision=_PRINT_PRECISION, threshold=1000, edgeitems=3, linewidth=75, floatmode="maxprec", legacy=False
            ):
                return (printer(other.low), printer(other.high)) == self.bounds
        if self.space is None:
            return False
        if isinstance(other, spaces.MultiDiscrete) and isinstance(self.space, spaces.MultiDiscrete):
            # a MultiDiscrete's repr leaves out its dtype
            return bool(np.array_equal(other.nvec, self.space.nvec) and np.array_equal(other.start, self.space.start))
        return bool(other == self.space)


def class_from_readable(item: Mapping[str, Any]) -> tuple[str, list[str]]:
    """``(module, owners)`` of a class from SB3's readable fields: its ``__module__`` and the classes that own
    the methods it lists (``<function ActorCriticPolicy.forward at 0x...>``), most frequent first."""
    module = str(item.get("__module__", ""))
    counts: dict[str, int] = {}
    for value in item.values():
        if isinstance(value, str):
            for match in _FUNCTION.finditer(value):
                owner = match[1].rpartition(".")[0]
                if owner:
                    counts[owner] = counts.get(owner, 0) + 1
    return module, sorted(counts, key=lambda owner: -counts[owner])


def find_readable_class(item: Mapping[str, Any], classes: Iterable[type] = ()) -> type | None:
    """The allowlisted class SB3's readable fields describe (by module and method owner), or ``None``."""
    module, owners = class_from_readable(item)
    found = {safe_class(f"{module}.{owner}", classes) for owner in owners} - {None}
    return found.pop() if len(found) == 1 else None


def space_from_readable(item: Mapping[str, Any]) -> ReadSpace:
    """A space from the readable fields SB3 writes beside its pickle (``item`` is the ``data`` entry).

    :raises Unreadable: for a space type it does not know, or fields it cannot parse
    """
    type_name = pickled_type(item)
    name = type_name.rpartition(".")[2]
    if not type_name.startswith(("gymnasium.spaces.", "gym.spaces.")):
        raise Unreadable(f"a space of type {type_name}")
    try:
        with _space_budget():
            return _readable_space(name, type_name, item)
    except (Unreadable, SpaceTooLarge):
        raise
    except (KeyError, TypeError, ValueError, OverflowError, IndexError, SyntaxError, RecursionError) as error:
        problem = f"{type(error).__name__}: {first_line(error)}"
        raise Unreadable(f"a {name} space whose fields cannot be read ({problem})") from None


def _readable_space(name: str, type_name: str, item: Mapping[str, Any]) -> ReadSpace:
    if name == "Box":
        shape, dtype = _shape(item["_shape"]), _space_dtype(item["dtype"])
        low = _bound(str(item["low"]), item.get("low_repr"), dtype, shape)
        high = _bound(str(item["high"]), item.get("high_repr"), dtype, shape)
        return _box(low, high, shape, dtype, (str(item["low"]), str(item["high"])), short=False)
    if name == "Discrete":
        dtype = _space_dtype(item.get("dtype", "int64"))
        return ReadSpace(_discrete(item["n"], item.get("start", 0), dtype), True, "Discrete")
    if name == "MultiDiscrete":
        shape, dtype = _shape(item["_shape"]), _space_dtype(item["dtype"])
        nvec, nvec_exact = _parse_array(str(item["nvec"]), dtype, shape)
        start, start_exact = _parse_array(str(item["start"]), dtype, shape)
        if nvec is None or start is None:
            return ReadSpace(None, False, "MultiDiscrete", shape, dtype)
        space = _multi_discrete(nvec, start, dtype)
        return ReadSpace(space, nvec_exact and start_exact, "MultiDiscrete", shape, dtype)
    if name == "MultiBinary":
        return ReadSpace(_multi_binary(item["n"]), True, "MultiBinary")
    if name == "Dict":
        parts = _SpaceText(str(item["spaces"])).mapping()
        return _dict_space(parts, sort_keys=bool(item.get("sort_keys", True)))
    raise Unreadable(f"a space of type {type_name}")


def _dict_space(parts: list[tuple[str, ReadSpace]], *, sort_keys: bool) -> ReadSpace:
    space: spaces.Dict | None = None
    if all(part.space is not None for _, part in parts):
        space = spaces.Dict([(key, part.space) for key, part in parts])  # type: ignore[misc]
        space.sort_keys = sort_keys
    return ReadSpace(space, all(part.exact for _, part in parts), "Dict", parts=tuple(parts))


def _box(
    low: tuple[np.ndarray | None, bool],
    high: tuple[np.ndarray | None, bool],
    shape: tuple[int, ...],
    dtype: np.dtype,
    bounds: tuple[str, str],
    *,
    short: bool,
) -> ReadSpace:
    (low_array, low_exact), (high_array, high_exact) = low, high
    space = None
    if low_array is not None and high_array is not None:
        space = spaces.Box(low=low_array, high=high_array, shape=shape, dtype=dtype)
    return ReadSpace(space, space is not None and low_exact and high_exact, "Box", shape, dtype, bounds, short)


def _bound(text: str, short_repr: Any, dtype: np.dtype, shape: tuple[int, ...]) -> tuple[np.ndarray | None, bool]:
    """A Box bound from its printed text, or from gymnasium's short repr (when the text is cut short)."""
    array, exact = _parse_array(text, dtype, shape)
    if array is None and isinstance(short_repr, str):
        array, exact = _parse_short(short_repr, dtype, shape)
    return array, exact


def _parse_short(text: str, dtype: np.dtype, shape: tuple[int, ...]) -> tuple[np.ndarray | None, bool]:
    """gymnasium's ``array_short_repr``: one number for a uniform bound, else the array's text."""
    if "[" in text:
        return _parse_array(text, dtype, shape)
    value, exact = _parse_number(text.strip(), dtype)
    return np.full(shape, value, dtype=dtype), exact


def _parse_array(text: str, dtype: np.dtype, shape: tuple[int, ...]) -> tuple[np.ndarray | None, bool]:
    """An array from ``str(array)``: ``(None, False)`` when NumPy printed it in part (``...``)."""
    if "..." in text:
        return None, False
    tokens = text.replace("[", " ").replace("]", " ").split()
    if len(tokens) != math.prod(shape):
        raise ValueError(f"{len(tokens)} numbers printed for shape {shape}")
    values = [_parse_number(token, dtype) for token in tokens]
    array = np.array([value for value, _ in values], dtype=dtype).reshape(shape)
    return array, all(exact for _, exact in values)


def _parse_number(token: str, dtype: np.dtype) -> tuple[Any, bool]:
    """One printed number as ``dtype``, and whether the text determines it exactly.

    NumPy prints a float with at most 8 digits after the point (of the mantissa, in scientific notation),
    and with fewer only when fewer give its shortest repr. So a number printed with fewer than 8 digits is
    exact when it is the shortest repr of one float of ``dtype``; one printed with 8 is exact when only one
    float of ``dtype`` rounds to it (float32 near 1 has 7 significant digits: it is; float64 is not).
    """
    if dtype.kind in "iu":
        value = int(token)
        info = np.iinfo(dtype)
        if not info.min <= value <= info.max:
            raise ValueError(f"{token} does not fit {dtype}")
        return dtype.type(value), True
    if dtype.kind != "f":
        raise ValueError(f"a bound of dtype {dtype}")
    if token.lower().lstrip("+-") in ("inf", "nan"):
        return dtype.type(float(token)), True
    match = _NUMBER.fullmatch(token)
    if match is None:
        raise ValueError(f"{token!r} is not a number")
    nearest = dtype.type(token)
    if not np.isfinite(nearest) or dtype.itemsize > 8:
        return nearest, False
    digits, exponent = len(match[3] or ""), int(match[4] or 0)
    printed = Decimal(token)
    candidates = [nearest]
    for direction in (-np.inf, np.inf):
        neighbour = nearest
        for _ in range(3):
            neighbour = np.nextafter(neighbour, dtype.type(direction))
            candidates.append(neighbour)
    if digits < _PRINT_PRECISION:
        hits = [c for c in candidates if Decimal(np.format_float_scientific(c, unique=True)) == printed]
    else:
        half = Decimal(5) * Decimal(10) ** (exponent - digits - 1)
        hits = [c for c in candidates if abs(Decimal(float(c)) - printed) <= half]
        # the outermost candidates must lie outside the interval, or more floats may round to the text
        if any(abs(Decimal(float(c)) - printed) <= half for c in (candidates[3], candidates[6])):
            hits = []
    if len(hits) == 1:
        return hits[0], True
    return nearest, False


def _shape(value: Any, *, charge: bool = True) -> tuple[int, ...]:
    """A shape read from a file; with ``charge``, its elements are counted against the space's budget (before
    anything of that shape is allocated). An array of more than :data:`MAX_SPACE_SIZE` is refused either way.

    :raises SpaceTooLarge: past the budget
    """
    shape = tuple(_int(n) for n in value)
    if any(n < 0 for n in shape):
        raise ValueError(f"a negative shape {shape}")
    if charge:
        _charge(math.prod(shape), f"shape {shape}")
    if math.prod(shape) > MAX_SPACE_SIZE:
        raise SpaceTooLarge(f"an array of shape {shape}: more than the {MAX_SPACE_SIZE} (10**8) elements allowed")
    return shape


def _int(value: Any) -> int:
    if isinstance(value, bool) or not isinstance(value, int | str):
        raise ValueError(f"{value!r} is not an integer")
    return int(value)


def _int_literal(text: str) -> Any:
    """Integers as NumPy prints them (``[[3 3]\n [2 2]]``) or as Python does (``(2, 3)``, ``5``)."""
    text = re.sub(r"\]\s*\[", "],[", text.strip())
    literal = ast.literal_eval(re.sub(r"(\d)\s+(?=[-\d])", r"\1,", text))
    values = np.asarray(literal)
    if values.dtype.kind not in "iu" or values.size > MAX_SPACE_SIZE:
        raise ValueError(f"{text[:60]!r} is not made of integers")
    return literal


class _SpaceText:
    """A parser of gymnasium's space reprs, as ``str`` of a dict of spaces writes them (a Dict space's
    readable ``spaces``): ``{'key': Box(-inf, inf, (3,), float64), ...}``; each space's repr is gymnasium's."""

    _KEY = re.compile(r"'(?:[^'\\]|\\.)*'|\"(?:[^\"\\]|\\.)*\"")
    _NAME = re.compile(r"[A-Za-z_]\w*")

    def __init__(self, text: str) -> None:
        self.text = text
        self.position = 0

    def mapping(self) -> list[tuple[str, ReadSpace]]:
        self._expect("{")
        parts = self._items("}")
        self._skip()
        if self.position != len(self.text):
            raise ValueError(f"text after the spaces at {self.position}")
        return parts

    def _items(self, closing: str) -> list[tuple[str, ReadSpace]]:
        parts: list[tuple[str, ReadSpace]] = []
        while not self._at(closing):
            if parts:
                self._expect(",")
            key = ast.literal_eval(self._match(self._KEY))
            self._expect(":")
            parts.append((str(key), self._space()))
        self._expect(closing)
        return parts

    def _space(self) -> ReadSpace:
        name = self._match(self._NAME)
        self._expect("(")
        if name == "Dict":
            return _dict_space(self._items(")"), sort_keys=True)
        if name == "Box":
            low, high = self._argument(), self._argument(comma=True)
            self._expect(",")
            shape = _shape(ast.literal_eval(self._balanced("(", ")")))
            self._expect(",")
            dtype = _space_dtype(self._match(self._NAME))
            self._expect(")")
            bounds = (low, high)
            return _box(
                _parse_short(low, dtype, shape), _parse_short(high, dtype, shape), shape, dtype, bounds, short=True
            )
        if name == "Discrete":
            n = self._argument()
            options = self._options()
            dtype = _space_dtype(options.get("dtype", "int64"))
            return ReadSpace(_discrete(n, options.get("start", 0), dtype), True, "Discrete")
        if name == "MultiDiscrete":
            nvec = np.array(_int_literal(self._argument()))
            _charge(nvec.size, f"shape {nvec.shape}")
            options = self._options()
            start = None if "start" not in options else np.array(_int_literal(options["start"]))
            space = _multi_discrete(nvec, start, None)
            return ReadSpace(space, False, "MultiDiscrete", space.shape)  # its repr leaves out the dtype
        if name == "MultiBinary":
            n = _int_literal(self._argument())
            self._expect(")")
            return ReadSpace(_multi_binary(n), True, "MultiBinary")
        raise Unreadable(f"a space of type {name} in a Dict space")

    def _options(self) -> dict[str, str]:
        options = {}
        while not self._at(")"):
            self._expect(",")
            key = self._match(self._NAME)
            self._expect("=")
            options[key] = self._argument()
        self._expect(")")
        return options

    def _argument(self, *, comma: bool = False) -> str:
        """The text of one argument: a bracketed array, or everything up to the next ``,`` or ``)``."""
        if comma:
            self._expect(",")
        self._skip()
        if self.text.startswith("[", self.position):
            return self._balanced("[", "]")
        end = self.position
        while end < len(self.text) and self.text[end] not in ",)":
            end += 1
        argument, self.position = self.text[self.position : end].strip(), end
        if not argument:
            raise ValueError(f"an empty argument at {end}")
        return argument

    def _balanced(self, opening: str, closing: str) -> str:
        self._skip()
        if not self.text.startswith(opening, self.position):
            raise ValueError(f"expected {opening!r} at {self.position}")
        depth, end = 0, self.position
        while end < len(self.text):
            depth += {opening: 1, closing: -1}.get(self.text[end], 0)
            end += 1
            if depth == 0:
                break
        if depth != 0:
            raise ValueError(f"unbalanced {opening!r}")
        found, self.position = self.text[self.position : end], end
        return found

    def _match(self, pattern: re.Pattern[str]) -> str:
        self._skip()
        match = pattern.match(self.text, self.position)
        if match is None:
            raise ValueError(f"unexpected text at {self.position}: {self.text[self.position : self.position + 20]!r}")
        self.position = match.end()
        return match[0]

    def _at(self, token: str) -> bool:
        self._skip()
        return self.text.startswith(token, self.position)

    def _expect(self, token: str) -> None:
        if not self._at(token):
            raise ValueError(f"expected {token!r} at {self.position}")
        self.position += len(token)

    def _skip(self) -> None:
        while self.position < len(self.text) and self.text[self.position].isspace():
            self.position += 1


def schedule_from_readable(item: Mapping[str, Any]) -> Any:
    """A schedule from SB3's readable fields: a ``FloatSchedule`` (its ``value_schedule`` repr), a
    ``ConstantSchedule``, ``LinearSchedule`` or RL Zoo's ``SimpleLinearSchedule`` (their number fields).

    :raises Unreadable: for a function or any other callable, whose code only the pickle holds
    """
    kind = pickled_type(item)
    try:
        if kind == class_name(FloatSchedule):
            return FloatSchedule(_schedule_from_repr(str(item["value_schedule"])))
        if kind == class_name(ConstantSchedule):
            return ConstantSchedule(_readable_number(item["val"]))
        if kind == class_name(LinearSchedule):
            start, end, fraction = (_readable_number(item[name]) for name in ("start", "end", "end_fraction"))
            return LinearSchedule(start, end, fraction)
        if kind in SIMPLE_LINEAR_SCHEDULES:
            return SimpleLinearSchedule(_readable_number(item["initial_value"]))
    except (KeyError, TypeError, ValueError, SyntaxError, RecursionError) as error:
        raise Unreadable(f"a {kind.rpartition('.')[2]} whose fields cannot be read ({first_line(error)})") from None
    if kind in ("builtins.function", "function"):
        raise Unreadable("a function (a callable schedule, whose code only the pickle holds)")
    raise Unreadable(f"an object of type {kind}")


def _schedule_from_repr(text: str) -> Any:
    """``ConstantSchedule(val=0.2)``, ``LinearSchedule(start=..., end=..., end_fraction=...)`` or RL Zoo's
    ``SimpleLinearSchedule(initial_value=...)``."""
    if text.startswith("<function"):
        raise Unreadable("a function (a callable schedule, whose code only the pickle holds)")
    node = ast.parse(text, mode="eval").body
    if not (isinstance(node, ast.Call) and isinstance(node.func, ast.Name) and not node.args):
        raise Unreadable(f"a schedule written as {text[:60]!r}")
    arguments = {keyword.arg: _readable_number(ast.unparse(keyword.value)) for keyword in node.keywords}
    if node.func.id == "ConstantSchedule" and set(arguments) == {"val"}:
        return ConstantSchedule(arguments["val"])
    if node.func.id == "LinearSchedule" and set(arguments) == {"start", "end", "end_fraction"}:
        return LinearSchedule(arguments["start"], arguments["end"], arguments["end_fraction"])
    if node.func.id == "SimpleLinearSchedule" and set(arguments) == {"initial_value"}:
        return SimpleLinearSchedule(arguments["initial_value"])
    raise Unreadable(f"a schedule written as {text[:60]!r}")


def _readable_number(value: Any) -> Any:
    """A number from a JSON field or its text: Python's repr (exact), or NumPy 2's ``np.float32(0.5)``."""
    if isinstance(value, bool):
        raise ValueError(f"{value!r} is not a number")
    if isinstance(value, int | float):
        return value
    text = str(value).strip()
    match = _NUMPY_SCALAR.fullmatch(text)
    if match:
        return getattr(np, match[1])(_readable_number(match[2]))
    number = ast.literal_eval(text)
    if isinstance(number, bool) or not isinstance(number, int | float):
        raise ValueError(f"{text!r} is not a number")
    return number


def dict_from_readable(item: Mapping[str, Any], classes: Iterable[type] = ()) -> dict[str, Any]:
    """A dict (``policy_kwargs``) from SB3's readable fields: its items that JSON holds, as they are, and the
    others from their text: an allowlisted class (``<class 'torch.nn.modules.activation.ReLU'>``), or a
    literal holding such classes (``{'activation_fn': <class '...'>}``).

    :raises Unreadable: for an item whose text is anything else (it may have been a string, or an object
        printed by its repr: only the pickle tells)
    """
    classes = tuple(classes)
    if not set(item) - {":type:", ":serialized:"}:
        # SB3 pickles a dict only when an item of it is not JSON, and writes every item beside the pickle
        raise Unreadable("a dict whose items only its pickle holds")
    result: dict[str, Any] = {}
    for key, value in item.items():
        if key in (":type:", ":serialized:"):
            continue
        if not isinstance(value, str):
            result[key] = value
            continue
        try:
            result[key] = _literal_with_classes(value, classes)
        except Unreadable as problem:
            raise Unreadable(f"its item {key!r}, {problem}") from None
    return result


def _literal_with_classes(text: str, classes: tuple[type, ...]) -> Any:
    names: list[str] = []

    def placeholder(match: re.Match[str]) -> str:
        names.append(match[1])
        return f"'\\x00class{len(names) - 1}'"

    if not _CLASS.search(text):
        raise Unreadable(f"written as the text {text[:60]!r}, which only the pickle can tell from a string")
    try:
        literal = ast.literal_eval(_CLASS.sub(placeholder, text))
    except (ValueError, SyntaxError, RecursionError):
        raise Unreadable(f"written as {text[:60]!r}, which is not a literal of classes and numbers") from None

    def resolve(value: Any) -> Any:
        if isinstance(value, str) and value.startswith("\x00class"):
            name = names[int(value[len("\x00class") :])]
            found = safe_class(name, classes)
            if found is None:
                raise Unreadable(f"the class {name}, which is not one the safe loader knows")
            return found
        if isinstance(value, list | tuple):
            return type(value)(resolve(item) for item in value)
        if isinstance(value, dict):
            return {resolve(key): resolve(item) for key, item in value.items()}
        return value

    return resolve(literal)


def class_object_from_readable(item: Mapping[str, Any], classes: Iterable[type] = ()) -> type:
    """A class from SB3's readable fields, from the allowlist.

    :raises Unreadable: naming the class when it is not in the allowlist
    """
    found = find_readable_class(item, classes)
    if found is not None:
        return found
    module, owners = class_from_readable(item)
    described = f"{module}.{owners[0]}" if owners else f"a class of {module or 'an unknown module'}"
    raise Unreadable(f"{described}, which is not a class the safe loader knows")


__all__ = [
    "JSON_FORM_VERSION",
    "SIMPLE_LINEAR_SCHEDULES",
    "ReadSpace",
    "SimpleLinearSchedule",
    "SpaceTooLarge",
    "Unreadable",
    "class_name",
    "class_object_from_readable",
    "dict_from_readable",
    "from_json_form",
    "pickled_type",
    "register_safe_classes",
    "safe_class",
    "schedule_from_readable",
    "space_from_readable",
    "to_json_form",
]
