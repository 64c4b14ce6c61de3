#!/usr/bin/env python3
"""Stream current positions to a neurosym server and print the forecasts it publishes.

The streaming mode: a tracker publishes one frame per tick on ``neurosym/v1/observe/<stream>``
(JSON: stamp, frame_id, agents with id and current x, y; no history) and the server, which keeps
the history, publishes a Forecast on ``neurosym/v1/forecast/<stream>`` for each frame, or an
ErrorReply on ``neurosym/v1/forecast/<stream>/error``. This script streams two synthetic
walkers (one of them crossing the other's path) at ``--rate`` frames per second.

Exit codes: 0 a forecast for every frame, 1 the server published an error, 2 anything else
(no forecast arrived in time).
"""

import argparse
import json
import queue
import sys
import time

import zenoh


def parse_args(argv):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--stream", default="python-demo", help="stream name (one key chunk)")
    p.add_argument("--model", default="default", help="model name or 'default'")
    p.add_argument("--samples", type=int, default=5, help="samples K per agent")
    p.add_argument("--seed", type=int, help="sampler seed")
    p.add_argument("--frames", type=int, default=10, help="frames to stream")
    p.add_argument("--rate", type=float, default=10.0, help="frames per second")
    p.add_argument("--timeout", type=float, default=5.0, help="seconds to wait for the last forecasts")
    p.add_argument("--format", choices=["summary", "json"], default="summary")
    p.add_argument("-c", "--config", help="zenoh configuration file (JSON5)")
    p.add_argument("-m", "--mode", choices=["peer", "client", "router"])
    p.add_argument("-e", "--connect", action="append", default=[], help="endpoint to connect to")
    p.add_argument("-l", "--listen", action="append", default=[], help="endpoint to listen on")
    p.add_argument("--no-multicast-scouting", action="store_true")
    return p.parse_args(argv)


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
    return conf


def frame(seq, stamp, elapsed, args):
    """Frame `seq` at `stamp` (the clock's time), `elapsed` s into the demo: a walker going east
    at 1.2 m/s and one going north at 1 m/s."""
    options = {"samples": args.samples}
    if args.seed is not None:
        options["seed"] = args.seed
    return {
        "seq": seq,
        "stamp": stamp,
        "frame_id": "map",
        "agents": [
            {"id": "east", "x": 1.2 * elapsed, "y": 2.0},
            {"id": "north", "x": 4.0, "y": -2.0 + elapsed},
        ],
        "model": args.model,
        "options": options,
    }


def line(key, payload):
    """A line for one published sample, and whether it was an error."""
    body = json.loads(payload)
    if key.endswith("/error"):
        return f"error {body['request_id']} {body['code']}: {body['message']}", True
    finals = ", ".join(
        f"{a['id']} -> ({a['samples'][0][-1][0]:.2f}, {a['samples'][0][-1][1]:.2f})"
        for a in body["agents"])
    return (f"forecast {body['request_id']} at {body['stamp']:.2f} s by {body['model']['name']}: "
            f"{finals}"), False


def main(argv=None):
    args = parse_args(argv)
    zenoh.init_log_from_env_or("error")
    events = queue.Queue()
    observe = f"neurosym/v1/observe/{args.stream}"
    with zenoh.open(zenoh_config(args)) as session:
        # Subscribe before the first frame, to both the forecasts and the errors.
        sub = session.declare_subscriber(
            f"neurosym/v1/forecast/{args.stream}/**",
            lambda s: events.put((str(s.key_expr), s.payload.to_bytes())))
        pub = session.declare_publisher(observe, encoding=zenoh.Encoding.APPLICATION_JSON)
        time.sleep(0.5)  # let the subscription reach the server
        got, failed = 0, False
        start = time.monotonic()
        # Stamps from the wall clock: they keep increasing if the script is run again on the
        # same stream (the server refuses a stamp that is not after the stream's last one).
        clock = time.time()
        for seq in range(args.frames):
            elapsed = seq / args.rate
            pub.put(json.dumps(frame(seq, clock + elapsed, elapsed, args)))
            time.sleep(max(0.0, start + (seq + 1) / args.rate - time.monotonic()))
        deadline = time.monotonic() + args.timeout
        while got < args.frames and time.monotonic() < deadline:
            try:
                key, payload = events.get(timeout=max(0.0, deadline - time.monotonic()))
            except queue.Empty:
                break
            text, is_error = line(key, payload)
            got += 1
            failed |= is_error
            print(payload.decode() if args.format == "json" else text, flush=True)
        sub.undeclare()
        pub.undeclare()
    if failed:
        return 1
    if got < args.frames:
        print(f"stream_client: {got} of {args.frames} frames answered", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
