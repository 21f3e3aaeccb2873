# Thesis Ch. 7.4, the velocity-defined trajectory at a tenth of its speed: the printed
# x_od' = [cos(sin t + pi/2), sin(sin t + pi/2), 0, cos t + 0.01 cos t] with the translational
# rates and the yaw rate x 0.1 (0.1 m/s, yaw +-0.1 rad), started by a 2 s septic ramp, lambda_Id
# = [5, 0, 0]. CHOSEN (docs/laws.md, measured): ch7_sim itself (1 m/s from rest, a velocity step
# at t = 0, yaw +-1 rad, i.e. the outer hand at ~2 m/s) needs driven-wheel torques far beyond the
# traction of this robot's wheels and diverges with every Ch. 7 law (and with vdc).
name: ch7_sim_slow
description: Ch. 7.4 velocity trajectory at 0.1 of its speed, 2 s ramp (the Ch. 7 comparison runs)
thesis: Ch. 7.4, Figs. 7.5-7.8
params: thesis_sim
law: sliding_mode
gains: {vdc: ch4_sim, computed_torque: ch4_sim, sliding_mode: ch7_sim_sampled, sliding_mode_wang: ch7_sim_sampled, sliding_mode_conventional: ch7_sim_sampled, vdc_lyapunov: ch5_sim_reduced, backstepping: ch6_sim}
# As ch4_sim: 200 Hz, 500 Hz for the sliding-mode laws (docs/laws.md).
control_period: {default: 0.005, sliding_mode: 0.002, sliding_mode_wang: 0.002, sliding_mode_conventional: 0.002}
duration: 12.0
robots:
  # ^oT_ic: each hand grasps one of the object's +-y faces, approaching along +-y (as ch7_sim).
  # heading: both platforms backing along the object's own start of travel, as the Ch. 7
  # figures of docs/laws.md were measured (the default now backs each along its own hand's,
  # 27 degrees either side of this for the object's start of yaw; not measured on the Ch. 7 laws).
  - {name: mmr1, grasp: [0.0, -0.5, 0.0, 0.0, 0.0, 1.5707963267948966], heading: -1.5607964934607301}
  - {name: mmr2, grasp: [0.0, 0.5, 0.0, 0.0, 0.0, -1.5707963267948966], heading: -1.5607964934607301}
trajectory: {type: velocity_ch7, start: [2.0, 0.5, 1.0, 0.0], duration: 12.0, scale: 0.1, yaw_scale: 0.1, ramp: 2.0}
internal_force: {lambda_d: [5.0, 0.0, 0.0]}
workspace: {x: [0.0, 5.0], y: [-1.0, 12.0], z: [0.5, 1.5]}
# The divergence guard (docs/safety.md): the object 0.3 m or 0.5 rad from its desired pose for
# 3 periods ends the run with the emergency stop. The laws that hold keep it below 0.15 m.
divergence: {position: 0.3, orientation: 0.5}
world:
  truth:
    # 30 % model mismatch, as ch7_sim.
    mass_scale: {object: 1.3, link_1: 1.3, link_2: 1.3, link_3: 1.3, link_4: 1.3}
    inertia_scale: {object: 1.3, link_1: 1.3, link_2: 1.3, link_3: 1.3, link_4: 1.3}
