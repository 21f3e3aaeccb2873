# Thesis Ch. 4.6 as the lab ran it: ch4_exp at the printed 0.015 s sampling, for the hardware
# and the lab twin (`mmr run ch4_exp_lab --backend hw --twin`, docs/hw.md "Twin"); the gain set
# mob_ets_lab is mob_ets_sim with the adaptation rates / 10 (gains.yaml: what 15 ms needs).
# Duration 30 s and amplitude 0.2 m are CHOSEN (not printed).
name: ch4_exp_lab
description: Ch. 4 experiment at the lab's 15 ms sampling (the lab twin)
thesis: Ch. 4.6, Figs. 4.10-4.15
params: mob_ets
law: vdc
gains: {vdc: mob_ets_lab, computed_torque: ch4_exp, sliding_mode: ch7_exp, sliding_mode_wang: ch7_exp, sliding_mode_conventional: ch7_exp, vdc_lyapunov: mob_ets_sim, backstepping: mob_ets_sim}
duration: 32.0
robots:
  - {name: mmr1, grasp: [0.0, -0.2, 0.0, 0.0, 0.0, 1.5707963267948966]}
  - {name: mmr2, grasp: [0.0, 0.2, 0.0, 0.0, 0.0, -1.5707963267948966]}
trajectory: {type: sinusoid_y, start: [0.1, -0.1, 0.42, 0.0], goal: [3.0, -0.1, 0.47, 0.0], duration: 30.0, amplitude: 0.2, periods: 1}
internal_force: {lambda_d: [0.0, 0.0, 0.0]}
workspace: {x: [-1.0, 4.0], y: [-1.5, 1.5], z: [0.3, 0.6]}
# The divergence guard (docs/safety.md): the object 0.15 m or 0.5 rad from its desired pose for
# 3 periods ends the run with the emergency stop (the Mob_ETS team is about a third the size).
divergence: {position: 0.15, orientation: 0.5}
control_period: 0.015          # [s] the printed sampling (Ch. 4.6)
