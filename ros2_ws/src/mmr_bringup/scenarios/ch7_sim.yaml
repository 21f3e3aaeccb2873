# Thesis Ch. 7.4: the object trajectory given by its velocity
# x_od' = [cos(sin t + pi/2), sin(sin t + pi/2), 0, cos t + 0.01 cos t], lambda_Id = [5, 0, 0].
# Start pose and the 12 s duration CHOSEN (not printed). The team starts in motion (world
# start_in_motion): x_od'(0) = [0, 1, 0, 1.01] is a velocity step from rest (at rest: VDC
# diverged in 0.20 s, docs/laws.md).
name: ch7_sim
description: Ch. 7 simulation, velocity-defined trajectory at its printed speed, started in motion
thesis: Ch. 7.4, Figs. 7.3-7.8
params: thesis_sim
law: vdc
gains: {vdc: ch4_sim, computed_torque: ch4_sim, sliding_mode: ch7_sim_sampled, sliding_mode_wang: ch7_sim_sampled, sliding_mode_conventional: ch7_sim_sampled, vdc_lyapunov: ch5_sim_reduced, backstepping: ch6_sim}
# As ch4_sim: 200 Hz, 500 Hz for the sliding-mode laws (docs/laws.md).
control_period: {default: 0.005, sliding_mode: 0.002, sliding_mode_wang: 0.002, sliding_mode_conventional: 0.002}
duration: 12.0
robots:
  # ^oT_ic: each hand grasps one of the object's +-y faces, approaching along +-y.
  - {name: mmr1, grasp: [0.0, -0.5, 0.0, 0.0, 0.0, 1.5707963267948966]}
  - {name: mmr2, grasp: [0.0, 0.5, 0.0, 0.0, 0.0, -1.5707963267948966]}
trajectory: {type: velocity_ch7, start: [2.0, 0.5, 1.0, 0.0], duration: 12.0}
internal_force: {lambda_d: [5.0, 0.0, 0.0]}
workspace: {x: [0.0, 5.0], y: [-1.0, 12.0], z: [0.5, 1.5]}
# The divergence guard (docs/safety.md): the object 0.3 m or 0.5 rad from its desired pose for
# 3 periods ends the run with the emergency stop. The laws that hold keep it below 0.15 m.
divergence: {position: 0.3, orientation: 0.5}
world:
  start_in_motion: true
  truth:
    # 30 % model mismatch: the simulated links and object are heavier than the controllers
    # believe (the nominal URDF); this is what the adaptive laws exist for.
    mass_scale: {object: 1.3, link_1: 1.3, link_2: 1.3, link_3: 1.3, link_4: 1.3}
    inertia_scale: {object: 1.3, link_1: 1.3, link_2: 1.3, link_3: 1.3, link_4: 1.3}
