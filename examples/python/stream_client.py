#!/usr/bin/env python3
"""Stream current positions to a neurosym server and print the forecasts it publishes.

The streaming mode: one frame per tick (current positions only; the server keeps the history),
a forecast back for each (docs/protocol.md, section 17). Two synthetic walkers, one crossing the
other's path, at ``--rate`` frames per second; stamps from the wall clock, so a second run on the
same stream still goes forward in time.

Exit codes: 0 a forecast for every frame, 1 the server published an error, 2 anything else.
"""

import argparse
import json
import sys
import time

import neurosym
from common import add_zenoh_flags, client_from


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--stream", default="python-demo", help="stream name (one key chunk)")
    p.add_argument("--model", default="default", help="model name or 'default'")
    p.add_argument("--samples", type=int, default=5, help="samples K per agent")
    p.add_argument("--frames", type=int, default=10, help="frames to stream")
    p.add_argument("--rate", type=float, default=10.0, help="frames per second")
    p.add_argument("--wait", type=float, default=5.0, help="seconds to wait for the last forecasts")
    p.add_argument("--format", choices=["summary", "json"], default="summary")
    add_zenoh_flags(p)
    args = p.parse_args(argv)
    got, failed = 0, False
    with client_from(args) as client, client.open_stream(args.stream) as stream:
        time.sleep(0.5)  # let the subscription reach the server
        clock = time.time()
        for seq in range(args.frames):
            t = seq / args.rate
            stream.publish(neurosym.Observation(
                seq=seq, stamp=clock + t, frame_id="map", model=args.model,
                options=neurosym.PredictOptions(samples=args.samples),
                agents=[neurosym.ObservedAgent("east", 1.2 * t, 2.0),
                        neurosym.ObservedAgent("north", 4.0, -2.0 + t)]))
            time.sleep(max(0.0, clock + (seq + 1) / args.rate - time.time()))
        deadline = time.monotonic() + args.wait
        while got < args.frames and (event := stream.next(deadline - time.monotonic())):
            got += 1
            failed |= isinstance(event, neurosym.ErrorReply)
            print(json.dumps(event.to_json()) if args.format == "json" else line(event), flush=True)
    if failed:
        return 1
    if got < args.frames:
        print(f"stream_client: {got} of {args.frames} frames answered", file=sys.stderr)
        return 2
    return 0


def line(event) -> str:
    if isinstance(event, neurosym.ErrorReply):
        return f"error {event.request_id} {event.code.value}: {event.message}"
    ends = ", ".join(f"{a.id} -> ({a.samples[0, -1, 0]:.2f}, {a.samples[0, -1, 1]:.2f})"
                     for a in event.agents)
    return f"forecast {event.request_id} at {event.stamp:.2f} s by {event.model.name}: {ends}"


if __name__ == "__main__":
    sys.exit(main())
