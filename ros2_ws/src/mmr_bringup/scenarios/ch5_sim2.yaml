# Thesis Ch. 5.5, second trajectory: (2, 0.5, 1, 0) -> (5, 0.7, 1, 0) along x with a sinusoid
# along y; lambda_Id = [5, 0, 0] (the internal-force test of Figs. 5.9, 5.13). Duration 20 s,
# amplitude 0.25 m CHOSEN.
name: ch5_sim2
description: Ch. 5 simulation 2, sinusoid with internal-force reference
thesis: Ch. 5.5, Figs. 5.9-5.13
params: thesis_sim
law: vdc
gains: {vdc: ch4_sim, computed_torque: ch4_sim, sliding_mode: ch7_sim_sampled, sliding_mode_wang: ch7_sim_sampled, sliding_mode_conventional: ch7_sim_sampled, vdc_lyapunov: ch5_sim_reduced, backstepping: ch6_sim}
# As ch4_sim: 200 Hz, 500 Hz for the sliding-mode laws (docs/laws.md).
control_period: {default: 0.005, sliding_mode: 0.002, sliding_mode_wang: 0.002, sliding_mode_conventional: 0.002}
duration: 22.0
robots:
  # ^oT_ic: each hand grasps one of the object's +-y faces, approaching along +-y.
  - {name: mmr1, grasp: [0.0, -0.5, 0.0, 0.0, 0.0, 1.5707963267948966]}
  - {name: mmr2, grasp: [0.0, 0.5, 0.0, 0.0, 0.0, -1.5707963267948966]}
trajectory: {type: sinusoid_y, start: [2.0, 0.5, 1.0, 0.0], goal: [5.0, 0.7, 1.0, 0.0], duration: 20.0, amplitude: 0.25, periods: 1}
internal_force: {lambda_d: [5.0, 0.0, 0.0]}
workspace: {x: [0.0, 7.0], y: [-1.5, 2.5], z: [0.5, 1.5]}
# The divergence guard (docs/safety.md): the object 0.3 m or 0.5 rad from its desired pose for
# 3 periods ends the run with the emergency stop. The laws that hold keep it below 0.15 m.
divergence: {position: 0.3, orientation: 0.5}
world:
  truth:
    # 30 % model mismatch: the simulated links and object are heavier than the controllers
    # believe (the nominal URDF); this is what the adaptive laws exist for.
    mass_scale: {object: 1.3, link_1: 1.3, link_2: 1.3, link_3: 1.3, link_4: 1.3}
    inertia_scale: {object: 1.3, link_1: 1.3, link_2: 1.3, link_3: 1.3, link_4: 1.3}
