# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
# ch6_exp1 at the lab's 15 ms sampling (Ch. 6.4 prints none: that of Ch. 4.6, 5.6 and 7.5), for the
# hardware and the lab twin (`mmr run ch6_exp1_lab --backend hw --twin`, docs/hw.md "Twin"), with
# ch4_exp_lab's VDC gain set mob_ets_lab. Everything else is ch6_exp1's (variant_of:
# docs/scenarios.md).
variant_of: ch6_exp1
name: ch6_exp1_lab
description: Ch. 6 experiment 1 at the lab's 15 ms sampling (the lab twin)
gains: {vdc: mob_ets_lab, computed_torque: ch4_exp, sliding_mode: ch7_exp, sliding_mode_wang: ch7_exp, sliding_mode_conventional: ch7_exp, vdc_lyapunov: mob_ets_sim, backstepping: mob_ets_sim}
control_period: 0.015          # [s] the lab's sampling (Ch. 4.6, 5.6, 7.5; Ch. 6.4 prints none)
