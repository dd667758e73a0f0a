"""``TRPO.load`` / ``PPO.load`` / ``A2C.load`` and ``sb3-trust eval`` on files that are not loadable models: one
clear line (``FileNotFoundError`` or ``ValueError`` in Python, exit status 2 on the command line), never a
traceback from inside zipfile, torch or SB3. Every bad file is made from a real model zip."""

from __future__ import annotations

import argparse
import base64
import io
import json
import zipfile
from collections.abc import Callable, Mapping
from pathlib import Path

import pytest
import torch as th
from stable_baselines3 import DQN
from stable_baselines3 import PPO as SB3PPO

from sb3_trust import A2C, PPO, TRPO
from sb3_trust.cli import main
from sb3_trust.common.safe_load import SafeLoadError

# a pickle (protocol 0) of a class in a module that does not exist: what a zip of a renamed policy holds
MISSING_CLASS_PICKLE = b"csb3_trust_old.policies\nActorCriticPolicy\np0\n."


def rewrite(source: Path, target: Path, changes: Mapping[str, bytes | None]) -> Path:
    """A copy of the zip ``source`` with the entries of ``changes`` replaced (``None``: removed)."""
    with zipfile.ZipFile(source) as original, zipfile.ZipFile(target, "w") as copy:
        for info in original.infolist():
            if info.filename not in changes:
                copy.writestr(info, original.read(info.filename))
        for name, content in changes.items():
            if content is not None:
                copy.writestr(name, content)
    return target


def with_data(source: Path, target: Path, change: Callable[[dict], None]) -> Path:
    with zipfile.ZipFile(source) as archive:
        data = json.loads(archive.read("data"))
    change(data)
    return rewrite(source, target, {"data": json.dumps(data).encode()})


def flip_byte_inside(source: Path, target: Path, entry: str) -> Path:
    """A copy with one byte flipped in the middle of ``entry``'s stored content (its checksum then fails)."""
    raw = bytearray(source.read_bytes())
    with zipfile.ZipFile(source) as archive:
        info = archive.getinfo(entry)
    # a local file header: 30 bytes, the name, the extra field (lengths at offsets 26 and 28)
    header = info.header_offset
    start = header + 30 + int.from_bytes(raw[header + 26 : header + 28], "little")
    start += int.from_bytes(raw[header + 28 : header + 30], "little")
    raw[start + info.compress_size // 2] ^= 0xFF
    target.write_bytes(bytes(raw))
    return target


@pytest.fixture(scope="module")
def zips(tmp_path_factory) -> dict[str, Path]:
    """Good zips of each kind, and every bad file made from them."""
    folder = tmp_path_factory.mktemp("zips")
    ppo = folder / "ppo.zip"
    PPO("MlpPolicy", "CartPole-v1", n_steps=16, batch_size=16, policy_kwargs={"net_arch": [8]}).save(ppo)
    TRPO("MlpPolicy", "CartPole-v1", n_steps=16, batch_size=16, policy_kwargs={"net_arch": [8]}).save(
        folder / "trpo.zip"
    )
    SB3PPO("MlpPolicy", "CartPole-v1", n_steps=16, batch_size=16, policy_kwargs={"net_arch": [8]}).save(
        folder / "sb3_ppo.zip"
    )
    DQN("MlpPolicy", "CartPole-v1", buffer_size=100, policy_kwargs={"net_arch": [8]}).save(folder / "dqn.zip")
    wider = folder / "wider.zip"
    PPO("MlpPolicy", "CartPole-v1", n_steps=16, batch_size=16, policy_kwargs={"net_arch": [12]}).save(wider)
    raw = ppo.read_bytes()
    for name, length in [("half", len(raw) // 2), ("last_byte_missing", len(raw) - 1), ("header_only", 30)]:
        (folder / f"truncated_{name}.zip").write_bytes(raw[:length])
    (folder / "text.zip").write_text("CartPole-v1:\n  n_steps: 64\n")
    (folder / "empty.zip").write_bytes(b"")
    with zipfile.ZipFile(folder / "no_data.zip", "w") as archive:
        archive.writestr("notes.txt", "a zip, but no model")
    flip_byte_inside(ppo, folder / "bad_checksum.zip", "policy.pth")
    rewrite(ppo, folder / "sb3_1x.zip", {"_stable_baselines3_version": b"1.8.0"})
    rewrite(ppo, folder / "no_version.zip", {"_stable_baselines3_version": None})
    rewrite(ppo, folder / "data_not_json.zip", {"data": b"{'policy_class': <class>"})
    with_data(ppo, folder / "no_spaces.zip", lambda data: data.pop("observation_space"))
    with_data(ppo, folder / "junk_n_steps.zip", lambda data: data.update(n_steps="many"))
    with_data(ppo, folder / "junk_policy_kwargs.zip", lambda data: data.update(policy_kwargs=3))

    def renamed_policy(data: dict) -> None:
        data["policy_class"][":serialized:"] = base64.b64encode(MISSING_CLASS_PICKLE).decode()
        data["policy_class"]["__module__"] = "sb3_trust_old.policies"

    with_data(ppo, folder / "renamed_policy.zip", renamed_policy)

    def foreign_policy(data: dict) -> None:  # a class of a module that exists, outside the allowlist
        data["policy_class"][":serialized:"] = base64.b64encode(MISSING_CLASS_PICKLE).decode()
        data["policy_class"]["__module__"] = "os"

    with_data(ppo, folder / "foreign_policy.zip", foreign_policy)
    # the safe path's own entries: sb3-trust's JSON form, and tensor files holding an object
    rewrite(ppo, folder / "json_form_not_json.zip", {"sb3_trust_data.json": b"{'policy_class': <class>"})
    rewrite(ppo, folder / "json_form_format_99.zip", {"sb3_trust_data.json": b'{"format": 99, "items": {}}'})
    with_object = io.BytesIO()
    th.save({"weight": argparse.Namespace(a=1)}, with_object)  # an object: torch's weights-only reader refuses it
    rewrite(ppo, folder / "object_in_policy.zip", {"policy.pth": with_object.getvalue()})
    # the parameters of a 12-unit network under the description of an 8-unit one (a changed policy layout)
    with zipfile.ZipFile(wider) as archive:
        wider_parameters = {name: archive.read(name) for name in ("policy.pth", "policy.optimizer.pth")}
    rewrite(ppo, folder / "other_parameters.zip", wider_parameters)
    return {path.stem: path for path in folder.iterdir()}


# case: (zip, class loading it, exception, text of its one line); "{path}" is the file's path
CASES = {
    "missing file": ("absent", PPO, FileNotFoundError, "model file {path} does not exist"),
    "truncated to half": ("truncated_half", PPO, ValueError, "{path} is a truncated or damaged zip file"),
    "last byte missing": ("truncated_last_byte_missing", PPO, ValueError, "{path} is a truncated or damaged zip file"),
    "header only": ("truncated_header_only", TRPO, ValueError, "{path} is a truncated or damaged zip file"),
    "damaged entry": ("bad_checksum", PPO, ValueError, "{path} is damaged: its entry 'policy.pth' fails its checksum"),
    "not a zip": ("text", A2C, ValueError, "{path} is not a zip file (a model saved with model.save() is one)"),
    "empty file": ("empty", PPO, ValueError, "{path} is empty (a model saved with model.save() is a zip file)"),
    "zip without data": (
        "no_data",
        PPO,
        ValueError,
        "{path} is a zip file but not a Stable-Baselines3 model (no 'data' entry)",
    ),
    "our PPO by TRPO": ("ppo", TRPO, ValueError, "{path} holds a PPO model, not TRPO: load it with PPO.load"),
    "SB3's PPO by TRPO": ("sb3_ppo", TRPO, ValueError, "{path} holds a PPO model, not TRPO: load it with PPO.load"),
    "TRPO by A2C": ("trpo", A2C, ValueError, "{path} holds a TRPO model, not A2C: load it with TRPO.load"),
    "off-policy model": ("dqn", PPO, ValueError, "{path} holds no on-policy model (TRPO, PPO or A2C)"),
    "SB3 1.x": (
        "sb3_1x",
        PPO,
        ValueError,
        "{path} was saved by Stable-Baselines3 1.8.0; sb3-trust loads models of Stable-Baselines3 2.x",
    ),
    "no version": ("no_version", PPO, ValueError, "{path} was saved by Stable-Baselines3 1.2 or older"),
    "data not JSON": ("data_not_json", PPO, ValueError, "{path} is damaged: its 'data' entry is not JSON"),
    "data without spaces": (
        "no_spaces",
        PPO,
        ValueError,
        "{path} is damaged or from an incompatible version: its data lacks 'observation_space'",
    ),
    "a saved value of the wrong kind": (
        "junk_n_steps",
        PPO,
        ValueError,
        "{path} holds saved data that PPO cannot use ('str' object cannot be interpreted as an integer)",
    ),
    "saved policy_kwargs not a mapping": ("junk_policy_kwargs", PPO, ValueError, "{path} holds saved data that PPO"),
    "policy class gone": (
        "renamed_policy",
        PPO,
        ValueError,
        "{path} is from an incompatible version: its 'policy_class' (defined in sb3_trust_old.policies) cannot be "
        "loaded here (ModuleNotFoundError: No module named 'sb3_trust_old')",
    ),
    "policy class outside the allowlist": (
        "foreign_policy",
        PPO,
        SafeLoadError,  # a ValueError that says the file needs trusting
        "{path}: its 'policy_class' cannot be read without unpickling it: it is os.TrustActorCriticPolicy, which is "
        "not a class the safe loader knows; pass custom_objects={{'policy_class': ...}}, or, if you trust the file, "
        "load it with trust_pickles=True (--trust-pickles on the command line)",
    ),
    "JSON form not JSON": (
        "json_form_not_json",
        PPO,
        ValueError,
        "{path} is damaged: its 'sb3_trust_data.json' entry is not JSON",
    ),
    "JSON form of another format": (
        "json_form_format_99",
        PPO,
        ValueError,
        "{path}: its 'sb3_trust_data.json' entry is of format 99; this sb3-trust reads format 1",
    ),
    "an object in a tensor file": (
        "object_in_policy",
        PPO,
        ValueError,
        "{path}: its entry 'policy.pth' is not a file of tensors only (torch.load(weights_only=True) refused it: ",
    ),
    "parameters of another layout": (
        "other_parameters",
        PPO,
        ValueError,
        "{path} is from an incompatible version: its parameters do not fit PPO's policy (Error(s) in loading "
        "state_dict for ",
    ),
}


def zip_path(zips: dict[str, Path], name: str) -> Path:
    return zips.get(name, zips["ppo"].parent / f"{name}.zip")


@pytest.mark.parametrize("case", list(CASES))
def test_load_raises_one_clear_line(zips, case):
    name, algo_class, error, text = CASES[case]
    path = zip_path(zips, name)
    with pytest.raises(error) as raised:
        algo_class.load(path)
    message = str(raised.value)
    assert "\n" not in message
    assert message.startswith(text.format(path=path))
    assert type(raised.value) is error  # not a subclass from deep inside (zipfile.BadZipFile, KeyError...)


def test_good_zips_still_load(zips):
    # the checks let through what loaded before: our own zips, and SB3's PPO zip into our PPO
    assert PPO.load(zips["ppo"]).n_steps == 16
    assert TRPO.load(zips["trpo"]).n_steps == 16
    assert PPO.load(zips["sb3_ppo"]).n_steps == 16
    assert PPO.load(str(zips["ppo"])[: -len(".zip")]).n_steps == 16  # SB3 adds the missing suffix
    with zips["ppo"].open("rb") as file:
        assert PPO.load(file).n_steps == 16  # a file object
    with zips["text"].open("rb") as file, pytest.raises(ValueError, match=r"^the model file is not a zip file"):
        PPO.load(file)


# the command line: `eval` says the same in one line, with exit status 2
EVAL_CASES = {case: CASES[case] for case in CASES if case not in ("SB3's PPO by TRPO", "TRPO by A2C")}


@pytest.mark.parametrize("case", list(EVAL_CASES))
def test_eval_exits_2_with_one_line(zips, capsys, case):
    name, algo_class, _, text = EVAL_CASES[case]
    path = zip_path(zips, name)
    algo = {PPO: "ppo", TRPO: "trpo", A2C: "a2c"}[algo_class]
    assert main(["eval", str(path), "--env", "CartPole-v1", "--algo", algo, "--n-episodes", "1"]) == 2
    captured = capsys.readouterr()
    lines = captured.err.splitlines()
    assert len(lines) == 1, lines
    expected = text.format(path=path)
    if case == "our PPO by TRPO":  # eval names its own option
        expected = f"{path} holds a PPO model, not TRPO (--algo trpo)"
    assert lines[0].startswith(f"sb3-trust: error: {expected}")
    assert captured.out == ""


def test_first_line_is_the_one_helper_of_every_one_line_error():
    from sb3_trust import config
    from sb3_trust.common import messages, safe_load, serialization

    assert config.first_line is messages.first_line
    assert safe_load.first_line is messages.first_line
    assert serialization.first_line is messages.first_line
    assert messages.first_line(ValueError("  bad value\nsecond line")) == "bad value"
    assert messages.first_line(KeyError()) == "KeyError"
    # cut to 200 characters: 197 of the message and "..."
    assert messages.first_line(ValueError("x" * 250)) == "x" * 197 + "..."
    assert messages.first_line(ValueError("y" * 200)) == "y" * 200
