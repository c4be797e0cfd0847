"""The table front of the stance checker: never accepts what the analytic checker rejects."""

from __future__ import annotations

import numpy as np

from tubeclimb.env import TubeClimbEnv


def test_tables_agree_with_the_analytic_checker(tiny_env: TubeClimbEnv) -> None:
    env = tiny_env
    fast = env.oracle.feasibility
    checker = env.world.checker
    rng = np.random.default_rng(1)
    nominal = np.asarray(env.world.robot.nominal_feet)
    m = 20000
    base = rng.uniform(-5, 5, (m, 2))
    # feet around their nominal places, 0-4 pitches off: feasible, infeasible and near limits
    feet = nominal + rng.normal(0.0, 1.5 * env.pitch, (m, 4, 2))
    ok_fast = fast.feasible(base, feet)
    ok_exact = checker.check(base, env.yaw, feet).ok
    assert not np.any(ok_fast & ~ok_exact)  # conservative: never a false accept
    assert 0.05 < ok_exact.mean() < 0.95  # the sample straddles the boundary
    agree = np.mean(ok_fast == ok_exact)
    assert agree >= 0.99, agree
