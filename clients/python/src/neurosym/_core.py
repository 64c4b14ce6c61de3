"""What the sync and the asyncio client share: the session, the replica set, and how each call's
query is built and its replies decoded. Neither waits here; ``Client`` and ``AsyncClient`` do."""

from __future__ import annotations

import json
from typing import Any

import zenoh

from . import keys
from ._query import Call, all_payloads, decode_json, first_payload
from .discovery import Replicas
from .errors import DecodeError, NeurosymError, NoReply, QueryTimeout, ZenohError
from .messages import Forecast, Horizon, Snapshot
from .options import ClientOptions
from .retry import predict_plan

#: The snapshot option overrides ``predict`` takes as keywords.
OVERRIDES = ("samples", "horizon", "seed", "modes", "draws", "agents", "include_interactions")


class Core:
    """One zenoh session, the options, and (with discovery) the live replica set."""

    def __init__(self, session: zenoh.Session, options: ClientOptions | None, owns: bool):
        self.session = session
        self.options = options or ClientOptions()
        self.owns = owns
        self.replicas = Replicas().start(session) if self.options.discovery else None

    def close(self) -> None:
        if self.replicas is not None:
            self.replicas.stop()
        if self.owns:
            self.session.close()

    def start(self, selector: str, payload: bytes | None, target: zenoh.QueryTarget,
              timeout: float, first_only: bool) -> Call:
        try:
            return Call.start(self.session, selector, payload, target, timeout, first_only)
        except zenoh.ZError as e:
            raise ZenohError(f"sending the query on {selector}: {e}") from None

    # ---- predict ----

    def plan(self, snapshot: Snapshot | dict, model: str, overrides: dict[str, Any]):
        """The wire JSON of a predict and its retry plan (``neurosym.retry``), for either client
        to drive."""
        check_model(model)
        return with_overrides(snapshot, overrides), predict_plan(self.options, self.replicas)

    def predict_call(self, wire: dict[str, Any], model: str, target: str | None,
                     timeout: float) -> tuple[str, Call]:
        """Sends one predict attempt (``wire`` with ``options.deadline_ms`` = the timeout, or its
        own sooner one) and notes it for the silence watch."""
        key = keys.replica_predict(target, model) if target else keys.predict(model)
        options = dict(wire.get("options") or {})
        budget = max(0, int(timeout * 1000))
        own = options.get("deadline_ms")
        options["deadline_ms"] = budget if own is None else min(own, budget)
        payload = json.dumps(dict(wire, options=options)).encode()
        if target is not None and self.replicas is not None:
            self.replicas.silences.sent(target)
        try:
            return key, self.start(key, payload, zenoh.QueryTarget.BEST_MATCHING, timeout, True)
        except NeurosymError:
            self.predict_ended(target, replied=False)
            raise

    def predict_outcome(self, key: str, call: Call, replies: list, timeout: float,
                        target: str | None) -> Forecast | NeurosymError:
        """The forecast of an attempt, or the error it ended with (returned, not raised: the
        retry plan decides)."""
        try:
            outcome: Forecast | NeurosymError = decode(
                Forecast, first_payload(replies, key, timeout, call.complete), key)
        except NeurosymError as e:
            outcome = e
        self.predict_ended(target, replied=not isinstance(outcome, (QueryTimeout, NoReply)))
        return outcome

    def predict_ended(self, target: str | None, replied: bool) -> None:
        if target is not None and self.replicas is not None:
            self.replicas.silences.ended(target, replied)

    # ---- label and control ----

    def label_call(self, snap: Snapshot | dict, params: dict[str, Any]) -> tuple[str, Call]:
        fields = []
        for name in ("calculus", "threshold", "q12", "frames"):
            if params.get(name) is not None:
                fields.append(f"{name}={params[name]}")
        if params.get("ids") is not None:
            fields.append("ids=" + "|".join(params["ids"]))
        selector = keys.QTC + ("?" + ";".join(fields) if fields else "")
        payload = json.dumps(wire_snapshot(snap)).encode()
        timeout = self.options.timeout
        return keys.QTC, self.start(selector, payload, zenoh.QueryTarget.BEST_MATCHING, timeout,
                                    True)

    def control_call(self, key: str, first: bool) -> Call:
        return self.start(key, None, zenoh.QueryTarget.ALL, self.options.timeout, first)

    def first(self, cls, key: str, call: Call, replies: list):
        return decode(cls, first_payload(replies, key, self.options.timeout, call.complete), key)

    def every(self, cls, key: str, replies: list) -> list:
        return [decode(cls, p, key) for p in all_payloads(replies, key, self.options.timeout)]


def decode(cls, payload: bytes, key: str):
    """``payload`` (JSON) as a ``cls`` message."""
    body = decode_json(payload, cls.__name__, key)
    try:
        return cls.from_json(body)
    except DecodeError as e:
        raise DecodeError(f"the reply on {key} is not a {cls.__name__}: {e}") from None


def wire_snapshot(snap: Snapshot | dict) -> dict[str, Any]:
    """The JSON object of a snapshot given as a ``Snapshot`` or a dict."""
    if isinstance(snap, Snapshot):
        return snap.to_json()
    if isinstance(snap, dict):
        return snap
    raise TypeError(f"a snapshot is a neurosym.Snapshot or a dict, not {type(snap).__name__}")


def with_overrides(snap: Snapshot | dict, overrides: dict[str, Any]) -> dict[str, Any]:
    """The snapshot's JSON with ``overrides`` (``samples=20``, ``horizon=12`` or a ``Horizon``,
    ``modes=3``, ...) set in its options."""
    unknown = set(overrides) - set(OVERRIDES)
    if unknown:
        raise TypeError(f"unknown predict option(s) {sorted(unknown)}; known: {OVERRIDES}")
    wire = dict(wire_snapshot(snap))
    options = dict(wire.get("options") or {})
    for name, value in overrides.items():
        if value is None:
            continue
        if name == "horizon" and isinstance(value, int):
            value = Horizon(steps=value)
        options[name] = value.to_json() if isinstance(value, Horizon) else value
    wire["options"] = options
    return wire


def check_model(model: str) -> str:
    return keys.check_chunk(model, "model")


class ClientBase:
    """What ``Client`` and ``AsyncClient`` share that needs no waiting."""

    _core: Core

    @property
    def session(self) -> zenoh.Session:
        """The zenoh session."""
        return self._core.session

    @property
    def options(self) -> ClientOptions:
        """The options the client was made with."""
        return self._core.options

    def replicas(self) -> list[str]:
        """The zenoh ids of the replicas known now (empty without discovery)."""
        return self._core.replicas.known() if self._core.replicas is not None else []
