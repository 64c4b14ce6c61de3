"""The asyncio client: every call as a coroutine, many predicts in flight on one event loop."""

from __future__ import annotations

import asyncio
import time

import numpy as np
import pytest

import neurosym
from neurosym import messages as m


def run(coro):
    return asyncio.run(asyncio.wait_for(coro, 30))


async def connected(server) -> neurosym.AsyncClient:
    client = await neurosym.AsyncClient.connect(connect=[server.endpoint],
                                                multicast_scouting=False)
    assert await client.wait_for_replicas(1, 5.0) == 1
    return client


def test_async_calls(server, scene):
    async def main():
        async with await connected(server) as client:
            f = await client.predict(scene, samples=4, modes=2, seed=3)
            assert f.agents[0].samples.shape == (4, f.horizon, 2)
            assert 1 <= len(f.agents[0].modes) <= 2
            one = await client.predict_on(client.replicas()[0], scene, model="cv")
            assert one.model.name == "cv"
            labels = await client.label(scene)
            assert labels.interactions.pairs
            assert "default" in {x.name for x in (await client.models()).models}
            [health] = await client.health()
            assert health.status == m.HealthStatus.OK
            assert (await client.stats(health.zid)).zid == health.zid
            assert len(await client.stats_all()) == 1
            with pytest.raises(neurosym.UnknownModel):
                await client.predict(scene, model="nosuch")
    run(main())


def test_many_predicts_in_flight(server, scene):
    async def main():
        async with await connected(server) as client:
            forecasts = await asyncio.gather(
                *[client.predict(scene, model="cv", seed=i) for i in range(64)])
            assert [f.request_id for f in forecasts] == [scene["request_id"]] * 64
            finals = {float(f.agents[0].samples[0, -1, 0]) for f in forecasts}
            assert len(finals) > 1  # each its own seed
    run(main())


def crowd(n: int) -> dict:
    """A scene of ``n`` walkers on a grid, 8 points 0.4 s apart."""
    agents = [{"id": f"p{i}", "history": [{"t": 0.4 * k, "x": (i % 20) * 1.5 + 0.5 * k,
                                           "y": (i // 20) * 1.5} for k in range(8)]}
              for i in range(n)]
    return {"request_id": "crowd", "stamp": 2.8, "frame_id": "map", "agents": agents}


def test_awaiting_a_forecast_leaves_the_loop_free(server):
    """While one slow forecast (200 people, K = 20 with the default model) is awaited, other
    tasks run: the wait is a future resolved from zenoh's thread, not a blocked loop."""
    async def main():
        async with await connected(server) as client:
            ticks = 0

            async def ticker():
                nonlocal ticks
                while True:
                    await asyncio.sleep(0.002)
                    ticks += 1

            tick = asyncio.create_task(ticker())
            await asyncio.sleep(0.01)
            start, before = time.monotonic(), ticks
            f = await client.predict(crowd(200), samples=20)
            took = time.monotonic() - start
            tick.cancel()
            assert len(f.agents) == 200
            assert took > 0.01, "the forecast came too fast to tell"
            assert ticks - before >= 2, (ticks - before, took)
    run(main())


def test_async_stream(server):
    async def main():
        async with await connected(server) as client:
            stream = client.open_stream("py-async")
            await asyncio.sleep(0.3)
            clock = time.time()
            got = []
            for seq in range(3):
                stream.publish({"seq": seq, "stamp": clock + 0.4 * seq, "frame_id": "map",
                                "model": "cv", "agents": [{"id": "a", "x": seq * 0.5, "y": 0}]})
                got.append(await stream.next_async(timeout=5.0))
            assert all(isinstance(e, m.Forecast) for e in got), got
            assert np.isfinite(got[-1].agents[0].samples).all()
            assert await stream.next_async(timeout=0.2) is None
            stream.close()
    run(main())
