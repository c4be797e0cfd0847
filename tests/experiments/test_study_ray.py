"""A two-run study through ``--backend ray`` on a local Ray that the test starts and stops."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from study_helpers import write_study

from tubeclimb.experiments.study import MARKER, run_study


@pytest.fixture
def local_ray():  # type: ignore[no-untyped-def]
    ray = pytest.importorskip("ray")
    try:
        ray.init(num_cpus=1, include_dashboard=False, log_to_driver=False)
    except Exception as exc:  # a sandbox without shared memory or sockets
        pytest.skip(f"ray cannot start here: {exc}")
    yield ray
    ray.shutdown()


def test_two_run_study_on_a_local_ray(root: Path, tmp_path: Path, local_ray) -> None:  # type: ignore[no-untyped-def]
    study = write_study(tmp_path, seeds=[0, 1], timesteps=40, eval_episodes=1)
    out = tmp_path / "study"
    result = run_study(study, out, backend="ray", progress=False)
    assert local_ray.is_initialized()  # the caller's Ray is left running for the caller
    assert sorted(o.label for o in result.outcomes) == ["md3qn/tiny_0", "md3qn/tiny_1"]
    assert [o.status for o in result.outcomes] == ["done", "done"], result.outcomes
    for seed in (0, 1):
        run = out / "runs" / "md3qn" / "md3qn" / f"tiny_{seed}"
        marker = json.loads((run / MARKER).read_text())
        assert marker["seed"] == seed and marker["action"] == "train"
        assert (run / "final_model.zip").is_file() and (run / "config.yml").is_file()
    # The same study again, still through Ray: nothing left to run.
    again = run_study(study, out, backend="ray", progress=False)
    assert again.outcomes == [] and len(again.skipped) == 2
