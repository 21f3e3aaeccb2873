# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
# Hardware config (config_file of the hw node; schema: docs/hw.md §Configuration) for the two
# Mob_ETS robots of ch4_exp: `mmr run ch4_exp --backend hw --hw-config <this file>`.
# Top-level keys: defaults of every robot; robots.<name>: that robot's values. The wheel
# geometry, joint names and bus rate come from the run (robots, params, control_rate), not here.
base_port: /dev/ttyUSB0        # one host XBee for both boards (they share the channel anyway)
base_baud: 115200
xbee_api_mode: 2
base_rate: 20.0                # [Hz] per robot: fits N <= 4 (docs/hw_protocol.md §Budget)
dynamixel_baud: 1000000
servo_ids: [1, 2, 3, 4]
servo_directions: [1, 1, 1, 1]
joint_offsets: [3.141592653589793, 3.141592653589793, 3.141592653589793, 3.141592653589793]
arm_torque_limits: [5.0, 5.0, 5.0, 5.0]
watchdog_timeout: 0.1
diagnostics_rate: 1.0
robots:
  mmr1:
    dynamixel_port: /dev/ttyUSB1
    base_address: '0x0013A20040000001'
  mmr2:
    dynamixel_port: /dev/ttyUSB2
    base_address: '0x0013A20040000002'
