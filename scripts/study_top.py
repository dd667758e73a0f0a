"""The best sampled trials of a finished study, as ``sb3-trust tune --enqueue`` points.

Reads the study's ``trials.csv`` (written by ``sb3-trust tune``) and prints one ``KEY=VALUE,...`` line per trial:
the ``--top`` complete trials of highest value, the base trial (trial 0, the config entry) left out, each with the
values its searched dimensions took (the user attributes the tuner records, ``gamma`` rather than the sampler's
``one_minus_gamma``). ``scripts/tune_mujoco.sh`` queues them into a confirmation study that trains each point, and
the base, on more seeds.

    python scripts/study_top.py docs/studies/trpo-Walker2d-v5-1m --top 2
"""

from __future__ import annotations

import argparse
import csv
import sys
from pathlib import Path

# the sampler's parameter names that are not the hyperparameter's own
RENAMED = {"one_minus_gamma": "gamma"}


def top_points(trials_csv: Path, top: int) -> list[str]:
    """``--enqueue`` strings of the ``top`` best complete trials of ``trials_csv``, the base trial excluded."""
    with trials_csv.open(newline="", encoding="utf-8") as file:
        rows = list(csv.DictReader(file))
    dimensions = (
        [RENAMED.get(name[len("params_") :], name[len("params_") :]) for name in rows[0] if name.startswith("params_")]
        if rows
        else []
    )
    sampled = [
        row for row in rows if row["state"] == "COMPLETE" and row.get("user_attrs_base", "") != "True" and row["value"]
    ]
    sampled.sort(key=lambda row: float(row["value"]), reverse=True)
    points = []
    for row in sampled[:top]:
        values = {name: row.get(f"user_attrs_{name}", "") for name in dimensions}
        points.append(",".join(f"{name}={value}" for name, value in values.items() if value != ""))
    return points


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("study", type=Path, help="the study's output folder (holding trials.csv)")
    parser.add_argument("--top", type=int, default=2, help="how many trials (default 2)")
    args = parser.parse_args(argv)
    path = args.study / "trials.csv"
    if not path.is_file():
        print(
            f"study_top.py: {path} does not exist (sb3-trust tune writes it when a study command ends)", file=sys.stderr
        )
        return 2
    for point in top_points(path, args.top):
        print(point)
    return 0


if __name__ == "__main__":
    sys.exit(main())
