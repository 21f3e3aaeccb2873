# Named gain sets of the thesis, per control law: {law: {set: {gain: value}}}.
# `_required` lists the gains a set (or an inline `gains:` mapping in a scenario) must give;
# `_optional` the ones it may give. Scalars multiply identity matrices of the right size.
# Where the thesis prints no value, the number is marked CHOSEN and docs/control.md says why.

vdc:
  _required: [K_B, K_a, K_o, K_lambda, rho_o, rho_B, rho_a]
  _optional: [K_f, lambda_f]
  # Ch. 4.5 (simulation): K_Bij = 25, K_aij = 15, K_o = 50, K_lambda = 5, rho_o = 0.7,
  # rho_Bij = 0.8, rho_aij = 0.8.
  ch4_sim:
    K_B: 25.0        # (4.21) rigid-body velocity gain [N.s/m] / [N.m.s/rad]
    K_a: 15.0        # (4.23) actuator velocity gain [N.m.s/rad]
    K_o: 50.0        # (4.19) object velocity gain
    K_lambda: 5.0    # (4.15) pose-error gain [1/s]
    rho_o: 0.7       # (4.19) object adaptation gain
    rho_B: 0.8       # (4.21) rigid-body adaptation gain
    rho_a: 0.8       # (4.23) actuator adaptation gain
    K_f: 0.001       # (4.16) internal-force gain [m/(N.s)] CHOSEN (not printed; docs/control.md)
    lambda_f: 20.0   # (4.17) internal-force filter bandwidth [1/s] CHOSEN (not printed)
  # Ch. 4.6 (experiment, Mob_ETS): 2.5, 1.5, 5, 5, 0.7, 0.8, 0.8; sampling 0.015 s.
  ch4_exp:
    K_B: 2.5
    K_a: 1.5
    K_o: 5.0
    K_lambda: 5.0
    rho_o: 0.7
    rho_B: 0.8
    rho_a: 0.8
    K_f: 0.001       # CHOSEN
    lambda_f: 20.0   # CHOSEN
  # The lab robot's parameter set in simulation: the Ch. 4.6 set with K_B, K_a and K_o / 10.
  # CHOSEN: the simulated Mob_ETS has 0.1-0.3 kg links with inertias of 1e-4 kg.m^2 and no
  # rotor inertia (the MX-64T's geared rotor is not in the URDF), so the printed K_B = 2.5 makes
  # the sampled per-link loops diverge at 5 ms (measured; docs/control.md). On the robots, whose
  # geared motors add inertia, use ch4_exp.
  mob_ets_sim:
    K_B: 0.25
    K_a: 0.15
    K_o: 0.5
    K_lambda: 5.0
    rho_o: 0.7
    rho_B: 0.8
    rho_a: 0.8
    K_f: 0.0         # the (4.16) loop diverges here at K_f = 0.001 (ch5_exp, measured); the
    lambda_f: 20.0   # feedforward of (4.20) holds lambda_Id = [1, 0, 0] (1.9 N of 2 N)

computed_torque:
  # The baseline of Ch. 4.6 / 6.4: the thesis prints no gains for it. CHOSEN so that its
  # nominal closed loop has the same bandwidth as the VDC loop (K_lambda = 5 [1/s]).
  _required: [K_p, K_d]
  _optional: []
  ch4_sim:
    K_p: 25.0        # [1/s^2] task-space position gain (critically damped with K_d = 10)
    K_d: 10.0        # [1/s]
  ch4_exp:
    K_p: 25.0
    K_d: 10.0
