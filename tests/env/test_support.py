"""The stable desired base position: closed-form KKT enumeration against cvxpy + Clarabel."""

from __future__ import annotations

import cvxpy as cp
import numpy as np
import pytest

from tubeclimb.env.support import project_onto_region, snap_inside, support_halfplanes
from tubeclimb.geometry import triangle_margin


def _cvxpy_projection(d: np.ndarray, normals: np.ndarray, offsets: np.ndarray) -> np.ndarray | None:
    x = cp.Variable(2)
    prob = cp.Problem(cp.Minimize(cp.sum_squares(x - d)), [normals @ x <= offsets])
    prob.solve(solver=cp.CLARABEL)
    return None if prob.status == "infeasible" else np.asarray(x.value)


def _random_case(rng: np.random.Generator) -> tuple[np.ndarray, float, np.ndarray, np.ndarray]:
    feet = rng.uniform(-200, 200, (1, 3, 2))
    yaw = float(rng.uniform(-np.pi, np.pi))
    centre = feet.mean(axis=1) + rng.normal(0, 20, (1, 2))
    goal = rng.uniform(-400, 400, 2)
    return feet, yaw, centre, goal


def test_projection_matches_cvxpy_on_random_regions() -> None:
    rng = np.random.default_rng(5)
    n_feasible = 0
    for _ in range(60):
        feet, yaw, centre, goal = _random_case(rng)
        normals, offsets = support_halfplanes(feet, yaw, 2.0, 5.0, centre, 30.0)
        x, ok = project_onto_region(goal, normals, offsets)
        ref = _cvxpy_projection(goal, normals[0], offsets[0])
        assert ok[0] == (ref is not None)
        if ref is not None:
            n_feasible += 1
            assert np.allclose(x[0], ref, atol=1e-4)
    assert n_feasible >= 15  # the comparison covered real cases, not only empty regions


def test_region_points_have_the_stability_margin() -> None:
    rng = np.random.default_rng(6)
    n_ok = 0
    for _ in range(40):
        feet, yaw, centre, goal = _random_case(rng)
        normals, offsets = support_halfplanes(feet, yaw, 0.0, 7.0)
        x, ok = project_onto_region(goal, normals, offsets)
        if ok[0]:
            n_ok += 1
            assert triangle_margin(x[0], feet[0]) >= 7.0 - 1e-6
    assert n_ok >= 20  # the margin was checked on real points, not only on empty regions


def test_destination_inside_is_its_own_projection() -> None:
    feet = np.array([[[0.0, 0.0], [200.0, 0.0], [0.0, 200.0]]])
    normals, offsets = support_halfplanes(feet, 0.0, 0.0, 5.0)
    x, ok = project_onto_region(np.array([40.0, 50.0]), normals, offsets)
    assert ok[0] and np.allclose(x[0], [40.0, 50.0])
    # Hand-computed: beyond the hypotenuse x + y = 200, shrunk by 5 mm -> x + y = 200 - 5 sqrt 2.
    x, ok = project_onto_region(np.array([150.0, 150.0]), normals, offsets)
    assert np.allclose(x[0], [100.0 - 2.5 * np.sqrt(2)] * 2)


def test_degenerate_triangle_has_no_region() -> None:
    feet = np.array([[[0.0, 0.0], [100.0, 0.0], [200.0, 0.0]]])
    normals, offsets = support_halfplanes(feet, 0.0, 0.0, 1.0)
    _, ok = project_onto_region(np.zeros(2), normals, offsets)
    assert not ok[0]


@pytest.mark.parametrize("kind", ["square", "triangular"])
def test_snap_lands_on_the_refined_lattice_inside(kind: str) -> None:
    p = 25.0
    a2 = np.array([0.0, p]) if kind == "square" else np.array([p / 2, p * np.sqrt(3) / 2])
    basis = np.column_stack([[p, 0.0], a2])
    rng = np.random.default_rng(7)
    feet = np.array([[[0.0, 0.0], [300.0, 0.0], [0.0, 300.0]]])
    normals, offsets = support_halfplanes(feet, 0.0, 0.0, 5.0)
    pts = rng.uniform(20, 120, (50, 2))
    snapped = snap_inside(pts, np.repeat(normals, 50, 0), np.repeat(offsets, 50, 0), basis, 16)
    frac = np.linalg.solve(basis, snapped.T).T * 16
    assert np.allclose(frac, np.round(frac), atol=1e-9)
    assert np.all(np.linalg.norm(snapped - pts, axis=1) <= p / 16 * 1.5)
    assert np.all(triangle_margin(snapped, feet[0]) >= 5.0 - 1e-9)
