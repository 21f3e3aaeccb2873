# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""Scenario files, launch files and the mmr command (run, list, record, report)."""
