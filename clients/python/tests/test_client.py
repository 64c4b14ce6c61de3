"""Every call of the sync client against a live server, and bad input answered with the typed
exception."""

from __future__ import annotations

import time

import numpy as np
import pytest
from conftest import free_port

import neurosym
from neurosym import messages as m


def test_predict_returns_typed_forecast_with_numpy_samples(client, scene):
    f = client.predict(scene, samples=5, seed=7)
    assert isinstance(f, m.Forecast)
    assert f.request_id == scene["request_id"]
    assert f.model.name == "default"
    assert [a.id for a in f.agents] == [a["id"] for a in scene["agents"]]
    for agent in f.agents:
        assert isinstance(agent.samples, np.ndarray)
        assert agent.samples.shape == (5, f.horizon, 2)
        assert np.isfinite(agent.samples).all()
    # same seed, same forecast
    again = client.predict(scene, samples=5, seed=7)
    np.testing.assert_array_equal(again.agents[0].samples, f.agents[0].samples)


def test_modes_have_paths_and_confidences_summing_to_one(client, scene):
    f = client.predict(scene, modes=3, seed=1)
    for agent in f.agents:
        paths, conf = neurosym.modes_arrays(agent)
        assert 1 <= len(agent.modes) <= 3
        assert paths.shape == (len(agent.modes), f.horizon, 2)
        assert conf[0] >= conf[-1] > 0
        assert conf.sum() == pytest.approx(1.0, abs=1e-6)


def test_snapshot_from_arrays_and_dataclasses(client):
    t = np.arange(8) * 0.4
    tracks = {"a": np.stack([t, 1.2 * t, np.zeros(8)], 1),
              "b": np.stack([t, 5.0 - t, 1.0 + 0 * t], 1)}
    snap = neurosym.snapshot(tracks, request_id="arrays",
                             options=m.PredictOptions(samples=3, horizon=m.Horizon(steps=6)))
    f = client.predict(snap, model="cv")
    assert f.request_id == "arrays" and f.horizon == 6
    assert f.agents[0].samples.shape == (3, 6, 2)
    # constant velocity continues agent a east at 1.2 m/s
    assert f.agents[0].samples[0, -1, 0] > tracks["a"][-1, 1]


def test_predict_on_one_replica_and_the_shared_key(client, scene):
    zid = client.replicas()[0]
    assert client.predict_on(zid, scene, model="cv").model.name == "cv"
    assert client.predict_on(None, scene, model="cv").model.name == "cv"


def test_label_models_health_stats(client, scene):
    labels = client.label(scene, calculus="c", ids=["ped-east"])
    assert isinstance(labels, m.QtcLabels)
    pairs = labels.interactions.pairs
    # only the ordered pairs that involve ped-east: 2 with each of the 3 others
    assert len(pairs) == 6 and all("ped-east" in (p.ego, p.other) for p in pairs)
    assert isinstance(pairs[0].alpha, np.ndarray)
    models = client.models()
    names = {x.name for x in models.models}
    assert {"cv", "default"} <= names
    health = client.health()
    assert [h.status for h in health] == [m.HealthStatus.OK]
    zid = health[0].zid
    stats = client.stats(zid)
    assert stats.zid == zid and stats.requests.ok > 0
    assert [s.zid for s in client.stats_all()] == [zid]


def test_stream_publishes_frames_and_iterates_forecasts(client):
    with client.open_stream("py-test") as stream:
        time.sleep(0.3)  # let the subscription reach the server
        clock = time.time()
        for seq in range(4):
            stream.publish(m.Observation(
                seq=seq, stamp=clock + 0.4 * seq, frame_id="map", model="cv",
                options=m.PredictOptions(samples=2),
                agents=[m.ObservedAgent(id="e", x=0.5 * seq, y=0.0),
                        m.ObservedAgent(id="n", x=3.0, y=0.4 * seq)]))
            time.sleep(0.1)  # a frame may supersede the one before if its forecast is not out
        events = [stream.next(timeout=5.0) for _ in range(4)]
    assert all(isinstance(e, m.Forecast) for e in events), events
    assert events[-1].agents[0].samples.shape[0] == 2


def test_stream_errors_arrive_as_error_replies(client):
    with client.open_stream("py-test-bad") as stream:
        time.sleep(0.3)
        stream.publish({"stamp": 1.0, "frame_id": "map", "agents": [{"id": "a", "x": 0.0}]})
        event = stream.next(timeout=5.0)
    assert isinstance(event, m.ErrorReply) and event.code == m.ErrorCode.BAD_REQUEST


@pytest.mark.parametrize("change, error", [
    (lambda s: s.pop("stamp"), neurosym.BadRequest),
    (lambda s: s["agents"][0]["history"][0].update(x=None), neurosym.BadRequest),
    (lambda s: s.update(version=99), neurosym.UnsupportedVersion),
    (lambda s: s["options"].update(samples=100000), neurosym.BadRequest),
    (lambda s: s["options"].update(modes=0), neurosym.BadRequest),
])
def test_bad_input_raises_the_typed_error(client, scene, change, error):
    scene.setdefault("options", {})
    change(scene)
    with pytest.raises(error) as info:
        client.predict(scene)
    assert info.value.code == error.code
    assert info.value.message


def test_unknown_model_and_invalid_names(client, scene):
    with pytest.raises(neurosym.UnknownModel):
        client.predict(scene, model="nosuch")
    with pytest.raises(neurosym.InvalidName):
        client.predict(scene, model="a/b")
    with pytest.raises(neurosym.InvalidName):
        client.open_stream("x*")
    with pytest.raises(TypeError):
        client.predict(scene, nosuch_option=1)


def test_deadline_passes_to_the_server(client, scene):
    # a budget of 0 ms has always passed when the request is dequeued
    scene.setdefault("options", {})["deadline_ms"] = 0
    with pytest.raises(neurosym.DeadlineExceeded):
        client.predict(scene)


def test_no_server_is_no_reply(tmp_path, scene):
    port = free_port()
    opts = neurosym.ClientOptions(timeout=0.5)
    with neurosym.Client.connect(listen=[f"tcp/127.0.0.1:{port}"], multicast_scouting=False,
                                 options=opts) as lonely:
        with pytest.raises(neurosym.NoReply):
            lonely.predict(scene)
        with pytest.raises(neurosym.NoReply):
            lonely.models()
        with pytest.raises(neurosym.NoReply):
            lonely.health()
