# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
# Ch. 3.5, first test: the virtual leader on a sinusoid along x, two followers (docs/formation.md).
kind: formation                 # the Ch. 3 formation (docs/formation.md), not a transport
name: formation_sinusoid
description: "Ch. 3 formation: virtual leader on a sinusoid, two followers"
thesis: Ch. 3.5, Figs. 3.5-3.6
params: mob_ets                 # the lab platforms (Ch. 3 "EtsRob"), arms held still
control_period: 0.005           # [s] Ch. 3.5: "The sampling time is set at 0.005 seconds"
duration: 45.0                  # [s] sim time of a run (leader 40 s + 5 s at rest)
leader:
  start: [0.0, 1.05, 0.69]      # [x_l, y_l, phi_l] [m, m, rad] (printed P_i)
  end: [4.05, 1.05, 0.69]       # printed P_f; phi = 0.69 at both ends fixes A = 0.532 m (1 period)
  duration: 40.0                # [s] not printed: CHOSEN (peak path speed 0.28 m/s)
  periods: 1                    # not printed: one period, the gentlest sine with these headings
formation:
  d: 0.2                        # [m] axle -> controlled point (Mob_ETS: CG-to-front 0.05 + 0.15)
  p: 2                          # bump order (3.20), not printed
  K_lf: [0.05, 0.05]            # [m/s, rad/s] K_lf of (3.26), not printed: CHOSEN
  rate_limit: [0.3, 0.3]        # [m/s, rad/s] saturation of (3.26) outside/at the range edges
  v_max: 0.6                    # [m/s] u_fmax (Mob_ETS top speed 1.05 m/s)
  w_max: 2.5                    # [rad/s]
  accel_limit: [1.0, 4.0]       # [m/s^2, rad/s^2] slew of the commanded u_f (wheel traction)
platform:                       # (3.34)-(3.38); Ch. 3.5 gains except K_a (docs/formation.md)
  K_o: 2.0                      # K_of = diag(2)
  K_w: 0.2                      # K_fw: printed 2 (see K_a)
  K_a: 0.3                      # K_af: printed 5; 5 + 2 is unstable at 5 ms on Mob_ETS wheels
  rho_o: 0.7                    # rho_of
  rho_w: 0.8                    # rho_afw
  rho_a: 0.8                    # rho_afw
  tau_max: 0.6                  # [N.m] below traction 1.5 * 11 N * 0.05 m = 0.8 N.m
  lambda_f: 0.0                 # (3.34)
  theta_scale: 0.8              # initial estimates 80 % of the URDF values (uncertain model)
arm:
  q_hold: [0.0, 1.2, -2.4, 0.0] # [rad] folded over the deck
  bandwidth: 20.0              # [rad/s] joint PD, critically damped on each joint's inertia
followers:
  - name: mmr1
    start: [0.0, 0.5, 0.0]      # printed P_f1
    ranges: [[1.0, 1.4, 4.0, 4.2]]     # (3.39): l [m], psi [rad]
  - name: mmr2
    start: [0.0, 1.5, 0.0]      # printed P_f2
    ranges: [[0.8, 1.1, 1.6, 1.8]]     # (3.39)
