"""The service's wire messages as typed dataclasses, generated from proto/schema/*.json.

Do not edit: run ``python3 clients/python/tools/gen_messages.py`` after the schemas change
(``tests/test_schema.py`` fails while this module and the schemas differ). Every message has
``to_json()`` (a dict ready for ``json.dumps``) and ``from_json(dict)``; numeric arrays decode
to ``numpy`` arrays (for example ``AgentForecast.samples``: K × horizon × 2). The module is
long (one dataclass per message of every schema) and repetitive by design: it is generated, and
never edited by hand.
"""

# fmt: off
# ruff: noqa: E501 (schema defaults and descriptions are kept whole)
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ._wire import Spec, WireEnum, WireMessage


class AgentKind(WireEnum):
    """What kind of agent a track belongs to."""
    PEDESTRIAN = 'pedestrian'
    """A person walking; the kind the models are trained on."""
    ROBOT = 'robot'
    """A robot, for example the ego robot itself."""
    OTHER = 'other'
    """Anything else. A JSON kind this version does not know also decodes as `other`."""


class ErrorCode(WireEnum):
    """Why a query failed. JSON: the snake_case name, for example `"bad_request"`.

    The set is closed in v1: a new code is a breaking change, except `deadline_exceeded`,
    which only answers requests carrying `options.deadline_ms` (clients that know it).
    """
    BAD_REQUEST = 'bad_request'
    """The payload could not be decoded, or it broke a limit (agents, history points,
    samples, horizon) or a rule (non-finite number, unknown option). Fix the request;
    retrying it unchanged fails again.
    """
    UNKNOWN_MODEL = 'unknown_model'
    """No model of the name in the key is loaded. `neurosym/v1/models` lists those that are."""
    OVERLOADED = 'overloaded'
    """The server's queue is full. Retry later, or on another replica."""
    INTERNAL = 'internal'
    """A bug or a failed forward pass on the server. Retrying may work; report it if it
    persists.
    """
    UNSUPPORTED_VERSION = 'unsupported_version'
    """The message's `version` is not one this server speaks."""
    PAYLOAD_TOO_LARGE = 'payload_too_large'
    """The payload is larger than the server's `max_payload_bytes`."""
    SHUTTING_DOWN = 'shutting_down'
    """The server is draining before exit and accepts no new work. Retry on another replica."""
    DEADLINE_EXCEEDED = 'deadline_exceeded'
    """The request's `options.deadline_ms` passed while it waited, so it was not run. Sent
    only to requests that carry a deadline. Not worth retrying: its caller has given up.
    """


class HealthStatus(WireEnum):
    """A replica's overall state. JSON: `"ok"`, `"degraded"` or `"draining"`."""
    OK = 'ok'
    """Serving normally."""
    DEGRADED = 'degraded'
    """Serving, but something is wrong: a rejected model file, or a queue near capacity."""
    DRAINING = 'draining'
    """Shutting down: finishing accepted work, refusing new work with `shutting_down`."""


class Q12(WireEnum):
    """How q1 and q2 are computed, as a selector parameter (`q12=projection`)."""
    PROJECTION = 'projection'
    """The displacement projected on the line between the agents (the double cross)."""
    DISTANCE = 'distance'
    """The change of distance to the other agent's previous position."""


@dataclass(eq=False)
class AgentForecast(WireMessage):
    """The forecast of one agent: K sample trajectories, and its modes when asked for."""
    id: str
    """The agent's id from the snapshot."""
    samples: np.ndarray
    """K trajectories, each of `horizon` points; point k (from 0) is at
    `stamp + (k+1)·time_step`. A deterministic model returns K = 1. Sample k of every agent
    belongs to one joint draw of the scene.
    """
    modes: list[PathMode] = field(default_factory=list)
    """Per-person modes, highest confidence first: at most `options.modes` paths, fewer when
    fewer draws differ; empty unless the snapshot asked for modes.
    """

    __wire__ = {
        'id': Spec.STR,
        'samples': Spec.array((None, None, 2), np.float64),
        'modes': Spec.list(Spec.ref(lambda: PathMode)),
    }


@dataclass
class AgentTrack(WireMessage):
    """One tracked agent and its observed positions."""
    id: str
    """Agent id, unique within the snapshot; forecasts are keyed by it."""
    history: list[StampedPoint]
    """Observed positions, oldest first, at any rate; the server resamples them to the
    model's time step.
    """
    kind: AgentKind = AgentKind('pedestrian')
    """What the agent is; `pedestrian` when absent."""

    __wire__ = {
        'id': Spec.STR,
        'history': Spec.list(Spec.ref(lambda: StampedPoint)),
        'kind': Spec.ref(lambda: AgentKind),
    }


@dataclass
class FrameCounts(WireMessage):
    """What became of the frames received on `neurosym/v1/observe/*`."""
    accepted: int = 0
    """Frames added to a stream's history."""
    dropped: int = 0
    """Frames dropped unread because newer ones filled the inbox (backpressure)."""
    elsewhere: int = 0
    """Frames of streams another replica serves, left to it (with several replicas each stream
    has one owner among them; docs/protocol.md, section 17).
    """
    received: int = 0
    """Frames received."""
    rejected: int = 0
    """Frames refused with an error on the stream's error key (bad frame, limit)."""

    __wire__ = {
        'accepted': Spec.INT,
        'dropped': Spec.INT,
        'elsewhere': Spec.INT,
        'received': Spec.INT,
        'rejected': Spec.INT,
    }


@dataclass
class Horizon(WireMessage):
    """Forecast horizon, in model steps or in seconds.

    JSON: `{"steps": 12}` or `{"seconds": 4.8}`. Seconds are turned into whole steps of the
    model's time step by the server.

    Exactly one field is set.
    """
    steps: int | None = None
    """A number of model steps."""
    seconds: float | None = None
    """A duration in seconds."""

    __wire__ = {
        'steps': Spec.INT,
        'seconds': Spec.FLOAT,
    }
    __one_of__ = True


@dataclass
class Interactions(WireMessage):
    """The pairwise qualitative interactions (QTC) the model used as input."""
    calculus: str
    """QTC calculus, for example `"QTC_C"`."""
    threshold: float
    """Distance threshold in metres below which a relative motion counts as zero."""
    agent_ids: list[str]
    """Agents taking part, in the order the model saw them."""
    steps: int
    """Number of observed steps the states cover."""
    pairs: list[PairInteraction]
    """One entry per ordered pair (ego, other)."""

    __wire__ = {
        'calculus': Spec.STR,
        'threshold': Spec.FLOAT,
        'agent_ids': Spec.list(Spec.STR),
        'steps': Spec.INT,
        'pairs': Spec.list(Spec.ref(lambda: PairInteraction)),
    }


@dataclass
class LatencySummary(WireMessage):
    """Quantiles of a latency distribution, in microseconds. All zero when `count` is 0."""
    count: int = 0
    """Number of values recorded."""
    max: int = 0
    """Largest value recorded."""
    mean: float = 0.0
    """Arithmetic mean."""
    p50: int = 0
    """Median."""
    p90: int = 0
    """90th percentile."""
    p99: int = 0
    """99th percentile."""
    p999: int = 0
    """99.9th percentile."""

    __wire__ = {
        'count': Spec.INT,
        'max': Spec.INT,
        'mean': Spec.FLOAT,
        'p50': Spec.INT,
        'p90': Spec.INT,
        'p99': Spec.INT,
        'p999': Spec.INT,
    }


@dataclass
class ModelInfo(WireMessage):
    """One loaded model."""
    name: str
    """Name used in the predict key."""
    version: str
    """Version string from the manifest."""
    architecture: str
    """Architecture, for example `"neurosym-sgan"` or `"cv"`."""
    loaded_at: float
    """When it was loaded, in seconds since the Unix epoch."""
    obs_len: int
    """Observed steps the model reads."""
    pred_len: int
    """Steps the model predicts by default."""
    time_step: float
    """Seconds per step."""
    aliases: list[str] = field(default_factory=list)
    """Other names the model answers to, for example `"default"`."""
    file: str | None = None
    """File the model was loaded from; `None` for built-in models such as `cv`."""
    manifest: Any = None
    """The model file's JSON manifest, as stored in the file (`null` for built-in models)."""
    purpose: str | None = None
    """What to ask this model for (the manifest's `purpose`; a line for the built-in models),
    `null` when its file says nothing.
    """

    __wire__ = {
        'name': Spec.STR,
        'version': Spec.STR,
        'architecture': Spec.STR,
        'loaded_at': Spec.FLOAT,
        'obs_len': Spec.INT,
        'pred_len': Spec.INT,
        'time_step': Spec.FLOAT,
        'aliases': Spec.list(Spec.STR),
        'file': Spec.optional(Spec.STR),
        'manifest': Spec.ANY,
        'purpose': Spec.optional(Spec.STR),
    }


@dataclass
class ModelRef(WireMessage):
    """Name and version of a served model."""
    name: str
    """The model's name, as used in `neurosym/v1/predict/<name>`."""
    version: str
    """The model's version string from its manifest."""

    __wire__ = {
        'name': Spec.STR,
        'version': Spec.STR,
    }


@dataclass
class ObservedAgent(WireMessage):
    """One agent seen in a frame."""
    id: str
    """Agent id, unique within the frame and stable across the stream's frames."""
    x: float
    """x in metres, at the frame's `stamp`."""
    y: float
    """y in metres, at the frame's `stamp`."""
    kind: AgentKind = AgentKind('pedestrian')
    """What the agent is; `pedestrian` when absent."""

    __wire__ = {
        'id': Spec.STR,
        'x': Spec.FLOAT,
        'y': Spec.FLOAT,
        'kind': Spec.ref(lambda: AgentKind),
    }


@dataclass
class OutcomeCounts(WireMessage):
    """Number of predict requests per outcome: `ok` plus one counter per [`ErrorCode`].

    [`ErrorCode`]: crate::ErrorCode
    """
    bad_request: int = 0
    """Answered `bad_request`."""
    deadline_exceeded: int = 0
    """Answered `deadline_exceeded`."""
    internal: int = 0
    """Answered `internal`."""
    ok: int = 0
    """Answered with a forecast."""
    overloaded: int = 0
    """Answered `overloaded`."""
    payload_too_large: int = 0
    """Answered `payload_too_large`."""
    shutting_down: int = 0
    """Answered `shutting_down`."""
    unknown_model: int = 0
    """Answered `unknown_model`."""
    unsupported_version: int = 0
    """Answered `unsupported_version`."""

    __wire__ = {
        'bad_request': Spec.INT,
        'deadline_exceeded': Spec.INT,
        'internal': Spec.INT,
        'ok': Spec.INT,
        'overloaded': Spec.INT,
        'payload_too_large': Spec.INT,
        'shutting_down': Spec.INT,
        'unknown_model': Spec.INT,
        'unsupported_version': Spec.INT,
    }


@dataclass(eq=False)
class PairInteraction(WireMessage):
    """QTC states and alpha weights of one ordered agent pair."""
    ego: str
    """The agent whose point of view the states take."""
    other: str
    """The other agent."""
    states: list[str]
    """One QTC state per observed step, as symbols, for example `"-0+0"`."""
    alpha: np.ndarray
    """The alpha weight of the pair per observed frame."""

    __wire__ = {
        'ego': Spec.STR,
        'other': Spec.STR,
        'states': Spec.list(Spec.STR),
        'alpha': Spec.array((None,), np.float64),
    }


@dataclass(eq=False)
class PathMode(WireMessage):
    """One mode of one agent: a path and how likely it is."""
    confidence: float
    """The share of the model's draws in this mode's cluster, in (0, 1]; an agent's modes sum
    to 1.
    """
    path: np.ndarray
    """`horizon` points, timed as the samples."""

    __wire__ = {
        'confidence': Spec.FLOAT,
        'path': Spec.array((None, 2), np.float64),
    }


@dataclass
class PredictOptions(WireMessage):
    """Options for one prediction. An absent or `null` option means "the server's default"."""
    agents: list[str] | None = None
    """Ids of the agents to forecast; absent or `null` forecasts every agent. All agents are
    still used as context.
    """
    deadline_ms: int | None = None
    """The caller's remaining budget, milliseconds, counted from the request's arrival at the
    server: a request still queued when it has passed is answered `deadline_exceeded`
    without running the model. Absent: no deadline.
    """
    draws: int | None = None
    """Joint draws M the modes are reduced from (seeded like the samples); default: the
    server's `modes.draws`. Fewer than `modes`, or more than `limits.max_samples`, is
    `bad_request`; ignored without `modes`.
    """
    horizon: Horizon | None = None
    """How far ahead to predict; default: the model's trained horizon."""
    include_interactions: bool = False
    """Whether to return the pairwise QTC states and alpha weights the model used."""
    modes: int | None = None
    """Per-person modes K: each forecast agent also gets up to K paths with a confidence each
    (summing to 1 per agent), clustered from `draws` joint draws of the model. Absent or
    `null`: no modes. 0, or more than the server's `limits.max_modes`, is `bad_request`.
    """
    samples: int | None = None
    """Number of sample trajectories K per agent; default: the server's configured K."""
    seed: int | None = None
    """Seed for the sampler, for reproducible samples; default: random."""

    __wire__ = {
        'agents': Spec.optional(Spec.list(Spec.STR)),
        'deadline_ms': Spec.optional(Spec.INT),
        'draws': Spec.optional(Spec.INT),
        'horizon': Spec.optional(Spec.ref(lambda: Horizon)),
        'include_interactions': Spec.BOOL,
        'modes': Spec.optional(Spec.INT),
        'samples': Spec.optional(Spec.INT),
        'seed': Spec.optional(Spec.INT),
    }


@dataclass
class QtcStats(WireMessage):
    """`neurosym/v1/qtc` queries answered, by outcome, and their latency."""
    latency_us: LatencySummary = field(default_factory=lambda: LatencySummary.from_json({'count': 0, 'max': 0, 'mean': 0.0, 'p50': 0, 'p90': 0, 'p99': 0, 'p999': 0}))
    """Arrival to reply of answered queries, microseconds."""
    requests: OutcomeCounts = field(default_factory=lambda: OutcomeCounts.from_json({'bad_request': 0, 'deadline_exceeded': 0, 'internal': 0, 'ok': 0, 'overloaded': 0, 'payload_too_large': 0, 'shutting_down': 0, 'unknown_model': 0, 'unsupported_version': 0}))
    """Queries answered, by outcome (`ok` for labels)."""

    __wire__ = {
        'latency_us': Spec.ref(lambda: LatencySummary),
        'requests': Spec.ref(lambda: OutcomeCounts),
    }


@dataclass
class RejectedModel(WireMessage):
    """A model file the server refused."""
    file: str
    """The file's path."""
    reason: str
    """Why it was refused."""
    at: float
    """When, in seconds since the Unix epoch."""

    __wire__ = {
        'file': Spec.STR,
        'reason': Spec.STR,
        'at': Spec.FLOAT,
    }


@dataclass
class ReloadCounts(WireMessage):
    """Model-file events of a replica's models folder since start (the Prometheus series
    `neurosym_model_reload_total{result}`).
    """
    error: int = 0
    """Files rejected (`result="error"`); the previous model of that name keeps serving."""
    ok: int = 0
    """Files loaded (`result="ok"`)."""
    unloaded: int = 0
    """Models unloaded because their file was deleted (`result="unloaded"`)."""

    __wire__ = {
        'error': Spec.INT,
        'ok': Spec.INT,
        'unloaded': Spec.INT,
    }


@dataclass
class Ros2MessageCounts(WireMessage):
    """What became of the messages received on the ROS 2 input topics. Every refused message is
    counted under one cause.
    """
    accepted: int = 0
    """Messages whose people were added to the histories."""
    bad_cdr: int = 0
    """Not valid CDR for the topic's type."""
    dropped: int = 0
    """Dropped unread because newer ones filled the inbox (backpressure)."""
    elsewhere: int = 0
    """Messages of input topics another replica serves, left to it (with several replicas each
    input topic has one owner among them, as a stream does; docs/ros2.md).
    """
    frame_changed: int = 0
    """A `frame_id` other than the topic's."""
    limit: int = 0
    """Over a limit of the histories (people, memory) or of predict."""
    out_of_order: int = 0
    """A stamp not after the topic's last one."""
    received: int = 0
    """Messages received."""
    wrong_type: int = 0
    """Another type (or type hash) than the topic's."""

    __wire__ = {
        'accepted': Spec.INT,
        'bad_cdr': Spec.INT,
        'dropped': Spec.INT,
        'elsewhere': Spec.INT,
        'frame_changed': Spec.INT,
        'limit': Spec.INT,
        'out_of_order': Spec.INT,
        'received': Spec.INT,
        'wrong_type': Spec.INT,
    }


@dataclass
class Ros2ObjectCounts(WireMessage):
    """What became of the objects (people) in accepted ROS 2 messages."""
    bad_value: int = 0
    """Left out: a NaN or infinite position, or an id already in the message."""
    ignored: int = 0
    """Left out: their most probable label is not one of `ros2.labels`."""
    restarted: int = 0
    """Taken, with a new history: the track jumped further than `ros2.jump_distance_m`."""
    taken: int = 0
    """Taken as people and forecast."""
    unknown_label: int = 0
    """Left out: a label the message type does not define."""

    __wire__ = {
        'bad_value': Spec.INT,
        'ignored': Spec.INT,
        'restarted': Spec.INT,
        'taken': Spec.INT,
        'unknown_label': Spec.INT,
    }


@dataclass
class Ros2Stats(WireMessage):
    """The ROS 2 interface: tracks kept now, messages and objects received, forecasts published."""
    enabled: bool = False
    """Whether the server is a ROS 2 node (`[ros2] enabled`)."""
    forecasts: OutcomeCounts = field(default_factory=lambda: OutcomeCounts.from_json({'bad_request': 0, 'deadline_exceeded': 0, 'internal': 0, 'ok': 0, 'overloaded': 0, 'payload_too_large': 0, 'shutting_down': 0, 'unknown_model': 0, 'unsupported_version': 0}))
    """`PredictedObjects` published (`ok`) and forecasts that failed, by code."""
    forecasts_dropped: int = 0
    """Forecasts skipped because a newer message of the same topic superseded them before a
    worker took them (backpressure).
    """
    latency_us: LatencySummary = field(default_factory=lambda: LatencySummary.from_json({'count': 0, 'max': 0, 'mean': 0.0, 'p50': 0, 'p90': 0, 'p99': 0, 'p999': 0}))
    """Message arrival to `PredictedObjects` publication, microseconds."""
    messages: Ros2MessageCounts = field(default_factory=lambda: Ros2MessageCounts.from_json({'accepted': 0, 'bad_cdr': 0, 'dropped': 0, 'elsewhere': 0, 'frame_changed': 0, 'limit': 0, 'out_of_order': 0, 'received': 0, 'wrong_type': 0}))
    """Messages received on the input topics, and what became of them."""
    objects: Ros2ObjectCounts = field(default_factory=lambda: Ros2ObjectCounts.from_json({'bad_value': 0, 'ignored': 0, 'restarted': 0, 'taken': 0, 'unknown_label': 0}))
    """Objects of accepted messages, and what became of them."""
    tracks: int = 0
    """People tracked now, over the input topics."""

    __wire__ = {
        'enabled': Spec.BOOL,
        'forecasts': Spec.ref(lambda: OutcomeCounts),
        'forecasts_dropped': Spec.INT,
        'latency_us': Spec.ref(lambda: LatencySummary),
        'messages': Spec.ref(lambda: Ros2MessageCounts),
        'objects': Spec.ref(lambda: Ros2ObjectCounts),
        'tracks': Spec.INT,
    }


@dataclass
class StampedPoint(WireMessage):
    """A position at a time."""
    t: float
    """Time in seconds, on the same clock as the snapshot's `stamp`."""
    x: float
    """x in metres."""
    y: float
    """y in metres."""

    __wire__ = {
        't': Spec.FLOAT,
        'x': Spec.FLOAT,
        'y': Spec.FLOAT,
    }


@dataclass
class StaticObject(WireMessage):
    """A static key object (door, counter, exit) that agents may interact with."""
    id: str
    """Object id, unique within the snapshot."""
    x: float
    """x in metres."""
    y: float
    """y in metres."""

    __wire__ = {
        'id': Spec.STR,
        'x': Spec.FLOAT,
        'y': Spec.FLOAT,
    }


@dataclass
class StatsWindow(WireMessage):
    """A replica's figures over a recent window (the last 50 to 60 s): what `Stats` counts since
    start, over `seconds` only.
    """
    batches: int = 0
    """Forward passes run in the window."""
    inference_us: LatencySummary = field(default_factory=lambda: LatencySummary.from_json({'count': 0, 'max': 0, 'mean': 0.0, 'p50': 0, 'p90': 0, 'p99': 0, 'p999': 0}))
    """The window's forward passes, microseconds (one value per batch)."""
    latency_us: LatencySummary = field(default_factory=lambda: LatencySummary.from_json({'count': 0, 'max': 0, 'mean': 0.0, 'p50': 0, 'p90': 0, 'p99': 0, 'p999': 0}))
    """End-to-end latency of the window's forecasts, microseconds."""
    queue_us: LatencySummary = field(default_factory=lambda: LatencySummary.from_json({'count': 0, 'max': 0, 'mean': 0.0, 'p50': 0, 'p90': 0, 'p99': 0, 'p999': 0}))
    """Queue waits of the window's forecasts, microseconds."""
    requests: OutcomeCounts = field(default_factory=lambda: OutcomeCounts.from_json({'bad_request': 0, 'deadline_exceeded': 0, 'internal': 0, 'ok': 0, 'overloaded': 0, 'payload_too_large': 0, 'shutting_down': 0, 'unknown_model': 0, 'unsupported_version': 0}))
    """Predict requests answered in the window, by outcome."""
    seconds: float = 0.0
    """How many seconds the window covers."""

    __wire__ = {
        'batches': Spec.INT,
        'inference_us': Spec.ref(lambda: LatencySummary),
        'latency_us': Spec.ref(lambda: LatencySummary),
        'queue_us': Spec.ref(lambda: LatencySummary),
        'requests': Spec.ref(lambda: OutcomeCounts),
        'seconds': Spec.FLOAT,
    }


@dataclass
class StreamStats(WireMessage):
    """The streaming mode: streams and agents tracked now, frames and forecasts since start."""
    agents: int = 0
    """Agents tracked now, over all streams."""
    agents_expired: int = 0
    """Agents dropped after `stream.agent_timeout_s` unseen."""
    forecasts: OutcomeCounts = field(default_factory=lambda: OutcomeCounts.from_json({'bad_request': 0, 'deadline_exceeded': 0, 'internal': 0, 'ok': 0, 'overloaded': 0, 'payload_too_large': 0, 'shutting_down': 0, 'unknown_model': 0, 'unsupported_version': 0}))
    """Forecasts published, and errors published on the stream's error key, by code."""
    forecasts_dropped: int = 0
    """Forecasts skipped because a newer frame of the same stream superseded them before a
    worker took them (backpressure).
    """
    frames: FrameCounts = field(default_factory=lambda: FrameCounts.from_json({'accepted': 0, 'dropped': 0, 'elsewhere': 0, 'received': 0, 'rejected': 0}))
    """Frames received, and what became of them."""
    latency_us: LatencySummary = field(default_factory=lambda: LatencySummary.from_json({'count': 0, 'max': 0, 'mean': 0.0, 'p50': 0, 'p90': 0, 'p99': 0, 'p999': 0}))
    """Frame arrival to forecast publication, microseconds."""
    memory_bytes: int = 0
    """Estimated bytes held by the histories now."""
    streams: int = 0
    """Streams tracked now."""
    streams_expired: int = 0
    """Streams dropped after `stream.idle_timeout_s` without a frame."""

    __wire__ = {
        'agents': Spec.INT,
        'agents_expired': Spec.INT,
        'forecasts': Spec.ref(lambda: OutcomeCounts),
        'forecasts_dropped': Spec.INT,
        'frames': Spec.ref(lambda: FrameCounts),
        'latency_us': Spec.ref(lambda: LatencySummary),
        'memory_bytes': Spec.INT,
        'streams': Spec.INT,
        'streams_expired': Spec.INT,
    }


@dataclass
class Timings(WireMessage):
    """Server-side timings of one request, in microseconds."""
    queue_us: int
    """Time spent waiting in the server's queue."""
    inference_us: int
    """Time of the batched forward pass that served this request."""
    total_us: int
    """Time from the query's arrival to the reply being sent."""
    batch_size: int
    """Number of scenes in the batch this request was part of."""

    __wire__ = {
        'queue_us': Spec.INT,
        'inference_us': Spec.INT,
        'total_us': Spec.INT,
        'batch_size': Spec.INT,
    }


@dataclass
class ForecastWarning(WireMessage):
    """A remark about the input that did not stop the forecast."""
    code: str
    """Machine-readable code, for example `short_history` (see [`warning_codes`]). The list
    is open: clients must accept codes they do not know.
    """
    message: str
    """Human-readable explanation."""
    agent: str | None = None
    """The agent concerned, if any."""

    __wire__ = {
        'code': Spec.STR,
        'message': Spec.STR,
        'agent': Spec.optional(Spec.STR),
    }


@dataclass
class Snapshot(WireMessage):
    """A scene snapshot: the body of a predict query. Travels as JSON or bincode.

    All coordinates are metres in the frame named by `frame_id`; all times are seconds on one
    clock (the planner's), shared by `stamp` and every history point.
    """
    request_id: str
    """Caller's id for this request, echoed in the forecast or error reply."""
    stamp: float
    """Time of the snapshot in seconds. Forecast point k is at `stamp + (k+1)·time_step`."""
    frame_id: str
    """Coordinate frame of every position (for example `"map"`), echoed in the forecast."""
    agents: list[AgentTrack]
    """Tracked agents with their observed histories."""
    options: PredictOptions = field(default_factory=lambda: PredictOptions.from_json({'agents': None, 'deadline_ms': None, 'draws': None, 'horizon': None, 'include_interactions': False, 'modes': None, 'samples': None, 'seed': None}))
    """What to predict and how; every option has a server-side default."""
    static_objects: list[StaticObject] = field(default_factory=list)
    """Static key objects in the scene (doors, counters); empty when absent."""
    version: int = 1
    """Protocol version; must be 1. JSON clients may leave it out."""

    __wire__ = {
        'request_id': Spec.STR,
        'stamp': Spec.FLOAT,
        'frame_id': Spec.STR,
        'agents': Spec.list(Spec.ref(lambda: AgentTrack)),
        'options': Spec.ref(lambda: PredictOptions),
        'static_objects': Spec.list(Spec.ref(lambda: StaticObject)),
        'version': Spec.INT,
    }


@dataclass
class Forecast(WireMessage):
    """The reply to a snapshot. Travels in the request's codec."""
    request_id: str
    """The snapshot's `request_id`, echoed."""
    stamp: float
    """The snapshot's `stamp`, echoed; time zero of the forecast."""
    frame_id: str
    """The snapshot's `frame_id`, echoed; the frame of every point."""
    model: ModelRef
    """The model that produced the forecast."""
    time_step: float
    """Seconds between two forecast points (the model's step)."""
    horizon: int
    """Number of points in every trajectory."""
    agents: list[AgentForecast]
    """One entry per forecast agent, in snapshot order."""
    interactions: Interactions | None = None
    """Pairwise QTC states and alpha weights; present only when the snapshot asked with
    `include_interactions` and the model uses them (JSON `null` otherwise).
    """
    timings: Timings = field(default_factory=lambda: Timings.from_json({'batch_size': 0, 'inference_us': 0, 'queue_us': 0, 'total_us': 0}))
    """Where the time went on the server."""
    version: int = 1
    """Protocol version; 1."""
    warnings: list[ForecastWarning] = field(default_factory=list)
    """Things the server changed or doubted about the input; empty when all was well."""

    __wire__ = {
        'request_id': Spec.STR,
        'stamp': Spec.FLOAT,
        'frame_id': Spec.STR,
        'model': Spec.ref(lambda: ModelRef),
        'time_step': Spec.FLOAT,
        'horizon': Spec.INT,
        'agents': Spec.list(Spec.ref(lambda: AgentForecast)),
        'interactions': Spec.optional(Spec.ref(lambda: Interactions)),
        'timings': Spec.ref(lambda: Timings),
        'version': Spec.INT,
        'warnings': Spec.list(Spec.ref(lambda: ForecastWarning)),
    }


@dataclass
class ErrorReply(WireMessage):
    """An error answer to a query. Travels as JSON or bincode."""
    code: ErrorCode
    """What kind of failure, for programs."""
    message: str
    """What went wrong, for people: names the field, limit or model concerned."""
    request_id: str = ''
    """The request's `request_id`, or `""` when the request could not be decoded."""
    version: int = 1
    """Protocol version; 1."""

    __wire__ = {
        'code': Spec.ref(lambda: ErrorCode),
        'message': Spec.STR,
        'request_id': Spec.STR,
        'version': Spec.INT,
    }


@dataclass
class Observation(WireMessage):
    """One frame of a stream. Travels as JSON or bincode (the publication's encoding says which;
    the stream's forecasts use the same).
    """
    stamp: float
    """Time of the frame, seconds; strictly increasing within a stream."""
    frame_id: str
    """Coordinate frame of every position (for example `"map"`); fixed for a stream."""
    agents: list[ObservedAgent]
    """The agents seen in this frame, with their current positions. Agents left out are kept
    (not forecast) until unseen for the server's `stream.agent_timeout_s`.
    """
    model: str | None = None
    """Model to forecast with (a name or `default`); `null` is `default`."""
    options: PredictOptions = field(default_factory=lambda: PredictOptions.from_json({'agents': None, 'deadline_ms': None, 'draws': None, 'horizon': None, 'include_interactions': False, 'modes': None, 'samples': None, 'seed': None}))
    """Forecast options (horizon, samples K, seed, agents, interactions), as in a snapshot."""
    seq: int = 0
    """The sender's frame counter, echoed in the forecast's `request_id` as `<stream>/<seq>`."""
    static_objects: list[StaticObject] = field(default_factory=list)
    """Static key objects in the scene now; empty when absent."""
    version: int = 1
    """Protocol version; must be 1. JSON clients may leave it out."""

    __wire__ = {
        'stamp': Spec.FLOAT,
        'frame_id': Spec.STR,
        'agents': Spec.list(Spec.ref(lambda: ObservedAgent)),
        'model': Spec.optional(Spec.STR),
        'options': Spec.ref(lambda: PredictOptions),
        'seq': Spec.INT,
        'static_objects': Spec.list(Spec.ref(lambda: StaticObject)),
        'version': Spec.INT,
    }


@dataclass
class QtcLabels(WireMessage):
    """The reply of `neurosym/v1/qtc`: the pairwise QTC states and alpha weights of a snapshot's
    agents over a window resampled to a step. Travels in the request's codec.
    """
    request_id: str
    """The snapshot's `request_id`, echoed."""
    stamp: float
    """The snapshot's `stamp`, echoed: the time of the last frame of the window."""
    frame_id: str
    """The snapshot's `frame_id`, echoed."""
    time_step: float
    """Seconds between two frames of the window (the default model's step)."""
    frames: int
    """Frames in the window; frame f is at `stamp - (frames - 1 - f)·time_step`."""
    q12_rule: Q12
    """The q1/q2 rule used: `projection` or `distance`."""
    interactions: Interactions
    """Calculus, threshold, agents and, per ordered pair, one state per step (frame f to
    f+1) and one alpha weight per frame (frame 0 is 0: it has no step before it).
    """
    timings: Timings = field(default_factory=lambda: Timings.from_json({'batch_size': 0, 'inference_us': 0, 'queue_us': 0, 'total_us': 0}))
    """Where the time went on the server (`queue_us` and `total_us`; no forward pass)."""
    version: int = 1
    """Protocol version; 1."""
    warnings: list[ForecastWarning] = field(default_factory=list)
    """Things the server changed or doubted about the input (short histories, unknown ids)."""

    __wire__ = {
        'request_id': Spec.STR,
        'stamp': Spec.FLOAT,
        'frame_id': Spec.STR,
        'time_step': Spec.FLOAT,
        'frames': Spec.INT,
        'q12_rule': Spec.ref(lambda: Q12),
        'interactions': Spec.ref(lambda: Interactions),
        'timings': Spec.ref(lambda: Timings),
        'version': Spec.INT,
        'warnings': Spec.list(Spec.ref(lambda: ForecastWarning)),
    }


@dataclass
class ModelList(WireMessage):
    """The models a server serves, and the model files it refused. JSON-only."""
    models: list[ModelInfo] = field(default_factory=list)
    """Loaded models, each answering `neurosym/v1/predict/<name>` (and its aliases)."""
    rejected: list[RejectedModel] = field(default_factory=list)
    """Model files that failed to load or validate; the previous model of that name, if any,
    keeps serving.
    """
    version: int = 1
    """Protocol version; 1."""

    __wire__ = {
        'models': Spec.list(Spec.ref(lambda: ModelInfo)),
        'rejected': Spec.list(Spec.ref(lambda: RejectedModel)),
        'version': Spec.INT,
    }


@dataclass
class Health(WireMessage):
    """A replica's health. JSON-only."""
    status: HealthStatus
    """Overall state."""
    zid: str
    """The replica's zenoh id, as in `neurosym/v1/replica/<zid>/...` and
    `neurosym/v1/alive/<zid>`.
    """
    uptime_s: float
    """Seconds since the server started."""
    models: int
    """Number of loaded models."""
    queue_depth: int
    """Scenes waiting in the queue now."""
    queue_capacity: int
    """Capacity of the queue; past it, requests get `overloaded`."""
    workers: int
    """Inference worker threads."""
    version: int = 1
    """Protocol version; 1."""

    __wire__ = {
        'status': Spec.ref(lambda: HealthStatus),
        'zid': Spec.STR,
        'uptime_s': Spec.FLOAT,
        'models': Spec.INT,
        'queue_depth': Spec.INT,
        'queue_capacity': Spec.INT,
        'workers': Spec.INT,
        'version': Spec.INT,
    }


@dataclass(eq=False)
class Stats(WireMessage):
    """Counters and latencies of one replica since start. JSON-only."""
    zid: str
    """The replica's zenoh id."""
    uptime_s: float
    """Seconds since the server started."""
    requests: OutcomeCounts
    """Predict requests answered, by outcome."""
    queue_depth: int
    """Scenes waiting in the queue now."""
    queue_capacity: int
    """Capacity of the queue."""
    batches: int
    """Forward passes run."""
    batch_size_hist: np.ndarray
    """Batch sizes seen: `[size, count]` pairs, ascending by size, sizes never seen left out."""
    latency_us: LatencySummary
    """End-to-end latency of answered requests (arrival to reply), microseconds."""
    queue_us: LatencySummary
    """Time requests waited in the queue, microseconds."""
    inference_us: LatencySummary
    """Time of the forward passes, microseconds (one value per batch)."""
    models: list[ModelRef]
    """Models loaded now."""
    model_reloads: ReloadCounts = field(default_factory=lambda: ReloadCounts.from_json({'error': 0, 'ok': 0, 'unloaded': 0}))
    """Model files loaded, rejected and unloaded since start; zero from servers without them."""
    qtc: QtcStats = field(default_factory=lambda: QtcStats.from_json({'latency_us': {'count': 0, 'max': 0, 'mean': 0.0, 'p50': 0, 'p90': 0, 'p99': 0, 'p999': 0}, 'requests': {'bad_request': 0, 'deadline_exceeded': 0, 'internal': 0, 'ok': 0, 'overloaded': 0, 'payload_too_large': 0, 'shutting_down': 0, 'unknown_model': 0, 'unsupported_version': 0}}))
    """The QTC labeller's queries (`neurosym/v1/qtc`); zero from servers without it."""
    ros2: Ros2Stats = field(default_factory=lambda: Ros2Stats.from_json({'enabled': False, 'forecasts': {'bad_request': 0, 'deadline_exceeded': 0, 'internal': 0, 'ok': 0, 'overloaded': 0, 'payload_too_large': 0, 'shutting_down': 0, 'unknown_model': 0, 'unsupported_version': 0}, 'forecasts_dropped': 0, 'latency_us': {'count': 0, 'max': 0, 'mean': 0.0, 'p50': 0, 'p90': 0, 'p99': 0, 'p999': 0}, 'messages': {'accepted': 0, 'bad_cdr': 0, 'dropped': 0, 'elsewhere': 0, 'frame_changed': 0, 'limit': 0, 'out_of_order': 0, 'received': 0, 'wrong_type': 0}, 'objects': {'bad_value': 0, 'ignored': 0, 'restarted': 0, 'taken': 0, 'unknown_label': 0}, 'tracks': 0}))
    """The ROS 2 interface; zero (`enabled: false`) from servers without it."""
    streams: StreamStats = field(default_factory=lambda: StreamStats.from_json({'agents': 0, 'agents_expired': 0, 'forecasts': {'bad_request': 0, 'deadline_exceeded': 0, 'internal': 0, 'ok': 0, 'overloaded': 0, 'payload_too_large': 0, 'shutting_down': 0, 'unknown_model': 0, 'unsupported_version': 0}, 'forecasts_dropped': 0, 'frames': {'accepted': 0, 'dropped': 0, 'elsewhere': 0, 'received': 0, 'rejected': 0}, 'latency_us': {'count': 0, 'max': 0, 'mean': 0.0, 'p50': 0, 'p90': 0, 'p99': 0, 'p999': 0}, 'memory_bytes': 0, 'streams': 0, 'streams_expired': 0}))
    """The streaming mode (`neurosym/v1/observe/*`); zero from servers without it."""
    version: int = 1
    """Protocol version; 1."""
    window: StatsWindow | None = None
    """The same figures over the last minute only (absent from servers that keep none)."""

    __wire__ = {
        'zid': Spec.STR,
        'uptime_s': Spec.FLOAT,
        'requests': Spec.ref(lambda: OutcomeCounts),
        'queue_depth': Spec.INT,
        'queue_capacity': Spec.INT,
        'batches': Spec.INT,
        'batch_size_hist': Spec.array((None, 2), np.int64),
        'latency_us': Spec.ref(lambda: LatencySummary),
        'queue_us': Spec.ref(lambda: LatencySummary),
        'inference_us': Spec.ref(lambda: LatencySummary),
        'models': Spec.list(Spec.ref(lambda: ModelRef)),
        'model_reloads': Spec.ref(lambda: ReloadCounts),
        'qtc': Spec.ref(lambda: QtcStats),
        'ros2': Spec.ref(lambda: Ros2Stats),
        'streams': Spec.ref(lambda: StreamStats),
        'version': Spec.INT,
        'window': Spec.optional(Spec.ref(lambda: StatsWindow)),
    }


__all__ = [
    'AgentForecast',
    'AgentKind',
    'AgentTrack',
    'ErrorCode',
    'ErrorReply',
    'Forecast',
    'ForecastWarning',
    'FrameCounts',
    'Health',
    'HealthStatus',
    'Horizon',
    'Interactions',
    'LatencySummary',
    'ModelInfo',
    'ModelList',
    'ModelRef',
    'Observation',
    'ObservedAgent',
    'OutcomeCounts',
    'PairInteraction',
    'PathMode',
    'PredictOptions',
    'Q12',
    'QtcLabels',
    'QtcStats',
    'RejectedModel',
    'ReloadCounts',
    'Ros2MessageCounts',
    'Ros2ObjectCounts',
    'Ros2Stats',
    'Snapshot',
    'StampedPoint',
    'StaticObject',
    'Stats',
    'StatsWindow',
    'StreamStats',
    'Timings',
]
