"""Rotated copies of a task, to measure how a policy trained at one heading does at another.

``python -m tubeclimb.env.heading_tasks TASK K OUT.yaml`` writes TASK turned by ``K`` quarter
turns (square patches only): the patch's rows and columns swap on odd ``K``, the base yaw is
``K * 90 deg``, and the evaluation cases are TASK's own fixed cases, each turned about the
patch so that every hole maps onto a hole (explicit ``evaluation.episodes`` with the start
holes). A policy trained on TASK, evaluated on the copy (``tubeclimb evaluate RUN --env
OUT.yaml``), then plays the same scenes seen from a turned base: by the lattice symmetry of
:mod:`tubeclimb.robot.headings` it should do exactly as well. ``K`` may also be a yaw in
degrees with ``--deg`` (then the plate and the cases are not turned: a heading that is not a
symmetry gets its own action set, see ``docs/headings.md``).
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from tubeclimb.config.plate import PatchOutlineConfig, PlateConfig
from tubeclimb.config.task import robot_path
from tubeclimb.env.gait_env import TubeClimbEnv
from tubeclimb.robot.headings import rotation_matrix_ij
from tubeclimb.robot.legs import LEGS


def turned_task(task: str, quarter_turns: int) -> dict[str, Any]:
    """The task ``task`` turned by ``quarter_turns`` x 90 deg, as a YAML-ready dict."""
    env = TubeClimbEnv(task)
    cfg = env.task
    plate_cfg = cfg.plate
    if (
        not isinstance(plate_cfg, PlateConfig)
        or plate_cfg.lattice.kind != "square"
        or not isinstance(plate_cfg.outline, PatchOutlineConfig)
    ):
        raise ValueError(f"{task}: only square patches given inline can be turned by 90 deg")
    k = int(quarter_turns) % 4
    rows, cols = plate_cfg.outline.rows, plate_cfg.outline.columns
    lat = env.lattice
    holes = env.world.plate.all_holes()
    lo = holes.min(axis=0)
    m = rotation_matrix_ij("square", k)
    turned = holes @ m.T
    shift = lo - turned.min(axis=0)  # back onto the same index range's origin
    r = np.array(
        [
            [math.cos(k * math.pi / 2), -math.sin(k * math.pi / 2)],
            [math.sin(k * math.pi / 2), math.cos(k * math.pi / 2)],
        ]
    )
    r = np.rint(r)  # exact for quarter turns
    t = lat.to_xy(shift)
    cases = []
    for spec in env.evaluation_episodes():
        feet = spec.feet_ij @ m.T + shift
        rc = lat.ij_to_rowcol(feet)
        cases.append(
            {
                "start": [float(v) for v in r @ np.asarray(spec.start_base) + t],
                "goal": [float(v) for v in r @ np.asarray(spec.goal) + t],
                "feet": {leg: [int(a) for a in rc[n]] for n, leg in enumerate(LEGS)},
            }
        )
    data = cfg.model_dump(mode="json", exclude_none=True)
    if k % 2:
        data["plate"]["outline"]["rows"], data["plate"]["outline"]["columns"] = cols, rows
    data["name"] = f"{cfg.name}_yaw{90 * k}"
    data["description"] = f"{cfg.name} turned by {90 * k} deg (its evaluation cases turned too)"
    data["base_yaw_rad"] = k * math.pi / 2
    data["start_goal"].pop("start_region", None)
    data["evaluation"] = {"episodes": cases}
    data["robot"] = str(robot_path(cfg, env.world.base_dir))  # absolute: OUT may be anywhere
    return data


def main() -> None:
    """Command line: write the turned task YAML."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("task")
    ap.add_argument("quarter_turns", type=int)
    ap.add_argument("out", type=Path)
    args = ap.parse_args()
    args.out.write_text(
        yaml.safe_dump(turned_task(args.task, args.quarter_turns), sort_keys=False),
        encoding="utf-8",
    )
    print(args.out)


if __name__ == "__main__":
    main()
