# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""The ``main`` of the mmr nodes (CONVENTIONS §3), written once."""

from __future__ import annotations

import signal
import sys
from collections.abc import Callable

import rclpy
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node

__all__ = ['spin_node']

#: Set once SIGINT or SIGTERM arrived: from then on an error out of rclpy is the shutdown.
_stopping = False


def _on_stop_signal(signum, frame) -> None:
    global _stopping
    _stopping = True
    raise KeyboardInterrupt


def spin_node(
    make_node: Callable[[], Node],
    prog: str,
    args=None,
    run: Callable[[Node], object] = rclpy.spin,
) -> None:
    """Init rclpy, build the node, ``run`` it (default: spin) until Ctrl-C or shutdown, clean up.

    A ``ValueError`` while building the node is a bad parameter: one line ``<prog>: <message>``
    on stderr and exit code 1, nothing left running. A signal can land inside a take or a
    publish: the KeyboardInterrupt then surfaces from pybind11 as a RuntimeError ("Unable to
    convert call argument"). Such an error after SIGINT/SIGTERM is the shutdown, not a fault;
    anything else raised while the context is up is a real error and propagates.
    """
    # Installed before rclpy.init, so rclpy's own handlers chain to these.
    signal.signal(signal.SIGINT, _on_stop_signal)
    signal.signal(signal.SIGTERM, _on_stop_signal)
    rclpy.init(args=args)
    try:
        node = make_node()
    except ValueError as e:
        print(f'{prog}: {e}', file=sys.stderr)
        rclpy.try_shutdown()
        sys.exit(1)
    try:
        run(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except Exception:
        if rclpy.ok() and not _stopping:
            raise
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
