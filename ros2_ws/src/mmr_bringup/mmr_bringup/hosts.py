# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""Where each node of ``mmr run`` runs: ``mmr run SCENARIO --hosts layout.yaml``.

A layout names hosts, each with the command prefix that starts a program there, places nodes
(by the labels ``mmr run`` prints: ``sim``, ``coordinator``, ``mmr1/controller``,
``state_publisher``, ``recorder``, ...) on them, and gives the environment every node gets on
top of the run's own::

    hosts:
      ops: {prefix: []}                                   # this machine
      backend: {prefix: [ip, netns, exec, lab-backend]}   # a network namespace (the test bed)
      robot1: {prefix: [ssh, -tt, mob-ets-1, env, -C, /home/lab/mmr]}   # a lab PC (not tested)
    nodes: {sim: backend, mmr1/controller: robot1}
    default: ops                                          # every node not placed
    env: {ROS_AUTOMATIC_DISCOVERY_RANGE: SUBNET, FASTDDS_BUILTIN_TRANSPORTS: UDPv4}

``mmr run`` itself (its run monitor is a DDS participant too) must be able to reach every host:
run it on a host of the layout. :mod:`mmr_bringup.netbed` writes layouts for its namespaces.
With ssh, a node's signals (Ctrl-C, the stop sequence) reach ssh, not the node: ``-tt`` makes
the remote side end it with the session; docs/network.md.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import yaml

__all__ = ['Layout', 'LayoutError']

_KEYS = {'hosts', 'nodes', 'default', 'env'}


class LayoutError(ValueError):
    """A layout file that cannot be used; the message names the file and the key."""


@dataclass(frozen=True)
class Layout:
    hosts: dict[str, list[str]]  #: host -> command prefix
    nodes: dict[str, str]  #: node label -> host
    default: str
    env: dict[str, str] = field(default_factory=dict)
    source: str = ''

    @classmethod
    def load(cls, path: str | Path) -> Layout:
        path = Path(path)
        try:
            d = yaml.safe_load(path.read_text(encoding='utf-8'))
        except (OSError, yaml.YAMLError) as e:
            raise LayoutError(f'--hosts {path}: cannot read it: {e}') from e
        return cls.from_dict(d, str(path))

    @classmethod
    def from_dict(cls, d, source: str = 'layout') -> Layout:
        def fail(msg: str):
            raise LayoutError(f'--hosts {source}: {msg}')

        if not isinstance(d, dict):
            fail('not a YAML mapping')
        extra = set(d) - _KEYS
        if extra:
            fail(f'unknown keys {sorted(extra)} (expected {sorted(_KEYS)})')
        raw = d.get('hosts')
        if not isinstance(raw, dict) or not raw:
            fail('hosts: a mapping of host name -> {prefix: [command words]} is required')
        hosts = {}
        for name, spec in raw.items():
            prefix = spec.get('prefix') if isinstance(spec, dict) else None
            if not isinstance(prefix, list) or not all(isinstance(w, str) and w for w in prefix):
                fail(f'hosts.{name}.prefix: a list of non-empty strings (may be empty: [])')
            if set(spec) - {'prefix'}:
                fail(f'hosts.{name}: unknown keys {sorted(set(spec) - {"prefix"})}')
            hosts[str(name)] = list(prefix)
        default = d.get('default', next(iter(hosts)))
        if default not in hosts:
            fail(f'default: {default!r} is not a host ({sorted(hosts)})')
        nodes = d.get('nodes') or {}
        if not isinstance(nodes, dict):
            fail('nodes: a mapping of node label -> host')
        for label, host in nodes.items():
            if host not in hosts:
                fail(f'nodes.{label}: {host!r} is not a host ({sorted(hosts)})')
        env = d.get('env') or {}
        if not isinstance(env, dict) or not all(
            isinstance(k, str) and isinstance(v, (str, int, float)) for k, v in env.items()
        ):
            fail('env: a mapping of variable -> value')
        return cls(
            hosts, {str(k): v for k, v in nodes.items()}, default,
            {k: str(v) for k, v in env.items()}, source,
        )  # fmt: skip

    def check_labels(self, labels: list[str]) -> None:
        """Every placed label is a node of the run (a typo would silently run it locally)."""
        unknown = sorted(set(self.nodes) - set(labels))
        if unknown:
            raise LayoutError(
                f'--hosts {self.source}: nodes {unknown} are not in this run (its nodes: '
                f'{", ".join(labels)})'
            )

    def host_of(self, label: str) -> str:
        return self.nodes.get(label, self.default)

    def prefix(self, label: str) -> list[str]:
        return self.hosts[self.host_of(label)]
