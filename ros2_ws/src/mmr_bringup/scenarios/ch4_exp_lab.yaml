# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
# Thesis Ch. 4.6 as the lab ran it: ch4_exp at the printed 0.015 s sampling, for the hardware
# and the lab twin (`mmr run ch4_exp_lab --backend hw --twin`, docs/hw.md "Twin"); the gain set
# mob_ets_lab is mob_ets_sim with the adaptation rates / 10 and K_lambda / 2 (gains.yaml: what
# 15 ms and the hw path need). Everything else is ch4_exp's (variant_of: docs/scenarios.md).
variant_of: ch4_exp
name: ch4_exp_lab
description: Ch. 4 experiment at the lab's 15 ms sampling (the lab twin)
gains: {vdc: mob_ets_lab, computed_torque: ch4_exp, sliding_mode: ch7_exp, sliding_mode_wang: ch7_exp, sliding_mode_conventional: ch7_exp, vdc_lyapunov: mob_ets_sim, backstepping: mob_ets_sim}
control_period: 0.015          # [s] the printed sampling (Ch. 4.6)
