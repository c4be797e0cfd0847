"""Per-heading action sets: the symmetric-heading mapping is an exact integer permutation."""

from __future__ import annotations

import math

import numpy as np
import pytest

from tubeclimb.geometry import rot
from tubeclimb.plate import Lattice
from tubeclimb.robot import Robot
from tubeclimb.robot.headings import (
    heading_entries,
    heading_workspace,
    permutation_between,
    rotation_matrix_ij,
    split_heading,
)
from tubeclimb.robot.workspace import compute_or_load_workspace

LATTICES = {"square": Lattice("square", 27.43), "triangular": Lattice("triangular", 24.89)}
ORDER = {"square": 4, "triangular": 6}


def test_generators_by_hand() -> None:
    """Hand-computed: R(90) a1 = a2, R(90) a2 = -a1; R(60) a1 = a2, R(60) a2 = a2 - a1."""
    sq = rotation_matrix_ij("square", 1)
    assert sq.tolist() == [[0, -1], [1, 0]]
    assert (sq @ [1, 0]).tolist() == [0, 1] and (sq @ [0, 1]).tolist() == [-1, 0]
    tri = rotation_matrix_ij("triangular", 1)
    assert (tri @ [1, 0]).tolist() == [0, 1] and (tri @ [0, 1]).tolist() == [-1, 1]
    assert rotation_matrix_ij("square", 2).tolist() == [[-1, 0], [0, -1]]
    assert rotation_matrix_ij("triangular", 3).tolist() == [[-1, 0], [0, -1]]


@pytest.mark.parametrize("kind", ["square", "triangular"])
def test_matrices_are_the_rotations(kind: str) -> None:
    """``M**k`` is ``B^-1 R(k step) B`` (checked in floats), integer, and of the group's order."""
    lat = LATTICES[kind]
    basis = np.column_stack([lat.a1, lat.a2])
    step = 2 * math.pi / ORDER[kind]
    for k in range(ORDER[kind] + 1):
        m = rotation_matrix_ij(kind, k)
        assert m.dtype == np.int64
        np.testing.assert_allclose(np.linalg.inv(basis) @ rot(k * step) @ basis, m, atol=1e-12)
    assert np.array_equal(rotation_matrix_ij(kind, ORDER[kind]), np.eye(2, dtype=np.int64))


def test_split_heading() -> None:
    assert split_heading("square", 0.0) == (0, 0.0)
    assert split_heading("square", math.pi / 2) == (1, 0.0)
    assert split_heading("square", -math.pi / 2) == (3, 0.0)
    assert split_heading("square", 3 * math.pi / 2 + 1e-12) == (3, 0.0)
    k, r = split_heading("square", math.pi / 6)
    assert k == 0 and r == pytest.approx(math.pi / 6)
    k, r = split_heading("triangular", 2 * math.pi / 3 + 0.1)
    assert k == 2 and r == pytest.approx(0.1)
    assert heading_entries("triangular", math.pi) == (1.0, 0.0)
    assert heading_entries("square", 0.0) == (math.cos(0.0), math.sin(0.0))


@pytest.mark.parametrize("kind", ["square", "triangular"])
def test_symmetric_headings_permute_yaw0_exactly(robot: Robot, kind: str) -> None:
    """At every symmetry angle the action set is yaw 0's, offsets rotated in integers, in the
    same order; and it is the set PyBullet finds when sampling at that yaw directly."""
    lat = LATTICES[kind]
    ws0 = compute_or_load_workspace(robot, lat, yaws=(0.0,))
    assert heading_workspace(robot, lat, 0.0) is not None
    assert np.array_equal(heading_workspace(robot, lat, 0.0).offsets, ws0.offsets)
    step = 2 * math.pi / ORDER[kind]
    for k in range(1, ORDER[kind]):
        ws = heading_workspace(robot, lat, k * step)
        m = rotation_matrix_ij(kind, k)
        assert ws.offsets.dtype == np.int64
        assert np.array_equal(ws.offsets, ws0.offsets @ m.T)
        assert np.array_equal(ws.leg_valid, ws0.leg_valid)
        # Rotating back by the inverse gives yaw 0's offsets exactly.
        back = rotation_matrix_ij(kind, ORDER[kind] - k)
        assert np.array_equal(ws.offsets @ back.T, ws0.offsets)
        if k == 1:  # independent check: PyBullet sampling at the yaw itself
            direct = compute_or_load_workspace(robot, lat, yaws=(k * step,))
            perm = permutation_between(ws.offsets, direct.offsets)
            assert perm is not None, "PyBullet's action set at the symmetry angle differs"
            assert np.array_equal(direct.leg_valid[:, perm], ws.leg_valid)


def test_other_heading_has_its_own_offsets(robot: Robot) -> None:
    """45 deg on square pitch is no symmetry: its own set, reused at 135 deg by rotation."""
    lat = LATTICES["square"]
    ws45 = heading_workspace(robot, lat, math.pi / 4)
    ws0 = heading_workspace(robot, lat, 0.0)
    assert permutation_between(ws45.offsets, ws0.offsets) is None
    ws135 = heading_workspace(robot, lat, 3 * math.pi / 4)
    assert np.array_equal(ws135.offsets, ws45.offsets @ rotation_matrix_ij("square", 1).T)
