# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""Small dense solves of the control period, without numpy's per-call wrapping.

``np.linalg.solve`` of a 6×6 system is a LAPACK ``dgesv`` (numpy's ``_umath_linalg.solve1``
gufunc) wrapped in Python: type promotion, shape checks and an ``errstate`` context cost about
three times the solve itself (≈ 8 µs of 11 on the dev machine). :func:`solve` calls the same
gufunc on float64 arrays, so the result is the same to the bit; a singular matrix (non-finite
solution) goes through ``np.linalg.solve`` again, which raises its ``LinAlgError`` (after the
gufunc's RuntimeWarning "invalid value": numpy's ``errstate`` context that would silence it
costs as much as the solve).
"""

from __future__ import annotations

import math

import numpy as np

try:  # numpy's LAPACK gesv gufunc, what np.linalg.solve calls for a vector right-hand side
    from numpy.linalg import _umath_linalg

    _SOLVE1 = _umath_linalg.solve1
except (ImportError, AttributeError):  # pragma: no cover - another numpy layout
    _SOLVE1 = None

__all__ = ['solve']

_F64 = np.dtype(np.float64)


def solve(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``np.linalg.solve(a, b)`` for an (n, n) matrix and an (n,) vector, the same result.

    Raises
    ------
    numpy.linalg.LinAlgError
        ``a`` is singular (as ``np.linalg.solve``).
    """
    if (
        _SOLVE1 is not None
        and type(a) is np.ndarray
        and type(b) is np.ndarray
        and a.dtype == _F64
        and b.dtype == _F64
        and a.ndim == 2
        and b.ndim == 1
        and a.shape[0] == a.shape[1] == b.shape[0]
    ):
        try:
            x = _SOLVE1(a, b, signature='dd->d')  # singular: NaN here, LinAlgError below
        except RuntimeWarning:  # warnings as errors
            pass
        else:
            if math.isfinite(x @ x):
                return x
    return np.linalg.solve(a, b)
