# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
# Not in the thesis: an object that turns a quarter turn −π/2 (clockwise) while it is carried 1.5 m along x
# and lifted 0.2 m, three robots on a ring (ch4_sim_3robots's, K_f = 0), 40 % mismatch. With turn_ccw_3robots it is the yaw-reversal
# pair of the thesis-scenario work: the same motion in both signs (docs/control.md).
name: turn_cw_3robots
description: quarter turn -pi/2 with a 0.2 m rise, 3 robots, 40 % mismatch (not in the thesis)
thesis: Ch. 4.5 (extension; yaw in both signs)
params: thesis_sim
law: vdc
gains:
  vdc: {K_B: 25.0, K_a: 15.0, K_o: 50.0, K_lambda: 5.0, rho_o: 0.7, rho_B: 0.8, rho_a: 0.8, K_f: 0.0, lambda_f: 20.0}
  computed_torque: ch4_sim
  sliding_mode: ch7_sim_sampled
  sliding_mode_wang: ch7_sim_sampled
  sliding_mode_conventional: ch7_sim_sampled
  vdc_lyapunov: ch5_sim_reduced
  backstepping: {K1_o: 5.0, K2_o: 50.0, K3_o: 0.2, rho_o: 0.7, K2_B: 25.0, K3_B: 0.1, K_a: 15.0, rho_B: 0.8, rho_a: 0.8, K_f: 0.0, lambda_f: 20.0}
# As ch4_sim: 200 Hz, 500 Hz for the sliding-mode laws (docs/laws.md).
control_period: {default: 0.005, sliding_mode: 0.002, sliding_mode_wang: 0.002, sliding_mode_conventional: 0.002}
duration: 14.0
robots: {layout: ring, count: 3, radius: 0.5, height: 0.0}
trajectory: {type: point_to_point, start: [2.0, 0.5, 1.0, 0.0], goal: [3.5, 0.5, 1.2, -1.5707963267948966], duration: 12.0}
internal_force: {lambda_d: [0.0, 0.0, 0.0]}
workspace: {x: [-2.0, 6.0], y: [-3.0, 4.0], z: [0.5, 1.5]}
divergence: {position: 0.3, orientation: 0.5}
world:
  truth:
    # 40 % model mismatch: the simulated links and object are heavier than the controllers believe.
    mass_scale: {object: 1.4, link_1: 1.4, link_2: 1.4, link_3: 1.4, link_4: 1.4}
    inertia_scale: {object: 1.4, link_1: 1.4, link_2: 1.4, link_3: 1.4, link_4: 1.4}
