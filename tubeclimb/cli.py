"""The ``tubeclimb`` command.

``tubeclimb train --agent md3qn --env square_patch --seed 0 [--timesteps T] [--set k=v ...]``
``tubeclimb train --resume runs/md3qn/square_patch_0 [--timesteps T]``
``tubeclimb evaluate runs/md3qn/square_patch_0 [--episodes N] [--model best|final|last]``

A mistake in the input (unknown agent or key, bad value, missing run folder) prints one line
to stderr and exits with status 2, without a traceback.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from tubeclimb.config.base import ConfigError


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of every subcommand."""
    parser = argparse.ArgumentParser(
        prog="tubeclimb", description="Train and evaluate gait planners on tube-sheet tasks."
    )
    commands = parser.add_subparsers(dest="command", required=True)

    train = commands.add_parser("train", help="train an agent; writes runs/<agent>/<env>_<seed>/")
    train.add_argument("--agent", default="md3qn", help="agents/<name>.yaml or a path (md3qn)")
    train.add_argument("--env", default="square_patch", help="task name, task YAML or gym id")
    train.add_argument("--seed", type=int, default=0, help="random seed; also names the run")
    train.add_argument("--timesteps", type=int, help="training budget (env steps), overrides")
    train.add_argument(
        "--set", action="append", default=[], metavar="KEY=VALUE", help="override a config key"
    )
    train.add_argument("--resume", type=Path, metavar="RUN_DIR", help="continue a run folder")
    train.add_argument("--overwrite", action="store_true", help="reuse an existing run folder")
    train.add_argument("--no-progress", action="store_true", help="no progress bar")
    train.add_argument("-v", "--verbose", action="count", default=0, help="SB3 verbosity")

    evaluate = commands.add_parser("evaluate", help="metric table of a run on fixed episodes")
    evaluate.add_argument("run_dir", type=Path, metavar="RUN_DIR")
    evaluate.add_argument("--episodes", type=int, help="number of fixed cases (default: all)")
    evaluate.add_argument("--model", default="best", choices=["best", "final", "last"])
    evaluate.add_argument("--env", help="evaluate on another task (same action count)")
    return parser


def main(argv: list[str] | None = None) -> int:
    """Entry point; returns the exit status (0 ok, 2 bad input, 130 interrupted)."""
    args = build_parser().parse_args(argv)
    try:
        if args.command == "train":
            return _train(args)
        return _evaluate(args)
    except ConfigError as exc:
        print(f"tubeclimb: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:  # outside training (which saves a checkpoint first)
        print("tubeclimb: interrupted", file=sys.stderr)
        return 130


def _train(args: argparse.Namespace) -> int:
    from tubeclimb.experiments.train import TrainingInterrupted, train

    if args.resume is not None and args.set:
        raise ConfigError("--set cannot change a run being resumed (its config.yml is fixed)")
    try:
        result = train(
            agent=args.agent,
            env=args.env,
            seed=args.seed,
            timesteps=args.timesteps,
            overrides=args.set,
            resume=args.resume,
            overwrite=args.overwrite,
            progress_bar=not args.no_progress,
            verbose=args.verbose,
        )
    except TrainingInterrupted as exc:
        print(f"tubeclimb: {exc}", file=sys.stderr)
        return 130
    print(f"trained {result.num_timesteps} steps; run folder: {result.run_dir}")
    return 0


def _evaluate(args: argparse.Namespace) -> int:
    from tubeclimb.experiments.evaluate import evaluate_run
    from tubeclimb.experiments.metrics import format_table

    result = evaluate_run(args.run_dir, episodes=args.episodes, which=args.model, env=args.env)
    title = (
        f"{args.run_dir} ({args.model} model) on {result.env_name}, {len(result.episodes)} episodes"
    )
    print(format_table(result.summary, title))
    print(f"saved {Path(args.run_dir) / 'evaluation.json'} and evaluation.csv")
    return 0


if __name__ == "__main__":
    sys.exit(main())
