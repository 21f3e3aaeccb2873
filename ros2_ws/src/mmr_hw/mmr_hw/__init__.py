# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""Lab hardware: XBee base link, Dynamixel MX-64T bus, hw node, device emulators."""
