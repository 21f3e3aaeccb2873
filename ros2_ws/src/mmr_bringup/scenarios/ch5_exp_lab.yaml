# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
# ch5_exp at the lab's 15 ms sampling (the printed sampling of the experiments, Ch. 5.6), for the
# hardware and the lab twin (`mmr run ch5_exp_lab --backend hw --twin`, docs/hw.md "Twin"), with
# ch4_exp_lab's VDC gain set mob_ets_lab. Everything else is ch5_exp's (variant_of:
# docs/scenarios.md).
variant_of: ch5_exp
name: ch5_exp_lab
description: Ch. 5 experiment at the lab's 15 ms sampling (the lab twin)
gains: {vdc: mob_ets_lab, computed_torque: ch4_exp, sliding_mode: ch7_exp, sliding_mode_wang: ch7_exp, sliding_mode_conventional: ch7_exp, vdc_lyapunov: mob_ets_sim, backstepping: mob_ets_sim}
control_period: 0.015          # [s] the printed sampling
