"""The compiled landing geometry gives the numpy route's tables, state for state."""

from __future__ import annotations

import numpy as np
import pytest

from tubeclimb.env import TubeClimbEnv


def _states(env: TubeClimbEnv, n: int, seed: int) -> list[tuple]:
    """States of seeded random masked episodes (base mm, feet ij, swing, goal mm)."""
    rng = np.random.default_rng(seed)
    env.reset(seed=seed)
    out = []
    for _ in range(n):
        st = env.state
        out.append((st["plate"], st["base"], st["feet_ij"], st["swing"], st["goal"]))
        _, _, term, trunc, _ = env.step(int(rng.choice(np.flatnonzero(env.action_masks()))))
        if term or trunc:
            env.reset(seed=int(rng.integers(1 << 30)))
    return out


@pytest.mark.parametrize("fixture", ["tiny_env", "default_env"])
def test_kernel_tables_equal_numpy_tables(fixture: str, request: pytest.FixtureRequest) -> None:
    env: TubeClimbEnv = request.getfixturevalue(fixture)
    oracle = env.oracle
    assert oracle.kernel is not None
    use_memo = oracle.use_memo
    oracle.use_memo = False  # compute every table, both ways
    try:
        states = _states(env, 150, seed=31)
        compiled = [oracle.evaluate(*s) for s in states]
        kernel, oracle.kernel = oracle.kernel, None
        try:
            reference = [oracle.evaluate(*s) for s in states]
        finally:
            oracle.kernel = kernel
    finally:
        oracle.use_memo = use_memo
    reasons = set()
    for got, ref in zip(compiled, reference, strict=True):
        np.testing.assert_array_equal(got.reasons, ref.reasons)
        np.testing.assert_allclose(got.base_target, ref.base_target, rtol=0, atol=1e-9)
        np.testing.assert_allclose(got.desired, ref.desired, rtol=0, atol=1e-9)
        reasons |= set(np.unique(ref.reasons).tolist())
    assert {0, 6, 7, 8} <= reasons or {0, 6, 8} <= reasons, reasons  # the kernel's stages ran
