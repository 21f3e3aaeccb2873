# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""Transport layer: serial ports by URL (``serial.serial_for_url``), so a device path, a pty
slave, ``loop://`` or ``socket://host:port`` all work, plus a dynamixel-sdk PortHandler that
opens its port the same way.
"""

import termios

import serial
from dynamixel_sdk import PortHandler
from dynamixel_sdk.port_handler import LATENCY_TIMER

from mmr_hw.errors import TransportError

#: What pyserial and termios raise when a port goes away (EIO on a closed pty, unplugged USB).
PORT_ERRORS = (OSError, serial.SerialException, termios.error)


def open_port(url: str, baudrate: int, timeout: float | None = 0.0) -> serial.SerialBase:
    """Open ``url`` at ``baudrate`` [baud]; ``timeout`` [s] for reads (0 = non-blocking).

    Raises TransportError naming the port when it cannot be opened.
    """
    try:
        return serial.serial_for_url(url, baudrate=baudrate, timeout=timeout, write_timeout=1.0)
    except (serial.SerialException, OSError, ValueError) as exc:
        raise TransportError(f'cannot open serial port {url!r} at {baudrate} baud: {exc}') from exc


#: The SDK's assumed USB-serial latency [ms] (its ``LATENCY_TIMER``, 16).
SDK_LATENCY_MS = float(LATENCY_TIMER)
#: A read of the Dynamixel port blocks this long at most for the bytes it asks for [s]
#: (:class:`UrlPortHandler`): it returns as soon as they are in.
READ_WAIT_S = 0.001


class UrlPortHandler(PortHandler):
    """dynamixel-sdk PortHandler whose port is opened with ``serial.serial_for_url``.

    The SDK's own ``setupPort`` calls ``serial.Serial(port=...)``, which takes device paths
    only. The packet timeout is the SDK's formula, byte time × length + 2 × latency + 2 ms,
    with the latency ``latency_ms`` (the hw parameter ``dynamixel_latency``; the SDK's 16 ms
    by default) instead of its module constant: an adapter at FTDI latency_timer=1 can detect
    a lost status packet sooner, an emulator on a busy host needs longer.

    The port is opened with a read timeout of :data:`READ_WAIT_S`, not the SDK's 0: the SDK
    waits for a status packet by calling ``readPort`` for the missing bytes until its packet
    timeout, so with a non-blocking port each robot's bus thread spun a core for the whole of
    every round trip (beside the twin, whose answers take a physics step, the hw node's bus
    cycle overran its period; docs/hw.md). A blocking read returns once the bytes it asks for
    are in, so the round trip is no longer, and the packet timeout is checked every 1 ms.
    """

    def __init__(self, port_name: str, latency_ms: float = SDK_LATENCY_MS) -> None:
        super().__init__(port_name)
        self.latency_ms = float(latency_ms)  # checked by its callers (DynamixelBus, hw_config)

    def setPacketTimeout(self, packet_length: int) -> None:  # noqa: N802 (SDK method name)
        self.packet_start_time = self.getCurrentTime()
        self.packet_timeout = self.tx_time_per_byte * packet_length + 2.0 * self.latency_ms + 2.0

    def setupPort(self, cflag_baud: int) -> bool:  # noqa: N802 (SDK method name)
        if self.is_open:
            self.closePort()
        self.ser = open_port(self.port_name, self.baudrate, timeout=READ_WAIT_S)
        self.is_open = True
        self.ser.reset_input_buffer()
        self.tx_time_per_byte = (1000.0 / self.baudrate) * 10.0
        return True
