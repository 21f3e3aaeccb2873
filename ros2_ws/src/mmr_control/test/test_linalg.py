# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""mmr_control.linalg.solve is np.linalg.solve, to the bit (truth: np.linalg.solve itself)."""

import numpy as np
import pytest

from mmr_control.linalg import solve


def test_solve_is_numpy_solve_to_the_bit():
    rng = np.random.default_rng(0)
    for n in (1, 3, 6, 9):
        for _ in range(300):
            a = rng.normal(size=(n, n)) * 10.0 ** rng.uniform(-3, 3)
            b = rng.normal(size=n)
            for m in (a, a.T, np.asfortranarray(a)):  # the observer solves with Jᵀ (a view)
                np.testing.assert_array_equal(solve(m, b), np.linalg.solve(m, b))


def test_other_inputs_and_a_singular_matrix_are_numpy_solve():
    a = np.array([[2.0, 1.0], [1.0, 3.0]])
    np.testing.assert_array_equal(solve(a.tolist(), [1, 2]), np.linalg.solve(a, [1, 2]))
    np.testing.assert_array_equal(
        solve(a, np.ones((2, 3))), np.linalg.solve(a, np.ones((2, 3)))
    )  # a matrix right-hand side
    with pytest.warns(RuntimeWarning), pytest.raises(np.linalg.LinAlgError, match='Singular'):
        solve(np.zeros((6, 6)), np.ones(6))
