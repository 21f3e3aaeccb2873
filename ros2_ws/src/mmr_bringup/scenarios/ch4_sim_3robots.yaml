# Ch. 4.5 trajectory carried by three robots spaced evenly around the object: the same code, only
# the scenario changes (the VDC promise).
name: ch4_sim_3robots
description: Ch. 4 simulation trajectory with three robots on a ring, 30 % mismatch
thesis: Ch. 4.5 (extension to N = 3)
params: thesis_sim
law: vdc
# The Ch. 4 simulation gains without the internal-force velocity loop (K_f = 0): with three
# robots on a ring the loop of (4.16) is unstable at K_f = 0.001; the feedforward of F_int^d in
# (4.20) alone holds the internal force (docs/control.md).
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
duration: 22.0
robots: {layout: ring, count: 3, radius: 0.5, height: 0.0}
trajectory: {type: sinusoid_y, start: [2.0, 0.5, 1.0, 0.0], goal: [5.0, 0.5, 1.0, 0.0], duration: 20.0, amplitude: 0.25, periods: 1}
internal_force: {lambda_d: [0.0, 0.0, 0.0]}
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
