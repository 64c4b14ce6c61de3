"""Building requests from arrays: a ``Snapshot`` from per-agent ``numpy`` tracks, and a forecast
agent's modes as arrays."""

from __future__ import annotations

import uuid
from typing import Mapping

import numpy as np

from .messages import AgentForecast, AgentTrack, PredictOptions, Snapshot, StampedPoint


def snapshot(tracks: Mapping[str, np.ndarray], *, stamp: float | None = None,
             frame_id: str = "map", request_id: str | None = None,
             options: PredictOptions | None = None) -> Snapshot:
    """A ``Snapshot`` of ``tracks``: agent id → an ``N × 3`` array of ``(t, x, y)`` rows, oldest
    first (seconds, metres). ``stamp`` defaults to the latest ``t``; ``request_id`` to a fresh
    UUID."""
    agents = []
    latest = -np.inf
    for agent_id, rows in tracks.items():
        a = np.asarray(rows, dtype=np.float64)
        if a.ndim != 2 or a.shape[1] != 3:
            raise ValueError(f"track {agent_id!r}: expected N x 3 (t, x, y), got {a.shape}")
        agents.append(AgentTrack(id=str(agent_id),
                                 history=[StampedPoint(t=t, x=x, y=y) for t, x, y in a.tolist()]))
        if len(a):
            latest = max(latest, float(a[:, 0].max()))
    if stamp is None:
        if not np.isfinite(latest):
            raise ValueError("no stamp given and no track has a point")
        stamp = latest
    return Snapshot(request_id=request_id or str(uuid.uuid4()), stamp=float(stamp),
                    frame_id=frame_id, agents=agents, options=options or PredictOptions())


def modes_arrays(agent: AgentForecast) -> tuple[np.ndarray, np.ndarray]:
    """An agent's modes as ``(paths, confidences)``: ``M × horizon × 2`` and ``M``, highest
    confidence first (``M = 0`` when no modes were asked for)."""
    if not agent.modes:
        horizon = agent.samples.shape[1] if agent.samples.ndim == 3 else 0
        return np.zeros((0, horizon, 2)), np.zeros(0)
    paths = np.stack([m.path for m in agent.modes])
    return paths, np.array([m.confidence for m in agent.modes])
