# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""The default world of the sim node when no world file is given: N robots around the object."""

from __future__ import annotations

import math
from collections.abc import Sequence

#: Object pose per parameter set when none is given: x y z [m] roll pitch yaw [rad]
#: (thesis Ch. 5.5 starts at z_o = 1 m; the lab robot holds the object at z ~ 0.45 m).
DEFAULT_OBJECT_POSE = {
    'thesis_sim': (0.0, 0.0, 1.0, 0.0, 0.0, 0.0),
    'mob_ets': (0.0, 0.0, 0.45, 0.0, 0.0, 0.0),
}


def default_world(
    params: str,
    n_robots: int,
    grasp_radius: float = 0.0,
    object_pose: Sequence[float] | None = None,
) -> dict:
    """World dict (schema of :class:`mmr_sim.config.WorldConfig`) with grasps on a circle.

    Robot i (1-based) grasps at angle θ_i = -π/2 + 2π (i-1)/N about the object's z axis, at
    ``grasp_radius`` [m] from the object origin (0: half the object's y size, i.e. on its ±y
    faces for N = 2), with the grasp frame's x axis (the arm's approach direction) pointing at
    the object's centre.
    """
    from mmr_description import PARAMETER_SETS, parameters

    if params not in PARAMETER_SETS:
        raise ValueError(f'params: unknown parameter set {params!r}; known: {PARAMETER_SETS}')
    if n_robots < 1:
        raise ValueError(f'robots: {n_robots} must be at least 1')
    if grasp_radius < 0.0 or not math.isfinite(grasp_radius):
        raise ValueError(f'grasp_radius: {grasp_radius} must be a non-negative number [m]')
    if grasp_radius == 0.0:
        grasp_radius = float(parameters(params)['object']['size'][1]) / 2.0
    pose = tuple(object_pose) if object_pose else DEFAULT_OBJECT_POSE[params]
    if len(pose) != 6:
        raise ValueError(f'object_pose: expected 6 numbers (x y z roll pitch yaw), got {pose}')
    robots = []
    for i in range(n_robots):
        th = -math.pi / 2.0 + 2.0 * math.pi * i / n_robots
        robots.append(
            {
                'name': f'mmr{i + 1}',
                'grasp': [
                    grasp_radius * math.cos(th),
                    grasp_radius * math.sin(th),
                    0.0,
                    0.0,
                    0.0,
                    th + math.pi,
                ],
            }
        )
    return {'params': params, 'object': {'pose': list(pose)}, 'robots': robots}
