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
  # The lab robot's parameter set in simulation (5 ms): the Ch. 4.6 set with K_B, K_a and K_o / 10.
  # CHOSEN when the simulated Mob_ETS had no rotor inertia (its 1e-4 kg.m^2 links made the printed
  # K_B = 2.5 diverge at 5 ms), and by 2026-12-23 even this set diverged on every lab scenario
  # (ch4/5/6_1/6_2/7_exp at 9.7/24.0/16.3/16.0/17.5 s). With the motors modelled (2026-12-24,
  # docs/sim.md "Motors") it carries them all: 0.032-0.057 mm RMS. Measured with the motors, not
  # shipped: K_B = 0.5 with the printed K_a = 1.5, K_o = 5 and K_f = 0 carries ch4-ch7_exp at
  # 0.022-0.040 mm, but the hw backend's emulator run (tests/test_hw_system.py, unloaded servos,
  # observer wrenches) ended with a singular Jacobian in a controller in the one run tried. On ch4_exp with the
  # printed K_a, K_o: K_B = 1.0 holds, 1.5 and the printed 2.5 oscillate. On the robots use ch4_exp.
  mob_ets_sim:
    K_B: 0.25
    K_a: 0.15
    K_o: 0.5
    K_lambda: 5.0
    rho_o: 0.7
    rho_B: 0.8
    rho_a: 0.8
    K_f: 0.0         # the (4.16) loop oscillates at K_f = 0.001 (ch5_exp, with and without the
    lambda_f: 20.0   # motors); with the motors the internal-force error is 2.8 N RMS there
  # The lab's printed 15 ms sampling (ch4_exp_lab; the lab twin, docs/hw.md "Twin"): mob_ets_sim
  # with the adaptation rates rho / 10. CHOSEN (2026-12-24, measured): at 15 ms mob_ets_sim
  # diverges on ch4_exp at 2.9 s, its wheels first (1.2 s), and so do K_B, K_a, K_o / 2, K_a / 3,
  # K_B / 2.5, K_o / 5, K_lambda / 2 (2.5-3.0 s): the adaptation is the loop that the sampling
  # breaks. With rho / 10: 0.18 mm RMS, 0.43 mm max over the 32 s in the sim.
  mob_ets_lab:
    K_B: 0.25
    K_a: 0.15
    K_o: 0.5
    K_lambda: 2.5    # / 2: through the hw path (the lab twin) K_lambda = 5 diverged at 6.6-13 s
    rho_o: 0.07
    rho_B: 0.08
    rho_a: 0.08
    K_f: 0.0
    lambda_f: 20.0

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

# Ch. 7.3 adaptive sliding mode with the bump-function reaching law, (7.30), (7.31), (7.36).
# Printed (Ch. 7.4 simulation): gamma'_i = 0.8, K_p = 50, K_lambda = 25, K_s = 50, beta = 0.1,
# K = 10; (Ch. 7.5 experiment): 7.5, 1.5, 15, 0.1, 5. Not printed, CHOSEN (docs/laws.md):
# s_q, the bump order l, gamma_i, delta_i(t) = delta_0 exp(-t/tau_delta),
# gamma'_i(t) = gamma_prime exp(-t/tau_gamma), the initial bound estimates a_hat_0, lambda_f.
sliding_mode:
  _required: [K_p, K_lambda, K_s, K]
  _optional: [beta, s_q, bump_order, gamma, gamma_prime, tau_gamma, delta_0, tau_delta, a_hat_0, a_hat_max, lambda_f, wheel_torque_max]
  ch7_sim: &smc_ch7_sim
    K_p: 50.0          # (7.22) [1/s]
    K_lambda: 25.0     # (7.21) internal-force feedback [-]
    K_s: 50.0          # (7.30) [N.s/m]
    K: 10.0            # (7.30) reaching gain [N]
    beta: 0.1          # (7.31)
    gamma_prime: 0.8   # (7.36) gamma'_i(0)
    s_q: 0.05          # (7.31) [m/s] CHOSEN
    bump_order: 2      # (7.31) l CHOSEN
    gamma: 50.0        # (7.36) gamma_i CHOSEN
    tau_gamma: 20.0    # (7.37) [s] CHOSEN
    delta_0: 1.0       # (7.37) CHOSEN
    tau_delta: 50.0    # (7.37) [s] CHOSEN
    a_hat_0: 0.0       # (7.36) initial bound estimates CHOSEN
    lambda_f: 20.0     # (4.17) filter of the measured internal force [1/s] CHOSEN
  ch7_exp: &smc_ch7_exp
    K_p: 7.5
    K_lambda: 1.5
    K_s: 15.0
    K: 5.0
    beta: 0.1
    gamma_prime: 0.8   # not printed for the experiment: the simulation value
    s_q: 0.05
    bump_order: 2
    gamma: 50.0
    tau_gamma: 20.0
    delta_0: 1.0
    tau_delta: 50.0
    a_hat_0: 0.0
    lambda_f: 20.0

  # The printed simulation set where it holds in this sampled simulation (500 Hz, PyBullet
  # ground contact), CHOSEN where it does not (docs/laws.md, measured): the printed K = 10
  # diverges (the sign term through J^T makes the driven wheels slip); K = 1, and the driven
  # wheel torques saturated at 10 N.m, below the traction mu N r = 11 N.m of the least loaded
  # wheel of ch4_sim at rest (N = 7.6 N, mu = 1.5, r = 1 m). delta_0 = 0.2 with a_hat_4,5(0) = 30
  # (the order of the arm's and object's weight at the hand, ~60 N) gives the (7.30) robust term
  # a small-signal gain sum(a psi^2)/delta = 300 N.s/m; gamma = [0.1 x 3, 3 x 2]: slow, because
  # while a wheel is at its traction limit s cannot reach 0 and a faster (7.36) winds a_hat up
  # without bound (gamma_4,5 = 30: a_4 = 662 and divergence on ch7_sim_slow, measured); leakage
  # gamma'_0 gamma T = 0.005 < 1; gamma gamma'_0 tau_gamma = 0.48 keeps e^-0.48 = 62 % of a_hat(0).
  # s_q = 0.5 m/s: the bump law's reaching gain stays near K = 1 for the |s| < 0.5 m/s of ch4_sim
  # at top speed, where K/beta = 10 N per axis beyond s_q = 0.05 drove the wheels to their limit and
  # diverged after ~15 s; the conventional law takes K = 5 (below).
  # Measured (docs/laws.md): the Ch. 7.4 comparisons hold on ch7_sim_slow; ch4_sim 22 s < 10 mm, all three.
  ch7_sim_sampled: &smc_ch7_sim_sampled
    K_p: 50.0          # printed
    K_lambda: 25.0     # printed
    K_s: 50.0          # printed
    K: 1.0             # CHOSEN (printed 10 diverges)
    beta: 0.1          # printed
    gamma_prime: 0.8   # printed
    s_q: 0.5           # [m/s] CHOSEN: 0.05 diverges on ch4_sim's 22 s (K/beta = 10 N beyond s_q)
    bump_order: 2      # CHOSEN
    gamma: [0.1, 0.1, 0.1, 3.0, 3.0]  # CHOSEN
    tau_gamma: 0.2     # [s] CHOSEN
    delta_0: 0.2       # CHOSEN
    tau_delta: 1000.0  # [s] CHOSEN: delta stays ~0.2 over a run
    a_hat_0: [0.0, 0.0, 0.0, 30.0, 30.0]  # CHOSEN
    lambda_f: 20.0     # CHOSEN
    wheel_torque_max: 10.0  # [N.m] CHOSEN: traction limit of the driven wheels

# (7.30) without the reaching term (Wang et al. 2004); the same gains (K unused).
sliding_mode_wang:
  _required: [K_p, K_lambda, K_s, K]
  _optional: [beta, s_q, bump_order, gamma, gamma_prime, tau_gamma, delta_0, tau_delta, a_hat_0, a_hat_max, lambda_f, wheel_torque_max]
  ch7_sim: *smc_ch7_sim
  ch7_exp: *smc_ch7_exp
  ch7_sim_sampled: *smc_ch7_sim_sampled

# (7.24): the nominal model A_m^T psi_m with the conventional reaching law K sign(s).
sliding_mode_conventional:
  _required: [K_p, K_lambda, K_s, K]
  _optional: [beta, s_q, bump_order, gamma, gamma_prime, tau_gamma, delta_0, tau_delta, a_hat_0, a_hat_max, lambda_f, wheel_torque_max]
  ch7_sim: *smc_ch7_sim
  ch7_exp: *smc_ch7_exp
  # The shared sampled set with K = 5 (printed 10): (7.24) has no adaptive bound, only K_s s and
  # K sign(s) beyond its model; ch4_sim 22 s (loop): K = 1 / 2 / 3 / 5 / 10 -> 10.3 / 9.88 /
  # 9.61 / 8.79 / 9.78 mm (docs/laws.md). The bump law diverges at K = 2 (it keeps K = 1).
  ch7_sim_sampled:
    <<: *smc_ch7_sim_sampled
    K: 5.0             # CHOSEN (printed 10; the shared set's 1 gives 10.3 mm on ch4_sim 22 s)

# Ch. 5.4 adaptive VDC with the Lyapunov proof, (5.11)-(5.33). Printed (Ch. 5.5 simulation):
# Gamma = diag(250), K_p = diag(125), K_lambda = 5, lambda_Id = [5, 0, 0]; (Ch. 5.6 experiment,
# sampling 0.015 s): Gamma = diag(50), K_p = 12, K_lambda = 0.5, lambda_Id = [1, 0, 0].
# K_lambda is the pose gain of (5.11)/(5.15), K_p the internal-force gain of (5.29) (the
# letters as the equations use them). Not printed, CHOSEN (docs/laws.md): Gamma_theta^-1 =
# rho_theta I of (5.28) (Ch. 4's rho_B), the (4.17) filter lambda_f of the measured internal
# force, below 2 / (T (1 + K_p)) for the one-period-delayed proportional loop of (5.29).
vdc_lyapunov:
  _required: [Gamma, K_p, K_lambda, rho_theta]
  _optional: [lambda_f]
  ch5_sim:
    Gamma: 250.0     # (5.27) [N.s/m] / [N.m.s/rad]
    K_p: 125.0       # (5.29) internal-force gain [-]
    K_lambda: 5.0    # (5.11), (5.15) pose gain [1/s]
    rho_theta: 0.8   # (5.28) CHOSEN
    lambda_f: 4.0    # (4.17) [1/s] CHOSEN: 1 - lambda_f T (1 + K_p) = -0.008 at T = 2 ms
  # The printed simulation set with Gamma and K_p of the printed experiment set (50, 12), K_lambda
  # as printed (5). CHOSEN (docs/laws.md): with the printed Gamma = 250 (K_p = 0) and with the
  # printed K_p = 125 (Gamma = 50) the 2 ms loop diverges after ~10 s on ch4_sim (measured);
  # with these the loop carries the 22 s of ch4_sim and ch5_sim2. K_p = 12 holds F_I at
  # K_p / (1 + K_p) = 92 % of F_I^d (ch5_sim2: 9.23 N of 10 N).
  ch5_sim_reduced:
    Gamma: 50.0
    K_p: 12.0
    K_lambda: 5.0
    rho_theta: 0.8   # CHOSEN
    lambda_f: 4.0    # CHOSEN: 1 - lambda_f T (1 + K_p) = 0.90 at T = 2 ms
  ch5_exp:
    Gamma: 50.0
    K_p: 12.0
    K_lambda: 0.5
    rho_theta: 0.8   # CHOSEN
    lambda_f: 4.0    # CHOSEN: 1 - lambda_f T (1 + K_p) = 0.22 at T = 15 ms
  # The lab robot's parameter set in simulation (5 ms), chosen before the motors were modelled
  # (2026-12-24) and not re-measured with them. CHOSEN (docs/laws.md): the printed Gamma = 50
  # gives T Gamma lambda_max(J M^-1 J^T) = 7316 on the simulated Mob_ETS (light wrist, no rotor
  # inertia; the sampled loop needs < 2) and diverges in 15 ms (measured); here Gamma is set for
  # the margin of the printed simulation set on its robot (T Gamma lambda_max = 0.5 at 2 ms):
  # 7.5 on the linear axes (lambda_max of the linear block 13 /kg), 0.003 on the angular ones
  # (29265 /(kg.m^2)), 0.49 in all. rho_theta = 0.8 diverges within 1.2 s (the 1e-4 kg.m^2
  # parameters); 0.01 holds. K_p and K_lambda as printed.
  mob_ets_sim:
    Gamma: [7.5, 7.5, 7.5, 0.003, 0.003, 0.003]
    K_p: 12.0
    K_lambda: 0.5
    rho_theta: 0.01
    lambda_f: 4.0    # 1 - lambda_f T (1 + K_p) = 0.74 at T = 5 ms

# Ch. 6.3 adaptive backstepping on the virtual decomposition, (6.15)-(6.30). Ch. 6 prints no
# gain values (Ch. 6.4 is the Mob_ETS experiment without numbers), so every number is CHOSEN
# (docs/laws.md): the gains Ch. 6 shares with Ch. 4 take the Ch. 4.5 values (K_1^o = K_lambda,
# K_2^o = K_o, K_2^B = K_B, K_a, rho's, K_f, lambda_f), the sign gains K_3 are new.
# boundary_layer = 0 is the printed sign(); > 0 replaces it by tanh(s/eps) (or sat(s/eps) with
# boundary_layer_shape: sat), eps in the units of e_2 [m/s, rad/s].
backstepping:
  _required: [K1_o, K2_o, K3_o, rho_o, K2_B, K3_B, K_a, rho_B, rho_a]
  _optional: [K2_v, K3_v, K_f, lambda_f, boundary_layer, boundary_layer_shape]
  # The printed sign(). K_3 CHOSEN: with K3_B = 0.5, K3_o = 1 the 2 ms loop diverges at 18.3 s
  # on ch4_sim (measured, docs/laws.md); these (/5) carry the 22 s at 0.48 mm RMS.
  ch6_sim: &bs_ch6_sim
    K1_o: 5.0        # (6.19) object pose gain [1/s] CHOSEN (Ch. 4.5 K_lambda)
    K2_o: 50.0       # (6.21) object velocity gain [N.s/m] CHOSEN (Ch. 4.5 K_o)
    K3_o: 0.2        # (6.21) object sign gain [N] CHOSEN
    rho_o: 0.7       # (6.21) object adaptation CHOSEN (Ch. 4.5)
    K2_B: 25.0       # (6.26) body velocity gain [N.s/m] / [N.m.s/rad] CHOSEN (Ch. 4.5 K_B)
    K3_B: 0.1        # (6.26) body sign gain [N] / [N.m] CHOSEN
    K_a: 15.0        # (6.29) actuator velocity gain [N.m.s/rad] CHOSEN (Ch. 4.5)
    rho_B: 0.8       # (6.26) CHOSEN (Ch. 4.5)
    rho_a: 0.8       # (6.29) CHOSEN (Ch. 4.5)
    K_f: 0.001       # (6.15) [m/(N.s)] CHOSEN (as vdc/ch4_sim)
    lambda_f: 20.0   # (6.16) [1/s] CHOSEN (as vdc/ch4_sim)
    boundary_layer: 0.0  # the printed sign()
  # ch6_sim with the boundary layer tanh(e_2 / 0.02): the sign terms' chatter (mean |tau_k -
  # tau_k-1| 1.44 N.m with sign) falls to 0.022 N.m (vdc: 0.017) on ch4_sim (measured). CHOSEN:
  # eps = 0.05 with K_3 x 5 makes a period-2 burst at 11-15 s (K_3/eps adds to K_2 on the
  # marginal wheel loop, docs/control.md).
  ch6_sim_bl:
    <<: *bs_ch6_sim
    boundary_layer: 0.02  # [m/s, rad/s] CHOSEN
  # The lab robot's parameter set in simulation (5 ms): vdc/mob_ets_sim's K_B, K_a, K_o, K_f for
  # K_2^B, K_a, K_2^o, K_f (docs/control.md); chosen on the robot without motors, not re-measured
  # with them (2026-12-24). CHOSEN (docs/laws.md): on the simulated Mob_ETS
  # (1e-4 kg.m^2 links, no rotor inertia) any sign() term diverges (K3_B = 1e-4: at 5.6 s on
  # ch6_exp1, measured), so this set has a boundary layer and small K_3.
  mob_ets_sim:
    K1_o: 5.0
    K2_o: 0.5
    K3_o: 0.01
    rho_o: 0.7
    K2_B: 0.25
    K3_B: 0.0005
    K_a: 0.15
    rho_B: 0.8
    rho_a: 0.8
    K_f: 0.0
    lambda_f: 20.0
    boundary_layer: 0.05
