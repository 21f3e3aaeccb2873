# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""``mmr run ... --backend hw --twin``: the lab twin (:mod:`mmr_sim.twin`) as the run's hardware.

The twin is started first, on the run's ``world.yaml``, and writes ``twin_hw.yaml``: the lab's
hardware config with only its port names replaced by the twin's pseudo-terminals. The hw node
is then started on that file, unchanged. At the end the twin is stopped and its figures
(``twin.json``: real time held, grasp error, radio) go into the run's metrics.
"""

from __future__ import annotations

import json
import signal
import subprocess
import time
from pathlib import Path

#: The twin has this long to build its world and open its ports [s] (PyBullet and the URDFs
#: load in about 2 s here; a busy machine takes longer).
READY_TIMEOUT = 60.0
#: And this long to write its figures once asked to stop [s].
STOP_TIMEOUT = 20.0
#: The twin runs on at least this long after the run's graph was told to stop [s], so that its
#: record shows the team's safe state (the arms, the object, the platforms after a fault).
SAFE_STATE_S = 2.5


class TwinError(RuntimeError):
    """The twin did not start, or died."""


class TwinProcess:
    """The twin of one run: ``out/twin_hw.yaml`` once ready, ``out/twin.json`` at the end.

    Parameters
    ----------
    exe : Path
        The ``twin`` executable (``mmr_sim``).
    out : Path
        The run folder (``world.yaml`` inside).
    control_period : float
        Of the run [s].
    lab_config : Path, optional
        The lab's hardware config (default: the twin's, ``mmr_hw/config/hw_lab.yaml``).
    env : dict
        The run's environment.
    options : list of str
        More twin arguments (radio latency, loss).
    """

    def __init__(
        self,
        exe: Path,
        out: Path,
        control_period: float,
        lab_config: Path | None,
        env: dict,
        options: list[str] | None = None,
    ) -> None:
        self.hw_config = out / 'twin_hw.yaml'
        self.summary_file = out / 'twin.json'
        self.log = out / 'logs' / 'twin.log'
        self.log.parent.mkdir(parents=True, exist_ok=True)
        cmd = [
            str(exe),
            '--world',
            str(out / 'world.yaml'),
            '--control-period',
            repr(control_period),
            '--hw-config-out',
            str(self.hw_config),
            '--summary',
            str(self.summary_file),
            *(['--lab-config', str(lab_config)] if lab_config else []),
            *(options or []),
        ]
        with open(self.log, 'wb') as fh:
            self.proc = subprocess.Popen(
                cmd,
                env=env,
                stdout=fh,
                stderr=subprocess.STDOUT,
                stdin=subprocess.DEVNULL,
                start_new_session=True,
            )

    def wait_ready(self, timeout: float = READY_TIMEOUT) -> None:
        """Until ``twin_hw.yaml`` exists; :class:`TwinError` if the twin exits or is late."""
        end = time.monotonic() + timeout
        while not self.hw_config.exists():
            code = self.proc.poll()
            if code is not None:
                raise TwinError(f'the twin exited with code {code}: {self.tail()}')
            if time.monotonic() > end:
                self.stop()
                raise TwinError(f'the twin did not open its ports within {timeout:g} s')
            time.sleep(0.05)

    def exited(self) -> int | None:
        return self.proc.poll()

    def tail(self, lines: int = 5) -> str:
        try:
            text = self.log.read_text(encoding='utf-8', errors='replace').strip().splitlines()
        except OSError:
            return '(no log)'
        return ' | '.join(text[-lines:]) or '(no output)'

    def stop(self, not_before: float | None = None) -> dict | None:
        """SIGINT (not before ``not_before``, a ``time.monotonic()``), wait for its figures
        (kill after :data:`STOP_TIMEOUT`); ``twin.json`` or None when it wrote none."""
        while not_before is not None and self.proc.poll() is None:
            left = not_before - time.monotonic()
            if left <= 0:
                break
            time.sleep(min(left, 0.1))
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGINT)
            try:
                self.proc.wait(STOP_TIMEOUT)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()
        try:
            return json.loads(self.summary_file.read_text(encoding='utf-8'))
        except (OSError, ValueError):
            return None
