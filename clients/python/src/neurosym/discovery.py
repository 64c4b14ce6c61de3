"""Replica discovery: the live servers, from their liveliness tokens (``neurosym/v1/alive/<zid>``),
and the round-robin choice of the replica for the next predict.

Zenoh routes a shared key to the nearest complete queryable and never spreads load, so the client
does: a liveliness subscriber with history delivers the tokens alive now, then every appearance
and disappearance; ``Replicas.pick`` hands the replicas out in turn, passing over those that went
silent (``neurosym.silence``). The subscriber's callbacks run on zenoh's threads, so the set is
guarded by a lock, and waiters (threads or asyncio tasks) are woken on every change.
"""

from __future__ import annotations

import asyncio
import threading
import time

import zenoh

from . import keys
from .silence import Silences


class Replicas:
    """The live replica set, in the order the replicas appeared, with a round-robin cursor."""

    def __init__(self):
        self._cond = threading.Condition()
        self._zids: list[str] = []
        self._cursor = 0
        self._seen = False
        self._waiters: list[tuple[asyncio.AbstractEventLoop, asyncio.Event]] = []
        self.silences = Silences()
        self._subscriber = None

    def start(self, session: zenoh.Session) -> Replicas:
        """Subscribes to the tokens on ``session`` (with history)."""
        self._subscriber = session.liveliness().declare_subscriber(
            keys.ALIVE_ANY, zenoh.handlers.Callback(self._on_sample), history=True)
        return self

    def stop(self) -> None:
        """Undeclares the subscriber."""
        if self._subscriber is not None:
            self._subscriber.undeclare()
            self._subscriber = None

    def _on_sample(self, sample: zenoh.Sample) -> None:
        zid = keys.zid_from_alive(sample.key_expr)
        if zid is None:
            return
        if sample.kind == zenoh.SampleKind.PUT:
            self.insert(zid)
        else:
            self.remove(zid)

    def insert(self, zid: str) -> None:
        """A replica appeared."""
        with self._cond:
            if zid in self._zids:
                return
            self._zids.append(zid)
            self._seen = True
            self._changed()

    def remove(self, zid: str) -> None:
        """A replica went; the rotation carries on with the one that would have come next."""
        with self._cond:
            if zid not in self._zids:
                return
            index = self._zids.index(zid)
            del self._zids[index]
            if index < self._cursor:
                self._cursor -= 1
            if self._cursor >= len(self._zids):
                self._cursor = 0
            self._changed()

    def _changed(self) -> None:
        self._cond.notify_all()
        for loop, event in self._waiters:
            loop.call_soon_threadsafe(event.set)

    def known(self) -> list[str]:
        """The replicas known now."""
        with self._cond:
            return list(self._zids)

    def knows(self, zid: str) -> bool:
        """Whether ``zid`` is known now."""
        with self._cond:
            return zid in self._zids

    def has_seen(self) -> bool:
        """Whether any replica was ever known."""
        with self._cond:
            return self._seen

    def next(self, exclude: list[str]) -> str | None:
        """The next replica in turn not in ``exclude`` (advancing the rotation), else ``None``."""
        with self._cond:
            n = len(self._zids)
            for i in range(n):
                zid = self._zids[(self._cursor + i) % n]
                if zid not in exclude:
                    self._cursor = (self._cursor + i + 1) % n
                    return zid
            return None

    def pick(self, tried: list[str]) -> str | None:
        """The target of the next attempt: the next replica in turn not tried and not silent
        (silence is ignored when it would leave none), else ``None`` (the shared key)."""
        self.silences.retain(self.known())
        silent = self.silences.silent()
        if silent:
            zid = self.next(silent + tried)
            if zid is not None:
                return zid
        return self.next(tried)

    def after_overload(self, target: str | None, tried: list[str]) -> str | None:
        """Where an overloaded attempt goes after its backoff: the next replica not tried yet,
        else (all tried) the next in turn again, else the shared key."""
        if target is not None:
            tried.append(target)
        nxt = self.pick(tried)
        if nxt is None:
            tried.clear()
            nxt = self.pick(tried)
        return nxt

    def wait_for(self, n: int, timeout: float) -> int:
        """Waits until ``n`` replicas are known or ``timeout`` passes; how many are known."""
        end = time.monotonic() + timeout
        with self._cond:
            while len(self._zids) < n and (left := end - time.monotonic()) > 0:
                self._cond.wait(left)
            return len(self._zids)

    def wait_next(self, exclude: list[str], timeout: float) -> str | None:
        """A replica not in ``exclude`` once one is known (within ``timeout``), else one of
        those excluded that is known again, else ``None``."""
        end = time.monotonic() + timeout
        with self._cond:
            while not [z for z in self._zids if z not in exclude]:
                left = end - time.monotonic()
                if left <= 0:
                    break
                self._cond.wait(left)
        return self.next(exclude) or self.next([])

    async def wait_for_async(self, n: int, timeout: float) -> int:
        """``wait_for`` without blocking the event loop."""
        await self._wait_async(lambda: len(self.known()) >= n, timeout)
        return len(self.known())

    async def wait_next_async(self, exclude: list[str], timeout: float) -> str | None:
        """``wait_next`` without blocking the event loop."""
        await self._wait_async(lambda: any(z not in exclude for z in self.known()), timeout)
        return self.next(exclude) or self.next([])

    async def _wait_async(self, ready, timeout: float) -> None:
        loop = asyncio.get_running_loop()
        event = asyncio.Event()
        entry = (loop, event)
        with self._cond:
            self._waiters.append(entry)
        try:
            end = loop.time() + timeout
            while True:
                event.clear()  # before the check: a change after it sets the event again
                if ready() or (left := end - loop.time()) <= 0:
                    break
                try:
                    await asyncio.wait_for(event.wait(), left)
                except asyncio.TimeoutError:
                    break
        finally:
            with self._cond:
                self._waiters.remove(entry)
