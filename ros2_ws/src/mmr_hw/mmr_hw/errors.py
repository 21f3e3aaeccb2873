# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""Exception hierarchy of mmr_hw: every failure is an exception, never an integer code.

::

    HwError
    ├── ConfigError            a bad parameter (names it)
    ├── TransportError         the port cannot be opened / was lost
    ├── ProtocolError          bytes that do not decode
    │   ├── FrameError         XBee frame: bad checksum, truncated, bad length
    │   ├── UnknownFrameError  XBee frame type or payload type we do not handle
    │   └── PayloadError       our payload: bad CRC, bad length, bad field
    └── DynamixelError
        ├── DynamixelCommError   no/corrupt status packet (SDK COMM_* result)
        ├── DynamixelServoError  a status packet carries error bits
        └── SdkVersionError      an unsupported dynamixel-sdk is installed
"""


class HwError(Exception):
    """Base of every mmr_hw error."""


class ConfigError(HwError, ValueError):
    """A parameter has a bad value; the message names the parameter."""


class TransportError(HwError):
    """The serial port cannot be opened, or was lost (unplugged, pty closed)."""


class ProtocolError(HwError):
    """Bytes that do not decode."""


class FrameError(ProtocolError):
    """An XBee API frame with a bad checksum, a bad length or truncated."""


class UnknownFrameError(ProtocolError):
    """An XBee API frame type or a payload type this stack does not handle."""


class PayloadError(ProtocolError):
    """An mmr base-link payload with a bad CRC, length or field value."""


class DynamixelError(HwError):
    """Dynamixel bus failure."""


class DynamixelCommError(DynamixelError):
    """No status packet, or a corrupt one (the SDK's COMM_* result, named in the message)."""


class DynamixelServoError(DynamixelError):
    """A status packet with error bits set.

    Attributes
    ----------
    dxl_id : int
        Servo id.
    error : int
        The status packet's error byte (protocol 1.0 bits, see ``mx64.ERROR_BITS``).
    """

    def __init__(self, dxl_id: int, error: int, message: str) -> None:
        super().__init__(message)
        self.dxl_id = dxl_id
        self.error = error


class SdkVersionError(DynamixelError):
    """The installed dynamixel-sdk breaks the protocol-1.0 calls this stack uses."""
