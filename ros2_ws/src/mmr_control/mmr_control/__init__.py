# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""Control library (VDC kinematics/dynamics, coordinated laws; pure numpy/pinocchio) and the coordinator and controller nodes."""
