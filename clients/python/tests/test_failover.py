"""Two replicas, spreading and faults: one replica killed mid-run loses no query; a full queue
answered ``overloaded`` is retried after a backoff until it is served."""

from __future__ import annotations

import asyncio
import threading
import time

import pytest
from conftest import Server

import neurosym


@pytest.fixture
def two(tmp_path):
    a = Server(tmp_path)
    b = Server(tmp_path, connect=[a.endpoint])
    yield a, b
    for s in (a, b):
        s.stop()


def ok_counts(client) -> dict[str, int]:
    return {s.zid: s.requests.ok for s in client.stats_all()}


def test_predicts_spread_over_both_replicas(two, scene):
    a, b = two
    with neurosym.Client.connect(connect=[a.endpoint, b.endpoint], multicast_scouting=False) as c:
        assert c.wait_for_replicas(2, 5.0) == 2
        before = ok_counts(c)
        for i in range(20):
            c.predict(scene, model="cv", seed=i)
        after = ok_counts(c)
        served = {z: after[z] - before.get(z, 0) for z in after}
        assert sorted(served.values()) == [10, 10], served


def test_a_replica_killed_mid_run_loses_no_query(two, scene):
    """Four threads predict back to back for 3 s; replica A is SIGKILLed after 1 s. Every
    predict returns a forecast (the queries A had in flight end with no reply and are sent to B)."""
    a, b = two
    c = neurosym.Client.connect(connect=[a.endpoint, b.endpoint], multicast_scouting=False,
                                options=neurosym.ClientOptions(timeout=1.0))
    assert c.wait_for_replicas(2, 5.0) == 2
    results: list[object] = []
    lock = threading.Lock()
    stop = time.monotonic() + 3.0

    def worker(n):
        i = 0
        while time.monotonic() < stop:
            try:
                out: object = c.predict(scene, seed=n * 100000 + i)
            except neurosym.NeurosymError as e:
                out = e
            with lock:
                results.append(out)
            i += 1

    threads = [threading.Thread(target=worker, args=(n,)) for n in range(4)]
    for t in threads:
        t.start()
    time.sleep(1.0)
    with lock:
        before_kill = len(results)
    a.kill()
    for t in threads:
        t.join()
    failures = [r for r in results if isinstance(r, Exception)]
    assert before_kill > 0 and len(results) > before_kill
    assert failures == [], f"{len(failures)} of {len(results)} failed: {failures[:3]}"
    assert len(c.replicas()) == 1  # A's token went with it
    c.close()


def test_overloaded_is_retried_after_a_backoff(tmp_path):
    """A replica with a queue of one and one worker, 48 heavy predicts at once: without retries
    some are refused ``overloaded``; with the default policy every one is served."""
    s = Server(tmp_path, "--queue-capacity", "1", "--workers", "1", "--max-batch", "1")
    scene = {"request_id": "burst", "stamp": 2.8, "frame_id": "map",
             "agents": [{"id": f"p{i}", "history": [{"t": 0.4 * k, "x": i + 0.5 * k, "y": 0.0}
                                                    for k in range(8)]} for i in range(40)]}

    async def burst(options):
        client = await neurosym.AsyncClient.connect(connect=[s.endpoint], options=options,
                                                    multicast_scouting=False)
        assert await client.wait_for_replicas(1, 5.0) == 1
        out = await asyncio.gather(*[client.predict(scene, samples=20, seed=i)
                                     for i in range(48)], return_exceptions=True)
        await client.close()
        return out

    try:
        bare = asyncio.run(burst(neurosym.ClientOptions(retries=0)))
        assert any(isinstance(r, neurosym.Overloaded) for r in bare), bare
        assert all(isinstance(r, (neurosym.Forecast, neurosym.Overloaded)) for r in bare)
        retried = asyncio.run(burst(neurosym.ClientOptions(timeout=5.0)))
        assert all(isinstance(r, neurosym.Forecast) for r in retried), \
            [r for r in retried if not isinstance(r, neurosym.Forecast)][:3]
    finally:
        s.stop()
