# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""A multi-host test bed on one machine: one Linux network namespace per "host", each joined by
a veth pair to a switch namespace, and nothing else (no route out of the machine, the root
namespace untouched). docs/network.md.

- No impairment: the switch is a kernel bridge (multicast snooping off, so DDS discovery's
  multicast reaches every host).
- Delay, jitter or loss: the switch is :mod:`mmr_bringup.netswitch`, in user space (this
  kernel has no ``netem``); ``rate`` adds a ``tbf`` qdisc on every host's interface.

Hosts get 10.77.0.<k>/24 on ``eth0`` (k = 1, 2, ...) and a multicast route on it. Every node a
host runs gets ``ROS_AUTOMATIC_DISCOVERY_RANGE=SUBNET`` (discovery on the bed's own subnet:
multicast, which has nowhere else to go) and ``FASTDDS_BUILTIN_TRANSPORTS=UDPv4`` (Fast DDS would
otherwise take shared memory between processes of one machine and bypass the network).

    python -m mmr_bringup.netbed --hosts ops backend robot1 robot2 --delay-ms 2 --loss 0.01 \\
        --place sim=backend mmr1/controller=robot1 mmr2/controller=robot2 --default ops \\
        -- mmr run ch4_sim --hosts {layout}

runs the command after ``--`` in the first host's namespace with ``{layout}`` replaced by the
layout file it wrote for ``mmr run --hosts`` (:mod:`mmr_bringup.hosts`), then removes every
namespace, also on failure or Ctrl-C. Needs root (CAP_NET_ADMIN).
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import yaml

from mmr_ros.rt_priority import RT_PRIORITY_ENV

__all__ = ['NetBed', 'available', 'main']

SUBNET = '10.77.0'
#: The transport graph on five hosts (tests/test_network_system.py, bench/bench_network.py): the
#: operator (mmr run, recorder, state publisher), the backend, the coordinator, one per robot.
FIVE_HOSTS = ['ops', 'backend', 'coord', 'robot1', 'robot2']
FIVE_HOST_PLACES = {
    'sim': 'backend',
    'coordinator': 'coord',
    'mmr1/controller': 'robot1',
    'mmr2/controller': 'robot2',
}
#: What every node on the bed needs in its environment (module doc).
NODE_ENV = {'ROS_AUTOMATIC_DISCOVERY_RANGE': 'SUBNET', 'FASTDDS_BUILTIN_TRANSPORTS': 'UDPv4'}


_ECHO_SERVER = """
import socket, sys
s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
s.bind(('0.0.0.0', 7777))
print('bound', flush=True)
s.settimeout(float(sys.argv[2]) + 5)
try:
    for _ in range(int(sys.argv[1])):
        data, addr = s.recvfrom(64)
        s.sendto(data, addr)
except OSError:
    pass
"""
_ECHO_CLIENT = """
import socket, sys, time
s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
s.settimeout(float(sys.argv[3]))
for k in range(int(sys.argv[2])):
    t0 = time.monotonic()
    s.sendto(str(k).encode(), (sys.argv[1], 7777))
    try:
        while s.recvfrom(64)[0] != str(k).encode():
            pass
        print(f'{(time.monotonic() - t0) * 1e3:.3f}', flush=True)
    except OSError:
        pass
    time.sleep(0.01)
"""


def _ip(*args: str) -> None:
    r = subprocess.run(['ip', *args], capture_output=True, text=True)
    if r.returncode != 0:
        raise RuntimeError(f'ip {" ".join(args)}: {r.stderr.strip() or r.returncode}')


def available() -> str | None:
    """None if namespaces can be made here, else why not (for a test's skip reason)."""
    if shutil.which('ip') is None:
        return 'no `ip` command (iproute2)'
    if os.geteuid() != 0:
        return 'network namespaces need root (CAP_NET_ADMIN)'
    name = f'mmrprobe{os.getpid()}'
    r = subprocess.run(['ip', 'netns', 'add', name], capture_output=True, text=True)
    if r.returncode != 0:
        return f'cannot make a network namespace: {r.stderr.strip()}'
    subprocess.run(['ip', 'netns', 'del', name], capture_output=True)
    return None


class NetBed:
    """The namespaces of ``hosts`` (names: letters, digits, '-', '_'), made by :meth:`up` and
    removed by :meth:`down` (also a context manager)."""

    def __init__(
        self,
        hosts: list[str],
        delay_ms: float = 0.0,
        jitter_ms: float = 0.0,
        loss: float = 0.0,
        rate: str | None = None,
        seed: int | None = 1,
        rt_priority: int = 0,
    ) -> None:
        """``rt_priority``: the user-space switch's SCHED_RR priority (0: normal), for a bed
        under a control loop in the real-time class (module doc)."""
        if not hosts or len(set(hosts)) != len(hosts) or len(hosts) > 200:
            raise ValueError(f'netbed: hosts must be 1-200 distinct names, got {hosts}')
        for h in hosts:
            if not h.replace('-', '').replace('_', '').isalnum():
                raise ValueError(f'netbed: host name {h!r}: letters, digits, - and _ only')
        self.hosts = list(hosts)
        self.delay_ms, self.jitter_ms, self.loss, self.rate, self.seed = (
            delay_ms, jitter_ms, loss, rate, seed,
        )  # fmt: skip
        self.rt_priority = int(rt_priority)
        self.tag = f'mmr{os.getpid() % 100000}'
        self.switch_ns = f'{self.tag}-sw'
        self.switch: subprocess.Popen | None = None
        self.made: list[str] = []

    def ns(self, host: str) -> str:
        return f'{self.tag}-{host}'

    def address(self, host: str) -> str:
        return f'{SUBNET}.{self.hosts.index(host) + 1}'

    def prefix(self, host: str) -> list[str]:
        """The command prefix that runs a program on ``host``."""
        return ['ip', 'netns', 'exec', self.ns(host)]

    @property
    def impaired(self) -> bool:
        return bool(self.delay_ms or self.jitter_ms or self.loss)

    def up(self) -> NetBed:
        try:
            self._up()
        except BaseException:
            self.down()
            raise
        return self

    def _up(self) -> None:
        sw = self.switch_ns
        _ip('netns', 'add', sw)
        self.made.append(sw)
        _ip('-n', sw, 'link', 'set', 'lo', 'up')
        ports = []
        for k, h in enumerate(self.hosts):
            ns = self.ns(h)
            _ip('netns', 'add', ns)
            self.made.append(ns)
            port = f'p{k}'
            _ip('-n', sw, 'link', 'add', port, 'type', 'veth', 'peer', 'name', 'eth0', 'netns', ns)
            ports.append(port)
            _ip('-n', ns, 'link', 'set', 'lo', 'up')
            _ip('-n', ns, 'addr', 'add', f'{self.address(h)}/24', 'dev', 'eth0')
            _ip('-n', ns, 'link', 'set', 'eth0', 'up')
            _ip('-n', ns, 'route', 'add', '224.0.0.0/4', 'dev', 'eth0')
            if self.rate:
                r = subprocess.run(
                    ['ip', 'netns', 'exec', ns, 'tc', 'qdisc', 'add', 'dev', 'eth0', 'root',
                     'tbf', 'rate', self.rate, 'burst', '32kbit', 'latency', '50ms'],
                    capture_output=True, text=True,
                )  # fmt: skip
                if r.returncode != 0:
                    raise RuntimeError(f'tc tbf on {ns}: {r.stderr.strip()}')
            _ip('-n', sw, 'link', 'set', port, 'up')
        if not self.impaired:
            _ip('-n', sw, 'link', 'add', 'br0', 'type', 'bridge', 'mcast_snooping', '0')
            for port in ports:
                _ip('-n', sw, 'link', 'set', port, 'master', 'br0')
            _ip('-n', sw, 'link', 'set', 'br0', 'up')
            return
        cmd = ['ip', 'netns', 'exec', sw, sys.executable, '-m', 'mmr_bringup.netswitch', *ports]
        cmd += ['--delay-ms', f'{self.delay_ms:g}', '--jitter-ms', f'{self.jitter_ms:g}']
        cmd += ['--loss', f'{self.loss:g}']
        if self.seed is not None:
            cmd += ['--seed', str(self.seed)]
        env = dict(os.environ)
        if self.rt_priority:
            env[RT_PRIORITY_ENV] = str(self.rt_priority)
        self.switch = subprocess.Popen(cmd, stderr=subprocess.PIPE, text=True, env=env)
        # Up once a ping crosses it (the first host to the second, or to itself).
        other = self.hosts[1] if len(self.hosts) > 1 else self.hosts[0]
        deadline = time.monotonic() + 30
        while time.monotonic() < deadline:
            if self.switch.poll() is not None:
                raise RuntimeError(f'netswitch ended: {self.switch.stderr.read()}')
            if self.ping(self.hosts[0], other, count=1, timeout=1) is not None:
                return
        raise RuntimeError('netbed: no ping crossed the switch within 30 s')

    def ping(self, src: str, dst: str, count: int = 1, timeout: float = 1.0) -> list[float] | None:
        """Round trips [ms] of ``count`` UDP echoes from ``src`` to ``dst``, 10 ms apart (None if
        none came back). The image has no ``ping``: a UDP echo on port 7777 of ``dst`` answers."""
        server = subprocess.Popen(
            [*self.prefix(dst), sys.executable, '-c', _ECHO_SERVER, str(count), f'{timeout:g}'],
            stdout=subprocess.PIPE, text=True,
        )  # fmt: skip
        try:
            server.stdout.readline()  # bound
            r = subprocess.run(
                [*self.prefix(src), sys.executable, '-c', _ECHO_CLIENT, self.address(dst),
                 str(count), f'{timeout:g}'],
                capture_output=True, text=True, timeout=30 + count * (timeout + 0.01),
            )  # fmt: skip
        finally:
            server.kill()
            server.wait()
        rtts = [float(v) for v in r.stdout.split()]
        return rtts or None

    def port_bytes(self, host: str) -> int:
        """Bytes the switch received from ``host`` so far (its port's rx counter)."""
        port = f'p{self.hosts.index(host)}'
        r = subprocess.run(
            ['ip', '-n', self.switch_ns, '-s', '-j', 'link', 'show', port],
            capture_output=True, text=True, check=True,
        )  # fmt: skip
        return int(json.loads(r.stdout)[0]['stats64']['rx']['bytes'])

    def layout(self, place: dict[str, str], default: str) -> dict:
        """The ``mmr run --hosts`` layout of this bed: node label -> host."""
        for h in [*place.values(), default]:
            if h not in self.hosts:
                raise ValueError(f'netbed: host {h!r} is not one of {self.hosts}')
        return {
            'hosts': {h: {'prefix': self.prefix(h)} for h in self.hosts},
            'nodes': dict(place),
            'default': default,
            'env': dict(NODE_ENV),
        }

    def down(self) -> str:
        """Remove every namespace made; returns what the switch printed (if it ran)."""
        out = ''
        if self.switch is not None:
            if self.switch.poll() is None:
                self.switch.send_signal(signal.SIGTERM)
            try:
                _, out = self.switch.communicate(timeout=10)
            except subprocess.TimeoutExpired:
                self.switch.kill()
                _, out = self.switch.communicate()
                out += 'netswitch: did not end within 10 s of SIGTERM: killed\n'

            self.switch = None
        for ns in reversed(self.made):
            subprocess.run(['ip', 'netns', 'del', ns], capture_output=True)
        self.made.clear()
        return out or ''

    def __enter__(self) -> NetBed:
        return self.up()

    def __exit__(self, *exc) -> None:
        self.down()


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    if '--' not in argv:
        print('netbed: give the command to run after --', file=sys.stderr)
        return 2
    cut = argv.index('--')
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--hosts', nargs='+', required=True, help='host names; the first runs CMD')
    ap.add_argument('--delay-ms', type=float, default=0.0)
    ap.add_argument('--jitter-ms', type=float, default=0.0)
    ap.add_argument('--loss', type=float, default=0.0)
    ap.add_argument('--rate', help='tbf rate on every host, e.g. 10mbit')
    ap.add_argument(
        '--rt-priority', type=int, default=0,
        help='SCHED_RR priority of the user-space switch (under mmr run --realtime: 6)',
    )  # fmt: skip
    ap.add_argument('--place', nargs='*', default=[], help='LABEL=HOST of mmr run\'s nodes')
    ap.add_argument('--default', help='host of every node not placed (default: the first)')
    args = ap.parse_args(argv[:cut])
    cmd = argv[cut + 1 :]
    if not cmd:
        ap.error('no command after --')
    why = available()
    if why is not None:
        print(f'netbed: {why}', file=sys.stderr)
        return 2
    bad = [p for p in args.place if '=' not in p]
    if bad:
        ap.error(f'--place: LABEL=HOST, got {bad}')
    place = dict(p.split('=', 1) for p in args.place)
    try:
        bed = NetBed(
            args.hosts, args.delay_ms, args.jitter_ms, args.loss, args.rate,
            rt_priority=args.rt_priority,
        )  # fmt: skip
    except ValueError as e:
        ap.error(str(e))
    with tempfile.TemporaryDirectory(prefix='netbed_') as tmp:
        path = Path(tmp) / 'layout.yaml'
        try:
            bed.up()
            path.write_text(yaml.safe_dump(bed.layout(place, args.default or args.hosts[0])))
            cmd = [c.replace('{layout}', str(path)) for c in cmd]
            return subprocess.call([*bed.prefix(args.hosts[0]), *cmd])
        except (RuntimeError, ValueError) as e:
            print(f'netbed: {e}', file=sys.stderr)
            return 2
        finally:
            out = bed.down()
            if out:
                print(out.strip(), file=sys.stderr)


if __name__ == '__main__':
    sys.exit(main())
