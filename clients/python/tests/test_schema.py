"""The Python messages and the service's JSON Schemas (proto/schema) cannot drift apart: the
generated module must be what the generator makes of the schemas today, every error code must
have its exception, and what the package sends and what a live server answers must validate."""

from __future__ import annotations

import importlib.util
import json
import pathlib

import jsonschema
import pytest
from conftest import REPO

import neurosym
from neurosym import messages as m

SCHEMAS = REPO / "proto" / "schema"
GENERATOR = REPO / "clients" / "python" / "tools" / "gen_messages.py"


def schema(name: str) -> dict:
    return json.loads((SCHEMAS / f"{name}.json").read_text())


def validate(body, name: str) -> None:
    jsonschema.Draft202012Validator(schema(name)).validate(body)


def test_generated_messages_are_up_to_date():
    spec = importlib.util.spec_from_file_location("gen_messages", GENERATOR)
    gen = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(gen)
    committed = pathlib.Path(m.__file__).read_text()
    assert committed == gen.generate(SCHEMAS), (
        "neurosym/messages.py differs from proto/schema: run clients/python/tools/gen_messages.py")


def test_every_schema_file_is_generated():
    spec = importlib.util.spec_from_file_location("gen_messages", GENERATOR)
    gen = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(gen)
    assert sorted(gen.ROOTS) == sorted(p.stem for p in SCHEMAS.glob("*.json"))


def test_every_error_code_has_its_exception():
    codes = {c.value for c in m.ErrorCode}
    assert codes == set(neurosym.errors.SERVER_ERRORS)
    for code, cls in neurosym.errors.SERVER_ERRORS.items():
        assert issubclass(cls, neurosym.ServerError) and cls.code == code


def test_messages_the_package_builds_validate(scene):
    snap = m.Snapshot.from_json(scene)
    validate(snap.to_json(), "snapshot")
    built = neurosym.snapshot({"a": [[0.0, 1.0, 2.0], [0.4, 1.5, 2.0]]},
                              options=m.PredictOptions(modes=3, horizon=m.Horizon(seconds=2.4)))
    validate(built.to_json(), "snapshot")
    frame = m.Observation(stamp=1.0, frame_id="map", agents=[m.ObservedAgent("a", 0.0, 1.0)],
                          seq=3, model="cv")
    validate(frame.to_json(), "observation")


def test_live_replies_validate_and_round_trip(client, scene):
    """Each reply as the server sent it validates against its schema, and decoding then
    encoding it gives the same JSON back (no field lost or renamed)."""
    import zenoh
    checks = [("neurosym/v1/predict/default", json.dumps(dict(scene, options={"modes": 2})),
               "forecast", m.Forecast),
              ("neurosym/v1/qtc", json.dumps(scene), "qtc_labels", m.QtcLabels),
              ("neurosym/v1/models", None, "model_list", m.ModelList),
              ("neurosym/v1/health", None, "health", m.Health),
              ("neurosym/v1/stats/*", None, "stats", m.Stats),
              ("neurosym/v1/predict/nosuch", json.dumps(scene), "error_reply", m.ErrorReply)]
    for key, payload, name, cls in checks:
        extra = {"payload": payload.encode(), "encoding": zenoh.Encoding.APPLICATION_JSON} \
            if payload else {}
        [reply] = list(client.session.get(key, timeout=5.0, **extra))
        sample = reply.ok if reply.ok is not None else reply.err
        body = json.loads(sample.payload.to_bytes())
        validate(body, name)
        assert normalise(cls.from_json(body).to_json()) == normalise(body), name


def normalise(body):
    """JSON with nulls left out (the package omits ``None`` fields) and floats as floats."""
    if isinstance(body, dict):
        return {k: normalise(v) for k, v in body.items() if v is not None}
    if isinstance(body, list):
        return [normalise(v) for v in body]
    if isinstance(body, bool) or not isinstance(body, (int, float)):
        return body
    return float(body)


@pytest.mark.parametrize("bad", [
    {"code": "overloaded"},                       # missing message
    {"code": "no_such_code", "message": "x"},     # unknown code
    {"code": 3, "message": "x"},                  # wrong type
])
def test_decoding_refuses_what_the_schema_refuses(bad):
    with pytest.raises(neurosym.DecodeError):
        m.ErrorReply.from_json(bad)
    with pytest.raises(jsonschema.ValidationError):
        validate(bad, "error_reply")
