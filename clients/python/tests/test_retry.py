"""The retry policy (neurosym.retry) step by step, against a replica set with no network: each
rule of docs/client.md's "Discovery, spreading and retries"."""

from __future__ import annotations

import pytest

import neurosym
from neurosym.discovery import Replicas
from neurosym.retry import Attempt, Sleep, WaitReplica, predict_plan

FORECAST = object()


def replicas(*zids):
    r = Replicas()
    for z in zids:
        r.insert(z)
    return r


def drive(plan, outcomes):
    """Runs the plan, answering its steps from ``outcomes`` (a list, consumed in order); the
    steps it took and its result (or the exception it raised)."""
    steps = []
    step = next(plan)
    try:
        while True:
            steps.append(step)
            step = plan.send(outcomes.pop(0) if not isinstance(step, Sleep) else None)
    except StopIteration as done:
        return steps, done.value
    except neurosym.NeurosymError as e:
        return steps, e


def targets(steps):
    return [s.target for s in steps if isinstance(s, Attempt)]


def timeout():
    return neurosym.QueryTimeout("k", 0.5)


def test_spreads_in_turn():
    r = replicas("a", "b", "c")
    opts = neurosym.ClientOptions()
    firsts = [next(predict_plan(opts, r)).target for _ in range(4)]
    assert firsts == ["a", "b", "c", "a"]


def test_timeout_costs_a_retry_on_another_replica():
    opts = neurosym.ClientOptions(retries=1)
    steps, result = drive(predict_plan(opts, replicas("a", "b")), [timeout(), FORECAST])
    assert targets(steps) == ["a", "b"] and result is FORECAST
    steps, result = drive(predict_plan(opts, replicas("a", "b")), [timeout(), timeout()])
    assert targets(steps) == ["a", "b"] and isinstance(result, neurosym.QueryTimeout)


def test_timeout_with_no_other_replica_goes_to_the_same_one():
    opts = neurosym.ClientOptions(retries=1)
    steps, result = drive(predict_plan(opts, replicas("a")), [timeout(), FORECAST])
    assert targets(steps) == ["a", "a"] and result is FORECAST


def test_overloaded_backs_off_elsewhere_without_spending_retries():
    opts = neurosym.ClientOptions(retries=1)
    over = [neurosym.Overloaded("full") for _ in range(3)]
    steps, result = drive(predict_plan(opts, replicas("a", "b")), over + [FORECAST])
    assert targets(steps) == ["a", "b", "a", "b"] and result is FORECAST
    sleeps = [s.seconds for s in steps if isinstance(s, Sleep)]
    assert len(sleeps) == 3 and 0.005 <= sleeps[0] < 0.01 and 0.01 <= sleeps[1] < 0.02


def test_overloaded_gives_up_when_the_backoff_is_spent():
    opts = neurosym.ClientOptions(backoff=neurosym.OverloadBackoff(max_retries=2))
    over = [neurosym.Overloaded("full") for _ in range(3)]
    steps, result = drive(predict_plan(opts, replicas("a")), over)
    assert len(targets(steps)) == 3 and isinstance(result, neurosym.Overloaded)


def test_request_errors_are_not_retried():
    for err in (neurosym.BadRequest("x"), neurosym.UnknownModel("x"),
                neurosym.DeadlineExceeded("x"), neurosym.Internal("x"),
                neurosym.DecodeError("x")):
        steps, result = drive(predict_plan(neurosym.ClientOptions(), replicas("a", "b")), [err])
        assert len(steps) == 1 and result is err


def test_shutting_down_goes_elsewhere_or_fails():
    opts = neurosym.ClientOptions()
    steps, result = drive(predict_plan(opts, replicas("a", "b")),
                          [neurosym.ShuttingDown("bye"), FORECAST])
    assert targets(steps) == ["a", "b"] and result is FORECAST
    steps, result = drive(predict_plan(opts, replicas("a")), [neurosym.ShuttingDown("bye")])
    assert isinstance(result, neurosym.ShuttingDown)


def test_no_reply_costs_no_retry_and_waits_for_a_replica():
    r = replicas("a")
    opts = neurosym.ClientOptions(retries=1, timeout=0.5)
    plan = predict_plan(opts, r)
    assert next(plan) == Attempt("a", 0.5)
    r.remove("a")  # the replica went: its query ended with no reply
    step = plan.send(neurosym.NoReply("k"))
    assert isinstance(step, WaitReplica) and step.exclude == ["a"]
    r.insert("a2")
    assert plan.send("a2") == Attempt("a2", pytest.approx(0.5, abs=0.05))
    # and a NoReply from the new one is still free: another wait, not a failure
    r.remove("a2")
    assert isinstance(plan.send(neurosym.NoReply("k")), WaitReplica)


def test_no_server_ever_seen_fails_after_the_shared_key():
    steps, result = drive(predict_plan(neurosym.ClientOptions(), Replicas()),
                          [neurosym.NoReply("k")])
    assert targets(steps) == [None] and isinstance(result, neurosym.NoReply)


def test_retries_off_is_one_attempt():
    opts = neurosym.ClientOptions(retries=0)
    steps, result = drive(predict_plan(opts, replicas("a", "b")), [neurosym.Overloaded("x")])
    assert len(steps) == 1 and isinstance(result, neurosym.Overloaded)
    assert opts.predict_bound() == opts.timeout


def test_silent_replica_is_passed_over(monkeypatch):
    r = replicas("a", "b")
    r.silences.sent("a")
    import neurosym.silence as silence
    monkeypatch.setattr(silence, "SILENT_AFTER", -1.0)
    assert [r.pick([]) for _ in range(3)] == ["b", "b", "b"]
    r.silences.ended("a", replied=True)
    assert sorted(r.pick([]) for _ in range(2)) == ["a", "b"]
