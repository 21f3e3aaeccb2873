# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
# Not in the thesis: an object that turns a quarter turn +π/2 (counter-clockwise) while it is carried 1.5 m along x
# and lifted 0.2 m, two robots on the object's ±y faces (ch5_sim1's), 40 % mismatch. With turn_cw_2robots it is the yaw-reversal
# pair of the thesis-scenario work: the same motion in both signs (docs/control.md).
name: turn_ccw_2robots
description: quarter turn +pi/2 with a 0.2 m rise, 2 robots, 40 % mismatch (not in the thesis)
thesis: Ch. 4.5 (extension; yaw in both signs)
params: thesis_sim
law: vdc
gains: {vdc: ch4_sim, computed_torque: ch4_sim, sliding_mode: ch7_sim_sampled, sliding_mode_wang: ch7_sim_sampled, sliding_mode_conventional: ch7_sim_sampled, vdc_lyapunov: ch5_sim_reduced, backstepping: ch6_sim}
# As ch4_sim: 200 Hz, 500 Hz for the sliding-mode laws (docs/laws.md).
control_period: {default: 0.005, sliding_mode: 0.002, sliding_mode_wang: 0.002, sliding_mode_conventional: 0.002}
duration: 14.0
robots:
  - {name: mmr1, grasp: [0.0, -0.5, 0.0, 0.0, 0.0, 1.5707963267948966]}
  - {name: mmr2, grasp: [0.0, 0.5, 0.0, 0.0, 0.0, -1.5707963267948966]}
trajectory: {type: point_to_point, start: [2.0, 0.5, 1.0, 0.0], goal: [3.5, 0.5, 1.2, 1.5707963267948966], duration: 12.0}
internal_force: {lambda_d: [0.0, 0.0, 0.0]}
workspace: {x: [-2.0, 6.0], y: [-3.0, 4.0], z: [0.5, 1.5]}
divergence: {position: 0.3, orientation: 0.5}
world:
  truth:
    # 40 % model mismatch: the simulated links and object are heavier than the controllers believe.
    mass_scale: {object: 1.4, link_1: 1.4, link_2: 1.4, link_3: 1.4, link_4: 1.4}
    inertia_scale: {object: 1.4, link_1: 1.4, link_2: 1.4, link_3: 1.4, link_4: 1.4}
