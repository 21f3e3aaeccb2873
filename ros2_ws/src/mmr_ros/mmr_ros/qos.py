# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""The QoS of every mmr topic, stated once (docs/topics.md).

Sensor-like state (joint states, odometry, wrenches, object state) is best effort: a lost sample
is replaced by the next one 5 ms later. The control path (effort commands, contact references)
is best effort too: a reliable reader holds every later sample back until a lost one is repaired,
which waits for the writer's heartbeat (Fast DDS: every 3 s), so on the network test bed 1 % of
frames lost stopped a lockstep team within 2 s (docs/network.md); a lost command is a missed
period in real time, and in lockstep the sim's re-published state is answered again. The
object reference and status are reliable with a small depth.
"""

from rclpy.qos import (
    DurabilityPolicy,
    HistoryPolicy,
    QoSProfile,
    ReliabilityPolicy,
)

#: Joint states, odometry, contact wrenches, object state.
STATE = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=5,
    reliability=ReliabilityPolicy.BEST_EFFORT,
    durability=DurabilityPolicy.VOLATILE,
)
#: Effort commands and contact references: the control path (module doc).
CONTROL = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=10,
    reliability=ReliabilityPolicy.BEST_EFFORT,
    durability=DurabilityPolicy.VOLATILE,
)
#: The object reference (recorded, not on the control path).
COMMAND = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=10,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.VOLATILE,
)
#: /clock.
CLOCK = COMMAND
#: Status topics and diagnostics.
STATUS = COMMAND
#: Controller state (for recording and plotting).
CONTROLLER_STATE = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=10,
    reliability=ReliabilityPolicy.BEST_EFFORT,
    durability=DurabilityPolicy.VOLATILE,
)
#: /robot_description and /tf_static: sent once, kept for late joiners (tf2's static QoS).
LATCHED = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=1,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.TRANSIENT_LOCAL,
)
#: /tf (tf2's dynamic-broadcaster QoS).
TF = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=100,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.VOLATILE,
)
#: What the state publisher samples at its own rate: only the newest sample is kept.
LATEST = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=1,
    reliability=ReliabilityPolicy.BEST_EFFORT,
    durability=DurabilityPolicy.VOLATILE,
)
