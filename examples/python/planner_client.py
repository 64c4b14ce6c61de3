#!/usr/bin/env python3
"""A robot planner's side of the neurosym forecast service, in Python.

Sends one scene snapshot (a JSON file, see ../scene-*.json) as a zenoh query on
``neurosym/v1/predict/<model>`` with encoding ``application/json`` and prints the forecast:
a short summary per agent (default) or the whole reply as JSON (``--format json``).

The query uses ``ConsolidationMode.NONE`` so that the reply is handed over the moment it
arrives (the default consolidation holds replies back until the query completes), and a
timeout so that a planner never waits forever. The server sends exactly one reply: a
Forecast, or an error reply whose payload is an ErrorReply ``{request_id, code, message}``.
Each attempt carries the time left as ``options.deadline_ms``; an ``overloaded`` reply is
retried after a capped exponential backoff with jitter, within the timeout.

Exit codes: 0 forecast printed, 1 the server answered with an error reply, 2 anything else
(no server answered, timeout, bad scene file).
"""

import argparse
import json
import math
import os
import pathlib
import random
import sys
import time

import zenoh

PREDICT_PREFIX = "neurosym/v1/predict/"
DEFAULT_SCENE = pathlib.Path(__file__).resolve().parent.parent / "scene-crossing.json"


class ServerError(Exception):
    """The server answered with an ErrorReply."""

    def __init__(self, reply):
        super().__init__(f"{reply.get('code')}: {reply.get('message')}")
        self.code = reply.get("code")
        self.reply = reply


class NoForecast(Exception):
    """No usable reply: nobody answered, zenoh timed out, or the reply was not JSON."""


def parse_args(argv):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--scene", type=pathlib.Path, default=DEFAULT_SCENE,
                   help="JSON Snapshot file (default: examples/scene-crossing.json)")
    p.add_argument("--model", default="default", help="model name, alias or 'default'")
    p.add_argument("--samples", type=int, help="samples K per agent (overrides the scene)")
    p.add_argument("--horizon", type=int, help="horizon in model steps (overrides the scene)")
    p.add_argument("--seed", type=int, help="sampler seed (overrides the scene)")
    p.add_argument("--modes", type=int, help="per-person modes K: paths with confidences")
    p.add_argument("--draws", type=int, help="joint draws M the modes are reduced from")
    p.add_argument("--timeout", type=float, default=2.0,
                   help="seconds to wait for a forecast, retries after `overloaded` included")
    p.add_argument("--format", choices=["summary", "json"], default="summary")
    # The zenoh flags of zenoh's own examples, as in the Rust CLI.
    p.add_argument("-c", "--config", help="zenoh configuration file (JSON5)")
    p.add_argument("-m", "--mode", choices=["peer", "client", "router"])
    p.add_argument("-e", "--connect", action="append", default=[], help="endpoint to connect to")
    p.add_argument("-l", "--listen", action="append", default=[], help="endpoint to listen on")
    p.add_argument("--no-multicast-scouting", action="store_true")
    p.add_argument("--cfg", action="append", default=[], metavar="KEY:VALUE",
                   help="any other zenoh setting, VALUE in JSON5 (repeatable, applied last)")
    # The zenoh password as the Rust CLI takes it: never on the command line, where ps shows it.
    p.add_argument("--password-file", type=pathlib.Path,
                   default=os.environ.get("NEUROSYM_ZENOH_PASSWORD_FILE"),
                   help="file holding the zenoh user/password password (less a trailing "
                        "newline), e.g. a compose or Kubernetes secret "
                        "[env: NEUROSYM_ZENOH_PASSWORD_FILE]; else $NEUROSYM_ZENOH_PASSWORD")
    return p.parse_args(argv)


def zenoh_password(args):
    """The password from --password-file, else $NEUROSYM_ZENOH_PASSWORD, else None."""
    if args.password_file:
        return pathlib.Path(args.password_file).read_text().rstrip("\r\n")
    return os.environ.get("NEUROSYM_ZENOH_PASSWORD")


def zenoh_config(args):
    conf = zenoh.Config.from_file(args.config) if args.config else zenoh.Config()
    if args.mode:
        conf.insert_json5("mode", json.dumps(args.mode))
    if args.connect:
        conf.insert_json5("connect/endpoints", json.dumps(args.connect))
    if args.listen:
        conf.insert_json5("listen/endpoints", json.dumps(args.listen))
    if args.no_multicast_scouting:
        conf.insert_json5("scouting/multicast/enabled", "false")
    password = zenoh_password(args)
    if password is not None:
        conf.insert_json5("transport/auth/usrpwd/password", json.dumps(password))
    for item in args.cfg:
        key, sep, value = item.partition(":")
        if not sep:
            raise ValueError(f"--cfg {item!r} is not KEY:VALUE")
        conf.insert_json5(key, value)
    return conf


def load_snapshot(args):
    snapshot = json.loads(args.scene.read_text())
    options = snapshot.setdefault("options", {}) or {}
    snapshot["options"] = options
    if args.samples is not None:
        options["samples"] = args.samples
    if args.horizon is not None:
        options["horizon"] = {"steps": args.horizon}
    if args.seed is not None:
        options["seed"] = args.seed
    if args.modes is not None:
        options["modes"] = args.modes
    if args.draws is not None:
        options["draws"] = args.draws
    return snapshot


def backoff_delays(min_delay=0.005, max_delay=0.2, rng=random):
    """The waits after successive ``overloaded`` replies, seconds: capped exponential with
    jitter, like the Rust client's (``min(min_delay * 2**n, max_delay)`` plus up to as much
    again, at random). An endless generator; the deadline stops it."""
    n = 0
    while True:
        base = min(min_delay * 2 ** n, max_delay)
        yield base + rng.uniform(0.0, base)
        n += 1


def predict(session, snapshot, model="default", timeout=2.0, delays=None):
    """Sends one snapshot and returns the forecast (a dict); raises ServerError or NoForecast.

    ``timeout`` is the whole call's deadline: each attempt tells the server the time left
    (``options.deadline_ms``), and an ``overloaded`` reply is retried after the next of
    ``delays`` (default ``backoff_delays()``) while that wait ends before the deadline."""
    deadline = time.monotonic() + timeout
    delays = backoff_delays() if delays is None else delays
    while True:
        left = deadline - time.monotonic()
        try:
            return predict_once(session, snapshot, model, left)
        except ServerError as e:
            if e.code != "overloaded":
                raise
            delay = next(delays)
            if time.monotonic() + delay >= deadline:
                raise
            time.sleep(delay)


def predict_once(session, snapshot, model, timeout):
    """One attempt of ``predict``, with ``options.deadline_ms`` set to ``timeout`` (or the
    snapshot's own sooner deadline)."""
    options = dict(snapshot.get("options") or {})
    own = options.get("deadline_ms")
    budget_ms = max(0, int(timeout * 1000))
    options["deadline_ms"] = budget_ms if own is None else min(own, budget_ms)
    replies = session.get(
        PREDICT_PREFIX + model,
        payload=json.dumps(dict(snapshot, options=options)).encode(),
        encoding=zenoh.Encoding.APPLICATION_JSON,
        consolidation=zenoh.ConsolidationMode.NONE,
        target=zenoh.QueryTarget.BEST_MATCHING,
        timeout=max(timeout, 0.001),
    )
    for reply in replies:  # exactly one reply is expected: take the first
        if reply.ok is not None:
            return json.loads(reply.ok.payload.to_bytes())
        err = reply.err
        text = err.payload.to_bytes().decode("utf-8", "replace")
        if str(err.encoding).startswith("application/json"):
            raise ServerError(json.loads(text))
        raise NoForecast(f"zenoh error reply ({err.encoding}): {text}")
    raise NoForecast(f"no reply on {PREDICT_PREFIX + model}: is a neurosym server running "
                     "and reachable (see --connect / --mode)?")


def summary(forecast):
    """One line per agent: mean and spread of the final positions, and sample 1's end."""
    lines = [f"forecast {forecast['request_id']} by {forecast['model']['name']} "
             f"{forecast['model']['version']}: {forecast['horizon']} steps of "
             f"{forecast['time_step']} s"]
    for agent in forecast["agents"]:
        finals = [s[-1] for s in agent["samples"] if s]
        if not finals:
            lines.append(f"  {agent['id']}: no samples")
            continue
        mx = sum(p[0] for p in finals) / len(finals)
        my = sum(p[1] for p in finals) / len(finals)
        spread = math.sqrt(sum((p[0] - mx) ** 2 + (p[1] - my) ** 2 for p in finals) / len(finals))
        lines.append(f"  {agent['id']}: {len(finals)} samples, final mean ({mx:.2f}, {my:.2f}), "
                     f"spread {spread:.2f} m")
        for i, mode in enumerate(agent.get("modes", [])):
            end = mode["path"][-1]
            lines.append(f"    mode {i + 1}: confidence {mode['confidence']:.2f}, "
                         f"ends ({end[0]:.2f}, {end[1]:.2f})")
    for w in forecast.get("warnings", []):
        lines.append(f"  warning {w['code']} ({w.get('agent')}): {w['message']}")
    return "\n".join(lines)


def main(argv=None):
    args = parse_args(argv)
    zenoh.init_log_from_env_or("error")
    try:
        snapshot = load_snapshot(args)
    except (OSError, ValueError) as e:
        print(f"planner_client: cannot read {args.scene}: {e}", file=sys.stderr)
        return 2
    try:
        conf = zenoh_config(args)
    except (OSError, ValueError, zenoh.ZError) as e:
        print(f"planner_client: zenoh configuration: {e}", file=sys.stderr)
        return 2
    with zenoh.open(conf) as session:
        try:
            forecast = predict(session, snapshot, args.model, args.timeout)
        except ServerError as e:
            print(f"planner_client: server replied {e}", file=sys.stderr)
            return 1
        except NoForecast as e:
            print(f"planner_client: {e}", file=sys.stderr)
            return 2
    if args.format == "json":
        print(json.dumps(forecast, indent=2))
    else:
        print(summary(forecast))
    return 0


if __name__ == "__main__":
    sys.exit(main())
