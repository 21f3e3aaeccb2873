# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""Emulated devices that answer real bytes over a pseudo-terminal."""
