# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""Pairing a node's inputs by control period: the lockstep protocol, written once.

In lockstep the state of control period k is stamped t_k = k·T (docs/control.md); a node acts on
period k when every one of its inputs stamped t_k has arrived, once, and ignores re-published
states of periods it has already answered. With a timer instead, it acts on the newest input of
each kind. No rclpy: messages are opaque, stamps are integer nanoseconds.
"""

from __future__ import annotations

from collections.abc import Callable, Hashable, Iterable
from typing import Any

__all__ = ['PeriodInbox']

#: ``act(k, ns, inputs) -> bool``: run the node's step for period k (stamp ns) on ``inputs``
#: (input name → message); False means "not answered", and the period is offered again.
Act = Callable[[int, int, dict], bool]

#: Stamps kept per input while waiting for the others (bounds memory if one input stops).
_MAX_PENDING = 200


class PeriodInbox:
    """Inputs of one node, keyed by input name and stamp.

    Parameters
    ----------
    inputs : iterable of hashable
        The input names (e.g. ``'joint_states'``, ``('wrench', 'mmr1')``).
    period_ns : int
        Control period T [ns] > 0.
    """

    def __init__(self, inputs: Iterable[Hashable], period_ns: int) -> None:
        if period_ns <= 0:
            raise ValueError(f'period_ns must be positive, got {period_ns}')
        self._boxes: dict[Hashable, dict[int, Any]] = {name: {} for name in inputs}
        self.period_ns = int(period_ns)
        #: The last period answered (-1: none yet).
        self.answered = -1

    def period(self, ns: int) -> int:
        """Control period index k of a stamp t_k = k·T [-]."""
        return int(round(ns / self.period_ns))

    def put(self, name: Hashable, ns: int, msg: Any) -> dict[Hashable, Any] | None:
        """Store an input; return every input of its period if that period is now complete.

        ``None`` while inputs of the period are missing, or if the period was answered already
        (a re-published state). The caller acts, then calls :meth:`done` — or not, to be offered
        the same period again when its next input arrives (e.g. while waiting for a start).
        """
        if self.period(ns) <= self.answered:
            return None
        box = self._boxes[name]
        box[ns] = msg
        if len(box) > _MAX_PENDING:
            del box[min(box)]
        if all(ns in b for b in self._boxes.values()):
            return {n: b[ns] for n, b in self._boxes.items()}
        return None

    def answered_last(self, ns: int) -> bool:
        """``ns`` is of the period answered last: a re-published input of it (lockstep: the sim
        re-publishes a state while a command of its period is missing, and the answer may have
        been lost on the way, so a node sends it again)."""
        return self.answered >= 0 and self.period(ns) == self.answered

    def done(self, ns: int) -> None:
        """Mark the period of ``ns`` answered and forget every input up to it."""
        self.answered = max(self.answered, self.period(ns))
        for box in self._boxes.values():
            for s in [s for s in box if s <= ns]:
                del box[s]

    def latest(self) -> dict[Hashable, Any] | None:
        """The newest input of each kind, or ``None`` if one has never arrived (timer mode)."""
        if not all(self._boxes.values()):
            return None
        return {n: b[max(b)] for n, b in self._boxes.items()}

    def take(self, name: Hashable, ns: int, msg: Any, lockstep: bool, act: Act) -> None:
        """A node's input callback, for either trigger.

        ``lockstep``: store, and when the period of ``ns`` is complete run ``act`` on it, marking
        it answered unless ``act`` returns False. Timer mode: keep only the input that arrived
        last, whatever its stamp (the timer calls :meth:`tick`): the newest by stamp would let
        one input stamped in the future hide every later one for the rest of the run.
        """
        if not lockstep:
            self._boxes[name] = {ns: msg}
            return
        got = self.put(name, ns, msg)
        if got is not None and act(self.period(ns), ns, got):
            self.done(ns)

    def tick(self, clock_input: Hashable, stamp_ns: Callable[[Any], int], act: Act) -> None:
        """A node's timer callback: ``act`` on the newest inputs, once every kind has arrived;
        the period is that of ``clock_input``'s stamp (``stamp_ns(message)``)."""
        got = self.latest()
        if got is not None:
            ns = stamp_ns(got[clock_input])
            act(self.period(ns), ns, got)

    def keep_latest(self) -> None:
        """Drop all but the newest input of each kind (timer mode keeps no backlog)."""
        for box in self._boxes.values():
            for s in sorted(box)[:-1]:
                del box[s]
