# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""Lab hardware: Zigbee/XBee base-board link, Dynamixel MX-64T bus, the hw node and device emulators."""
