"""The NLPs built in a process, kept for the solves that follow.

Building a gait NLP and IPOPT's derivative functions with it costs as much as a solve (12-15 s at
50 nodes with the between-node term). Every start, every restart and every speed of one body and
one set of settings solves the same NLP (the speed and the prior curves are its parameters), so
the solves of a run share one :class:`NLPCache`, passed to them explicitly. A worker process
forked by :func:`walkassist.core.workers.fork_pool` with ``context=cache`` inherits the built
NLPs without pickling them.
"""

from __future__ import annotations

import json
from typing import Callable

from ...core.signals import interrupts_deferred
from ...model import HumanModel


def body_key(model: HumanModel) -> str:
    """A key identifying the body (all model parameters) for the cache's keys."""
    return json.dumps(model.to_dict(), sort_keys=True)


class NLPCache:
    """One built NLP per kind (prediction, tracking, co-design ...), rebuilt when its key changes.

    Only the last NLP of a kind is kept: the previous one is freed before the next is built (one
    large NLP of a kind in memory at a time).
    """

    def __init__(self):
        self._built: dict[str, tuple] = {}

    def get(self, kind: str, key, build: Callable[[], object]):
        """The NLP of ``kind`` for ``key``, from ``build()`` unless the last one built had that key."""
        entry = self._built.get(kind)
        if entry is None or entry[0] != key:
            self._built.pop(kind, None)  # free the old NLP before building the next
            with interrupts_deferred():  # CasADi's build drops an exception raised in a signal handler
                built = build()
            self._built[kind] = (key, built)
        return self._built[kind][1]
