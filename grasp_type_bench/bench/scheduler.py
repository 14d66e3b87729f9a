"""Which chunk a worker runs next: stay on the objects it has built, so each builds few scenes.

A chunk holds the tasks of one ``(object, pose)``. Building an object's scene costs a model
compile and a GL context, and the worker keeps both; so a worker keeps taking chunks of an
object it has already built, then starts an object nobody has started (the one with the most
chunks left, to balance the tail), and only when every object is started does it help with the
object that has the most chunks left (one more scene, instead of an idle core).
"""

from __future__ import annotations

from collections import OrderedDict, deque
from collections.abc import Hashable, Mapping, Sequence
from typing import Any

__all__ = ["AffinityScheduler"]

Chunk = Sequence[Mapping[str, Any]]


class AffinityScheduler:
    """Hands out chunks to workers with object affinity (see the module docstring).

    Args:
        chunks: Chunks of tasks; a chunk's object is its first task's ``object_id``.
    """

    def __init__(self, chunks: Sequence[Chunk]) -> None:
        self._left: OrderedDict[str, deque[Chunk]] = OrderedDict()
        for chunk in chunks:
            if chunk:
                self._left.setdefault(str(chunk[0].get("object_id")), deque()).append(chunk)
        self._started: set[str] = set()
        self._built: dict[Hashable, set[str]] = {}

    def __len__(self) -> int:
        return sum(len(q) for q in self._left.values())

    def built(self, worker: Hashable) -> set[str]:
        """Objects whose chunks ``worker`` has been given."""
        return set(self._built.get(worker, ()))

    def next_chunk(self, worker: Hashable) -> Chunk | None:
        """The next chunk for ``worker``, or None when every chunk is handed out."""
        own = self._built.setdefault(worker, set())
        candidates = [o for o in self._left if o in own]
        if not candidates:
            fresh = [o for o in self._left if o not in self._started]
            candidates = fresh or list(self._left)
            if not candidates:
                return None
            candidates = [max(candidates, key=lambda o: len(self._left[o]))]
        obj = candidates[0]
        queue = self._left[obj]
        chunk = queue.popleft()
        if not queue:
            del self._left[obj]
        own.add(obj)
        self._started.add(obj)
        return chunk
