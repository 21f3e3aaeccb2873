# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""URDF/xacro models of the mobile manipulator robot and the carried object (parameter sets thesis_sim and mob_ets)."""
