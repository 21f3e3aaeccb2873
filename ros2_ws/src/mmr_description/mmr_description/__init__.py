# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""URDF/xacro of the mobile manipulator and the object (thesis_sim, mob_ets)."""
