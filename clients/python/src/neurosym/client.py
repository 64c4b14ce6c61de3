"""``Client``: the synchronous client of the forecast service over one zenoh session.

Predicts spread over the replicas and are retried as ``neurosym.retry`` describes; ``label``,
``models``, ``health`` and ``stats`` are one query each. Every call blocks the calling thread
only (zenoh delivers replies on its own threads), so one client may serve many threads.
``neurosym.aio.AsyncClient`` is the same over asyncio.
"""

from __future__ import annotations

import time
from typing import Any, Iterable

import zenoh

from . import keys
from ._core import ClientBase, Core, check_model, with_overrides
from .config import zenoh_config
from .errors import ZenohError
from .messages import Forecast, Health, ModelList, QtcLabels, Snapshot, Stats
from .options import ClientOptions
from .retry import Attempt, Sleep, WaitReplica
from .stream import Stream

#: How long ``connect`` waits for the first replica by default, seconds.
DISCOVERY_WAIT = 0.5


class Client(ClientBase):
    """A client of the forecast service.

    ``Client.connect(connect=["tcp/127.0.0.1:7447"])`` opens its own session (closed by
    ``close()`` or the ``with`` block); ``Client(session)`` uses one the caller owns."""

    def __init__(self, session: zenoh.Session, options: ClientOptions | None = None, *,
                 _owns_session: bool = False):
        self._core = Core(session, options, _owns_session)

    @classmethod
    def connect(cls, config: zenoh.Config | None = None, options: ClientOptions | None = None,
                *, discovery_wait: float = DISCOVERY_WAIT, **config_args: Any) -> Client:
        """Opens a zenoh session with ``config`` (else ``zenoh_config(**config_args)``: mode,
        connect, listen, multicast_scouting, ...) and a client over it, then waits up to
        ``discovery_wait`` seconds for the first replica's token (as the CLI does), so that a
        first predict right after does not race discovery."""
        client = cls(open_session(config, config_args), options, _owns_session=True)
        if discovery_wait > 0:
            client.wait_for_replicas(1, discovery_wait)
        return client

    def __enter__(self) -> Client:
        return self

    def __exit__(self, *_exc) -> None:
        self.close()

    def close(self) -> None:
        """Stops discovery, and closes the session if the client opened it."""
        self._core.close()

    def wait_for_replicas(self, n: int = 1, timeout: float = 1.0) -> int:
        """Waits until ``n`` replicas are known or ``timeout`` passes; how many are known."""
        replicas = self._core.replicas
        return replicas.wait_for(n, timeout) if replicas is not None else 0

    def predict(self, snapshot: Snapshot | dict, model: str = keys.DEFAULT_MODEL,
                **overrides: Any) -> Forecast:
        """The forecast of ``snapshot`` by ``model`` (a name, an alias or ``"default"``).
        Keywords override the snapshot's options: ``samples``, ``horizon`` (steps, or a
        ``Horizon``), ``seed``, ``modes``, ``draws``, ``agents``, ``include_interactions``.
        Raises the ``ServerError`` subclass of the server's code, ``QueryTimeout``,
        ``NoReply``, ``DecodeError`` or ``ZenohError`` once the retry policy gives up."""
        wire, plan = self._core.plan(snapshot, model, overrides)
        step = next(plan)
        while True:
            outcome: object = None
            if isinstance(step, Attempt):
                outcome = self._attempt(wire, model, step.target, step.timeout)
            elif isinstance(step, Sleep):
                time.sleep(step.seconds)
            elif isinstance(step, WaitReplica):
                outcome = self._core.replicas.wait_next(step.exclude, step.timeout)
            try:
                step = plan.send(outcome)
            except StopIteration as done:
                return done.value

    def predict_on(self, target: str | None, snapshot: Snapshot | dict,
                   model: str = keys.DEFAULT_MODEL, **overrides: Any) -> Forecast:
        """One attempt at one replica (its zid; ``None``: the shared key), without retry."""
        check_model(model)
        outcome = self._attempt(with_overrides(snapshot, overrides), model, target,
                                self._core.options.timeout)
        if isinstance(outcome, Exception):
            raise outcome
        return outcome

    def _attempt(self, wire, model, target, timeout):
        key, call = self._core.predict_call(wire, model, target, timeout)
        return self._core.predict_outcome(key, call, call.wait(timeout), timeout, target)

    def label(self, snapshot: Snapshot | dict, *, calculus: str | None = None,
              threshold: float | None = None, q12: str | None = None, frames: int | None = None,
              ids: Iterable[str] | None = None) -> QtcLabels:
        """The pairwise QTC states and alpha weights of ``snapshot`` (``neurosym/v1/qtc``);
        options left out take the server's default model's settings. One attempt."""
        params = dict(calculus=calculus, threshold=threshold, q12=q12, frames=frames,
                      ids=list(ids) if ids is not None else None)
        key, call = self._core.label_call(snapshot, params)
        return self._core.first(QtcLabels, key, call, call.wait(self._core.options.timeout))

    def models(self) -> ModelList:
        """The models served: the first replica's answer."""
        call = self._core.control_call(keys.MODELS, first=True)
        return self._core.first(ModelList, keys.MODELS, call, call.wait(self.options.timeout))

    def health(self) -> list[Health]:
        """The health of every replica that answers within the timeout."""
        call = self._core.control_call(keys.HEALTH, first=False)
        return self._core.every(Health, keys.HEALTH, call.wait(self.options.timeout))

    def stats(self, zid: str) -> Stats:
        """The stats of one replica."""
        key = keys.stats(zid)
        call = self._core.control_call(key, first=True)
        return self._core.first(Stats, key, call, call.wait(self.options.timeout))

    def stats_all(self) -> list[Stats]:
        """The stats of every replica that answers within the timeout."""
        call = self._core.control_call(keys.STATS_ANY, first=False)
        return self._core.every(Stats, keys.STATS_ANY, call.wait(self.options.timeout))

    def open_stream(self, name: str) -> Stream:
        """Opens stream ``name`` of the streaming mode (``Stream``: publish frames, iterate
        forecasts)."""
        return Stream(self._core.session, name)


def open_session(config: zenoh.Config | None, config_args: dict[str, Any]) -> zenoh.Session:
    """A zenoh session with ``config``, else ``zenoh_config(**config_args)``."""
    if config is not None and config_args:
        raise TypeError("give a zenoh.Config or its arguments, not both")
    try:
        return zenoh.open(config if config is not None else zenoh_config(**config_args))
    except zenoh.ZError as e:
        raise ZenohError(f"opening the zenoh session: {e}") from None
