"""The Functions memoised on a model graph, safe to call from several threads.

Every layer keeps the Functions it derives from a graph (trim solvers, Jacobians, integrators,
compiled libraries) on the :class:`~handling.model.VehicleModel`, built once. Several threads
may ask for them and call them at the same time — a user's thread pool, a multi-threaded Dask
worker — so the memo makes two promises:

* **One build.** A Function is built once however many threads ask for it at the same moment:
  the first builds it, the others wait for it (a lock per key, so that building one Function
  never waits for another).
* **No shared work memory where CasADi shares it.** A Function whose evaluation is plain code on
  the work vectors of the call — an SX graph (also one that calls ``fast_newton`` rootfinders,
  which CasADi expands into plain code), a compiled library, a map over those — is shared by
  every thread: CasADi checks out a memory object per call. The *solvers* with memory of their
  own — the ``newton`` rootfinder with its linear solver, the integrators (CVODES, IDAS, fixed
  step), IPOPT, and MX graphs that may call them — are not safe to call from two threads at
  once: a second concurrent call works on memory that was never set up (the interpreter died of
  it, inside the ASWV's robust path). Each thread gets its own copy of those, made by
  deserialising the first one (the same graph, the same numbers) and kept for as long as the
  thread lives.
"""

from __future__ import annotations

import threading
from collections import OrderedDict
from dataclasses import dataclass, field
from typing import Any, Callable, Hashable

import casadi as ca

#: CasADi classes whose numeric calls keep no state beyond the call's own work vectors, so one
#: instance serves every thread (maps here are only built over such Functions,
#: :mod:`handling.model.evaluate`). Every other Function is copied per thread.
SHARED_CLASSES = frozenset({"SXFunction", "External", "Map", "ThreadMap", "OmpMap"})


def shared_between_threads(value: Any) -> bool:
    """Whether one instance of a memoised value may be called from several threads at once:
    anything that is not a CasADi Function (tuples of call nodes, markers), and the Functions of
    :data:`SHARED_CLASSES`."""
    return not isinstance(value, ca.Function) or value.class_name() in SHARED_CLASSES


@dataclass
class _Entry:
    value: Any
    per_thread: bool
    build: Callable[[], Any]
    serialized: str | None = None
    lock: threading.Lock = field(default_factory=threading.Lock)

    def copy(self) -> Any:
        """A new instance of the value for another thread: the first instance deserialised (the
        same graph), or built again where CasADi cannot serialise it."""
        with self.lock:
            if self.serialized is None:
                try:
                    self.serialized = self.value.serialize()
                except RuntimeError:
                    self.serialized = ""
        if self.serialized:
            return ca.Function.deserialize(self.serialized)
        return self.build()


class FunctionMemo:
    """Functions built on one graph, memoised under hashable keys (least recently used dropped
    beyond ``size``), each built once and per thread where CasADi needs it (module docstring)."""

    def __init__(self, size: int) -> None:
        self.size = int(size)
        self._entries: "OrderedDict[Hashable, _Entry]" = OrderedDict()
        self._lock = threading.Lock()
        self._building: dict[Hashable, threading.RLock] = {}
        self._local = threading.local()

    def __contains__(self, key: Hashable) -> bool:
        return key in self._entries

    def keys(self) -> list[Hashable]:
        with self._lock:
            return list(self._entries)

    def get(self, key: Hashable, build: Callable[[], Any]) -> Any:
        """The value memoised under ``key``, built with ``build()`` on first use; this thread's
        own copy where the value is not shared between threads."""
        entry = self._lookup(key)
        if entry is None:
            with self._key_lock(key):
                entry = self._lookup(key)
                if entry is None:
                    value = build()
                    entry = _Entry(value, not shared_between_threads(value), build)
                    with self._lock:
                        self._entries[key] = entry
                        while len(self._entries) > self.size:
                            self._entries.popitem(last=False)
                        self._building.pop(key, None)
                    if entry.per_thread:
                        self._copies()[key] = (entry, value)
                    return value
        if not entry.per_thread:
            return entry.value
        copies = self._copies()
        mine = copies.get(key)
        if mine is None or mine[0] is not entry:  # none yet, or one of an entry since dropped and rebuilt
            mine = copies[key] = (entry, entry.copy())
        copies.move_to_end(key)
        while len(copies) > self.size:
            copies.popitem(last=False)
        return mine[1]

    def _lookup(self, key: Hashable) -> _Entry | None:
        with self._lock:
            entry = self._entries.get(key)
            if entry is not None:
                self._entries.move_to_end(key)
            return entry

    def _key_lock(self, key: Hashable) -> threading.RLock:
        with self._lock:
            return self._building.setdefault(key, threading.RLock())

    def _copies(self) -> "OrderedDict[Hashable, tuple[_Entry, Any]]":
        copies = getattr(self._local, "copies", None)
        if copies is None:
            copies = self._local.copies = OrderedDict()
        return copies
