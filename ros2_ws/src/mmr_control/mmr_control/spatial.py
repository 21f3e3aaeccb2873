# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""Spatial algebra of virtual decomposition control (VDC), thesis Ch. 2.2.1 and (4.2).

Conventions (docs/vdc_core.md):

* a twist ``V = [v; w]`` (6,) is the linear velocity [m/s] of a frame's origin and its angular
  velocity [rad/s], both expressed in that frame (body-frame twist), linear part first, like
  pinocchio's ``pin.Motion``;
* a wrench ``F = [f; n]`` (6,) is a force [N] and a moment [N·m] about the frame's origin,
  expressed in that frame, force first, like ``pin.Force``;
* ``^A U_B`` (6, 6) transforms a wrench from frame B to frame A, ``^A F = ^A U_B ^B F``, and its
  transpose transforms twists of rigidly connected frames the other way,
  ``^B V = ^A U_B^T ^A V`` (2.28).

With ``M = pin.SE3(^A R_B, ^A r_AB)`` (the placement of B in A)::

    ^A U_B   == M.toDualActionMatrix()          # acts on pin.Force
    ^A U_B^T == M.toActionMatrixInverse()       # == M.inverse().toActionMatrix(), on pin.Motion

The hot paths of :mod:`mmr_control.vdc` do not call these functions per body; they are the
readable reference the fast code is tested against.
"""

import numpy as np


def cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``a × b`` (3,) of two 3-vectors: the floating-point operations of ``np.cross`` in the
    same order, so the same bits (tested), at about 1 µs where ``np.cross``, general over axes
    and broadcasting, takes 25 µs; the control periods call it for single vectors."""
    a0, a1, a2 = np.asarray(a, dtype=float).tolist()
    b0, b1, b2 = np.asarray(b, dtype=float).tolist()
    return np.array([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0])


def skew(v: np.ndarray) -> np.ndarray:
    """Skew-symmetric matrix ``S(v)`` with ``S(v) x = v × x`` (2.26).

    Parameters
    ----------
    v : (3,) array

    Returns
    -------
    (3, 3) array
    """
    return np.array(
        [
            [0.0, -v[2], v[1]],
            [v[2], 0.0, -v[0]],
            [-v[1], v[0], 0.0],
        ]
    )


def transform_matrix(rotation: np.ndarray, translation: np.ndarray) -> np.ndarray:
    """Force/moment transformation ``^A U_B`` from frame B to frame A (4.2).

    .. math::
        {}^A U_B = \\begin{bmatrix} {}^A R_B & 0 \\\\ S({}^A r_{AB})\\,{}^A R_B & {}^A R_B
        \\end{bmatrix}

    Parameters
    ----------
    rotation : (3, 3) array
        ``^A R_B``, the orientation of B in A.
    translation : (3,) array
        ``^A r_AB`` [m], the origin of B from the origin of A, in A's coordinates.

    Returns
    -------
    (6, 6) array
        ``^A U_B``; equals ``pin.SE3(rotation, translation).toDualActionMatrix()``.

    Notes
    -----
    The printed (2.25) omits the factor ``^A R_B`` in the lower-left block; (4.2) is right.
    """
    R = np.asarray(rotation, dtype=float)
    U = np.zeros((6, 6))
    U[:3, :3] = R
    U[3:, 3:] = R
    U[3:, :3] = skew(np.asarray(translation, dtype=float)) @ R
    return U


def transform_matrix_inverse(rotation: np.ndarray, translation: np.ndarray) -> np.ndarray:
    """``^B U_A = (^A U_B)^{-1}`` for the same arguments as :func:`transform_matrix`.

    Returns
    -------
    (6, 6) array
    """
    R = np.asarray(rotation, dtype=float)
    return transform_matrix(R.T, -R.T @ np.asarray(translation, dtype=float))


def transform_matrix_from_homogeneous(T: np.ndarray) -> np.ndarray:
    """``^A U_B`` (6, 6) from the homogeneous placement ``^A T_B`` (4, 4) of B in A (4.2)."""
    T = np.asarray(T, dtype=float)
    return transform_matrix(T[:3, :3], T[:3, 3])


def twist_to_child(U: np.ndarray, V_parent: np.ndarray) -> np.ndarray:
    """Twist of a rigidly attached frame B from the twist of A, ``^B V = ^A U_B^T ^A V`` (2.28).

    Parameters
    ----------
    U : (6, 6) array
        ``^A U_B``.
    V_parent : (6,) array
        ``^A V`` [m/s, rad/s].

    Returns
    -------
    (6,) array
    """
    return U.T @ V_parent


def wrench_to_parent(U: np.ndarray, F_child: np.ndarray) -> np.ndarray:
    """Wrench at frame B expressed at frame A, ``^A F = ^A U_B ^B F`` (2.33), (4.4).

    Parameters
    ----------
    U : (6, 6) array
        ``^A U_B``.
    F_child : (6,) array
        ``^B F`` [N, N·m].

    Returns
    -------
    (6,) array
    """
    return U @ F_child


def motion_cross(V: np.ndarray) -> np.ndarray:
    """Spatial cross product on twists, ``V ×`` (6, 6), for ``[linear; angular]`` ordering.

    ``motion_cross(V) @ X`` is the derivative of a twist ``X`` carried by a frame moving with
    twist ``V`` (pinocchio's ``Motion.cross``).

    Parameters
    ----------
    V : (6,) array

    Returns
    -------
    (6, 6) array
        ``[[S(w), S(v)], [0, S(w)]]``.
    """
    X = np.zeros((6, 6))
    Sw = skew(V[3:])
    X[:3, :3] = Sw
    X[:3, 3:] = skew(V[:3])
    X[3:, 3:] = Sw
    return X


def force_cross(V: np.ndarray) -> np.ndarray:
    """Dual spatial cross product ``V ×*`` (6, 6) on wrenches, ``= -motion_cross(V).T``."""
    return -motion_cross(V).T
