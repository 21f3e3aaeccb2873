# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""mmr_hw: the lab robots' hardware: XBee base link, Dynamixel MX-64T bus, the hw node and the
device emulators the tests use. Layers: transport (``transport``), protocols
(``crc``, ``payload``, ``xbee``, ``dxl_protocol``, ``mx64``), devices (``base_link``,
``dynamixel_bus``), pure cores (``wheel_core``, ``budget``, ``object_fk``; ``hw_core``: every
device of the node behind configure/activate/read/write/deactivate; ``diagnostics``: the
statuses as plain data), configuration (``hw_config``), node (``hw_node``, thin).
"""
