"""tubeclimb: hierarchical motion planning for a quadruped crawling on a steam-generator tube sheet.

Layers, each importing only from the ones above it in this list:

- ``tubeclimb.config``: YAML schemas (pydantic) and one-line config errors. (One exception:
  ``load_task`` lazily calls ``tubeclimb.plate.fit`` to check that the robot fits the plate.)
- ``tubeclimb.plate``: tube-sheet lattices, outlines, plugging maps, keep-out zones.
- ``tubeclimb.robot``: the HIT_Spibot-like quadruped, kinematics, PyBullet checks, workspace.
- ``tubeclimb.planners``: base motion (cvxpy / Clarabel / KKT), base turning (TOPSIS), search.
- ``tubeclimb.env``: the gait-planning MDP as gymnasium environments.
- ``tubeclimb.agents``: MD3QN and its variants on stable-baselines3.
- ``tubeclimb.experiments``: training, evaluation, ablations, tables and plots.

Units everywhere: millimetres and radians.

Importing this package registers the gymnasium ids (:func:`register_envs`): ``TubeClimb-v0``
and ``TubeClimb-<task>-v0`` for every ``envs/tasks/*.yaml``. Registration only records entry
points, so it costs no import of the environment code.
"""

from __future__ import annotations

__version__ = "0.1.0"

#: The environment class, as a gymnasium entry point (imported only by ``gym.make``).
ENTRY_POINT = "tubeclimb.env.gait_env:TubeClimbEnv"


def task_env_id(name: str) -> str:
    """Gymnasium id of a task file's environment."""
    return f"TubeClimb-{name}-v0"


def register_envs() -> list[str]:
    """Register ``TubeClimb-v0`` and one id per task file; return every id (idempotent).

    This is also the ``gymnasium.envs`` entry point in ``setup.cfg`` (gymnasium before 1.0
    calls it on import; 1.x has no plugin loading). For worker processes started by
    SB3's ``SubprocVecEnv`` (a forkserver on Linux), it adds this package to the forkserver's
    preload list, so a worker that only calls ``gym.make("TubeClimb-tiny-v0")`` finds the id.
    """
    from pathlib import Path

    from gymnasium.envs.registration import register, registry

    from tubeclimb.config.base import PROJECT_ROOT

    ids = ["TubeClimb-v0"]
    if "TubeClimb-v0" not in registry:
        register(id="TubeClimb-v0", entry_point=ENTRY_POINT)
    for path in sorted(Path(PROJECT_ROOT / "envs" / "tasks").glob("*.yaml")):
        env_id = task_env_id(path.stem)
        ids.append(env_id)
        if env_id not in registry:
            register(id=env_id, entry_point=ENTRY_POINT, kwargs={"config": str(path)})
    _preload_in_forkserver()
    return ids


def _preload_in_forkserver() -> None:
    """Add ``tubeclimb`` to the multiprocessing forkserver's preload modules.

    A forkserver worker starts from a fresh interpreter that imports only ``__main__`` (and
    nothing at all under pytest or ``python -c``), so the ids registered here would be missing
    in it. Preloading has effect only if the forkserver has not started yet; it changes nothing
    for the fork and spawn start methods.
    """
    import multiprocessing

    try:
        from multiprocessing import forkserver
    except ImportError:  # a platform without the forkserver start method
        return
    current = list(
        getattr(getattr(forkserver, "_forkserver", None), "_preload_modules", None) or ["__main__"]
    )
    if __name__ not in current:
        multiprocessing.set_forkserver_preload([*current, __name__])


REGISTERED_IDS = register_envs()
