# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""PyBullet simulation of N mobile manipulators carrying one object; the sim node."""
