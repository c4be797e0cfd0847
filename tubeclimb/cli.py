"""The ``tubeclimb`` command.

``tubeclimb train --agent md3qn --env square_patch --seed 0 [--timesteps T] [--set k=v ...]``
``tubeclimb train --resume runs/md3qn/square_patch_0 [--timesteps T]``
``tubeclimb evaluate runs/md3qn/square_patch_0 [--episodes N] [--model best|final|last]``
``tubeclimb evaluate --planner exact|greedy --env square_patch [--episodes N]``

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
    evaluate.add_argument("run_dir", type=Path, metavar="RUN_DIR", nargs="?",
                          help="run folder (not with --planner)")
    evaluate.add_argument("--planner", choices=["exact", "greedy"],
                          help="score a search planner instead of a run (needs --env)")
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
        print(format_table(result.summary, f"planner {args.planner} on {result.env_name}, "
                                           f"{len(result.episodes)} episodes"))
        if result.saved_as is not None:
            print(f"saved {result.saved_as} and {result.saved_as.with_suffix('.csv').name}")
        return 0
    if args.run_dir is None:
        raise ConfigError("evaluate needs RUN_DIR (or --planner exact|greedy --env TASK)")
    result = evaluate_run(args.run_dir, episodes=args.episodes, which=args.model, env=args.env)
    title = (
        f"{args.run_dir} ({args.model} model) on {result.env_name}, {len(result.episodes)} episodes"
    )
    print(format_table(result.summary, title))
    if result.saved_as is not None:
        print(f"saved {result.saved_as} and {result.saved_as.with_suffix('.csv').name}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
