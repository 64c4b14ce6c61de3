"""One zenoh query, its replies delivered by callbacks on zenoh's threads, waited for by a thread
(``wait``) or an asyncio task (``wait_async``); and how a reply becomes a message or an error.

Every query uses ``ConsolidationMode.NONE``, so a reply is handed over the moment it arrives
(the default consolidation holds replies back until the query completes).
"""

from __future__ import annotations

import asyncio
import json
import threading
import time
from typing import Any

import zenoh

from .errors import (DecodeError, ForeignError, NeurosymError, NoReply, QueryTimeout,
                     server_error)

JSON = zenoh.Encoding.APPLICATION_JSON
#: Extra wait past a query's timeout for zenoh's own timeout reply.
GRACE = 0.2


class Call:
    """The replies of one query so far, and whether it is over."""

    def __init__(self, first_only: bool):
        self.first_only = first_only
        self.replies: list[zenoh.Reply] = []
        self.complete = False
        self._cond = threading.Condition()
        self._waiters: list[tuple[asyncio.AbstractEventLoop, asyncio.Future]] = []

    @classmethod
    def start(cls, session: zenoh.Session, selector: str, payload: bytes | None,
              target: zenoh.QueryTarget, timeout: float, first_only: bool) -> Call:
        """Sends the query; its replies arrive in the returned ``Call``."""
        call = cls(first_only)
        extra: dict[str, Any] = {}
        if payload is not None:
            extra = {"payload": payload, "encoding": JSON}
        session.get(selector, zenoh.handlers.Callback(call._on_reply, call._on_done),
                    consolidation=zenoh.ConsolidationMode.NONE, target=target,
                    timeout=max(timeout, 0.001), **extra)
        return call

    def _ready(self) -> bool:
        return self.complete or (self.first_only and bool(self.replies))

    def _on_reply(self, reply: zenoh.Reply) -> None:
        with self._cond:
            self.replies.append(reply)
            self._wake()

    def _on_done(self) -> None:
        with self._cond:
            self.complete = True
            self._wake()

    def _wake(self) -> None:
        if self._ready():
            self._cond.notify_all()
            for loop, fut in self._waiters:
                loop.call_soon_threadsafe(_resolve, fut)
            self._waiters.clear()

    def wait(self, timeout: float) -> list[zenoh.Reply]:
        """Blocks until the first reply (``first_only``) or the end of the query, at most
        ``timeout`` + ``GRACE``; the replies so far."""
        end = time.monotonic() + timeout + GRACE
        with self._cond:
            while not self._ready() and (left := end - time.monotonic()) > 0:
                self._cond.wait(left)
            return list(self.replies)

    async def wait_async(self, timeout: float) -> list[zenoh.Reply]:
        """``wait`` without blocking the event loop."""
        loop = asyncio.get_running_loop()
        fut = loop.create_future()
        with self._cond:
            if self._ready():
                return list(self.replies)
            self._waiters.append((loop, fut))
        try:
            await asyncio.wait_for(asyncio.shield(fut), timeout + GRACE)
        except asyncio.TimeoutError:
            pass
        with self._cond:
            if (loop, fut) in self._waiters:
                self._waiters.remove((loop, fut))
            return list(self.replies)


def _resolve(fut: asyncio.Future) -> None:
    if not fut.done():
        fut.set_result(None)


def decode_json(payload: bytes, what: str, key: str) -> Any:
    """A reply payload parsed as JSON (``DecodeError`` when it is not)."""
    try:
        return json.loads(payload)
    except (UnicodeDecodeError, json.JSONDecodeError) as e:
        raise DecodeError(f"the {what} reply on {key} is not JSON: {e}") from None


def reply_error(reply: zenoh.Reply, key: str, timeout: float) -> NeurosymError:
    """The error an error reply stands for: the server's ``ErrorReply`` as its exception class,
    zenoh's own timeout as ``QueryTimeout``, anything else ``ForeignError``."""
    err = reply.err
    raw = err.payload.to_bytes()
    text = raw.decode("utf-8", "replace")
    if str(err.encoding).startswith("application/json"):
        body = decode_json(raw, "error", key)
        if isinstance(body, dict) and isinstance(body.get("code"), str):
            return server_error(body["code"], str(body.get("message", "")),
                                str(body.get("request_id", "")))
    if text.strip().lower() == "timeout":
        return QueryTimeout(key, timeout)
    return ForeignError(f"error reply on {key} that is not a neurosym error: {text}")


def first_payload(replies: list[zenoh.Reply], key: str, timeout: float, complete: bool) -> bytes:
    """The payload of the first reply, or the error it (or its absence) stands for."""
    if not replies:
        if complete:
            raise NoReply(key)
        raise QueryTimeout(key, timeout)
    reply = replies[0]
    if reply.ok is None:
        raise reply_error(reply, key, timeout)
    return reply.ok.payload.to_bytes()


def all_payloads(replies: list[zenoh.Reply], key: str, timeout: float) -> list[bytes]:
    """The payloads of every ok reply (a control query: one per replica). None: the first
    error reply's error, else ``NoReply``."""
    oks = [r.ok.payload.to_bytes() for r in replies if r.ok is not None]
    if oks:
        return oks
    if replies:
        raise reply_error(replies[0], key, timeout)
    raise NoReply(key)
