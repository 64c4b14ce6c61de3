"""The retry policy of a predict, written once for the sync and the asyncio client.

``predict_plan`` is a generator that decides, and the clients act: it yields what to do next
(``Attempt`` a target, ``Sleep``, ``WaitReplica``), is sent each outcome (a ``Forecast``, or the
``NeurosymError`` the attempt ended with; the replica found, for a wait), and returns the forecast
or raises the error that ends the predict. The rules are the Rust client's, documented once in
docs/client.md ("Discovery, spreading and retries"):

- Each attempt goes to the next known replica in turn (``neurosym/v1/replica/<zid>/predict/...``),
  the shared key when none is known, and carries ``options.deadline_ms`` = its timeout.
- Retried: a timeout, no reply at all (``NoReply``: the replica went), ``overloaded`` and
  ``shutting_down``; every other error is returned at once.
- ``overloaded``: after the next backoff delay (``OverloadBackoff``), on a replica not tried yet
  (all tried: the next in turn), while the wait ends before the deadline; it costs no retry.
- A timeout or ``shutting_down`` costs one of ``ClientOptions.retries`` and goes to a replica not
  tried yet; with none, a timeout goes to the same replica again (its link may have dropped the
  query) and a shutdown is returned.
- An attempt that reached no replica costs no retry; with no other replica known it waits up to
  one timeout for one to (re)appear if any was known before, else it tries the shared key once.
- The whole predict is bounded by ``ClientOptions.predict_bound()``.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Generator, Union

from .discovery import Replicas
from .errors import NeurosymError, NoReply, Overloaded, QueryTimeout, ShuttingDown
from .options import ClientOptions


@dataclass
class Attempt:
    """Send one attempt to ``target`` (a replica's zid; ``None``: the shared key)."""

    target: str | None
    timeout: float


@dataclass
class Sleep:
    """Wait this many seconds (the backoff after ``overloaded``)."""

    seconds: float


@dataclass
class WaitReplica:
    """Wait up to ``timeout`` for a replica not in ``exclude`` (send back its zid, or ``None``)."""

    exclude: list[str]
    timeout: float


Step = Union[Attempt, Sleep, WaitReplica]


def retryable(err: NeurosymError) -> bool:
    """Whether the same request may succeed on another replica."""
    return isinstance(err, (QueryTimeout, NoReply, Overloaded, ShuttingDown))


def predict_plan(opts: ClientOptions, replicas: Replicas | None) -> Generator[Step, object, object]:
    """The steps of one predict (see the module docs); returns the forecast or raises."""
    deadline = time.monotonic() + opts.predict_bound()
    retries_left = opts.retries
    delays = opts.backoff.delays()
    tried: list[str] = []
    pick = replicas.pick if replicas is not None else (lambda _tried: None)
    target = pick(tried)
    while True:
        timeout = max(0.0, min(opts.timeout, deadline - time.monotonic()))
        outcome = yield Attempt(target, timeout)
        if not isinstance(outcome, NeurosymError):
            return outcome
        err = outcome
        if opts.retries == 0 or not retryable(err) or time.monotonic() >= deadline:
            raise err
        if isinstance(err, Overloaded):
            delay = next(delays, None)
            if delay is None or time.monotonic() + delay >= deadline:
                raise err
            yield Sleep(delay)
            target = replicas.after_overload(target, tried) if replicas is not None else None
            continue
        reached_none = isinstance(err, NoReply)
        if not reached_none:
            if retries_left == 0:
                raise err
            retries_left -= 1
        if target is not None:
            tried.append(target)
        gone = reached_none or (target is not None and not replicas.knows(target))
        nxt = pick(tried)
        if nxt is None:
            nxt = yield from _no_other_replica(err, target, tried, gone, replicas, opts, deadline)
        target = nxt


def _no_other_replica(err, target, tried, gone, replicas, opts, deadline):
    """Where a retry goes when no replica is left untried (raises when nowhere)."""
    if gone:
        zid = None
        if replicas is not None and replicas.has_seen():
            wait = max(0.0, min(opts.timeout, deadline - time.monotonic()))
            zid = yield WaitReplica(list(tried), wait)
        if zid is None and target is None:
            raise err  # the shared key failed already
        return zid
    if isinstance(err, QueryTimeout):
        again = replicas.pick([]) if replicas is not None else None
        if again is None:
            raise err
        return again
    raise err
