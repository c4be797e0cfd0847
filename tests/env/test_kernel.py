"""The compiled landing geometry gives the numpy route's tables, state for state."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import pytest
from env_helpers import random_states

from tubeclimb.env import TubeClimbEnv
from tubeclimb.env.compiled.oracle import CompiledLandingOracle
from tubeclimb.env.compiled.sampler import CompiledEpisodeSampler
from tubeclimb.env.episodes import EpisodeSampler
from tubeclimb.env.world import World

ReferenceWorld = Callable[[TubeClimbEnv], World]


_states = random_states


@pytest.mark.parametrize("fixture", ["tiny_env", "default_env"])
def test_kernel_tables_equal_numpy_tables(
    fixture: str, request: pytest.FixtureRequest, reference_world: ReferenceWorld
) -> None:
    env: TubeClimbEnv = request.getfixturevalue(fixture)
    oracle, ref_oracle = env.oracle, reference_world(env).oracle
    assert isinstance(oracle, CompiledLandingOracle)
    assert not isinstance(ref_oracle, CompiledLandingOracle)
    use_memo = oracle.use_memo
    oracle.use_memo = ref_oracle.use_memo = False  # compute every table, both ways
    try:
        states = _states(env, 150, seed=31)
        compiled = [oracle.evaluate(*s) for s in states]
        reference = [ref_oracle.evaluate(*s) for s in states]
    finally:
        oracle.use_memo = ref_oracle.use_memo = use_memo
    reasons = set()
    for got, ref in zip(compiled, reference, strict=True):
        np.testing.assert_array_equal(got.reasons, ref.reasons)
        np.testing.assert_allclose(got.base_target, ref.base_target, rtol=0, atol=1e-9)
        np.testing.assert_allclose(got.desired, ref.desired, rtol=0, atol=1e-9)
        reasons |= set(np.unique(ref.reasons).tolist())
    assert {0, 6, 7, 8} <= reasons or {0, 6, 8} <= reasons, reasons  # the kernel's stages ran


def _tables_equal(got: object, ref: object) -> None:
    for name in ("mask", "reasons", "targets_ij"):
        np.testing.assert_array_equal(getattr(got, name), getattr(ref, name), err_msg=name)
    for name in ("base_target", "desired"):
        np.testing.assert_allclose(
            getattr(got, name), getattr(ref, name), rtol=0, atol=1e-9, err_msg=name
        )


def test_compiled_memo_hits_equal_numpy_memo_hits(
    tiny_env: TubeClimbEnv, reference_world: ReferenceWorld
) -> None:
    """The compiled hit path (entry + this plate's codes) against the numpy route's, on the
    same memo: every state evaluated twice per route, so the second is a hit."""
    oracles = {"compiled": tiny_env.oracle, "numpy": reference_world(tiny_env).oracle}
    saved_memo = {route: oracle.memo for route, oracle in oracles.items()}
    try:
        states = _states(tiny_env, 80, seed=47)
        results = {}
        for route in ("compiled", "numpy"):
            oracle = oracles[route]
            oracle.memo = {}
            oracle.hits = 0
            misses = [oracle.evaluate(*s) for s in states]
            hits = [oracle.evaluate(*s) for s in states]
            assert oracle.hits >= len(states)
            results[route] = (misses, hits)
    finally:
        for route, oracle in oracles.items():
            oracle.memo = saved_memo[route]
    for got, ref in zip(sum(results["compiled"], []), sum(results["numpy"], []), strict=True):
        _tables_equal(got, ref)
    assert any(t.mask.any() for t in results["compiled"][1])


def test_keepout_fallback_equals_numpy_route(
    tiny_env: TubeClimbEnv, monkeypatch: pytest.MonkeyPatch, reference_world: ReferenceWorld
) -> None:
    """Where the kernel does not apply (near keep-outs), compiled screening + numpy geometry
    + compiled finishing give the reference tables, with and without the memo."""
    oracle, ref_oracle = tiny_env.oracle, reference_world(tiny_env).oracle
    states = _states(tiny_env, 40, seed=5)
    monkeypatch.setattr(oracle.kernel, "applies", lambda base: False)
    for use_memo in (False, True):
        monkeypatch.setattr(oracle, "use_memo", use_memo)
        monkeypatch.setattr(oracle, "memo", {})
        compiled = [oracle.evaluate(*s) for s in states]
        monkeypatch.setattr(ref_oracle, "use_memo", use_memo)
        monkeypatch.setattr(ref_oracle, "memo", {})
        reference = [ref_oracle.evaluate(*s) for s in states]
        for got, ref in zip(compiled, reference, strict=True):
            _tables_equal(got, ref)


def test_stance_table_matches_the_two_rasters(default_env: TubeClimbEnv) -> None:
    """The cropped one-lookup table against ``certain`` and ``extent`` on every cell of a
    random sample, inside and outside the cropped box."""
    from tubeclimb.env.compiled.layout import INFEASIBLE
    from tubeclimb.env.compiled.stance import stance_table

    f = default_env.oracle.feasibility
    table, corners = stance_table(f.certain, f.extent)
    assert table.nbytes < f.certain.nbytes + f.extent.nbytes
    rng = np.random.default_rng(2)
    leg = rng.integers(0, 4, 20_000)
    ij = rng.integers(0, f.certain.shape[1], (20_000, 2))
    rel = ij - corners[leg]
    inside = np.all((rel >= 0) & (rel < table.shape[1:]), axis=1)
    got = np.full(len(leg), INFEASIBLE, dtype=np.int64)
    got[inside] = table[leg[inside], rel[inside, 0], rel[inside, 1]]
    want = np.where(
        f.certain[leg, ij[:, 0], ij[:, 1]], f.extent[leg, ij[:, 0], ij[:, 1]], INFEASIBLE
    )
    np.testing.assert_array_equal(got, want)
    assert f.certain[leg, ij[:, 0], ij[:, 1]].any() and (~inside).any()


@pytest.mark.parametrize("fixture", ["tiny_env", "default_env"])
def test_compiled_start_placement_equals_numpy_route(
    fixture: str, request: pytest.FixtureRequest
) -> None:
    """Start bases of the compiled placement against ``EpisodeSampler.start_base``: the same
    verdict on every stance (accepted and rejected ones), the same base; ties would have to lie
    within 1e-9 mm of the region's boundary, and none occur here."""
    from tubeclimb.geometry import to_world

    env: TubeClimbEnv = request.getfixturevalue(fixture)
    smp, plate = env.world.sampler, env.world.plate
    assert isinstance(smp, CompiledEpisodeSampler)
    rng = np.random.default_rng(8)
    verdicts = []
    for _ in range(1500):
        xy = smp._draw_start(rng, plate)
        feet_xy = plate.lattice.to_xy(plate.lattice.nearest_ij(to_world(smp._nominal, xy, smp.yaw)))
        feet_xy = feet_xy + rng.normal(0, 40, (4, 2)) * (rng.random() < 0.5)
        centred = feet_xy.mean(axis=0) - smp._nominal_mean + rng.normal(0, 20, 2)
        got = smp.start_base(feet_xy, centred, plate)
        want = EpisodeSampler.start_base(smp, feet_xy, centred, plate)  # the reference
        assert (got is None) == (want is None)
        if want is not None:
            np.testing.assert_allclose(got, want, rtol=0, atol=1e-9)
        verdicts.append(want is not None)
    assert any(verdicts) and not all(verdicts)


def test_closed_form_knees_equal_ik_knees(default_env: TubeClimbEnv) -> None:
    """Knees by circle intersection against the IK + FK route on feet of feasible cells, and
    the leg-leg verdict against the IK-knee verdict on stances near the clearance."""
    from tubeclimb.env.compiled import collisions as kn

    f = default_env.oracle.feasibility
    stance = default_env.oracle.kernel.stance
    legs, consts, links = stance.legs, stance.consts, stance.links
    rng = np.random.default_rng(4)
    cells = [np.argwhere(f.certain[leg]) for leg in range(4)]
    worst, verdicts = 0.0, []
    for _ in range(4000):
        work = np.zeros((4, 6))
        for leg in range(4):
            ij = cells[leg][rng.integers(len(cells[leg]))]
            work[leg, :2] = f.origins[leg] + (ij + rng.random(2)) * f.cell
        ref = work.copy()
        kn.ik_knees_nb(legs, ref)
        closed = work.copy()
        if kn.closed_form_knees_nb(legs, closed):
            worst = max(worst, float(np.abs(closed[:, 4:] - ref[:, 4:]).max()))
        got = kn.collide_nb(legs, consts, links, work)
        assert got == kn.links_collide_nb(legs, consts, links, ref)
        verdicts.append(got)
    assert worst < 1e-9
    assert any(verdicts) and not all(verdicts)


@pytest.mark.parametrize("task", ["square_patch", "triangular_patch"])
def test_compiled_memo_keys_equal_numpy_keys(task: str, reference_world: ReferenceWorld) -> None:
    """Destination, swing foot and memo key: the compiled route against the numpy one, with
    near goals (the snapped-destination branch) and far ones (the heading branch). On the
    triangular lattice grid positions sit halfway between two 1-nm keys before the shift, so
    last-bit differences would show here."""
    env = TubeClimbEnv(task)
    oracle, ref_oracle = env.oracle, reference_world(env).oracle
    rng = np.random.default_rng(5)
    env.reset(seed=5)
    kinds = set()
    for t in range(600):
        base, feet, swing = env.state["base"], env.state["feet_ij"], env.state["swing"]
        goal = base + rng.normal(0, 60, 2) if t % 2 else env.state["goal"]
        got = oracle._lookup(base, feet, swing, goal)
        want = ref_oracle._lookup(base, feet, swing, goal)
        assert got[3] == want[3]
        np.testing.assert_allclose(got[0], want[0], rtol=0, atol=1e-9)
        np.testing.assert_allclose(got[1], want[1], rtol=0, atol=1e-9)
        kinds.add(want[3][11])
        _, _, term, trunc, _ = env.step(int(rng.choice(np.flatnonzero(env.action_masks()))))
        if term or trunc:
            env.reset()
    assert kinds == {0, 1}
