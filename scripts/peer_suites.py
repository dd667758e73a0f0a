"""Run SB3's and sb3-contrib's own tests of PPO, A2C and TRPO with sb3-trust's classes in their place.

sb3-trust's algorithms are meant to drop into code written for SB3: this script takes the test suites of the
installed stable-baselines3 and sb3-contrib releases (their source archives from the package registry, `pip
download --no-binary :all:`), makes ``stable_baselines3.PPO``, ``stable_baselines3.A2C`` and ``sb3_contrib.TRPO``
name sb3-trust's classes (a ``conftest.py`` beside the tests), and runs the tests that exercise those algorithms.
Every one must pass except the intended deviations listed below, each with its reason; a listed deviation that
passes is reported too, so the list stays true. Exit status 0 when the outcome is exactly that, 1 otherwise.

    python scripts/peer_suites.py                  # both suites (about 2 minutes on an idle 2-core machine)
    python scripts/peer_suites.py --suites sb3     # one of them
"""

from __future__ import annotations

import argparse
import importlib.metadata
import subprocess
import sys
import tarfile
import tempfile
import time
import xml.etree.ElementTree as ElementTree
from dataclasses import dataclass
from pathlib import Path


@dataclass(frozen=True)
class Suite:
    name: str
    distribution: str  # the package registry's name
    files: tuple[str, ...]  # test files, relative to the archive's tests/ folder (empty: all)
    select: str  # pytest -k expression


SUITES = {
    "sb3": Suite(
        "sb3",
        "stable-baselines3",
        (
            "test_run.py",
            "test_save_load.py",
            "test_dict_env.py",
            "test_spaces.py",
            "test_gae.py",
            "test_callbacks.py",
            "test_predict.py",
            "test_custom_policy.py",
            "test_sde.py",
            "test_deterministic.py",
            "test_train_eval_mode.py",
            "test_identity.py",
            "test_logger.py",
            "test_cnn.py",
        ),
        "ppo or a2c or PPO or A2C",
    ),
    "sb3-contrib": Suite("sb3-contrib", "sb3-contrib", (), "trpo or TRPO"),
}

# Tests that fail on purpose, with the reason. Each entry is one test; a new one needs its own reason.
DEVIATIONS: dict[str, str] = {
    "sb3/test_gae.py::test_infinite_horizon[True-A2C]": (
        "A2C's optimizer is the specification's Adam (lr 1e-3 by default, 1e-2 here), where SB3 uses RMSprop: the "
        "value of the start state reaches 47.3 of 50 in the test's 500 steps, not 50 +- 1 (with SB3's RMSprop in "
        "policy_kwargs it reaches 50.0, so the bootstrapping of time-limit truncations the test checks is right)"
    ),
    "sb3/test_save_load.py::test_save_load_backward_compatible[PPO]": (
        "loading is safe by default: the zip's learning_rate and clip_range are lambdas, which are code, and the "
        "safe loader refuses them with one line naming the entry and the opt-out; PPO.load(..., "
        "trust_pickles=True) loads them as SB3 does (tests/test_safe_load.py)"
    ),
    "sb3/test_identity.py::test_discrete[env2-A2C]": (
        "the test's MultiBinary identity task and its one seed are tuned to SB3's A2C defaults (RMSprop, separate "
        "64-64 Tanh networks, gradient clipping at 0.5); with the specification's (Adam, a shared 256-256 ReLU "
        "trunk, no clipping) seed 3 reaches 57.6 of the threshold 90. With SB3's defaults passed to sb3-trust's A2C "
        "it reaches SB3's own 94.5, 87.2 and 48.0 on seeds 3-5 exactly, so the difference is the defaults"
    ),
}

# What the conftest.py beside the copied tests does before any test module imports SB3's classes
SUBSTITUTION = '''\
"""Written by sb3-trust's scripts/peer_suites.py: SB3's and sb3-contrib's names for PPO, A2C and TRPO are
sb3-trust's classes in these tests."""
import sb3_contrib
import sb3_contrib.trpo
import stable_baselines3
import stable_baselines3.a2c
import stable_baselines3.ppo

import sb3_trust

stable_baselines3.PPO = stable_baselines3.ppo.PPO = sb3_trust.PPO
stable_baselines3.A2C = stable_baselines3.a2c.A2C = sb3_trust.A2C
sb3_contrib.TRPO = sb3_contrib.trpo.TRPO = sb3_trust.TRPO
'''


def source_archive(distribution: str, cache: Path) -> Path:
    """The installed release's source archive, downloaded from the package registry once into ``cache``."""
    version = importlib.metadata.version(distribution)
    prefix = distribution.replace("-", "_")
    found = sorted(cache.glob(f"{prefix}-{version}.tar.gz")) + sorted(cache.glob(f"{distribution}-{version}.tar.gz"))
    if found:
        return found[0]
    cache.mkdir(parents=True, exist_ok=True)
    command = [sys.executable, "-m", "pip", "download", "--quiet", "--no-deps", "--no-binary", ":all:"]
    subprocess.run([*command, f"{distribution}=={version}", "-d", str(cache)], check=True)
    found = sorted(cache.glob(f"{prefix}-{version}.tar.gz")) + sorted(cache.glob(f"{distribution}-{version}.tar.gz"))
    if not found:
        raise SystemExit(f"peer_suites: pip downloaded no source archive of {distribution}=={version} into {cache}")
    return found[0]


def extract_tests(archive: Path, target: Path) -> Path:
    """The archive's ``tests/`` folder, copied into ``target`` with the substitution's ``conftest.py``."""
    with tarfile.open(archive) as tar:
        members = [m for m in tar.getmembers() if m.isfile() and "/tests/" in m.name]
        for member in members:
            member.name = member.name.split("/tests/", 1)[1]
            tar.extract(member, target, filter="data")
    conftest = target / "conftest.py"
    existing = conftest.read_text() if conftest.exists() else ""
    conftest.write_text(SUBSTITUTION + "\n" + existing)
    return target


def outcomes(junit: Path, suite: str) -> dict[str, str]:
    """``{"suite/file.py::test[params]": "passed" | "failed" | "skipped"}`` from pytest's JUnit XML."""
    results = {}
    for case in ElementTree.parse(junit).getroot().iter("testcase"):
        module = case.get("classname", "").replace(".", "/")
        node = f"{suite}/{module}.py::{case.get('name')}"
        if case.find("failure") is not None or case.find("error") is not None:
            results[node] = "failed"
        elif case.find("skipped") is not None:
            results[node] = "skipped"
        else:
            results[node] = "passed"
    return results


def run_suite(suite: Suite, work: Path, cache: Path) -> tuple[dict[str, str], float]:
    tests = extract_tests(source_archive(suite.distribution, cache), work / suite.name)
    junit = work / f"{suite.name}.xml"
    command = [sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", "-k", suite.select]
    command += [f"--junitxml={junit}", "-o", "junit_family=xunit1", *suite.files]
    start = time.perf_counter()
    subprocess.run(command, cwd=tests, check=False)
    elapsed = time.perf_counter() - start
    if not junit.exists():
        raise SystemExit(f"peer_suites: pytest wrote no report for {suite.name} (see its output above)")
    return outcomes(junit, suite.name), elapsed


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--suites", nargs="+", choices=sorted(SUITES), default=sorted(SUITES))
    parser.add_argument(
        "--cache",
        type=Path,
        default=Path.home() / ".cache" / "sb3-trust" / "peer-suites",
        help="where the source archives are kept between runs",
    )
    args = parser.parse_args(argv)

    results: dict[str, str] = {}
    rows = []
    with tempfile.TemporaryDirectory(prefix="peer-suites-") as folder:
        for name in args.suites:
            suite = SUITES[name]
            found, elapsed = run_suite(suite, Path(folder), args.cache)
            results.update(found)
            counts = {kind: sum(1 for v in found.values() if v == kind) for kind in ("passed", "failed", "skipped")}
            version = importlib.metadata.version(suite.distribution)
            rows.append((f"{suite.distribution} {version}", counts, elapsed))

    failed = {node for node, outcome in results.items() if outcome == "failed"}
    listed = {node for node in DEVIATIONS if node.split("/", 1)[0] in args.suites}
    unexpected = sorted(failed - listed)
    stale = sorted(node for node in listed if results.get(node) != "failed")

    print("\nsuite | passed | failed (of them listed deviations) | skipped | seconds")
    for label, counts, elapsed in rows:
        name = next(s.name for s in SUITES.values() if label.startswith(s.distribution))
        deviations = sum(1 for node in listed if node.startswith(name + "/") and results.get(node) == "failed")
        print(f"{label} | {counts['passed']} | {counts['failed']} ({deviations}) | {counts['skipped']} | {elapsed:.0f}")
    for node in sorted(failed & listed):
        print(f"deviation (intended): {node}: {DEVIATIONS[node]}")
    for node in unexpected:
        print(f"FAILED, not a listed deviation: {node}")
    for node in stale:
        print(f"listed as a deviation but {results.get(node, 'not run')}: {node} (remove it from DEVIATIONS)")
    return 1 if unexpected or stale else 0


if __name__ == "__main__":
    sys.exit(main())
