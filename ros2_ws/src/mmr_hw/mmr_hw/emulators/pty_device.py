# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""A pseudo-terminal with an emulated device behind it, run in a thread.

The host opens ``PtyDevice.port`` (the pty slave) like a serial device. Every byte in both
directions is recorded (``tap_rx``: host → device, ``tap_tx``: device → host) so tests can parse
the wire independently of both the SDK and the emulator.
"""

import os
import select
import threading
import time
import tty
from typing import Protocol


class Device(Protocol):
    def on_bytes(self, data: bytes, now: float) -> bytes: ...

    def on_tick(self, now: float) -> bytes: ...


class Pty:
    """A raw pseudo-terminal: the host opens :attr:`port` (the slave) like a serial device;
    this side reads and writes the master, recording every byte (:attr:`tap_rx` host → device,
    :attr:`tap_tx` device → host).

    Parameters
    ----------
    link : str or None
        Also make a symlink at this path to the slave (for running by hand).
    """

    def __init__(self, link: str | None = None) -> None:
        self.master, self._slave = os.openpty()
        tty.setraw(self._slave)
        os.set_blocking(self.master, False)
        self.port = os.ttyname(self._slave)
        self.link = link
        if link:
            if os.path.lexists(link):
                os.unlink(link)
            os.symlink(self.port, link)
        self.tap_rx = bytearray()
        self.tap_tx = bytearray()
        self.lock = threading.Lock()

    def read(self) -> bytes:
        """What the host wrote since the last read (b'' if nothing)."""
        try:
            data = os.read(self.master, 4096)
        except (BlockingIOError, InterruptedError):
            return b''
        if data:
            with self.lock:
                self.tap_rx.extend(data)
        return data

    def write(self, out: bytes) -> None:
        """Send ``out`` to the host (waits while the pty's buffer is full)."""
        with self.lock:
            self.tap_tx.extend(out)
        view = memoryview(out)
        while view:
            try:
                n = os.write(self.master, view)
            except BlockingIOError:
                time.sleep(0.0005)
                continue
            view = view[n:]

    def taps(self) -> tuple[bytes, bytes]:
        """Copies of (host → device, device → host) bytes so far."""
        with self.lock:
            return bytes(self.tap_rx), bytes(self.tap_tx)

    def close(self) -> None:
        """Close both ends (the host then sees a pulled cable) and remove the link."""
        for fd in (self.master, self._slave):
            if fd >= 0:
                try:
                    os.close(fd)
                except OSError:
                    pass
        self.master = self._slave = -1
        if self.link and os.path.islink(self.link):
            os.unlink(self.link)


class PtyDevice:
    """Serve ``device`` on a new pty (:class:`Pty`) until :meth:`close` (or :meth:`unplug`).

    Parameters
    ----------
    device : Device
        ``on_bytes(data, now)`` answers host bytes; ``on_tick(now)`` advances the model and may
        emit bytes; ``now`` is ``time.monotonic()`` [s].
    tick : float
        Model period [s] (select timeout).
    link : str or None
        Also make a symlink at this path to the slave (for running by hand).
    """

    def __init__(self, device: Device, tick: float = 0.001, link: str | None = None) -> None:
        self.device = device
        self.tick = tick
        self.pty = Pty(link)
        self.port = self.pty.port
        self.link = link
        self.tap_rx, self.tap_tx, self.lock = self.pty.tap_rx, self.pty.tap_tx, self.pty.lock
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name=f'pty-{self.port}', daemon=True)
        self.error: BaseException | None = None

    def start(self) -> 'PtyDevice':
        self._thread.start()
        return self

    def __enter__(self) -> 'PtyDevice':
        return self.start()

    def __exit__(self, *exc) -> None:
        self.close()

    def _run(self) -> None:
        pty = self.pty
        try:
            while not self._stop.is_set():
                r, _, _ = select.select([pty.master], [], [], self.tick)
                now = time.monotonic()
                if r:
                    data = pty.read()
                    if data:
                        out = self.device.on_bytes(data, now)
                        if out:
                            pty.write(out)
                out = self.device.on_tick(now)
                if out:
                    pty.write(out)
        except OSError as exc:  # master closed by unplug()
            if not self._stop.is_set():
                self.error = exc
        except BaseException as exc:  # surface model errors to the test
            self.error = exc
            raise

    def taps(self) -> tuple[bytes, bytes]:
        """Copies of (host → device, device → host) bytes so far."""
        return self.pty.taps()

    def unplug(self) -> None:
        """Simulate a pulled USB cable: stop serving and close both pty ends."""
        self._stop.set()
        self._thread.join(timeout=1.0)
        link, self.pty.link = self.pty.link, None  # the link stays until close()
        self.pty.close()
        self.pty.link = link

    def close(self) -> None:
        if self.pty.master >= 0:
            self.unplug()
        if self.link and os.path.islink(self.link):
            os.unlink(self.link)
