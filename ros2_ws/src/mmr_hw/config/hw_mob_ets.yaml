# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
# hw node parameters for one Mob_ETS robot (docs/hw.md). Ports: see docs/hw.md §Ports.
hw:
  ros__parameters:
    robot_name: mmr1
    dynamixel_port: /dev/ttyUSB0
    dynamixel_baud: 1000000
    servo_ids: [1, 2, 3, 4]
    servo_directions: [1, 1, 1, 1]
    joint_offsets: [3.141592653589793, 3.141592653589793, 3.141592653589793, 3.141592653589793]
    servo_torque_per_amp: 1.4634
    arm_torque_limits: [5.0, 5.0, 5.0, 5.0]
    base_port: /dev/ttyUSB1
    base_baud: 115200
    xbee_api_mode: 2
    base_address: '0x0013A20040000001'
    base_rate: 20.0
    control_rate: 200.0
    watchdog_timeout: 0.1
    # wheel_radius [m] and wheel_separation [m] are not set here on purpose: they must equal
    # mmr_description's mob_ets set (measured on the robot). The node refuses to start until
    # they are given: -p params:=mob_ets (from mmr_description), or
    # -p wheel_radius:=<r> -p wheel_separation:=<d>.
    encoder_counts_per_rev: 400
    gear_ratio: 30.0
    wheel_directions: [1, 1]
