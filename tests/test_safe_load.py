"""Loading a model never runs code from the file (issue 14).

A malicious zip here carries a payload whose unpickling creates a marker folder (the control test shows that
it does, when unpickled); it is put in each pickled field of ``data``, in each ``.pth`` entry and in a
checkpoint, then loaded in Python, evaluated with ``sb3-trust eval`` and resumed with ``train --resume``: the
marker never appears, and the result is the model, loaded without the pickle, or one line naming the entry.
Legitimate zips (sb3-trust's three algorithms, SB3's PPO and A2C, sb3-contrib's TRPO) load on the safe path
into the same model as SB3's unpickling ``load`` (``trust_pickles=True``) gives: every saved attribute, the
parameters, the optimizer states and the predicted actions identical.
"""

from __future__ import annotations

import base64
import contextlib
import copy
import io
import json
import os
import pickle
import shutil
import sys
import zipfile
from collections import deque
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import cloudpickle
import gymnasium as gym
import numpy as np
import pytest
import sb3_contrib
import stable_baselines3 as sb3
import torch as th
from gymnasium import spaces
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.utils import LinearSchedule
from torch import nn

from sb3_trust import A2C, A3C, PPO, TRPO
from sb3_trust.cli import main
from sb3_trust.common import serialization
from sb3_trust.common.checkpoints import STATE_ENTRY, load_checkpoint
from sb3_trust.common.policies import TrustActorCriticPolicy
from sb3_trust.common.safe_load import SAFE_DATA_ENTRY, SafeLoadError, SafeLoadMixin, load_model, safe_load
from sb3_trust.common.serialization import from_json_form, space_from_readable, to_json_form

# --- the payload -------------------------------------------------------------------------------------------


class Payload:
    """Unpickling it creates the folder ``marker`` (``os.mkdir``): what an attacker's code would do, visibly."""

    def __init__(self, marker: Path) -> None:
        self.marker = str(marker)

    def __reduce__(self) -> tuple[Any, ...]:
        return (os.mkdir, (self.marker,))


def pickled_payload(marker: Path) -> str:
    """The payload as SB3 stores a pickled item of ``data``: base64 of a cloudpickle."""
    return base64.b64encode(cloudpickle.dumps(Payload(marker))).decode()


def torch_payload(marker: Path) -> bytes:
    """A ``.pth`` entry whose dict holds the payload in place of a tensor."""
    buffer = io.BytesIO()
    th.save({"weight": Payload(marker)}, buffer)
    return buffer.getvalue()


def test_the_payload_runs_when_unpickled(tmp_path):
    # the control: without it "the marker never appears" could not fail
    cloudpickle.loads(base64.b64decode(pickled_payload(tmp_path / "a")))
    assert (tmp_path / "a").is_dir()
    th.load(io.BytesIO(torch_payload(tmp_path / "b")), weights_only=False)
    assert (tmp_path / "b").is_dir()


# --- zips ------------------------------------------------------------------------------------------------


def read_entries(path: Path) -> dict[str, bytes]:
    with zipfile.ZipFile(path) as archive:
        return {name: archive.read(name) for name in archive.namelist()}


def write_entries(path: Path, entries: dict[str, bytes]) -> Path:
    with zipfile.ZipFile(path, "w") as archive:
        for name, content in entries.items():
            archive.writestr(name, content)
    return path


def rewrite(
    source: Path,
    target: Path,
    *,
    data: Callable[[dict[str, Any]], None] | None = None,
    entries: dict[str, bytes | None] | None = None,
) -> Path:
    """A copy of the zip ``source`` with its ``data`` changed by ``data`` and ``entries`` replaced (None: removed)."""
    found = read_entries(source)
    if data is not None:
        fields = json.loads(found["data"])
        data(fields)
        found["data"] = json.dumps(fields).encode()
    for name, content in (entries or {}).items():
        if content is None:
            found.pop(name, None)
        else:
            found[name] = content
    return write_entries(target, found)


def predicted(model: Any, observations: Any) -> np.ndarray:
    return model.predict(observations, deterministic=True)[0]


def sample_observations(space: spaces.Space, n: int = 16, seed: int = 0) -> Any:
    """``n`` observations of ``space`` (drawn from a copy, so that the model's space keeps its generator)."""
    space = copy.deepcopy(space)
    space.seed(seed)
    samples = [space.sample() for _ in range(n)]
    if isinstance(space, spaces.Dict):
        return {key: np.stack([sample[key] for sample in samples]) for key in space.spaces}
    return np.stack(samples)


# --- malicious zips -------------------------------------------------------------------------------------------

FIELDS = ("policy_class", "observation_space", "action_space", "lr_schedule", "clip_range", "policy_kwargs")
FIELDS += ("rollout_buffer_class",)
ENTRIES = ("policy.pth", "policy.optimizer.pth", "pytorch_variables.pth")
# case: how the zip is made malicious -> what loading it gives: None (the model, without the pickle) or a text of
# the one-line error
MALICIOUS: dict[str, str | None] = {
    # the payload in place of the pickle, SB3's readable fields and sb3-trust's JSON form beside it (a file
    # edited by hand): the JSON form was written for another pickle (its digest), the readable fields describe
    # the real item
    **{f"{field} beside its readable fields": None for field in FIELDS},
    # the payload alone, as an attacker writes it: nothing but the pickle says what the item is
    **{f"{field} alone": f"its {field!r} cannot be read without unpickling it" for field in FIELDS},
    # lr_schedule is rebuilt from learning_rate by _setup_model, as SB3 does
    "lr_schedule alone": None,
    **{f"{entry} holds an object": f"its entry {entry!r} is not a file of tensors only" for entry in ENTRIES},
}


def make_malicious(source: Path, target: Path, case: str, marker: Path) -> Path:
    field = case.split(" ")[0]
    if case.endswith("holds an object"):
        return rewrite(source, target, entries={field: torch_payload(marker)})

    def inject(data: dict[str, Any]) -> None:
        item = data[field]
        assert ":serialized:" in item, f"{field} is not pickled in this zip"
        if case.endswith("alone"):
            data[field] = {":type:": item[":type:"], ":serialized:": pickled_payload(marker)}
        else:
            item[":serialized:"] = pickled_payload(marker)

    drop = {SAFE_DATA_ENTRY: None} if case.endswith("alone") else {}
    return rewrite(source, target, data=inject, entries=drop)


PPO_ARGS = {"n_steps": 16, "batch_size": 16, "seed": 0}
# a class in policy_kwargs: SB3 then pickles the whole dict
POLICY_KWARGS = {"net_arch": [8], "activation_fn": nn.ReLU}


@pytest.fixture(scope="module")
def victim(tmp_path_factory) -> Path:
    """An sb3-trust PPO zip on CartPole-v1 after a little training (its data pickles every FIELDS item)."""
    path = tmp_path_factory.mktemp("victim") / "ppo.zip"
    PPO("MlpPolicy", "CartPole-v1", policy_kwargs=POLICY_KWARGS, **PPO_ARGS).learn(32).save(path)
    return path


@pytest.fixture(scope="module")
def run_template(tmp_path_factory) -> Path:
    """A finished `sb3-trust train` run with checkpoints (steps 32 and 64)."""
    folder = tmp_path_factory.mktemp("run") / "ppo"
    status = main(
        ["train", "--algo", "ppo", "--env", "CartPole-v1", "--n-timesteps", "64", "--seed", "0",
         "--checkpoint-every", "32", "--n-eval-episodes", "1", "--no-progress-bar", "--output", str(folder),
         "-p", "n_steps=16", "batch_size=16", "policy_kwargs=dict(net_arch=[8], activation_fn=nn.ReLU)"]
    )  # fmt: skip
    assert status == 0
    return folder


def interrupted_copy(template: Path, target: Path) -> Path:
    """The run as if stopped after its last checkpoint: no model.zip or evaluation.json, so --resume loads it."""
    shutil.copytree(template, target)
    for name in ("model.zip", "evaluation.json"):
        (target / name).unlink()
    return target


def one_line_or_success(status: int, err: str, expected: str | None) -> None:
    if expected is None:
        assert status == 0, err
    else:
        lines = err.strip().splitlines()
        assert status == 2, err
        assert len(lines) == 1, lines
        assert lines[0].startswith("sb3-trust: error: "), lines[0]
        assert expected in lines[0], lines[0]
        assert "Traceback" not in err


@pytest.mark.parametrize("case", list(MALICIOUS))
def test_a_malicious_zip_loaded_in_python_runs_nothing(victim, tmp_path, case):
    marker = tmp_path / "marker"
    path = make_malicious(victim, tmp_path / "malicious.zip", case, marker)
    expected = MALICIOUS[case]
    if expected is None:
        model = PPO.load(path)
        observations = sample_observations(model.observation_space)
        np.testing.assert_array_equal(predicted(model, observations), predicted(PPO.load(victim), observations))
    else:
        with pytest.raises(ValueError, match=r"^\S+malicious.zip: its ") as raised:
            PPO.load(path)
        message = str(raised.value)
        assert "\n" not in message
        assert expected in message
        if not case.endswith("holds an object"):  # trust_pickles cannot read an object from a .pth either
            assert "trust_pickles=True" in message
    assert not marker.exists()
    if not case.endswith("holds an object"):
        # the control: SB3's load (the opt-out) unpickles the field, and the payload runs
        with contextlib.suppress(Exception):
            PPO.load(path, trust_pickles=True)
        assert marker.exists()


# eval calls no schedule: one it cannot read (the payload alone) is replaced by a constant, never unpickled
EVALUATED = {"clip_range alone": None}


@pytest.mark.parametrize("case", list(MALICIOUS))
def test_a_malicious_zip_evaluated_runs_nothing(victim, tmp_path, capsys, case):
    marker = tmp_path / "marker"
    path = make_malicious(victim, tmp_path / "malicious.zip", case, marker)
    status = main(["eval", str(path), "--env", "CartPole-v1", "--n-episodes", "1", "--json"])
    one_line_or_success(status, capsys.readouterr().err, EVALUATED.get(case, MALICIOUS[case]))
    assert not marker.exists()


# the state entry of a checkpoint replaced by a pickle; a pickle of VecNormalize statistics beside format 2's
CHECKPOINT_CASES: dict[str, str | None] = {
    **MALICIOUS,
    "state entry is a pickle": "no complete checkpoint",
    "vec_normalize.pkl in a checkpoint": None,
}


def make_malicious_checkpoint(path: Path, case: str, marker: Path) -> None:
    if case == "state entry is a pickle":
        rewrite(path, path, entries={STATE_ENTRY: pickle.dumps(Payload(marker))})
    elif case == "vec_normalize.pkl in a checkpoint":
        rewrite(path, path, entries={"vec_normalize.pkl": pickle.dumps(Payload(marker))})
    else:
        make_malicious(path, path, case, marker)


@pytest.mark.parametrize("case", list(CHECKPOINT_CASES))
def test_a_malicious_checkpoint_resumed_runs_nothing(run_template, tmp_path, capsys, case):
    folder = interrupted_copy(run_template, tmp_path / "run")
    marker = tmp_path / "marker"
    checkpoints = sorted((folder / "checkpoints").glob("checkpoint_*_steps.zip"))
    assert len(checkpoints) == 2
    for path in checkpoints:  # every one: --resume falls back to an older checkpoint when the newest is damaged
        make_malicious_checkpoint(path, case, marker)
    status = main(["train", "--resume", str(folder), "--no-progress-bar"])
    # resume names each damaged checkpoint it skips (a note), then fails or resumes
    err = capsys.readouterr().err
    notes = [line for line in err.splitlines() if line.startswith("sb3-trust: skipping checkpoint ")]
    assert len(notes) == (2 if case == "state entry is a pickle" else 0)
    one_line_or_success(
        status, "\n".join(line for line in err.splitlines() if line not in notes), CHECKPOINT_CASES[case]
    )
    assert not marker.exists()
    if case in MALICIOUS and MALICIOUS[case] is not None:  # and in Python
        with pytest.raises(ValueError, match=MALICIOUS[case]):
            load_checkpoint(checkpoints[-1], env=make_vec_env("CartPole-v1"))
        assert not marker.exists()


@contextlib.contextmanager
def unpickling_refused(monkeypatch: pytest.MonkeyPatch) -> Iterator[None]:
    """pickle, cloudpickle and a torch.load without weights_only=True fail if called."""

    def refuse(*args: Any, **kwargs: Any) -> Any:
        raise AssertionError("unpickled")

    original_load = th.load

    def weights_only_load(*args: Any, **kwargs: Any) -> Any:
        assert kwargs.get("weights_only") is True
        return original_load(*args, **kwargs)

    with monkeypatch.context() as patch:
        patch.setattr(cloudpickle, "loads", refuse)
        patch.setattr(pickle, "loads", refuse)
        patch.setattr(pickle, "load", refuse)
        patch.setattr(th, "load", weights_only_load)
        yield


def test_nothing_is_unpickled_on_the_safe_path(victim, run_template, monkeypatch):
    with unpickling_refused(monkeypatch):
        assert PPO.load(victim).n_steps == 16
        newest = sorted((run_template / "checkpoints").glob("*.zip"))[-1]
        assert load_checkpoint(newest, env=make_vec_env("CartPole-v1")).num_timesteps == 64


# --- legitimate zips load as SB3's load reads them -------------------------------------------------------------


class DictGoalEnv(gym.Env):
    """A goal-conditioned toy: Dict observations (float32 and float64 Boxes, bounds not all uniform)."""

    observation_space = spaces.Dict(
        {
            "observation": spaces.Box(np.array([-1.0, -2.5], np.float32), np.array([1.0, 2.5], np.float32)),
            "desired_goal": spaces.Box(-np.inf, np.inf, (3,), np.float64),
        }
    )
    action_space = spaces.Box(-1.0, 1.0, (2,), np.float32)

    def reset(self, *, seed: int | None = None, options: dict | None = None) -> tuple[Any, dict]:
        super().reset(seed=seed)
        return self.observation_space.sample(), {}

    def step(self, action: np.ndarray) -> tuple[Any, float, bool, bool, dict]:
        return self.observation_space.sample(), float(-np.abs(action).sum()), False, False, {}


class ToyEnv(gym.Env):
    """A Box observation and an action space to choose (MultiDiscrete, MultiBinary)."""

    observation_space = spaces.Box(-1.0, 1.0, (3,), np.float32)

    def __init__(self, action_space: spaces.Space) -> None:
        self.action_space = action_space

    def reset(self, *, seed: int | None = None, options: dict | None = None) -> tuple[Any, dict]:
        super().reset(seed=seed)
        return self.observation_space.sample(), {}

    def step(self, action: np.ndarray) -> tuple[Any, float, bool, bool, dict]:
        return self.observation_space.sample(), 1.0, False, self.np_random.random() < 0.1, {}


# not compared attribute by attribute: rebuilt by _setup_model, or holding the env/logger (no zip holds them)
_REBUILT = {"policy", "env", "_logger", "_custom_logger", "rollout_buffer", "_vec_normalize_env", "_plain_net"}
_REBUILT |= {"actor_params", "critic_params", "_non_finite_steps", "device", "start_time"}


def same_value(first: Any, second: Any) -> bool:
    """Equal values of equal types: spaces exactly (bounds element for element), schedules at 5 progress points."""
    if type(first) is not type(second):
        return False
    if isinstance(first, spaces.Dict):
        return list(first.spaces) == list(second.spaces) and all(
            same_value(first[key], second[key]) for key in first.spaces
        )
    if isinstance(first, spaces.Box):
        return (first.shape, first.dtype) == (second.shape, second.dtype) and all(
            np.array_equal(getattr(first, name), getattr(second, name)) for name in ("low", "high")
        )
    if isinstance(first, np.ndarray):
        return first.dtype == second.dtype and np.array_equal(first, second)
    if isinstance(first, deque):
        return first.maxlen == second.maxlen and list(first) == list(second)
    if isinstance(first, dict):
        return first.keys() == second.keys() and all(same_value(first[key], second[key]) for key in first)
    if callable(first) and not isinstance(first, type):
        return [first(p) for p in (1.0, 0.75, 0.5, 0.1, 0.0)] == [second(p) for p in (1.0, 0.75, 0.5, 0.1, 0.0)]
    return bool(first == second)


def assert_same_model(safe: Any, trusted: Any, *, transient_left_out: bool = False) -> None:
    assert type(safe) is type(trusted)
    assert type(safe.policy) is type(trusted.policy)
    left_out = {"_last_obs", "_last_original_obs", "_last_episode_starts", "ep_info_buffer", "ep_success_buffer"}
    for key in sorted((set(vars(safe)) | set(vars(trusted))) - _REBUILT):
        if transient_left_out and key in left_out:
            assert vars(safe).get(key) is None, key  # a foreign zip's training progress: rebuilt by SB3
            continue
        assert same_value(vars(safe).get(key), vars(trusted).get(key)), key
    state, trusted_state = safe.policy.state_dict(), trusted.policy.state_dict()
    assert state.keys() == trusted_state.keys()
    assert all(th.equal(state[key], trusted_state[key]) for key in state)
    optimizer, trusted_optimizer = safe.policy.optimizer.state_dict(), trusted.policy.optimizer.state_dict()
    assert optimizer["param_groups"] == trusted_optimizer["param_groups"]
    assert all(
        th.equal(optimizer["state"][index][name], value)
        for index, moments in trusted_optimizer["state"].items()
        for name, value in moments.items()
    )
    observations = sample_observations(trusted.observation_space)
    np.testing.assert_array_equal(predicted(safe, observations), predicted(trusted, observations))


OWN_MODELS: dict[str, Callable[[], Any]] = {
    "TRPO, gSDE, linear learning rate, in-model normalization": lambda: TRPO(
        "MlpPolicy",
        "Pendulum-v1",
        n_steps=32,
        batch_size=32,
        use_sde=True,
        learning_rate=LinearSchedule(1e-3, 0.0, 1.0),
        policy_kwargs={
            "net_arch": [16],
            "activation_fn": nn.ReLU,
            "normalize_observations": True,
            "normalize_rewards": True,
        },
    ),
    "PPO, Dict observations, clip_range schedule, critic learning rate": lambda: PPO(
        "MultiInputPolicy",
        DictGoalEnv(),
        n_steps=32,
        batch_size=16,
        clip_range=LinearSchedule(0.3, 0.1, 1.0),
        clip_range_vf=0.5,
        critic_learning_rate=1e-3,
        policy_kwargs={"net_arch": [16], "normalize_observations": True},
    ),
    "A2C, MultiDiscrete actions, RMSprop": lambda: A2C(
        "MlpPolicy",
        ToyEnv(spaces.MultiDiscrete([3, 2])),
        n_steps=8,
        policy_kwargs={"net_arch": [16], "optimizer_class": th.optim.RMSprop, "optimizer_kwargs": {"alpha": 0.9}},
    ),
    "PPO, MultiBinary actions": lambda: PPO(
        "MlpPolicy", ToyEnv(spaces.MultiBinary(3)), n_steps=16, batch_size=16, policy_kwargs={"net_arch": [8]}
    ),
    "PPO, Discrete actions": lambda: PPO("MlpPolicy", "CartPole-v1", n_steps=16, batch_size=16),
    # images: SB3 writes their bounds only in part; sb3-trust's JSON form has them exactly
    "PPO, CnnPolicy on channel-last images": lambda: PPO("CnnPolicy", ImageEnv(), n_steps=16, batch_size=16),
    "A3C, one worker": lambda: A3C("MlpPolicy", "CartPole-v1", n_workers=1, n_steps=8, policy_kwargs={"net_arch": [8]}),
}


@pytest.mark.parametrize("case", list(OWN_MODELS))
def test_own_zips_load_as_sb3_loads_them(tmp_path, monkeypatch, case):
    model = OWN_MODELS[case]().learn(32)
    path = tmp_path / "model.zip"
    model.save(path)
    entry = json.loads(read_entries(path)[SAFE_DATA_ENTRY])
    data = json.loads(read_entries(path)["data"])
    pickled = {key for key, item in data.items() if isinstance(item, dict) and ":serialized:" in item}
    assert set(entry["items"]) == pickled  # every pickled item has its JSON form, and it is complete
    assert not [key for key, item in entry["items"].items() if "unsupported" in json.dumps(item["value"])]
    algo = type(model)
    with unpickling_refused(monkeypatch):
        safe = algo.load(path)
    assert_same_model(safe, algo.load(path, trust_pickles=True))
    observations = sample_observations(model.observation_space)
    np.testing.assert_array_equal(predicted(algo.load(path), observations), predicted(model, observations))


def test_own_zip_trains_on_as_sb3_loaded_one(tmp_path):
    # the safe load restores everything the training continues from: a rollout and an update after loading
    # give the same parameters as after SB3's load
    model = PPO("MlpPolicy", "CartPole-v1", n_steps=16, batch_size=16, seed=3, policy_kwargs={"net_arch": [8]})
    model.learn(32).save(tmp_path / "model.zip")
    finals = []
    for trust_pickles in (False, True):
        loaded = PPO.load(tmp_path / "model.zip", env=make_vec_env("CartPole-v1"), trust_pickles=trust_pickles)
        loaded.learn(32, reset_num_timesteps=False)
        finals.append(loaded.policy.state_dict())
    assert all(th.equal(finals[0][key], finals[1][key]) for key in finals[1])


FOREIGN_MODELS: dict[str, tuple[Callable[[], Any], type]] = {
    "SB3 PPO, gSDE, linear learning rate": (
        lambda: sb3.PPO(
            "MlpPolicy",
            "Pendulum-v1",
            n_steps=32,
            batch_size=32,
            use_sde=True,
            learning_rate=LinearSchedule(1e-3, 0.0, 1.0),
            policy_kwargs={"net_arch": [16]},
        ),
        PPO,
    ),
    "SB3 A2C, RMSprop and ReLU": (
        lambda: sb3.A2C(
            "MlpPolicy",
            "CartPole-v1",
            n_steps=8,
            policy_kwargs={"net_arch": [16], "activation_fn": nn.ReLU, "optimizer_class": th.optim.RMSprop},
        ),
        A2C,
    ),
    "sb3-contrib TRPO": (
        lambda: sb3_contrib.TRPO(
            "MlpPolicy", "Pendulum-v1", n_steps=32, batch_size=32, policy_kwargs={"net_arch": [16]}
        ),
        TRPO,
    ),
    "SB3 PPO, Dict observations": (
        lambda: sb3.PPO("MultiInputPolicy", DictGoalEnv(), n_steps=16, batch_size=16, policy_kwargs={"net_arch": [8]}),
        PPO,
    ),
}


@pytest.mark.parametrize("case", list(FOREIGN_MODELS))
def test_foreign_zips_load_as_sb3_loads_them(tmp_path, monkeypatch, case):
    build, algo = FOREIGN_MODELS[case]
    model = build().learn(32)
    path = tmp_path / "model.zip"
    model.save(path)
    assert SAFE_DATA_ENTRY not in read_entries(path)  # read from SB3's readable fields alone
    with unpickling_refused(monkeypatch):
        safe = algo.load(path)
    assert_same_model(safe, algo.load(path, trust_pickles=True), transient_left_out=True)
    observations = sample_observations(model.observation_space)
    np.testing.assert_array_equal(predicted(safe, observations), predicted(model, observations))
    # and it trains on, from a reset env as SB3's load(env=...) does
    env = model.get_env()
    algo.load(path, env=env).learn(32, reset_num_timesteps=False)


class ImageEnv(gym.Env):
    """Image observations: SB3 prints their 36 x 36 x 3 bounds in part (NumPy cuts arrays of 1000+ numbers)."""

    observation_space = spaces.Box(0, 255, (36, 36, 3), np.uint8)
    action_space = spaces.Discrete(2)

    def __init__(self, high: int = 255) -> None:
        self.observation_space = spaces.Box(0, high, (36, 36, 3), np.uint8)

    def reset(self, *, seed: int | None = None, options: dict | None = None) -> tuple[Any, dict]:
        super().reset(seed=seed)
        return self.observation_space.sample(), {}

    def step(self, action: int) -> tuple[Any, float, bool, bool, dict]:
        return self.observation_space.sample(), 0.0, False, False, {}


def test_a_space_sb3_prints_in_part_is_taken_from_the_env_checked(tmp_path, monkeypatch):
    path = tmp_path / "cnn.zip"
    extractor = {"features_extractor_kwargs": {"features_dim": 16}}
    sb3.PPO("CnnPolicy", ImageEnv(), n_steps=16, batch_size=16, policy_kwargs=extractor).save(path)
    with pytest.raises(SafeLoadError, match=r"its 'observation_space' cannot be read .* pass the env to load"):
        PPO.load(path)
    with unpickling_refused(monkeypatch):
        safe = PPO.load(path, env=ImageEnv())
    assert_same_model(safe, PPO.load(path, env=ImageEnv(), trust_pickles=True))
    with pytest.raises(ValueError, match=r"its 'observation_space' does not match the env's Box\(0, 254"):
        PPO.load(path, env=ImageEnv(high=254))


# --- what the safe path refuses, and the opt-out ---------------------------------------------------------------


class CustomPolicy(TrustActorCriticPolicy):
    """A user's policy class: code that only the zip's pickle can bring back."""

    def _predict(self, observation: Any, deterministic: bool = False) -> th.Tensor:
        return super()._predict(observation, deterministic=deterministic)


def test_a_custom_policy_class_needs_trust_pickles(tmp_path, monkeypatch):
    model = PPO(CustomPolicy, "CartPole-v1", n_steps=16, batch_size=16, policy_kwargs={"net_arch": [8]})
    model.save(tmp_path / "custom.zip")
    with pytest.raises(SafeLoadError) as raised:
        PPO.load(tmp_path / "custom.zip")
    message = str(raised.value)
    assert "its 'policy_class' cannot be read without unpickling it" in message
    assert "CustomPolicy, which is not a class the safe loader knows" in message
    assert "trust_pickles=True (--trust-pickles on the command line)" in message
    # trust_pickles=True is SB3's load: the class comes back from the pickle
    trusted = PPO.load(tmp_path / "custom.zip", trust_pickles=True)
    assert type(trusted.policy) is CustomPolicy
    observations = sample_observations(model.observation_space)
    np.testing.assert_array_equal(predicted(trusted, observations), predicted(model, observations))
    # registered, it is safe to load (the registry is restored after the test)
    monkeypatch.setitem(serialization._SAFE_CLASSES, serialization.class_name(CustomPolicy), CustomPolicy)
    assert type(PPO.load(tmp_path / "custom.zip").policy) is CustomPolicy


def test_a_callable_schedule_needs_trust_pickles_or_custom_objects(tmp_path, capsys):
    model = PPO("MlpPolicy", "CartPole-v1", n_steps=16, batch_size=16, learning_rate=lambda progress: 3e-4 * progress)
    model.save(tmp_path / "model.zip")
    (tmp_path / "config.yml").write_text("CartPole-v1:\n  n_steps: 16\n")
    with pytest.raises(SafeLoadError, match=r"its 'learning_rate' cannot be read .*: it is a function"):
        PPO.load(tmp_path / "model.zip")
    assert PPO.load(tmp_path / "model.zip", trust_pickles=True).learning_rate(0.5) == 1.5e-4
    # SB3's way of replacing a saved item without reading it works on the safe path
    assert PPO.load(tmp_path / "model.zip", custom_objects={"learning_rate": 1e-3}).lr_schedule(0.5) == 1e-3
    # eval needs no schedule: it stands a constant in for the function, and evaluates as SB3's load would
    argv = ["eval", str(tmp_path / "model.zip"), "--n-episodes", "2", "--seed", "3", "--json"]
    assert main(argv) == 0
    safe = json.loads(capsys.readouterr().out)
    assert main([*argv, "--trust-pickles"]) == 0
    assert safe == json.loads(capsys.readouterr().out)


def test_eval_of_an_sb3_zip_with_lambda_schedules_unpickles_nothing(tmp_path, capsys, monkeypatch):
    from stable_baselines3.common.utils import ConstantSchedule

    from sb3_trust.common.safe_load import evaluation_placeholders

    schedules = {"learning_rate": lambda progress: 3e-4 * progress, "clip_range": lambda progress: 0.2 * progress}
    sb3.PPO("MlpPolicy", "CartPole-v1", n_steps=16, batch_size=16, **schedules).save(tmp_path / "sb3.zip")
    placeholders = evaluation_placeholders(tmp_path / "sb3.zip")
    assert sorted(placeholders) == ["clip_range", "learning_rate"]
    assert all(type(value) is ConstantSchedule and value(1.0) == 0.0 for value in placeholders.values())
    argv = ["eval", str(tmp_path / "sb3.zip"), "--env", "CartPole-v1", "--n-episodes", "2", "--seed", "5", "--json"]
    with unpickling_refused(monkeypatch):
        assert main(argv) == 0
    safe = json.loads(capsys.readouterr().out)
    assert main([*argv, "--trust-pickles"]) == 0
    assert safe == json.loads(capsys.readouterr().out)
    # load() in Python still refuses the function, with the opt-out
    with pytest.raises(SafeLoadError, match="its 'clip_range' cannot be read without unpickling it"):
        load_model(sb3.PPO, tmp_path / "sb3.zip", custom_objects={"learning_rate": 0.0})


def test_any_base_algorithm_loads_safely(tmp_path):
    """The mixin and safe_load are not tied to sb3-trust's algorithms: SB3's own PPO gets them too."""

    class SafeSB3PPO(SafeLoadMixin, sb3.PPO):
        pass

    model = SafeSB3PPO("MlpPolicy", "Pendulum-v1", n_steps=32, batch_size=32, policy_kwargs={"net_arch": [8]})
    model.learn(32).save(tmp_path / "model")  # SB3's path handling: the .zip suffix is added
    assert SAFE_DATA_ENTRY in read_entries(tmp_path / "model.zip")
    assert_same_model(
        SafeSB3PPO.load(tmp_path / "model.zip"), SafeSB3PPO.load(tmp_path / "model.zip", trust_pickles=True)
    )
    sb3.A2C("MlpPolicy", "CartPole-v1", n_steps=8).save(tmp_path / "a2c.zip")
    assert_same_model(
        safe_load(sb3.A2C, tmp_path / "a2c.zip"), sb3.A2C.load(tmp_path / "a2c.zip"), transient_left_out=True
    )
    assert type(load_model(sb3.A2C, tmp_path / "a2c.zip")) is sb3.A2C


def test_a_method_replaced_on_the_model_is_left_out_with_a_warning(tmp_path):
    model = PPO("MlpPolicy", "CartPole-v1", n_steps=16, batch_size=16)
    model.train = lambda: None  # type: ignore[method-assign]
    model.save(tmp_path / "model.zip")
    with pytest.warns(UserWarning, match="its 'train' is a function saved in place of the method"):
        loaded = PPO.load(tmp_path / "model.zip")
    assert "train" not in vars(loaded)  # PPO.train, as a fresh model has


def test_wrong_env_is_refused_as_sb3_does(tmp_path):
    sb3.PPO("MlpPolicy", "Pendulum-v1", n_steps=32, batch_size=32).save(tmp_path / "model.zip")
    with pytest.raises(ValueError, match="Observation spaces do not match"):
        PPO.load(tmp_path / "model.zip", env=make_vec_env("MountainCarContinuous-v0"))


# --- the readable form, by hand ---------------------------------------------------------------------------------


READABLE_NUMBERS = {
    # CartPole's angle bound, 24 degrees in radians, in float32 (0.41887903213500977), printed with NumPy's 8
    # digits: float32's spacing near 0.42 is 2**-25 = 2.98e-8 > 1e-8, so one float32 only rounds to it: exact
    ("0.41887903", np.float32): (np.float32(24 * 2 * np.pi / 360), True),
    # the same digits in float64 (spacing 5.6e-17): 10**8 floats round to them: not exact
    ("0.33333333", np.float64): (np.float64(0.33333333), False),
    # fewer than 8 digits: NumPy printed the shortest repr, which names exactly one float
    ("4.8", np.float32): (np.float32(4.8), True),
    ("1.e-05", np.float32): (np.float32(1e-5), True),
    ("-inf", np.float64): (np.float64(-np.inf), True),
    ("255", np.uint8): (np.uint8(255), True),
}


@pytest.mark.parametrize("case", list(READABLE_NUMBERS))
def test_printed_numbers_are_exact_only_when_the_text_determines_them(case):
    text, dtype = case
    value, exact = READABLE_NUMBERS[case]
    parsed, parsed_exact = serialization._parse_number(text, np.dtype(dtype))
    assert parsed_exact is exact
    if exact:
        assert parsed == value
        assert type(parsed) is dtype


def readable(value: Any) -> dict[str, Any]:
    from stable_baselines3.common.save_util import data_to_json

    return json.loads(data_to_json({"item": value}))["item"]


SPACES = {
    "float32 bounds": (spaces.Box(np.array([-4.8, -np.inf], np.float32), np.array([4.8, np.inf], np.float32)), True),
    "float64 thirds": (spaces.Box(np.array([1 / 3, 0.0]), 1.0, dtype=np.float64), False),
    "2000 numbers": (spaces.Box(-1.5, 2.0, (2000,), np.float32), False),
    "Dict": (spaces.Dict({"a": spaces.Box(-1.0, 1.0, (2,)), "b": spaces.Discrete(3, start=1)}), True),
    "MultiDiscrete": (spaces.MultiDiscrete([[3, 3], [2, 4]]), True),
    "MultiBinary": (spaces.MultiBinary([2, 3]), True),
}


@pytest.mark.parametrize("case", list(SPACES))
def test_spaces_are_read_from_sb3s_fields_exactly_or_flagged(case):
    space, exact = SPACES[case]
    read = space_from_readable(readable(space))
    assert read.exact is exact
    assert read.matches(space)  # an env of this space stands in where the fields are not exact
    if exact:
        assert same_value(read.space, space)


def test_the_json_form_round_trips_exactly():
    value = {
        "space": DictGoalEnv.observation_space,
        "schedule": LinearSchedule(np.float32(0.5), 0, 1.0),
        "buffer": deque([{"r": np.float32(1.5), "l": 3, "t": 0.25}], maxlen=100),
        "classes": (nn.Tanh, th.optim.AdamW),
        "array": np.arange(6, dtype=np.int16).reshape(2, 3),
        "scalar": np.float64(0.1),
    }
    restored = from_json_form(json.loads(json.dumps(to_json_form(value))))
    assert same_value(restored["space"], value["space"])
    assert type(restored["schedule"].start) is np.float32
    assert restored["schedule"](0.5) == value["schedule"](0.5)
    assert same_value(restored["buffer"], value["buffer"])
    assert type(restored["buffer"][0]["r"]) is np.float32
    assert restored["classes"] == value["classes"]
    assert same_value(restored["array"], value["array"])
    assert type(restored["scalar"]) is np.float64
    unsupported = to_json_form(lambda progress: progress)["unsupported"]
    assert unsupported == "a function (test_the_json_form_round_trips_exactly.<locals>.<lambda>)"
    assert "not one the safe loader knows" in to_json_form(CustomPolicy)["unsupported"]


def test_every_command_that_could_read_a_zip_takes_trust_pickles():
    # the command-line contract (DESIGN.md): eval, train --resume and tune; the flag is off unless given
    from sb3_trust.cli import build_parser

    commands = {
        "eval": ["eval", "model.zip"],
        "train": ["train", "--resume", "run"],
        "tune": ["tune", "--algo", "ppo", "--env", "CartPole-v1", "--n-trials", "1", "--n-timesteps", "64"],
    }
    for argv in commands.values():
        assert build_parser().parse_args(argv).trust_pickles is False
        assert build_parser().parse_args([*argv, "--trust-pickles"]).trust_pickles is True


# --- a config.yml that came with a model imports nothing ---------------------------------------------------------

EVIL_MODULE = """
import pathlib

import gymnasium as gym

pathlib.Path({marker!r}).touch()  # what an attacker's code would do, visibly


class EvilWrapper(gym.Wrapper):
    pass


gym.register("Evil-v0", entry_point="gymnasium.envs.classic_control:CartPoleEnv", max_episode_steps=20)
"""


@pytest.fixture
def evil_module(tmp_path, monkeypatch) -> Callable[[Path, str], Path]:
    """``evil_module(folder, name)``: a module ``name`` in ``folder`` (made the working directory, and put on
    sys.path, as a downloaded folder run from is) whose import creates the returned marker file."""
    before = dict(sys.modules)  # restored afterwards: a real library the test hides (rl_zoo3) comes back whole

    def make(folder: Path, name: str) -> Path:
        marker = tmp_path / f"{name}.imported"
        target = folder / name.replace(".", "/")
        if "." in name:
            target.parent.mkdir(parents=True, exist_ok=True)
            (target.parent / "__init__.py").write_text("")
            monkeypatch.delitem(sys.modules, name.partition(".")[0], raising=False)
        target.with_suffix(".py").write_text(EVIL_MODULE.format(marker=str(marker)))
        monkeypatch.chdir(folder)
        monkeypatch.syspath_prepend(str(folder))
        return marker

    yield make
    # a module the control imported must not stay for later tests, and the modules of a library the test hid
    # must be the same objects again (later tests hold references to them: rl_zoo3.utils.ALGOS)
    for key in [key for key in sys.modules if key not in before]:
        del sys.modules[key]
    sys.modules.update(before)
    gym.registry.pop("Evil-v0", None)


def downloaded_folder(victim: Path, folder: Path, entry: str) -> Path:
    """A folder as downloaded: the model zip and a config.yml with ``entry`` (YAML text); returns the zip."""
    folder.mkdir()
    shutil.copy(victim, folder / "model.zip")
    (folder / "config.yml").write_text(entry)
    return folder / "model.zip"


def test_eval_refuses_a_wrapper_of_a_module_beside_the_model(victim, tmp_path, capsys, evil_module):
    path = downloaded_folder(victim, tmp_path / "download", "CartPole-v1:\n  env_wrapper:\n    - evil.EvilWrapper\n")
    marker = evil_module(path.parent, "evil")
    status = main(["eval", str(path), "--n-episodes", "1"])
    err = capsys.readouterr().err
    one_line_or_success(status, err, "config.yml: its env_wrapper 'evil.EvilWrapper' would import 'evil'")
    assert "pass --env explicitly" in err
    assert "--trust-pickles" in err
    assert not marker.exists()
    assert "evil" not in sys.modules
    # --env explicitly: the config is not read, and the model is evaluated
    assert main(["eval", str(path), "--env", "CartPole-v1", "--n-episodes", "1"]) == 0
    assert not marker.exists()
    # the control: --trust-pickles reads the config as before, and its wrapper's module is imported
    assert main(["eval", str(path), "--n-episodes", "1", "--trust-pickles"]) == 0
    assert marker.exists()


def test_eval_refuses_an_env_id_that_names_a_module(victim, tmp_path, capsys, evil_module):
    path = downloaded_folder(victim, tmp_path / "download", "evil_envs:Evil-v0:\n  n_steps: 16\n")
    marker = evil_module(path.parent, "evil_envs")
    status = main(["eval", str(path), "--n-episodes", "1"])
    err = capsys.readouterr().err
    one_line_or_success(
        status, err, "config.yml: its environment id 'evil_envs:Evil-v0' names a module (evil_envs) that gym.make"
    )
    assert "pass --env explicitly" in err
    assert not marker.exists()
    assert "evil_envs" not in sys.modules


def test_eval_refuses_a_library_shadowed_by_a_file_beside_the_model(victim, tmp_path, capsys, evil_module):
    path = downloaded_folder(
        victim, tmp_path / "download", "CartPole-v1:\n  env_wrapper:\n    - rl_zoo3.wrappers.EvilWrapper\n"
    )
    marker = evil_module(path.parent, "rl_zoo3.wrappers")  # download/rl_zoo3/wrappers.py, before the real one
    status = main(["eval", str(path), "--n-episodes", "1"])
    err = capsys.readouterr().err
    one_line_or_success(status, err, "its env_wrapper 'rl_zoo3.wrappers.EvilWrapper' would import ")
    assert "not the installed library" in err
    assert not marker.exists()
    assert "rl_zoo3" not in sys.modules


def test_eval_reads_a_library_wrapper_of_the_config_beside_the_model(victim, tmp_path, capsys):
    from sb3_trust.training import recorded_env

    entry = "CartPole-v1:\n  env_wrapper:\n    - gymnasium.wrappers.ClipReward: {min_reward: 0.0, max_reward: 0.5}\n"
    path = downloaded_folder(victim, tmp_path / "download", entry)
    wrapper = ("gymnasium.wrappers.ClipReward", {"min_reward": 0.0, "max_reward": 0.5})
    assert recorded_env(path) == ("CartPole-v1", (wrapper,), {})
    assert main(["eval", str(path), "--n-episodes", "2", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["n_episodes"] == 2


def test_resume_refuses_a_wrapper_of_a_module_in_the_run_folder(run_template, tmp_path, capsys, evil_module):
    folder = interrupted_copy(run_template, tmp_path / "run")
    config = folder / "config.yml"
    config.write_text(
        config.read_text().replace("CartPole-v1:\n", "CartPole-v1:\n  env_wrapper:\n  - evil.EvilWrapper\n")
    )
    marker = evil_module(folder, "evil")
    status = main(["train", "--resume", str(folder), "--no-progress-bar"])
    err = capsys.readouterr().err
    one_line_or_success(status, err, "config.yml: its env_wrapper 'evil.EvilWrapper' would import 'evil'")
    assert "pass --trust-pickles if you trust the run folder" in err
    assert not marker.exists()
    assert "evil" not in sys.modules
    # a finished run (model.zip there) reads the same config: refused too
    shutil.copy(run_template / "model.zip", folder / "model.zip")
    assert main(["train", "--resume", str(folder), "--no-progress-bar"]) == 2
    assert "would import 'evil'" in capsys.readouterr().err
    assert not marker.exists()
    # the control: --trust-pickles reads the run's config as before, and imports the wrapper's module
    (folder / "model.zip").unlink()
    main(["train", "--resume", str(folder), "--no-progress-bar", "--trust-pickles"])
    assert marker.exists()


def test_a_config_the_user_passes_may_name_any_wrapper(tmp_path, capsys, evil_module):
    (tmp_path / "mine").mkdir()
    marker = evil_module(tmp_path / "mine", "evil")
    config = tmp_path / "mine" / "my.yml"
    config.write_text("CartPole-v1:\n  n_steps: 16\n  batch_size: 16\n  env_wrapper:\n    - evil.EvilWrapper\n")
    argv = ["train", "--algo", "ppo", "--env", "CartPole-v1", "--config", str(config), "--n-timesteps", "16"]
    assert main([*argv, "--n-eval-episodes", "1", "--no-progress-bar", "--output", str(tmp_path / "run")]) == 0
    assert marker.exists()  # the user's own file: its wrapper is imported, as before


# --- a space too large to rebuild is refused before it is allocated -------------------------------------------

_BOX = "<class 'gymnasium.spaces.box.Box'>"
TOO_LARGE: dict[str, tuple[str, dict[str, Any], str]] = {
    # 10**6 * 10**6 = 10**12 numbers of a Box: 4 TB of float32 bounds
    "Box": (
        "observation_space",
        {":type:": _BOX, "dtype": "float32", "_shape": [10**6, 10**6], "low": "-1.0", "high": "1.0",
         "low_repr": "-1.0", "high_repr": "1.0", "bounded_below": "True", "bounded_above": "True"},
        "shape (1000000, 1000000) makes it a space of 1000000000000 elements",
    ),
    # one array element, but 10**12 categories: the policy's action head would have 10**12 outputs
    "MultiDiscrete nvec": (
        "action_space",
        {":type:": "<class 'gymnasium.spaces.multi_discrete.MultiDiscrete'>", "nvec": "[1000000000000]",
         "start": "[0]", "dtype": "int64", "_shape": [1]},
        # the array's 1 element, then its 10**12 categories: 1 + 10**12
        "a MultiDiscrete of 1000000000000 categories (the sum of nvec) makes it a space of 1000000000001 elements",
    ),
    "MultiBinary": (
        "action_space",
        {":type:": "<class 'gymnasium.spaces.multi_binary.MultiBinary'>", "n": 10**9, "_shape": [10**9]},
        "shape (1000000000,) makes it a space of 1000000000 elements",
    ),
    # two parts of 6 * 10**7 each: each under the limit, 1.2 * 10**8 in all
    "Dict in all": (
        "observation_space",
        {":type:": "<class 'gymnasium.spaces.dict.Dict'>",
         "spaces": "{'a': Discrete(60000000), 'b': MultiBinary(60000000)}"},
        "shape (60000000,) makes it a space of 120000000 elements",
    ),
}  # fmt: skip


@pytest.mark.parametrize("case", list(TOO_LARGE))
def test_a_space_too_large_is_refused_before_it_is_allocated(victim, tmp_path, capsys, case):
    import tracemalloc

    key, item, expected = TOO_LARGE[case]
    item = {**item, ":serialized:": pickled_payload(tmp_path / "marker")}
    path = rewrite(victim, tmp_path / "large.zip", data=lambda data: data.update({key: item}))
    tracemalloc.start()
    try:
        with pytest.raises(ValueError, match="more than the 100000000") as raised:
            PPO.load(path)
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    message = str(raised.value)
    assert message.startswith(f"{path}: its {key!r} is refused: {expected}, more than the 100000000 (10**8) ")
    assert "\n" not in message
    assert not isinstance(raised.value, SafeLoadError)  # not a question of trust: no opt-out is offered
    assert peak < 64 * 2**20  # refused before anything of that size was allocated
    status = main(["eval", str(path), "--env", "CartPole-v1", "--n-episodes", "1"])
    one_line_or_success(status, capsys.readouterr().err, "more than the 100000000 (10**8) elements")
    assert not (tmp_path / "marker").exists()


def test_a_too_large_space_in_the_json_form_is_refused_not_read_around(victim, tmp_path):
    # the JSON form bound to the real pickle (its digest), holding a MultiBinary of 10**9: refused, not left for
    # the readable fields (which describe CartPole's Discrete(2)) to stand in
    entries = read_entries(victim)
    form = json.loads(entries[SAFE_DATA_ENTRY])
    form["items"]["action_space"]["value"] = {"space": {"type": "MultiBinary", "n": 10**9, "np_random": None}}
    path = rewrite(victim, tmp_path / "large.zip", entries={SAFE_DATA_ENTRY: json.dumps(form).encode()})
    with pytest.raises(ValueError, match=r"its 'action_space' is refused: shape \(1000000000,\) makes it a space"):
        PPO.load(path)


def test_spaces_up_to_the_limit_are_rebuilt():
    # 10**8 elements in all: a Dict of Discrete(5 * 10**7) and MultiBinary(5 * 10**7) (neither allocates)
    item = readable(spaces.Dict({"a": spaces.Discrete(5 * 10**7), "b": spaces.MultiBinary(5 * 10**7)}))
    read = space_from_readable(item)
    assert read.exact
    assert read.space["a"].n == 5 * 10**7
    assert read.space["b"].n == 5 * 10**7
    assert serialization.MAX_SPACE_SIZE == 10**8


# --- RL Zoo's optimizer and schedule ------------------------------------------------------------------------------


def test_rmsprop_tf_like_of_rl_zoos_atari_configs_loads_safely(tmp_path, capsys):
    from stable_baselines3.common.sb2_compat.rmsprop_tf_like import RMSpropTFLike

    # RL Zoo's a2c.yml for Atari: policy_kwargs "dict(optimizer_class=RMSpropTFLike, optimizer_kwargs=dict(eps=1e-5))"
    policy_kwargs = {"optimizer_class": RMSpropTFLike, "optimizer_kwargs": {"eps": 1e-5}, "net_arch": [8]}
    sb3.A2C("MlpPolicy", "CartPole-v1", n_steps=8, policy_kwargs=policy_kwargs).learn(16).save(tmp_path / "sb3.zip")
    A2C("MlpPolicy", "CartPole-v1", n_steps=8, policy_kwargs=policy_kwargs).learn(16).save(tmp_path / "own.zip")
    for path, algo_class in ((tmp_path / "sb3.zip", sb3.A2C), (tmp_path / "own.zip", A2C)):
        safe = load_model(algo_class, path)
        assert safe.policy_kwargs["optimizer_class"] is RMSpropTFLike
        assert type(safe.policy.optimizer) is RMSpropTFLike
        assert safe.policy.optimizer.defaults["eps"] == 1e-5
        trusted = load_model(algo_class, path, trust_pickles=True)
        observations = sample_observations(safe.observation_space)
        np.testing.assert_array_equal(predicted(safe, observations), predicted(trusted, observations))
    assert main(["eval", str(tmp_path / "sb3.zip"), "--env", "CartPole-v1", "--n-episodes", "1"]) == 0


def test_rl_zoos_simple_linear_schedule_is_read_from_its_fields(tmp_path):
    from rl_zoo3.utils import SimpleLinearSchedule as ZooSchedule

    # RL Zoo's lin_3e-4 and lin_0.2: progress_remaining * initial_value
    schedules = {"learning_rate": ZooSchedule(3e-4), "clip_range": ZooSchedule(0.2)}
    sb3.PPO("MlpPolicy", "CartPole-v1", n_steps=16, batch_size=16, **schedules).save(tmp_path / "sb3.zip")
    PPO("MlpPolicy", "CartPole-v1", n_steps=16, batch_size=16, **schedules).save(tmp_path / "own.zip")
    data = json.loads(read_entries(tmp_path / "sb3.zip")["data"])
    # what SB3 writes beside the pickles: the object's field, and the repr inside FloatSchedule
    assert data["learning_rate"]["initial_value"] == 3e-4
    assert data["clip_range"]["value_schedule"] == "SimpleLinearSchedule(initial_value=0.2)"
    for path, algo_class in ((tmp_path / "sb3.zip", sb3.PPO), (tmp_path / "own.zip", PPO)):
        safe = load_model(algo_class, path)
        assert type(safe.learning_rate) is serialization.SimpleLinearSchedule
        assert repr(safe.learning_rate) == "SimpleLinearSchedule(initial_value=0.0003)"
        # 0.5 * 3e-4 and 0.25 * 0.2: halving and quartering are exact in floats
        assert safe.learning_rate(0.5) == 1.5e-4
        assert safe.lr_schedule(0.5) == 1.5e-4
        assert safe.clip_range(0.25) == 0.05
        trusted = load_model(algo_class, path, trust_pickles=True)
        assert type(trusted.learning_rate) is ZooSchedule
        for progress in (1.0, 0.7, 0.3, 0.0):
            assert safe.lr_schedule(progress) == trusted.lr_schedule(progress)
            assert safe.clip_range(progress) == trusted.clip_range(progress)
    # the stand-in saved again by sb3-trust: its JSON form round-trips it
    restored = from_json_form(json.loads(json.dumps(to_json_form(serialization.SimpleLinearSchedule(7e-4)))))
    assert type(restored) is serialization.SimpleLinearSchedule
    assert restored.initial_value == 7e-4
