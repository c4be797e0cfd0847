"""Run stable-baselines3's own DQN tests with MD3QN in DQN's place (``make sb3-suite``).

The test files come from SB3's sdist of the installed (pinned) version, downloaded once with
``pip download --no-deps --no-binary :all:`` and cached under ``$TUBECLIMB_RUNS/sb3_suite``;
nothing of them is copied into this repository. The DQN cases (``-k "DQN or dqn"``) of
:data:`TEST_FILES` run three times, with the plugin ``sb3_dropin`` choosing what ``DQN`` is:

1. ``dqn``: SB3's ``DQN``, the baseline: the cases that pass here at all;
2. ``md3qn``: MD3QN with every flag off and DQN's defaults: every baseline case must pass;
3. ``md3qn-dueling-double``: the same with the dueling head and double targets, on the
   baseline cases except :data:`NUMERIC_CASES` (those that compare numbers with DQN's).

Exit status 1 when a required case does not pass. Counts and times go to stdout and to
``summary.json`` beside the cache.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tarfile
import time
import xml.etree.ElementTree as ET
from pathlib import Path

import stable_baselines3

TEST_FILES = (
    "test_run",
    "test_save_load",
    "test_predict",
    "test_deterministic",
    "test_train_eval_mode",
    "test_callbacks",
    "test_tensorboard",
    "test_n_step_replay",
    "test_custom_policy",
    "test_cnn",
    "test_dict_env",
    "test_identity",
    "test_spaces",
)
SELECTION = "DQN or dqn"
MODES = ("dqn", "md3qn", "md3qn-dueling-double")

#: Baseline cases left out of the dueling + double run because they compare MD3QN's numbers
#: with DQN's (a dueling network has other parameters and other Q-values). None of the DQN
#: cases of these files does: each compares a model with itself (save/load, two runs of the
#: same seed) or with a learning threshold, so all of them run with dueling and double on.
NUMERIC_CASES: tuple[str, ...] = ()

PLUGIN_DIR = Path(__file__).resolve().parent


def fetch_tests(cache: Path, version: str) -> Path:
    """The sdist's ``tests/`` (and its ``pyproject.toml``, which holds the pytest settings),
    extracted once into ``cache``; the folder holding them."""
    root = cache / f"stable_baselines3-{version}-tests"
    if (root / "tests").is_dir():
        return root
    sdist = cache / "sdist" / f"stable_baselines3-{version}.tar.gz"
    if not sdist.exists():
        subprocess.run(
            [
                sys.executable,
                "-m",
                "pip",
                "download",
                "-q",
                "--no-deps",
                "--no-binary",
                ":all:",
                f"stable-baselines3=={version}",
                "-d",
                str(sdist.parent),
            ],
            check=True,
        )
    prefix = f"stable_baselines3-{version}/"
    partial = root.with_name(root.name + ".partial")
    with tarfile.open(sdist) as tar:
        members = [
            m
            for m in tar.getmembers()
            if m.isfile()
            and (m.name.startswith(prefix + "tests/") or m.name == prefix + "pyproject.toml")
        ]
        for member in members:
            member.name = member.name[len(prefix) :]
        tar.extractall(partial, members=members, filter="data")
    partial.rename(root)
    return root


def run_mode(
    root: Path, mode: str, cache: Path, deselect: list[str]
) -> tuple[dict[str, str], float]:
    """Outcome (passed / failed / skipped) of every selected case in one mode, and seconds."""
    report = cache / f"{mode}.xml"
    env = {
        **os.environ,
        "TUBECLIMB_SB3_DROPIN": mode,
        "OMP_NUM_THREADS": "1",
        "MKL_NUM_THREADS": "1",
        "PYTHONPATH": os.pathsep.join(
            filter(None, [str(PLUGIN_DIR), os.environ.get("PYTHONPATH")])
        ),
    }
    command = [
        sys.executable,
        "-m",
        "pytest",
        "-q",
        "-p",
        "no:cacheprovider",
        "-p",
        "sb3_dropin",
        "-k",
        SELECTION,
        f"--junitxml={report}",
        *(f"--deselect={case}" for case in deselect),
        *(f"tests/{name}.py" for name in TEST_FILES),
    ]
    start = time.perf_counter()
    subprocess.run(command, cwd=root, env=env, check=False)
    seconds = time.perf_counter() - start
    return parse_junit(report), seconds


def parse_junit(report: Path) -> dict[str, str]:
    """``{case id: outcome}`` from a JUnit XML report; ids name the drop-in ``DQN``."""
    outcomes = {}
    for case in ET.parse(report).getroot().iter("testcase"):
        module = case.get("classname", "").replace(".", "/")
        name = case.get("name", "").replace("DropInDQN", "DQN")
        outcome = "passed"
        for child in case:
            if child.tag in ("failure", "error"):
                outcome = "failed"
            elif child.tag == "skipped":
                outcome = "skipped"
        outcomes[f"{module}.py::{name}"] = outcome
    return outcomes


def counts(outcomes: dict[str, str]) -> dict[str, int]:
    return {k: sum(v == k for v in outcomes.values()) for k in ("passed", "failed", "skipped")}


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    default_cache = Path(os.environ.get("TUBECLIMB_RUNS", "runs")) / "sb3_suite"
    parser.add_argument("--cache", type=Path, default=default_cache)
    args = parser.parse_args()
    cache = args.cache.resolve()
    cache.mkdir(parents=True, exist_ok=True)
    version = stable_baselines3.__version__
    root = fetch_tests(cache, version)

    results: dict[str, dict[str, str]] = {}
    seconds: dict[str, float] = {}
    for mode in MODES:
        deselect = [case.replace("DQN", "DropInDQN") for case in NUMERIC_CASES]
        results[mode], seconds[mode] = run_mode(
            root, mode, cache, deselect if mode == "md3qn-dueling-double" else []
        )
    baseline = sorted(c for c, o in results["dqn"].items() if o == "passed")
    required = {
        "md3qn": baseline,
        "md3qn-dueling-double": [c for c in baseline if c not in NUMERIC_CASES],
    }
    missing = {
        mode: [c for c in cases if results[mode].get(c) != "passed"]
        for mode, cases in required.items()
    }

    print(f"\nstable-baselines3 {version}: DQN cases of {len(TEST_FILES)} test files")
    summary = {
        "version": version,
        "selection": SELECTION,
        "excluded": list(NUMERIC_CASES),
        "modes": {},
    }
    for mode in MODES:
        c = counts(results[mode])
        summary["modes"][mode] = {
            **c,
            "seconds": round(seconds[mode], 1),
            "required_not_passed": missing.get(mode, []),
        }
        print(
            f"  {mode:22s} {c['passed']:3d} passed {c['failed']:3d} failed "
            f"{c['skipped']:3d} skipped  {seconds[mode]:6.1f} s"
        )
    (cache / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
    failed = False
    for mode, cases in missing.items():
        for case in cases:
            failed = True
            print(
                f"FAIL {mode}: {case} passes with SB3's DQN, not here "
                f"({results[mode].get(case, 'not run')})"
            )
    if not baseline:
        print("FAIL: no case passed with SB3's DQN (broken setup?)")
        failed = True
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
