# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""Transport layer: serial ports by URL (``serial.serial_for_url``), so a device path, a pty
slave, ``loop://`` or ``socket://host:port`` all work, plus a dynamixel-sdk PortHandler that
opens its port the same way.
"""

import termios

import serial
from dynamixel_sdk import PortHandler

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


class UrlPortHandler(PortHandler):
    """dynamixel-sdk PortHandler whose port is opened with ``serial.serial_for_url``.

    The SDK's own ``setupPort`` calls ``serial.Serial(port=...)``, which takes device paths
    only; everything else (packet timeouts, byte times) is the SDK's.
    """

    def setupPort(self, cflag_baud: int) -> bool:  # noqa: N802 (SDK method name)
        if self.is_open:
            self.closePort()
        self.ser = open_port(self.port_name, self.baudrate, timeout=0)
        self.is_open = True
        self.ser.reset_input_buffer()
        self.tx_time_per_byte = (1000.0 / self.baudrate) * 10.0
        return True
