# Thesis Ch. 6.4, test 2: the same start and goal as test 1 with a sinusoid along y (the
# backstepping-vs-computed-torque comparison of Figs. 6.10-6.12). Duration 40 s, amplitude 0.3 m
# CHOSEN.
name: ch6_exp2
description: Ch. 6 experiment 2, sinusoidal trajectory
thesis: Ch. 6.4, Figs. 6.8-6.12
params: mob_ets
law: vdc
# Simulated Mob_ETS: the mob_ets_sim gain set (docs/control.md); on the robots use ch4_exp.
gains: {vdc: mob_ets_sim, computed_torque: ch4_exp, sliding_mode: ch7_exp, sliding_mode_wang: ch7_exp, sliding_mode_conventional: ch7_exp, vdc_lyapunov: mob_ets_sim, backstepping: mob_ets_sim}
duration: 42.0
# The travel is mostly along y here: the hands grasp the +-x faces so that, with the platforms
# backing along the travel, the waists stay inside the MX-64T range (+-2.6 rad).
robots:
  - {name: mmr1, grasp: [-0.15, 0.0, 0.0, 0.0, 0.0, 0.0]}
  - {name: mmr2, grasp: [0.15, 0.0, 0.0, 0.0, 0.0, 3.141592653589793]}
trajectory: {type: sinusoid_y, start: [0.1, -0.1, 0.42, 0.0], goal: [3.0, 5.0, 0.47, 0.0], duration: 40.0, amplitude: 0.3, periods: 1}
workspace: {x: [-1.0, 4.0], y: [-1.0, 6.0], z: [0.3, 0.6]}
# The divergence guard (docs/safety.md): the object 0.15 m or 0.5 rad from its desired pose for
# 3 periods ends the run with the emergency stop (the Mob_ETS team is about a third the size).
divergence: {position: 0.15, orientation: 0.5}
