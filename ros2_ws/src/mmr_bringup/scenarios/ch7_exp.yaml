# Thesis Ch. 7.5: Mob_ETS, (0.1, -0.1, 0.42, 0) -> (4, 0, 0.48, 0), displacement along x, y and
# z. Duration 40 s CHOSEN.
name: ch7_exp
description: Ch. 7 experiment trajectory on the lab robots' parameter set
thesis: Ch. 7.5, Figs. 7.10-7.11
params: mob_ets
law: vdc
# Simulated Mob_ETS: the mob_ets_sim gain set (docs/control.md); on the robots use ch4_exp.
gains: {vdc: mob_ets_sim, computed_torque: ch4_exp, sliding_mode: ch7_exp, sliding_mode_wang: ch7_exp, sliding_mode_conventional: ch7_exp, vdc_lyapunov: mob_ets_sim, backstepping: mob_ets_sim}
duration: 42.0
robots:
  - {name: mmr1, grasp: [0.0, -0.2, 0.0, 0.0, 0.0, 1.5707963267948966]}
  - {name: mmr2, grasp: [0.0, 0.2, 0.0, 0.0, 0.0, -1.5707963267948966]}
trajectory: {type: point_to_point, start: [0.1, -0.1, 0.42, 0.0], goal: [4.0, 0.0, 0.48, 0.0], duration: 40.0}
workspace: {x: [-1.0, 5.0], y: [-1.5, 1.5], z: [0.3, 0.6]}
# The divergence guard (docs/safety.md): the object 0.15 m or 0.5 rad from its desired pose for
# 3 periods ends the run with the emergency stop (the Mob_ETS team is about a third the size).
divergence: {position: 0.15, orientation: 0.5}
