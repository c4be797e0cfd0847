"""Exact and greedy search planners against expectations that do not use the planners.

The optima below are established by brute force *through the environment itself* (every
action sequence up to a depth, each replayed by ``reset`` + ``step``, no model, no heuristic)
on constructed plates where few holes are free (corridors, a plugged detour), so the count is
small enough to enumerate; or by exhibiting a shorter valid env episode (greedy not optimal).
"""

from __future__ import annotations

import numpy as np
import pytest

from tubeclimb.config.plate import MapPlugging
from tubeclimb.env import TubeClimbEnv
from tubeclimb.env.episodes import EpisodeSpec
from tubeclimb.env.search_model import SearchModel
from tubeclimb.planners.search import (
    OPTIMAL,
    UNREACHABLE,
    MoveBound,
    exact_plan,
    greedy_plan,
)


@pytest.fixture(scope="module")
def tiny() -> TubeClimbEnv:
    return TubeClimbEnv("tiny")


def plugged_env(
    base: TubeClimbEnv, free: np.ndarray, tmp_path, verify: bool = False
) -> TubeClimbEnv:
    """The base env's task on its plate with every hole plugged except ``free`` (ij)."""
    plate = base.world.plate
    holes = plate.all_holes()
    keep = (holes[:, None, :] == free[None]).all(axis=-1).any(axis=1)
    rowcol = base.lattice.ij_to_rowcol(holes[~keep])
    csv = tmp_path / "plugs.csv"
    csv.write_text("row,column\n" + "".join(f"{r},{c}\n" for r, c in rowcol), encoding="utf-8")
    plate_cfg = base.task.plate.model_copy(
        update={"plugging": MapPlugging(kind="map", csv=str(csv))}
    )
    task = base.task.model_copy(update={"plate": plate_cfg})
    return TubeClimbEnv(task, verify_with_pybullet=verify)


def corridor(env: TubeClimbEnv, spec: EpisodeSpec, span: int, extra=()) -> np.ndarray:
    """Each foot's own lattice row, from its hole to ``span`` holes ahead (+i), and ``extra``."""
    holes = [f + np.array([d, 0]) for f in spec.feet_ij for d in range(span + 1)]
    return np.array(holes + [np.asarray(e) for e in extra], dtype=np.int64)


def replay(env: TubeClimbEnv, spec: EpisodeSpec, actions) -> tuple[bool, list[dict]]:
    """Play ``actions`` in the env from ``spec``; (success at the last action, infos)."""
    env.reset(options={"episode": spec})
    infos = []
    for i, a in enumerate(actions):
        assert env.action_masks()[a], f"action {a} at move {i} is not landable"
        _, _, terminated, truncated, info = env.step(a)
        infos.append(info)
        if terminated or truncated:
            return bool(info["is_success"]) and i == len(actions) - 1, infos
    return False, infos


def brute_force(env: TubeClimbEnv, spec: EpisodeSpec, depth: int) -> int | None:
    """Fewest moves to success over every env episode of at most ``depth`` moves (or None)."""
    frontier: list[list[int]] = [[]]
    for n in range(1, depth + 1):
        nxt = []
        for prefix in frontier:
            env.reset(options={"episode": spec})
            done = False
            for a in prefix:
                _, _, term, trunc, _ = env.step(a)
                done = term or trunc
            assert not done
            for a in np.flatnonzero(env.action_masks()).tolist():
                env.reset(options={"episode": spec})
                for b in prefix:
                    env.step(b)
                _, _, term, trunc, info = env.step(a)
                if info.get("is_success"):
                    return n
                if not (term or trunc):
                    nxt.append([*prefix, a])
        frontier = nxt
    return None


def test_corridor_optimum_by_brute_force(tiny: TubeClimbEnv, tmp_path) -> None:
    spec = tiny.evaluation_episodes()[0]
    env = plugged_env(tiny, corridor(tiny, spec, 3), tmp_path)
    truth = brute_force(env, spec, 4)
    assert truth is not None
    result = exact_plan(SearchModel(env, spec))
    assert result.status == OPTIMAL and result.cost == truth
    ok, _ = replay(env, spec, result.actions)
    assert ok


def test_plugged_detour_optimum_by_brute_force(tiny: TubeClimbEnv, tmp_path) -> None:
    """lf's row is plugged one hole ahead; the row beside it is free: lf must step aside."""
    spec = tiny.evaluation_episodes()[0]
    lf = spec.feet_ij[0]
    free = [f for f in corridor(tiny, spec, 3) if not (f[1] == lf[1] and f[0] > lf[0])]
    side = [lf + np.array([d, -1]) for d in range(1, 4)]
    env = plugged_env(tiny, np.array(free + side), tmp_path)
    truth = brute_force(env, spec, 4)
    result = exact_plan(SearchModel(env, spec))
    assert result.status == OPTIMAL and result.cost == truth
    moved_lf = [s.feet[0] for s in result.stances]
    assert any(f[1] == lf[1] - 1 for f in moved_lf)  # the detour is taken
    assert replay(env, spec, result.actions)[0]


def test_walled_in_is_unreachable(tiny: TubeClimbEnv, tmp_path) -> None:
    """Only the four start holes are free: no foot can move, so no plan exists (by hand)."""
    spec = tiny.evaluation_episodes()[0]
    env = plugged_env(tiny, np.asarray(spec.feet_ij), tmp_path)
    result = exact_plan(SearchModel(env, spec))
    assert result.status == UNREACHABLE and result.cost is None and not result.actions


def test_goal_one_stride_away(tiny: TubeClimbEnv) -> None:
    """A goal that some first move reaches (checked by stepping the env): optimum 1."""
    spec0 = tiny.evaluation_episodes()[0]
    tiny.reset(options={"episode": spec0})
    a = int(np.flatnonzero(tiny.action_masks())[0])
    goal = tiny.landing_table.base_target[a]
    spec = EpisodeSpec(spec0.start_base, spec0.feet_ij, goal.copy(), spec0.plugging_seed)
    firsts = []
    for b in np.flatnonzero(EnvMask(tiny, spec)).tolist():
        tiny.reset(options={"episode": spec})
        firsts.append(bool(tiny.step(b)[4].get("is_success")))
    assert any(firsts)  # the independent fact: one move suffices (and one is needed)
    result = exact_plan(SearchModel(tiny, spec))
    assert result.status == OPTIMAL and result.cost == 1
    assert replay(tiny, spec, result.actions)[0]


def EnvMask(env: TubeClimbEnv, spec: EpisodeSpec) -> np.ndarray:  # noqa: N802
    env.reset(options={"episode": spec})
    return env.action_masks()


def test_greedy_not_optimal_on_tiny_case(tiny: TubeClimbEnv) -> None:
    """Greedy's episode is valid but longer than another valid env episode (the exact one)."""
    spec = tiny.evaluation_episodes()[0]
    model = SearchModel(tiny, spec)
    greedy, exact = greedy_plan(model), exact_plan(model)
    assert greedy.solved and exact.status == OPTIMAL
    assert replay(tiny, spec, greedy.actions)[0] and replay(tiny, spec, exact.actions)[0]
    assert len(greedy.actions) > len(exact.actions)
    assert brute_force(tiny, spec, exact.cost) == exact.cost  # nothing shorter exists


def test_plans_replay_and_pass_pybullet(tiny: TubeClimbEnv) -> None:
    env = TubeClimbEnv("tiny", verify_with_pybullet=True)
    for index in range(3):
        spec = tiny.evaluation_episodes()[index]
        model = SearchModel(tiny, spec)
        for plan in (exact_plan(model), greedy_plan(model)):
            ok, infos = replay(env, spec, plan.actions)
            assert ok == plan.solved
            assert all(all(i["pybullet"]["ok"]) for i in infos)
            assert infos[-1]["episode_metrics"]["invalid_actions"] == 0


def test_model_successors_equal_env_steps(tiny: TubeClimbEnv) -> None:
    """The adapter's successors are the env's own steps (base, feet, swing, success)."""
    spec = tiny.evaluation_episodes()[1]
    model = SearchModel(tiny, spec)
    stance, prefix = model.start(), []
    for _ in range(3):
        moves = model.moves(stance)
        tiny.reset(options={"episode": spec})
        for a in prefix:
            tiny.step(a)
        assert sorted(m.action for m in moves) == np.flatnonzero(tiny.action_masks()).tolist()
        for move in moves[:6]:
            tiny.reset(options={"episode": spec})
            for a in prefix:
                tiny.step(a)
            *_, info = tiny.step(move.action)
            st = tiny.state
            assert np.array_equal(st["base"], move.stance.base)
            assert np.array_equal(st["feet_ij"], move.stance.feet_array)
            assert st["swing"] == move.stance.swing
            assert bool(info.get("is_success")) == model.is_goal(move.stance)
        prefix.append(moves[0].action)
        stance = moves[0].stance


def test_heuristic_admissible_on_solved_cases(tiny: TubeClimbEnv) -> None:
    """h <= true cost-to-go: on every state of optimal plans (a chain), and h(start) <= A*'s
    cost, whose optimality is checked against Dijkstra (h = 0) on the same cases."""
    zero = _Zero()
    for index in range(6):
        spec = tiny.evaluation_episodes()[index]
        model = SearchModel(tiny, spec)
        h = MoveBound(model)
        result = exact_plan(model)
        assert result.status == OPTIMAL
        assert exact_plan(model, heuristic=zero).cost == result.cost
        for i, stance in enumerate(result.stances):
            # the suffix of an optimal plan is optimal from its state
            assert h(stance) <= result.cost - i
        assert h(result.stances[-1]) == 0


class _Zero:
    """The null heuristic (Dijkstra)."""

    def __call__(self, stance) -> int:
        return 0

    def batch(self, stances) -> list[int]:
        return [0] * len(stances)


def test_budget_never_claims_optimal(tiny: TubeClimbEnv) -> None:
    """A budget that runs out gives no plan and a lower bound no larger than the optimum."""
    env = TubeClimbEnv("square_patch")
    spec = env.evaluation_episodes()[3]  # optimum 6, found after ~25k expansions
    result = exact_plan(SearchModel(env, spec), node_budget=300)
    assert result.status == "budget_exhausted" and result.cost is None and not result.actions
    assert result.expanded == 300
    for index in range(4):
        model = SearchModel(tiny, tiny.evaluation_episodes()[index])
        full, cut = exact_plan(model), exact_plan(model, node_budget=1)
        assert cut.status == "budget_exhausted" and 1 <= cut.lower_bound <= full.cost


def test_history_search_agrees_where_the_rules_do_not_bind(tiny: TubeClimbEnv) -> None:
    """Phase 2 (oscillation history in the state) finds the same optimum as phase 1 on cases
    whose relaxed plans already pass the env's monitor, and its plans replay in the env."""
    import time

    from tubeclimb.planners.search import _astar

    for index in range(3):
        spec = tiny.evaluation_episodes()[index]
        model = SearchModel(tiny, spec)
        relaxed = exact_plan(model)
        full = _astar(model, MoveBound(model), 50_000, 30.0, True, time.perf_counter())
        assert relaxed.phase == 1 and full.status == OPTIMAL and full.cost == relaxed.cost
        assert replay(tiny, spec, full.actions)[0]
