# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""ROS plumbing shared by the mmr nodes: QoS of every topic, the node ``main``, message
conversions. The cores (``mmr_control``, ``mmr_sim.world``, ``mmr_hw`` drivers) import none of
this; only the thin nodes do.
"""
