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


class PtyDevice:
    """Serve ``device`` on a new pty until :meth:`close` (or :meth:`unplug`).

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
        self._master, self._slave = os.openpty()
        tty.setraw(self._slave)
        os.set_blocking(self._master, False)
        self.port = os.ttyname(self._slave)
        self.link = link
        if link:
            if os.path.lexists(link):
                os.unlink(link)
            os.symlink(self.port, link)
        self.tap_rx = bytearray()
        self.tap_tx = bytearray()
        self.lock = threading.Lock()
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

    def _write(self, out: bytes) -> None:
        with self.lock:
            self.tap_tx.extend(out)
        view = memoryview(out)
        while view:
            try:
                n = os.write(self._master, view)
            except BlockingIOError:
                time.sleep(0.0005)
                continue
            view = view[n:]

    def _run(self) -> None:
        try:
            while not self._stop.is_set():
                r, _, _ = select.select([self._master], [], [], self.tick)
                now = time.monotonic()
                if r:
                    try:
                        data = os.read(self._master, 4096)
                    except (BlockingIOError, InterruptedError):
                        data = b''
                    if data:
                        with self.lock:
                            self.tap_rx.extend(data)
                        out = self.device.on_bytes(data, now)
                        if out:
                            self._write(out)
                out = self.device.on_tick(now)
                if out:
                    self._write(out)
        except OSError as exc:  # master closed by unplug()
            if not self._stop.is_set():
                self.error = exc
        except BaseException as exc:  # surface model errors to the test
            self.error = exc
            raise

    def taps(self) -> tuple[bytes, bytes]:
        """Copies of (host → device, device → host) bytes so far."""
        with self.lock:
            return bytes(self.tap_rx), bytes(self.tap_tx)

    def unplug(self) -> None:
        """Simulate a pulled USB cable: stop serving and close both pty ends."""
        self._stop.set()
        self._thread.join(timeout=1.0)
        for fd in (self._master, self._slave):
            try:
                os.close(fd)
            except OSError:
                pass
        self._master = self._slave = -1

    def close(self) -> None:
        if self._master >= 0:
            self.unplug()
        if self.link and os.path.islink(self.link):
            os.unlink(self.link)
