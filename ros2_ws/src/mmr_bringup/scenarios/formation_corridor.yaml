# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
# Ch. 3.5, second test: straight line through a corridor, the formation reconfigures before it.
kind: formation                 # the Ch. 3 formation (docs/formation.md), not a transport
name: formation_corridor
description: "Ch. 3 formation: reconfiguration through a corridor"
thesis: Ch. 3.5, Figs. 3.7-3.8
params: mob_ets
control_period: 0.005
duration: 55.0                  # [s] leader 50 s + 5 s at rest
leader:
  start: [2.0, 2.0, 0.0]        # printed P_i
  end: [10.0, 2.0, 0.0]         # printed P_f
  duration: 50.0                # [s] CHOSEN (peak speed 0.35 m/s)
  periods: 0                    # straight line
formation:
  d: 0.2
  p: 2
  K_lf: [0.05, 0.05]
  rate_limit: [0.3, 0.3]
  v_max: 0.6
  w_max: 2.5
  accel_limit: [1.0, 4.0]       # [m/s^2, rad/s^2] slew of the commanded u_f (wheel traction)
platform:
  K_o: 2.0
  K_w: 0.2
  K_a: 0.3
  rho_o: 0.7
  rho_w: 0.8
  rho_a: 0.8
  tau_max: 0.6                  # [N.m] below traction 1.5 * 11 N * 0.05 m = 0.8 N.m
  lambda_f: 0.0
  theta_scale: 0.8
arm:
  q_hold: [0.0, 1.2, -2.4, 0.0]
  bandwidth: 20.0              # [rad/s] joint PD, critically damped on each joint's inertia
# The corridor is not dimensioned in the thesis: CHOSEN 2.5 m long, 0.9 m wide, centred on the
# leader's line; virtual walls (segments), checked geometrically against the platform footprints.
corridor: {x: [5.0, 7.5], y: [1.55, 2.45]}
followers:
  - name: mmr1
    start: [1.5, 1.0, 0.0]      # printed P_f1
    # outside (3.40), inside (3.41), drop back in line (the distance of (3.40), the bearing of
    # (3.41): its point is past the corridor then), outside (3.40); l [m], psi [rad]
    ranges: [[1.2, 1.4, 3.8, 4.0], [1.0, 1.2, 3.09, 3.19], [1.2, 1.4, 3.09, 3.19],
             [1.2, 1.4, 3.8, 4.0]]
    switch_x: [4.4, 8.8, 9.4]   # leader x [m]: "just before entering inside the corridor"
  - name: mmr2
    start: [1.5, 3.0, 0.0]      # printed P_f2
    ranges: [[1.0, 1.2, 1.8, 2.1], [0.5, 0.7, 3.09, 3.19], [1.0, 1.2, 1.8, 2.1]]
    switch_x: [3.6, 9.6]        # merges before and leaves after mmr1 (docs/formation.md)
