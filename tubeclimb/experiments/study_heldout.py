"""Held-out evaluation of a study: derived tasks that training never saw, and the evaluations.

Why: the fixed cases pick the best model, so they are not unseen. The final model is also
played on derived tasks written as YAML into ``<study>/tasks/``: the training task with another
evaluation seed, with 0/5/10/20 % random plugging, and other tasks such as ``sg_half``. Each
lands in the run folder as ``evaluation_<derived>.json`` like ``tubeclimb evaluate --env``.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any

import yaml

from tubeclimb.config.base import load_yaml, resolve_path
from tubeclimb.experiments.study_config import HeldOutConfig

if TYPE_CHECKING:  # study_plan imports this module (derive_heldout_tasks)
    from tubeclimb.experiments.study_plan import RunSpec


def derive_heldout_tasks(task: str, heldout: HeldOutConfig, folder: Path) -> list[Path]:
    """Write the held-out variants of ``task`` as task YAML files in ``folder``.

    Paths inside the task (plate, robot) are made absolute, so the files load from anywhere.
    Each derived task draws its own evaluation cases (``evaluation.seed``); a plugging
    variant also redraws the plugging of every case from that seed.
    """
    from tubeclimb.experiments.envs import resolve_env

    target = resolve_env(task)
    if target.task_path is None:
        return []  # a plain gymnasium id has no task file to derive from
    base = load_yaml(target.task_path)
    base_dir = target.task_path.parent
    for key in ("plate", "robot"):
        if isinstance(base.get(key), str):
            base[key] = str(resolve_path(base[key], base_dir).resolve())
    count = int((base.get("evaluation") or {}).get("count", 20))
    folder.mkdir(parents=True, exist_ok=True)
    written: list[Path] = []

    def write(suffix: str, data: dict[str, Any]) -> None:
        name = f"{target.name}_{suffix}"
        data = {**data, "name": name, "description": f"held-out variant of {target.name}: {suffix}"}
        path = folder / f"{name}.yaml"
        path.write_text(yaml.safe_dump(data, sort_keys=False), encoding="utf-8")
        resolve_env(str(path))  # the same checks as any task file (fit, schema)
        written.append(path)

    for seed in heldout.eval_seeds:
        write(f"evalseed{seed}", {**base, "evaluation": {"count": count, "seed": seed}})
    for fraction in heldout.plugging:
        data = {**base, "evaluation": {"count": count, "seed": heldout.seed}}
        if fraction == 0.0:
            data.pop("plugging", None)
        else:
            old = dict(base.get("plugging") or {})
            mode = old.get("mode", heldout.plugging_mode)
            plug: dict[str, Any] = {"fraction": fraction, "mode": mode}
            plug.update({k: v for k, v in old.items() if k not in ("fraction", "mode")})
            data["plugging"] = plug
        write(f"plug{round(fraction * 100):02d}", data)
    return written


def evaluate_all(spec: RunSpec, run_dir: Path) -> dict[str, Any]:
    """The final model on the training task, then on every held-out task (an inapplicable
    one, e.g. another action count, is recorded as such, not scored)."""
    from tubeclimb.experiments.evaluate import evaluate_run

    main = evaluate_run(run_dir, episodes=spec.eval_episodes, which="final")
    out: dict[str, Any] = {"train_task": {"env": main.env_name, "metrics": main.summary}}
    for task in spec.heldout:
        try:
            result = evaluate_run(
                run_dir,
                episodes=episodes_for(task, spec.heldout_episodes),
                which="final",
                env=task,
                node_budget=spec.heldout_node_budget,
                time_budget=spec.heldout_time_budget,
            )
        except Exception as exc:  # e.g. another lattice's action count: recorded, not scored
            out[Path(task).stem] = {"error": f"{type(exc).__name__}: {' '.join(str(exc).split())}"}
            continue
        out[result.env_name] = {"env": result.env_name, "metrics": result.summary}
    return out


def episodes_for(task: str, wanted: int | None) -> int | None:
    """``wanted`` cases, at most the task's own count."""
    if wanted is None:
        return None
    from tubeclimb.experiments.envs import resolve_env

    resolved = resolve_env(task).resolved_task()
    if resolved is None or resolved.evaluation.episodes is not None:
        return wanted
    return min(wanted, resolved.evaluation.count)
