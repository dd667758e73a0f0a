"""Unit tests of the benchmark scripts' helpers (scripts/ is not a package: imported by path). No training."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest
from gymnasium import spaces
from torch import nn

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "scripts"))

from _docs import MarkerError, require_markers, write_between_markers
from bench_mujoco import (
    CSV_FIELDS,
    BenchmarkError,
    EntrySummary,
    RunRecord,
    ZeroActions,
    _difference,
    check_header,
    evaluation_steps,
    listed_algos,
    read_header,
)
from confirm_verdict import candidate_trial, verdict_lines
from sb3_reference_run import sb3_arguments
from study_top import top_points


@pytest.mark.parametrize(
    ("rollout", "budget", "eval_freq", "expected"),
    [
        # rollouts start at 2048 k: the first start at or after 5000, 10000, 15000 evaluates; learn() ends with
        # the rollout that crosses 20000 (18432 + 2048), where the final evaluation is
        (2048, 20_000, 5_000, [0, 6_144, 10_240, 16_384, 20_480]),
        # the Fetch entries' 8 x 2048 rollouts at the benchmark's interval: 491,520 < 500,000 starts a last rollout
        # without evaluating (no multiple crossed), and the run ends at 507,904
        (
            16_384,
            500_000,
            50_000,
            [0, 65_536, 114_688, 163_840, 212_992, 262_144, 311_296, 360_448, 409_600, 458_752, 507_904],
        ),
        # a rollout longer than the interval: one evaluation per rollout start, the next due at the multiple after it
        (65_536, 200_000, 50_000, [0, 65_536, 131_072, 196_608, 262_144]),
        # a budget inside the first rollout: step 0 and the end only
        (2048, 2_000, 1_000, [0, 2_048]),
    ],
)
def test_evaluation_steps_follow_the_periodic_evaluation_rule(rollout, budget, eval_freq, expected):
    assert evaluation_steps(rollout, budget, eval_freq) == expected


def test_zero_actions_are_the_box_point_nearest_zero():
    fetch = ZeroActions(spaces.Box(-1.0, 1.0, (4,), np.float32))
    actions, state = fetch.predict({"observation": np.ones((3, 25)), "desired_goal": np.ones((3, 3))})
    assert state is None
    assert actions.dtype == np.float32
    np.testing.assert_array_equal(actions, np.zeros((3, 4)))
    shifted = ZeroActions(spaces.Box(np.array([0.5, -2.0], np.float32), np.array([1.0, -1.0], np.float32)))
    np.testing.assert_array_equal(shifted.predict(np.ones((1, 3)))[0], [[0.5, -1.0]])


def test_write_between_markers_replaces_only_the_block(tmp_path: Path):
    readme = tmp_path / "README.md"
    readme.write_text("# title\n\n<!-- t:start -->\nold\n<!-- t:end -->\n\nafter\n", encoding="utf-8")
    write_between_markers(readme, "t", "| a |\n|---|")
    assert readme.read_text(encoding="utf-8") == "# title\n\n<!-- t:start -->\n| a |\n|---|\n<!-- t:end -->\n\nafter\n"
    write_between_markers(readme, "t", "new")  # written again: the same block, replaced
    assert readme.read_text(encoding="utf-8").count("<!-- t:start -->") == 1
    assert "new\n<!-- t:end -->" in readme.read_text(encoding="utf-8")


def test_marker_errors_are_one_line_and_leave_the_file_alone(tmp_path: Path):
    stray = tmp_path / "stray.md"
    text = "<!-- t:end -->\n<!-- t:start -->\nkept\n<!-- t:end -->\n"  # an end marker before the block
    stray.write_text(text, encoding="utf-8")
    write_between_markers(stray, "t", "x")
    assert stray.read_text(encoding="utf-8") == "<!-- t:end -->\n<!-- t:start -->\nx\n<!-- t:end -->\n"
    cases = {
        tmp_path / "missing.md": "cannot read",
        tmp_path / "no_block.md": "has no <!-- t:start --> ... <!-- t:end --> block",
        tmp_path / "binary.md": "not UTF-8 text",
    }
    (tmp_path / "no_block.md").write_text("<!-- t:start --> without its end\n", encoding="utf-8")
    (tmp_path / "binary.md").write_bytes(b"\xff\xfe<!-- t:start -->")
    for path, message in cases.items():
        before = path.read_bytes() if path.exists() else None
        with pytest.raises(MarkerError, match=message) as error:
            require_markers(path, "t")
        assert "\n" not in str(error.value)
        with pytest.raises(MarkerError, match=message):
            write_between_markers(path, "t", "x")
        assert (path.read_bytes() if path.exists() else None) == before


def test_study_top_points_are_the_best_complete_sampled_trials(tmp_path: Path):
    """The two best complete trials, not the base (trial 0) even where it scores highest, nor a pruned trial above
    them; each as the values the tuner recorded, gamma for one_minus_gamma, unset dimensions (sde_sample_freq
    without use_sde) left out."""
    header = "number,value,params_n_steps,params_one_minus_gamma,params_sde_sample_freq,params_use_sde,"
    header += "user_attrs_base,user_attrs_gamma,user_attrs_n_steps,user_attrs_sde_sample_freq,user_attrs_use_sde,state"
    rows = [
        "0,4538.9,1024,0.01,,False,True,0.99,1024,,False,COMPLETE",  # the base: best, but not a sampled trial
        "1,438.2,4096,0.004,64,True,,0.996,4096,64,True,COMPLETE",
        "2,5000.0,512,0.02,,False,,0.98,512,,False,PRUNED",  # pruned: its value is an intermediate one
        "3,4520.1,2048,0.0057,,False,,0.9943,2048,,False,COMPLETE",
        "4,,256,0.1,,False,,0.9,256,,False,FAIL",
    ]
    path = tmp_path / "trials.csv"
    path.write_text("\n".join([header, *rows]) + "\n", encoding="utf-8")
    assert top_points(path, 2) == [
        "n_steps=2048,gamma=0.9943,use_sde=False",
        "n_steps=4096,gamma=0.996,sde_sample_freq=64,use_sde=True",
    ]
    assert top_points(path, 5) == top_points(path, 2)  # only two sampled trials completed


def _confirmation(*finals: list[float], seeds: list[list[int]] | None = None) -> list[dict[str, object]]:
    same = [[1000, 1001, 1002]] * len(finals)
    return [
        {"number": n, "label": str(n), "base": n == 0, "seeds": (seeds or same)[n], "finals": values}
        for n, values in enumerate(finals)
    ]


def test_confirm_verdict_keeps_the_base_unless_a_paired_interval_lies_above_0():
    """Trial 1 beats the base on every seed (+100, +200, +300: each resample's mean is at least +100): it is the
    entry. Trial 2 has the higher mean (+700) but loses one seed (-100, +200, +2000: a resample of three -100s
    has mean -100), so its interval contains 0 and it is passed over even though its mean is the highest."""
    trials = _confirmation([1000.0, 2000.0, 3000.0], [1100.0, 2200.0, 3300.0], [900.0, 2200.0, 5000.0])
    lines, chosen = verdict_lines(trials)
    assert chosen == "1"
    assert "1 | 2200.0 | +200.0 | [+100.0, +300.0]" in lines
    assert lines[-1] == "entry: trial 1"
    # no point clears the base: the base is the entry
    lines, chosen = verdict_lines(_confirmation([1000.0, 2000.0, 3000.0], [900.0, 2200.0, 5000.0]))
    assert (chosen, lines[-1]) == ("0", "entry: trial 0 (the base: no sampled point's interval lies above 0)")
    # trials of different seeds (confirmations before --same-seeds): unpaired, no verdict
    seeds = [[1000, 1001, 1002], [1003, 1004, 1005]]
    lines, chosen = verdict_lines(_confirmation([1000.0, 2000.0, 3000.0], [1100.0, 2200.0, 3300.0], seeds=seeds))
    assert chosen is None
    assert "1 | 2200.0 | +200.0 | n/a" in lines


def test_confirm_verdict_sets_another_studys_base_beside_the_sampled_points(tmp_path):
    """``--candidate``: the base trial of a one-trial study on the same seeds joins as a sampled point under the same
    rule. Its finals 1100, 2200, 3300 against the base's 1000, 2000, 3000: differences +100, +200, +300, interval
    [+100, +300] above 0, so it is the entry, named by its folder; the study's own point (900, 2200, 5000: one seed
    lost) is passed over."""
    header = "number,value,user_attrs_base,user_attrs_seeds,user_attrs_final_returns,state"
    folder = tmp_path / "ppo-Hopper-v5-1m-preset"
    folder.mkdir()
    (folder / "trials.csv").write_text(
        header + '\n0,3300.0,True,"[1000, 1001, 1002]","{""Hopper-v5"": [1100.0, 2200.0, 3300.0]}",COMPLETE\n',
        encoding="utf-8",
    )
    candidate = candidate_trial(folder)
    assert (candidate["label"], candidate["base"], candidate["finals"]) == (
        "ppo-Hopper-v5-1m-preset trial 0",
        False,
        [1100.0, 2200.0, 3300.0],
    )
    lines, chosen = verdict_lines([*_confirmation([1000.0, 2000.0, 3000.0], [900.0, 2200.0, 5000.0]), candidate])
    assert chosen == "ppo-Hopper-v5-1m-preset trial 0"
    assert "ppo-Hopper-v5-1m-preset trial 0 | 2200.0 | +200.0 | [+100.0, +300.0]" in lines
    assert lines[-1] == "entry: ppo-Hopper-v5-1m-preset trial 0"
    # a study whose base did not complete has no candidate to give
    (folder / "trials.csv").write_text(header + "\n0,,True,,,FAIL\n", encoding="utf-8")
    with pytest.raises(ValueError, match="no complete base trial"):
        candidate_trial(folder)


def _summary(entry: str, config: str, finals: list[float]) -> EntrySummary:
    runs = {
        seed: RunRecord(
            ("trpo", "Walker2d-v5", entry, seed), [{"final": 1, "mean_return": value, "config": config}], False
        )
        for seed, value in enumerate(finals)
    }
    return EntrySummary("trpo", "Walker2d-v5", entry, list(runs), runs, resamples=200)


def test_difference_names_an_entry_that_is_rl_zoos_configuration():
    """sb3-trust - rl-zoo on the same seeds: finals 4700, 3800 against 4600, 3800 differ by +100 and 0 (mean +50,
    every resample's mean within [0, 100]: contains 0); the same finals under one configuration hash are RL Zoo's
    configuration run again, and the verdict says so."""
    reference = _summary("rl-zoo", "aaa", [4600.0, 3800.0])
    interval, judged = _difference(_summary("sb3-trust", "bbb", [4700.0, 3800.0]), reference)
    assert interval == "50.0 [0.000, 100.0]"
    assert judged == "at least as good (contains 0)"
    interval, judged = _difference(_summary("sb3-trust", "aaa", [4600.0, 3800.0]), reference)
    assert interval == "0.000 [0.000, 0.000]"
    assert judged == "at least as good (contains 0); the entry is RL Zoo's configuration"


@pytest.mark.parametrize("missing", [2, 1])
def test_an_older_benchmark_csv_is_upgraded_in_place_with_the_new_columns_empty(tmp_path: Path, missing: int):
    """A CSV written before the machine-speed column (2 columns fewer) or before the CPU column (1 fewer) gets
    the current header; its rows keep their values and leave the new columns empty. Other columns are refused."""
    old = CSV_FIELDS[:-missing]
    path = tmp_path / "benchmark.csv"
    row = [str(i) for i in range(len(old))]
    path.write_text(",".join(old) + "\n" + ",".join(row) + "\n")
    check_header(path)
    assert read_header(path) == CSV_FIELDS
    assert path.read_text().splitlines()[1] == ",".join(row + [""] * missing)
    path.write_text("env,algo,something\n")
    with pytest.raises(BenchmarkError, match="has other columns"):
        check_header(path)


def test_a_manipulation_env_lists_only_the_algorithms_with_runs():
    """MuJoCo envs list TRPO and PPO whatever ran (the goal compares both); a manipulation env with PPO runs only
    lists PPO; one with no runs yet lists both, as pending."""
    record = RunRecord(("ppo", "FetchReach-v4", "sb3-trust", 0), [], running=False)
    records = {record.key: record}
    assert listed_algos("Walker2d-v5", records) == ["trpo", "ppo"]
    assert listed_algos("FetchReach-v4", records) == ["ppo"]
    assert listed_algos("FetchPush-v4", records) == ["trpo", "ppo"]


def test_sb3_reference_run_passes_sb3_equivalents_and_refuses_the_rest():
    # a study's base.yml as the benchmark writes it: sb3-trust-only keys at SB3's behaviour are dropped, the
    # entry's own keys go to SB3's PPO, policy_kwargs are parsed (nn.ReLU is a class); a per-rollout advantage
    # normalization has no SB3 equivalent
    entry = {
        "learning_rate": 9.8e-5, "n_steps": 512, "normalize_advantage": "minibatch", "desired_kl": None,
        "critic_learning_rate": None, "normalize": True, "n_envs": 1, "policy": "MlpPolicy", "n_timesteps": 1e6,
        "policy_kwargs": "dict(activation_fn=nn.ReLU, net_arch=dict(pi=[256, 256], vf=[256, 256]))",
    }  # fmt: skip
    arguments = sb3_arguments(entry)
    assert arguments == {
        "learning_rate": 9.8e-5,
        "n_steps": 512,
        "policy_kwargs": {
            "activation_fn": nn.ReLU,
            "net_arch": {"pi": [256, 256], "vf": [256, 256]},
        },
    }
    with pytest.raises(ValueError, match="normalize_advantage='rollout' has no SB3 equivalent"):
        sb3_arguments({**entry, "normalize_advantage": "rollout"})
