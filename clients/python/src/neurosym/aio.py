"""``AsyncClient``: the asyncio client. The same calls as ``Client``, as coroutines: zenoh's
callbacks resolve asyncio futures on the caller's event loop, so no thread waits and no call
blocks the loop. The retry policy is the sync client's (``neurosym.retry``), driven by awaits.
"""

from __future__ import annotations

import asyncio
from typing import Any, Iterable

import zenoh

from . import keys
from ._core import ClientBase, Core, check_model, with_overrides
from .client import DISCOVERY_WAIT, open_session
from .messages import Forecast, Health, ModelList, QtcLabels, Snapshot, Stats
from .options import ClientOptions
from .retry import Attempt, Sleep, WaitReplica
from .stream import Stream


class AsyncClient(ClientBase):
    """A client of the forecast service for asyncio programs.

    ``await AsyncClient.connect(connect=[...])`` opens its own session (closed by
    ``await close()`` or ``async with``); ``AsyncClient(session)`` uses one the caller owns."""

    def __init__(self, session: zenoh.Session, options: ClientOptions | None = None, *,
                 _owns_session: bool = False):
        self._core = Core(session, options, _owns_session)

    @classmethod
    async def connect(cls, config: zenoh.Config | None = None,
                      options: ClientOptions | None = None, *,
                      discovery_wait: float = DISCOVERY_WAIT, **config_args: Any) -> AsyncClient:
        """As ``Client.connect`` (the session opens on a worker thread: it may take a while)."""
        session = await asyncio.to_thread(open_session, config, config_args)
        client = cls(session, options, _owns_session=True)
        if discovery_wait > 0:
            await client.wait_for_replicas(1, discovery_wait)
        return client

    async def __aenter__(self) -> AsyncClient:
        return self

    async def __aexit__(self, *_exc) -> None:
        await self.close()

    async def close(self) -> None:
        """Stops discovery, and closes the session if the client opened it."""
        await asyncio.to_thread(self._core.close)

    async def wait_for_replicas(self, n: int = 1, timeout: float = 1.0) -> int:
        """Waits until ``n`` replicas are known or ``timeout`` passes; how many are known."""
        replicas = self._core.replicas
        return await replicas.wait_for_async(n, timeout) if replicas is not None else 0

    async def predict(self, snapshot: Snapshot | dict, model: str = keys.DEFAULT_MODEL,
                      **overrides: Any) -> Forecast:
        """As ``Client.predict``."""
        wire, plan = self._core.plan(snapshot, model, overrides)
        step = next(plan)
        while True:
            outcome: object = None
            if isinstance(step, Attempt):
                outcome = await self._attempt(wire, model, step.target, step.timeout)
            elif isinstance(step, Sleep):
                await asyncio.sleep(step.seconds)
            elif isinstance(step, WaitReplica):
                outcome = await self._core.replicas.wait_next_async(step.exclude, step.timeout)
            try:
                step = plan.send(outcome)
            except StopIteration as done:
                return done.value

    async def predict_on(self, target: str | None, snapshot: Snapshot | dict,
                         model: str = keys.DEFAULT_MODEL, **overrides: Any) -> Forecast:
        """One attempt at one replica (``None``: the shared key), without retry."""
        check_model(model)
        outcome = await self._attempt(with_overrides(snapshot, overrides), model, target,
                                      self._core.options.timeout)
        if isinstance(outcome, Exception):
            raise outcome
        return outcome

    async def _attempt(self, wire, model, target, timeout):
        key, call = self._core.predict_call(wire, model, target, timeout)
        replies = await call.wait_async(timeout)
        return self._core.predict_outcome(key, call, replies, timeout, target)

    async def label(self, snapshot: Snapshot | dict, *, calculus: str | None = None,
                    threshold: float | None = None, q12: str | None = None,
                    frames: int | None = None, ids: Iterable[str] | None = None) -> QtcLabels:
        """As ``Client.label``."""
        params = dict(calculus=calculus, threshold=threshold, q12=q12, frames=frames,
                      ids=list(ids) if ids is not None else None)
        key, call = self._core.label_call(snapshot, params)
        replies = await call.wait_async(self.options.timeout)
        return self._core.first(QtcLabels, key, call, replies)

    async def models(self) -> ModelList:
        """As ``Client.models``."""
        call = self._core.control_call(keys.MODELS, first=True)
        replies = await call.wait_async(self.options.timeout)
        return self._core.first(ModelList, keys.MODELS, call, replies)

    async def health(self) -> list[Health]:
        """As ``Client.health``."""
        call = self._core.control_call(keys.HEALTH, first=False)
        return self._core.every(Health, keys.HEALTH, await call.wait_async(self.options.timeout))

    async def stats(self, zid: str) -> Stats:
        """As ``Client.stats``."""
        key = keys.stats(zid)
        call = self._core.control_call(key, first=True)
        return self._core.first(Stats, key, call, await call.wait_async(self.options.timeout))

    async def stats_all(self) -> list[Stats]:
        """As ``Client.stats_all``."""
        call = self._core.control_call(keys.STATS_ANY, first=False)
        replies = await call.wait_async(self.options.timeout)
        return self._core.every(Stats, keys.STATS_ANY, replies)

    def open_stream(self, name: str) -> Stream:
        """As ``Client.open_stream``; iterate it with ``async for``."""
        return Stream(self._core.session, name)
