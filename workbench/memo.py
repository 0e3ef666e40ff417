"""A bounded, thread-safe cache of pure results, for the few module-level memories of the
workbench and its cases (expanded minors, symbolic systems, deserialised functions, reductions).

    >>> systems = BoundedCache(8)
    >>> sysm = systems.get(key, lambda: build_system(...))

The value is made outside the lock (a slow build does not stall other threads); two threads
missing the same key at once both make it, and the first one stored is kept.
"""
from __future__ import annotations

import threading
from collections import OrderedDict
from typing import Callable, Hashable, TypeVar

__all__ = ["BoundedCache"]

T = TypeVar("T")


class BoundedCache:
    """At most ``size`` entries; the least recently used is dropped first.

    Parameters
    ----------
    size : int
        The number of entries kept (>= 1).

    Raises
    ------
    ValueError
        ``size`` is not an integer >= 1.
    """

    def __init__(self, size: int) -> None:
        if isinstance(size, bool) or not isinstance(size, int) or size < 1:
            raise ValueError(f"size must be an integer >= 1, got {size!r}")
        self.size = size
        self._items: OrderedDict = OrderedDict()
        self._lock = threading.Lock()

    def get(self, key: Hashable, make: Callable[[], T]) -> T:
        """The value stored under ``key``, made by ``make()`` and stored when there is none.

        Parameters
        ----------
        key : hashable
            The full description of the value's inputs.
        make : callable
            Makes the value (no arguments).

        Returns
        -------
        object
            The stored value (shared between callers: never modify it).
        """
        with self._lock:
            if key in self._items:
                self._items.move_to_end(key)
                return self._items[key]
        value = make()
        with self._lock:
            if key in self._items:            # another thread made it meanwhile: keep the first
                return self._items[key]
            self._items[key] = value
            while len(self._items) > self.size:
                self._items.popitem(last=False)
        return value

    def __len__(self) -> int:
        return len(self._items)

    def __contains__(self, key: Hashable) -> bool:
        return key in self._items

    def clear(self) -> None:
        """Drop every entry."""
        with self._lock:
            self._items.clear()
