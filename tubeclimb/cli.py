"""The ``tubeclimb`` command.

``tubeclimb train --agent md3qn --env square_patch --seed 0 [--timesteps T] [--set k=v ...]``
``tubeclimb train --resume runs/md3qn/square_patch_0 [--timesteps T]``
``tubeclimb evaluate runs/md3qn/square_patch_0 [--episodes N] [--model best|final|last]``
``tubeclimb validate PLAN.json [--png P] [--gif G] [--frames DIR]``: replay a plan in PyBullet
(exit 0 clean, 1 at the first violation, 2 for a malformed plan or a plate/robot mismatch)
``tubeclimb plan --plate PLATE.yaml [--plugging MAP.csv] --path PATH (--policy RUN_DIR |
--planner exact|greedy) [--fallback exact|none] [--leg-mm D] --out PLAN.json [--png P]
[--gif G]``: a validated plan of an inspection path with its turns (exit 1 with one line naming
the leg or corner when the path cannot be followed; nothing is written then)
``tubeclimb paths --plate PLATE --policy RUN_DIR --out DIR [--count 20] [--seed 0]
[--no-exact]``: random inspection paths planned by the learned policy (exact fallback) and the
exact planner (:mod:`tubeclimb.experiments.paths`)
``tubeclimb tune --agent maskable_ppo --env square_patch --trials N --timesteps T
[--study-dir DIR] [--seed S] [--write-doc docs/tuning.md]`` (:mod:`tubeclimb.experiments.tune`)
``tubeclimb evaluate --planner exact|greedy --env square_patch [--episodes N]``
``tubeclimb ablate studies/full.yaml [--workers N] [--backend local|ray] [--address ADDR]``
``tubeclimb report runs/studies/full [--markdown docs/results.md]``

A mistake in the input (unknown agent or key, bad value, missing run folder, a damaged model
or checkpoint, an environment the agent cannot use) prints one line to stderr and exits with
status 2, without a traceback. Training that fails once started (non-finite loss or weights,
an error in the environment) saves a checkpoint and exits with 1; Ctrl-C and SIGTERM save a
checkpoint and exit with 130 and 143.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import NoReturn

from tubeclimb.config.base import ConfigError
from tubeclimb.protocols import SEARCH_PLANNERS

#: What a new run uses when ``--agent``, ``--env`` or ``--seed`` is not given.
DEFAULTS = {"agent": "md3qn", "env": "square_patch", "seed": 0}


class _Parser(argparse.ArgumentParser):
    """argparse with its usage errors as the one line every other input error is."""

    def error(self, message: str) -> NoReturn:
        self.exit(2, f"{self.prog}: error: {message}\n")


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of every subcommand."""
    parser = _Parser(
        prog="tubeclimb", description="Train and evaluate gait planners on tube-sheet tasks."
    )
    commands = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)

    train = commands.add_parser("train", help="train an agent; writes runs/<agent>/<env>_<seed>/")
    # No argparse defaults: --resume must tell whether they were given (see DEFAULTS).
    train.add_argument("--agent", help="agents/<name>.yaml or a path (default: md3qn)")
    train.add_argument("--env", help="task name, task YAML or gym id (default: square_patch)")
    train.add_argument("--seed", type=int, help="random seed in [0, 2**32-1]; names the run (0)")
    train.add_argument("--timesteps", type=int, help="training budget (env steps), overrides")
    train.add_argument(
        "--set", action="append", default=[], metavar="KEY=VALUE", help="override a config key"
    )
    train.add_argument("--resume", type=Path, metavar="RUN_DIR", help="continue a run folder")
    train.add_argument("--overwrite", action="store_true", help="reuse an existing run folder")
    train.add_argument("--no-progress", action="store_true", help="no progress bar")
    train.add_argument("-v", "--verbose", action="count", default=0, help="SB3 verbosity")

    evaluate = commands.add_parser("evaluate", help="metric table of a run on fixed episodes")
    evaluate.add_argument(
        "run_dir", type=Path, metavar="RUN_DIR", nargs="?", help="run folder (not with --planner)"
    )
    evaluate.add_argument(
        "--planner",
        choices=SEARCH_PLANNERS,
        help="score a search planner instead of a run (needs --env)",
    )
    evaluate.add_argument("--episodes", type=int, help="number of fixed cases (default: all)")
    evaluate.add_argument("--model", default="best", choices=["best", "final", "last"])
    evaluate.add_argument("--env", help="evaluate on another task (same action count)")
    evaluate.add_argument(
        "--no-gap",
        action="store_true",
        help="skip the optimality gap (the exact optimum of each case: minutes the first time "
        "on a task, then cached under runs/cache/optima/)",
    )

    check = commands.add_parser("validate", help="replay a plan JSON in PyBullet and check it")
    check.add_argument("plan", type=Path, metavar="PLAN.json")
    check.add_argument("--png", type=Path, help="also draw the plan on the plate (PNG)")
    check.add_argument("--gif", type=Path, help="also write an animated top view (GIF)")
    check.add_argument(
        "--frames",
        type=Path,
        metavar="DIR",
        help="also render the PyBullet replay to DIR/frame_NNNN.png",
    )

    plan = commands.add_parser("plan", help="plan an inspection path (turns, legs, gait)")
    plan.add_argument("--plate", required=True, help="plate YAML or name (envs/plates/)")
    plan.add_argument("--plugging", help="plugging map CSV (row,column), replaces the plate's")
    plan.add_argument(
        "--path", required=True, help='waypoints: "x,y;x,y" (mm), "rc:row,col;row,col", or a file'
    )
    gait = plan.add_mutually_exclusive_group(required=True)
    gait.add_argument("--policy", help="trained run folder: the learned gait policy walks the legs")
    gait.add_argument("--planner", choices=SEARCH_PLANNERS, help="a search planner instead")
    plan.add_argument(
        "--fallback",
        choices=["exact", "none"],
        default="exact",
        help="with --policy: the exact planner takes over a leg the policy gives up (default)",
    )
    plan.add_argument(
        "--leg-mm",
        type=float,
        help="longest leg, mm (default: the policy's longest training distance; 150 for search)",
    )
    plan.add_argument("--out", required=True, type=Path, metavar="PLAN.json")
    plan.add_argument("--png", type=Path, help="also draw the plan on the plate (PNG)")
    plan.add_argument("--gif", type=Path, help="also write an animated top view (GIF)")
    paths = commands.add_parser(
        "paths", help="random inspection paths on a sheet: policy (+fallback) against exact"
    )
    paths.add_argument("--plate", required=True, help="plate YAML or name (envs/plates/)")
    paths.add_argument("--policy", required=True, type=Path, help="trained run folder")
    paths.add_argument("--out", required=True, type=Path, help="results folder (a rerun continues)")
    paths.add_argument("--count", type=int, default=20, help="number of paths (20)")
    paths.add_argument("--seed", type=int, default=0, help="seed of the drawn paths (0)")
    paths.add_argument("--no-exact", action="store_true", help="skip the exact planner alone")
    paths.add_argument(
        "--exact-count", type=int, help="the exact planner alone on the first N paths only"
    )
    paths.add_argument("--leg-mm", type=float, help="split length of the policy's legs, mm")
    tune = commands.add_parser("tune", help="resumable hyperparameter search (Optuna TPE)")
    tune.add_argument("--agent", required=True, help="agents/<name>.yaml with a search space")
    tune.add_argument("--env", default=DEFAULTS["env"], help="task (default: square_patch)")
    tune.add_argument(
        "--trials",
        type=int,
        required=True,
        help="finished trials wanted in the study (a rerun continues it)",
    )
    tune.add_argument("--timesteps", type=int, required=True, help="training budget per trial")
    tune.add_argument(
        "--study-dir", type=Path, help="study folder (default: $TUBECLIMB_RUNS/tune/<agent>_<env>)"
    )
    tune.add_argument("--seed", type=int, default=0, help="training seed of every trial (0)")
    tune.add_argument("--sampler-seed", type=int, default=0, help="TPE sampler seed (0)")
    tune.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="a config value of every trial (the search space's come after)",
    )
    tune.add_argument(
        "--write-doc",
        type=Path,
        metavar="MARKDOWN",
        help="also put the trials table into this document",
    )
    _add_study_commands(commands)
    return parser


def _add_study_commands(commands: argparse._SubParsersAction) -> None:
    """``ablate`` and ``report`` (:mod:`tubeclimb.experiments.study`, ``.report``)."""
    ablate = commands.add_parser("ablate", help="run a study: agents x tasks x seeds")
    ablate.add_argument("study", metavar="STUDY.yaml", help="studies/<name>.yaml or a path")
    ablate.add_argument("--out", type=Path, help="study folder (default: runs/studies/<name>)")
    ablate.add_argument("--workers", type=int, default=1, help="parallel runs (default 1)")
    ablate.add_argument("--backend", default="local", choices=["local", "ray"])
    ablate.add_argument("--address", help="Ray cluster address (default: a local Ray)")
    ablate.add_argument("--no-progress", action="store_true", help="no progress bar")
    report = commands.add_parser("report", help="tables and figures of a study folder")
    report.add_argument("study_dir", type=Path, metavar="STUDY_DIR")
    report.add_argument("--markdown", type=Path, help="page to write (figures beside it)")
    report.add_argument("--reps", type=int, default=2000, help="bootstrap resamples")


def main(argv: list[str] | None = None) -> int:
    """Entry point; returns the exit status (0 ok, 2 bad input, 130 interrupted)."""
    args = build_parser().parse_args(argv)
    try:
        if args.command == "train":
            return _train(args)
        if args.command == "validate":
            return _validate(args)
        if args.command == "plan":
            return _plan(args)
        if args.command == "tune":
            return _tune(args)
        if args.command == "ablate":
            return _ablate(args)
        if args.command == "report":
            return _report(args)
        if args.command == "paths":
            return _paths(args)
        return _evaluate(args)
    except ConfigError as exc:
        print(f"tubeclimb: error: {_one_line(str(exc))}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:  # outside training (which saves a checkpoint first)
        print("tubeclimb: interrupted", file=sys.stderr)
        return 130


def _one_line(text: str) -> str:
    return " ".join(text.split("\n"))


def _train(args: argparse.Namespace) -> int:
    from tubeclimb.experiments.train import TrainingFailed, TrainingInterrupted, train

    if args.resume is not None:
        given = [f"--{name}" for name in DEFAULTS if getattr(args, name) is not None]
        if args.set:
            given.append("--set")
        if given:
            raise ConfigError(
                f"{', '.join(given)} cannot change a run being resumed "
                f"(its config.yml is fixed; only --timesteps can raise the budget)"
            )
    settings = {name: getattr(args, name) for name in DEFAULTS}
    settings = {k: DEFAULTS[k] if v is None else v for k, v in settings.items()}
    try:
        result = train(
            agent=settings["agent"],
            env=settings["env"],
            seed=settings["seed"],
            timesteps=args.timesteps,
            overrides=args.set,
            resume=args.resume,
            overwrite=args.overwrite,
            progress_bar=not args.no_progress,
            verbose=args.verbose,
        )
    except TrainingInterrupted as exc:
        print(f"tubeclimb: {exc}", file=sys.stderr)
        return 128 + int(exc.signum)
    except TrainingFailed as exc:
        print(f"tubeclimb: error: {_one_line(str(exc))}", file=sys.stderr)
        return 1
    print(f"trained {result.num_timesteps} steps; run folder: {result.run_dir}")
    return 0


def _evaluate(args: argparse.Namespace) -> int:
    from tubeclimb.experiments.evaluate import evaluate_planner, evaluate_run
    from tubeclimb.experiments.metrics import format_table

    if args.planner is not None:
        if args.run_dir is not None or args.env is None:
            raise ConfigError("--planner takes --env TASK and no RUN_DIR")
        result = evaluate_planner(args.planner, args.env, episodes=args.episodes)
        print(
            format_table(
                result.summary,
                f"planner {args.planner} on {result.env_name}, {len(result.episodes)} episodes",
            )
        )
        if result.saved_as is not None:
            print(f"saved {result.saved_as} and {result.saved_as.with_suffix('.csv').name}")
        return 0
    if args.run_dir is None:
        raise ConfigError("evaluate needs RUN_DIR (or --planner exact|greedy --env TASK)")
    result = evaluate_run(
        args.run_dir,
        episodes=args.episodes,
        which=args.model,
        env=args.env,
        optimality=not args.no_gap,
    )
    title = (
        f"{args.run_dir} ({args.model} model) on {result.env_name}, {len(result.episodes)} episodes"
    )
    print(format_table(result.summary, title))
    if result.saved_as is not None:
        print(f"saved {result.saved_as} and {result.saved_as.with_suffix('.csv').name}")
    return 0


def _validate(args: argparse.Namespace) -> int:
    from tubeclimb.mission.cli import validate_command

    return validate_command(args.plan, png=args.png, gif=args.gif, frames=args.frames)


def _plan(args: argparse.Namespace) -> int:
    from tubeclimb.mission.cli import plan_command

    return plan_command(
        args.plate,
        args.path,
        args.out,
        plugging=args.plugging,
        policy=args.policy,
        planner=args.planner,
        fallback=args.fallback == "exact",
        leg_mm=args.leg_mm,
        png=args.png,
        gif=args.gif,
    )


def _tune(args: argparse.Namespace) -> int:
    from tubeclimb.experiments.tune import (
        best_trial,
        default_study_dir,
        trials_table,
        tune,
        write_doc_table,
    )

    study_dir = args.study_dir or default_study_dir(args.agent, args.env)
    records = tune(
        args.agent,
        args.env,
        args.trials,
        args.timesteps,
        study_dir,
        seed=args.seed,
        sampler_seed=args.sampler_seed,
        overrides=args.set,
    )
    print(trials_table(records))
    best = best_trial(records)
    print(f"best: trial {best['number']}: {best['params']}; study folder: {study_dir}")
    if args.write_doc is not None:
        write_doc_table(args.write_doc, records)
        print(f"wrote the trials table into {args.write_doc}")
    return 0


def _ablate(args: argparse.Namespace) -> int:
    from tubeclimb.experiments.study import run_study

    result = run_study(
        args.study,
        args.out,
        workers=args.workers,
        backend=args.backend,
        address=args.address,
        progress=not args.no_progress,
    )
    done = sum(1 for o in result.outcomes if o.status == "done")
    print(
        f"study folder: {result.folder}; {done} runs done, {len(result.skipped)} already "
        f"finished, {len(result.failed)} failed"
    )
    for outcome in result.failed:
        print(f"tubeclimb: failed: {outcome.label}: {outcome.error}", file=sys.stderr)
    if result.interrupted:
        print(
            "tubeclimb: study interrupted (checkpoints saved); run the same command again to "
            "resume it",
            file=sys.stderr,
        )
        return 130
    return 1 if result.failed else 0


def _report(args: argparse.Namespace) -> int:
    from tubeclimb.experiments.report import main_report

    if args.reps < 100:
        raise ConfigError(f"--reps {args.reps}: at least 100 bootstrap resamples")
    main_report(args.study_dir, args.markdown, args.reps)
    return 0


def _paths(args: argparse.Namespace) -> int:
    import torch as th

    from tubeclimb.experiments.paths import run_paths

    th.set_num_threads(1)
    if args.count < 1:
        raise ConfigError(f"--count {args.count}: at least 1 path")
    run_paths(
        args.plate,
        args.policy,
        args.out,
        args.count,
        args.seed,
        not args.no_exact,
        exact_count=args.exact_count,
        max_leg_mm=args.leg_mm,
    )
    print((args.out / "summary.md").read_text(encoding="utf-8"), end="")
    return 0


if __name__ == "__main__":
    sys.exit(main())
