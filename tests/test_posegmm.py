"""Seed 001's stable-pose model (eq. 9): GMR of a known mixture, BIC, round trips through a file."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from grasplab.controllers.posegmm import PoseModel, fit_pose_model


def _two_component_model() -> PoseModel:
    # In normalised units: pi = (0.5, 0.5), mu_1 = (0, 0), mu_2 = (3, 4) over (r, q), both
    # Sigma = [[1, 0.5], [0.5, 1]]. Original units: r = 1 + 2 z_r, q = 5 + 10 z_q.
    cov = np.array([[1.0, 0.5], [0.5, 1.0]])
    return PoseModel(
        ("r",),
        ("q",),
        np.array([0.5, 0.5]),
        np.array([[0.0, 0.0], [3.0, 4.0]]),
        np.stack([cov, cov]),
        np.array([1.0, 5.0]),
        np.array([2.0, 10.0]),
    )


def test_gmr_conditional_mean_of_a_known_mixture() -> None:
    model = _two_component_model()
    # Query z_q = 1 (q = 15): h_i ~ N(1 | mu_q,i, 1): h_1 = 1 / (1 + e^-4) = 0.982014,
    # h_2 = 0.017986. Conditional means mu_r + 0.5 (z_q - mu_q): 0.5 and 3 - 1.5 = 1.5.
    # E[z_r | z_q] = 0.5 * 0.982014 + 1.5 * 0.017986 = 0.517986; r = 1 + 2 * that.
    h2 = 1.0 / (1.0 + math.exp(4.0))
    expected = 1.0 + 2.0 * (0.5 * (1.0 - h2) + 1.5 * h2)
    assert model.regress([15.0]) == pytest.approx([expected], abs=1e-12)
    assert expected == pytest.approx(2.035972, abs=1e-6)
    # Eq. 9 at G = (1, 5) (z = 0): 0.5 N(0 | 0, S) + 0.5 N(0 | (3, 4), S).
    inv = np.linalg.inv(np.array([[1.0, 0.5], [0.5, 1.0]]))
    norm = 1.0 / (2.0 * math.pi * math.sqrt(0.75))
    d2 = np.array([3.0, 4.0]) @ inv @ np.array([3.0, 4.0])
    lik = 0.5 * norm + 0.5 * norm * math.exp(-0.5 * d2)
    assert model.log_likelihood([1.0, 5.0]) == pytest.approx(math.log(lik))
    assert model.query_sigma([15.0]) == pytest.approx(1.0)


@pytest.mark.parametrize("suffix", [".npz", ".json"])
def test_pose_model_round_trips_through_a_file(tmp_path: Path, suffix: str) -> None:
    model = _two_component_model()
    path = tmp_path / f"poses{suffix}"
    model.save(path)
    back = PoseModel.load(path)
    assert back.names == ("r", "q")
    for q in (-3.0, 5.0, 15.0, 40.0):
        assert back.regress([q]) == pytest.approx(model.regress([q]), abs=1e-12)


def test_fit_picks_two_components_by_bic_and_regresses_each_branch() -> None:
    rng = np.random.default_rng(0)
    # Two clusters with opposite slopes of r on q: r = q (q near 0) and r = 10 - q (q near 5).
    q1, q2 = rng.normal(0.0, 0.5, 60), rng.normal(5.0, 0.5, 60)
    x = np.concatenate(
        [
            np.column_stack([q1 + rng.normal(0, 0.05, 60), q1]),
            np.column_stack([10.0 - q2 + rng.normal(0, 0.05, 60), q2]),
        ]
    )
    model, bic = fit_pose_model(x, ("r",), ("q",), max_components=4)
    assert model.n_components == 2, bic
    assert model.regress([0.3]) == pytest.approx([0.3], abs=0.1)
    assert model.regress([5.2]) == pytest.approx([4.8], abs=0.1)
