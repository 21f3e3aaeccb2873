# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""VDC control library (numpy/pinocchio) and the coordinator and controller nodes."""
