"""Which point of a MuJoCo confirmation study becomes the shipped entry.

A confirmation (``scripts/tune_mujoco.sh <algo>:<env>:1m-confirm``) trains its base, RL Zoo's hyperparameters
(trial 0), and the 1M-step study's best sampled points on the same seeds (``sb3-trust tune --same-seeds``). This
reads its ``trials.csv`` and prints, per sampled point, the mean of its per-seed final returns, and the mean of
its paired differences from the base with their 95% percentile bootstrap interval. The rule, fixed before the
paired confirmations ran: a sampled point replaces the base only if that interval lies above 0 (the best mean
among such points); otherwise the entry is the base. A confirmation whose trials trained different seeds (before
``--same-seeds``) is not paired: its differences are printed unpaired and no verdict is given.

A candidate that the 1M-step study could not sample (another network, another normalization of advantages: the
entry shipped before the study, say) is trained in a study of its own, one trial, its base, on the confirmation's
seeds; ``--candidate <its folder>`` sets that trial beside the sampled points, under the same rule.

    python scripts/confirm_verdict.py docs/studies/trpo-Ant-v5-1m-confirm
    python scripts/confirm_verdict.py docs/studies/ppo-Hopper-v5-1m-paired \\
        --candidate docs/studies/ppo-Hopper-v5-1m-preset
"""

from __future__ import annotations

import argparse
import csv
import json
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_learning import bootstrap_interval

RESAMPLES = 10_000


def read_trials(trials_csv: Path, label: str = "") -> list[dict[str, object]]:
    """Complete trials of ``trials_csv``: number, label (``label`` and the number: how the table names it), whether
    it is the base, seeds, and per-seed final returns (one env: the first env id's)."""
    with trials_csv.open(newline="", encoding="utf-8") as file:
        rows = [row for row in csv.DictReader(file) if row["state"] == "COMPLETE"]
    if rows and "user_attrs_final_returns" not in rows[0]:
        raise ValueError(f"{trials_csv}: its trials record no per-seed final returns (made before final_returns)")
    trials = []
    for row in rows:
        finals = json.loads(row["user_attrs_final_returns"])
        trials.append(
            {
                "number": int(row["number"]),
                "label": f"{label}{row['number']}",
                "base": row.get("user_attrs_base", "") == "True",
                "seeds": json.loads(row["user_attrs_seeds"]),
                "finals": [float(value) for value in next(iter(finals.values()))],
            }
        )
    return trials


def candidate_trial(study: Path) -> dict[str, object]:
    """The base trial of the one-trial study ``study`` (its folder), labelled ``<folder> trial 0``, as a candidate:
    not a base of the confirmation it joins."""
    base = next((trial for trial in read_trials(study / "trials.csv", f"{study.name} trial ") if trial["base"]), None)
    if base is None:
        raise ValueError(f"{study}: no complete base trial (trial 0)")
    return {**base, "base": False}


def verdict_lines(trials: list[dict[str, object]]) -> tuple[list[str], str | None]:
    """The table's lines and the chosen trial's label (``None``: not paired, or no base)."""
    base = next((trial for trial in trials if trial["base"]), None)
    if base is None:
        return ["no complete base trial (trial 0) yet"], None
    base_finals: list[float] = base["finals"]  # type: ignore[assignment]
    paired = all(trial["seeds"] == base["seeds"] for trial in trials)
    lines = [
        f"base (trial {base['label']}): mean {sum(base_finals) / len(base_finals):.1f} over seeds {base['seeds']}",
        "trial | mean | minus base, mean | 95% bootstrap interval" + (" (paired)" if paired else " (UNPAIRED)"),
    ]
    chosen, chosen_mean = str(base["label"]), None
    for trial in trials:
        if trial is base:
            continue
        finals: list[float] = trial["finals"]  # type: ignore[assignment]
        mean = sum(finals) / len(finals)
        if paired:
            differences = [a - b for a, b in zip(finals, base_finals, strict=True)]
            low, high = bootstrap_interval(differences, RESAMPLES)
            gap = sum(differences) / len(differences)
            if low > 0 and (chosen_mean is None or mean > chosen_mean):
                chosen, chosen_mean = str(trial["label"]), mean
            lines.append(f"{trial['label']} | {mean:.1f} | {gap:+.1f} | [{low:+.1f}, {high:+.1f}]")
        else:
            lines.append(f"{trial['label']} | {mean:.1f} | {mean - sum(base_finals) / len(base_finals):+.1f} | n/a")
    if not paired:
        lines.append("the trials trained different seeds: no paired verdict")
        return lines, None
    lines.append(
        f"entry: {'trial ' if chosen.isdigit() else ''}{chosen}"
        + (" (the base: no sampled point's interval lies above 0)" if chosen == base["label"] else "")
    )
    return lines, chosen


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("study", type=Path, help="the confirmation's output folder (holding trials.csv)")
    parser.add_argument(
        "--candidate",
        type=Path,
        action="append",
        default=[],
        metavar="FOLDER",
        help="a one-trial study on the same seeds whose base trial joins the sampled points (repeatable)",
    )
    args = parser.parse_args(argv)
    for path in [args.study / "trials.csv", *(folder / "trials.csv" for folder in args.candidate)]:
        if not path.is_file():
            print(
                f"confirm_verdict.py: {path} does not exist (sb3-trust tune writes it when a study ends)",
                file=sys.stderr,
            )
            return 2
    try:
        trials = read_trials(args.study / "trials.csv")
        trials += [candidate_trial(folder) for folder in args.candidate]
    except ValueError as error:
        print(f"confirm_verdict.py: {error}", file=sys.stderr)
        return 2
    lines, _ = verdict_lines(trials)
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    sys.exit(main())
