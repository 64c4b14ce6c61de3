"""``Stream``: one stream of the streaming mode (docs/protocol.md, section 17).

A tracker publishes one frame (``Observation``: current positions only) per tick on
``neurosym/v1/observe/<stream>``; the server keeps the history and publishes a ``Forecast`` for
each frame on ``neurosym/v1/forecast/<stream>``, or an ``ErrorReply`` on ``.../error``. The
subscriber is declared first, so no event of the first frame is missed.
"""

from __future__ import annotations

import asyncio
import json
import queue
import threading
from typing import Iterator, Union

import zenoh

from . import keys
from ._core import decode
from .errors import NeurosymError, ZenohError
from .messages import ErrorReply, Forecast, Observation

#: What the server publishes for a stream: a frame's forecast, or why a frame got none.
StreamEvent = Union[Forecast, ErrorReply]


class Stream:
    """A stream's publisher and the subscriber of its forecasts and errors. ``next(timeout)``
    (or iteration) gives the events in arrival order; ``await next_async(timeout)`` (or
    ``async for``) the same from asyncio."""

    def __init__(self, session: zenoh.Session, name: str):
        self.name = name
        self._events: queue.Queue = queue.Queue()
        self._lock = threading.Lock()
        self._async: list[tuple[asyncio.AbstractEventLoop, asyncio.Future]] = []
        events_key = keys.forecasts(name) + "/**"
        try:
            self._subscriber = session.declare_subscriber(
                events_key, zenoh.handlers.Callback(self._on_sample))
            self._publisher = session.declare_publisher(
                keys.observe(name), encoding=zenoh.Encoding.APPLICATION_JSON)
        except zenoh.ZError as e:
            raise ZenohError(f"opening stream {name}: {e}") from None

    def __enter__(self) -> Stream:
        return self

    def __exit__(self, *_exc) -> None:
        self.close()

    def close(self) -> None:
        """Undeclares the publisher and the subscriber."""
        self._publisher.undeclare()
        self._subscriber.undeclare()

    def publish(self, frame: Observation | dict) -> None:
        """Publishes one frame (an ``Observation`` or its JSON dict)."""
        body = frame.to_json() if isinstance(frame, Observation) else frame
        self._publisher.put(json.dumps(body).encode())

    def _on_sample(self, sample: zenoh.Sample) -> None:
        key = str(sample.key_expr)
        cls = ErrorReply if key.endswith("/error") else Forecast
        try:
            event: StreamEvent | NeurosymError = decode(cls, sample.payload.to_bytes(), key)
        except NeurosymError as e:
            event = e
        with self._lock:
            waiter = self._async.pop(0) if self._async else None
            if waiter is None:
                self._events.put(event)
        if waiter is not None:
            loop, fut = waiter
            loop.call_soon_threadsafe(_deliver, fut, event, self._events)

    def next(self, timeout: float | None = None) -> StreamEvent | None:
        """The next event, waiting up to ``timeout`` seconds (``None``: for ever); ``None`` when
        none came. A payload that does not decode raises its ``DecodeError``."""
        try:
            event = self._events.get(timeout=None if timeout is None else max(0.0, timeout))
        except queue.Empty:
            return None
        if isinstance(event, Exception):
            raise event
        return event

    def __iter__(self) -> Iterator[StreamEvent]:
        while True:
            event = self.next()
            if event is not None:
                yield event

    async def next_async(self, timeout: float | None = None) -> StreamEvent | None:
        """``next`` without blocking the event loop."""
        loop = asyncio.get_running_loop()
        with self._lock:
            try:
                event = self._events.get_nowait()
            except queue.Empty:
                fut = loop.create_future()
                self._async.append((loop, fut))
                event = None
        if event is None:
            try:
                event = await asyncio.wait_for(fut, timeout)
            except asyncio.TimeoutError:
                with self._lock:
                    if (loop, fut) in self._async:
                        self._async.remove((loop, fut))
                return None
        if isinstance(event, Exception):
            raise event
        return event

    def __aiter__(self):
        return self

    async def __anext__(self) -> StreamEvent:
        while True:
            event = await self.next_async()
            if event is not None:
                return event


def _deliver(fut: asyncio.Future, event, fallback: queue.Queue) -> None:
    """Hands ``event`` to an awaiting task, or back to the queue if that task gave up."""
    if fut.done():
        fallback.put(event)
    else:
        fut.set_result(event)
