"""TOPSIS: rank alternatives by closeness to the ideal and distance from the anti-ideal.

Hwang and Yoon's Technique for Order of Preference by Similarity to Ideal Solution, as the
paper's base turning planner uses it. Steps, for a decision matrix X (A alternatives x K
criteria):

1. vector normalisation per criterion: ``r_ij = x_ij / sqrt(sum_i x_ij^2)``, which makes the
   ranking independent of each criterion's unit (mm, rad, counts);
2. weighting: ``v_ij = w_j r_ij`` with the weights normalised to sum 1;
3. ideal ``v+_j`` (best value per criterion: max for a benefit, min for a cost) and anti-ideal
   ``v-_j`` (the worst);
4. Euclidean distances ``S+_i``, ``S-_i`` of each alternative to them;
5. closeness ``C_i = S-_i / (S+_i + S-_i)`` in [0, 1]; rank by decreasing C.

A criterion whose column is all zero carries no information and normalises to zeros. When
every alternative coincides with both the ideal and the anti-ideal (``S+ = S- = 0``, e.g. a
single alternative), each is as good as the ideal and gets ``C = 1``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class TopsisResult:
    """Closeness (A,) in [0, 1], ranking (A,) alternative indices best first, and the pieces."""

    closeness: np.ndarray
    ranking: np.ndarray
    weighted: np.ndarray
    ideal: np.ndarray
    anti_ideal: np.ndarray
    dist_ideal: np.ndarray
    dist_anti_ideal: np.ndarray


def topsis(matrix: np.ndarray, weights: np.ndarray, benefit: np.ndarray) -> TopsisResult:
    """Run TOPSIS on ``matrix`` (A, K) with ``weights`` (K,) >= 0 and ``benefit`` (K,) bool.

    ``benefit[j]`` is true when larger values of criterion j are better, false for a cost.
    Ties in closeness keep the original order of the alternatives (stable ranking).
    """
    x = np.asarray(matrix, dtype=np.float64)
    w = np.asarray(weights, dtype=np.float64)
    b = np.asarray(benefit, dtype=bool)
    if x.ndim != 2 or x.shape[0] == 0:
        raise ValueError(f"decision matrix must be (A>=1, K), got shape {x.shape}")
    if w.shape != (x.shape[1],) or b.shape != (x.shape[1],):
        raise ValueError(f"weights and benefit must have shape ({x.shape[1]},)")
    if not np.all(np.isfinite(x)):
        raise ValueError("decision matrix must be finite")
    if np.any(w < 0.0) or not w.sum() > 0.0:
        raise ValueError("weights must be >= 0 with a positive sum")
    norms = np.linalg.norm(x, axis=0)
    r = np.divide(x, norms, out=np.zeros_like(x), where=norms > 0.0)
    v = r * (w / w.sum())
    ideal = np.where(b, v.max(axis=0), v.min(axis=0))
    anti = np.where(b, v.min(axis=0), v.max(axis=0))
    s_plus = np.linalg.norm(v - ideal, axis=1)
    s_minus = np.linalg.norm(v - anti, axis=1)
    total = s_plus + s_minus
    closeness = np.divide(s_minus, total, out=np.ones_like(total), where=total > 0.0)
    ranking = np.argsort(-closeness, kind="stable")
    return TopsisResult(closeness, ranking, v, ideal, anti, s_plus, s_minus)
