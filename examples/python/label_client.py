#!/usr/bin/env python3
"""Ask a neurosym server for the QTC states of a scene's agent pairs (``neurosym/v1/qtc``).

Sends a scene snapshot (JSON, the same as for predict) as a zenoh query whose selector
parameters choose the labelling: ``calculus`` (b, c, bc, c2), ``threshold`` (m per step),
``q12`` (projection, distance), ``frames`` and ``ids`` (only the pairs of these agents,
separated by ``|``). Prints one line per ordered pair: its states, oldest first, and the
alpha weight of the last frame.

Exit codes: 0 labels printed, 1 the server answered with an error reply, 2 anything else.
"""

import argparse
import json
import pathlib
import sys

import zenoh

DEFAULT_SCENE = pathlib.Path(__file__).resolve().parent.parent / "scene-crossing.json"


def parse_args(argv):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--scene", type=pathlib.Path, default=DEFAULT_SCENE, help="JSON Snapshot file")
    p.add_argument("--calculus", choices=["b", "c", "bc", "c2"])
    p.add_argument("--threshold", type=float)
    p.add_argument("--q12", choices=["projection", "distance"])
    p.add_argument("--ids", help="comma-separated agent ids: only their pairs")
    p.add_argument("--timeout", type=float, default=2.0)
    p.add_argument("--format", choices=["summary", "json"], default="summary")
    p.add_argument("-e", "--connect", action="append", default=[], help="endpoint to connect to")
    p.add_argument("--no-multicast-scouting", action="store_true")
    return p.parse_args(argv)


def selector(args):
    params = [f"{k}={v}" for k, v in (("calculus", args.calculus), ("threshold", args.threshold),
                                      ("q12", args.q12)) if v is not None]
    if args.ids:
        params.append("ids=" + "|".join(args.ids.split(",")))
    return "neurosym/v1/qtc" + ("?" + ";".join(params) if params else "")


def main(argv=None):
    args = parse_args(argv)
    zenoh.init_log_from_env_or("error")
    conf = zenoh.Config()
    if args.connect:
        conf.insert_json5("connect/endpoints", json.dumps(args.connect))
    if args.no_multicast_scouting:
        conf.insert_json5("scouting/multicast/enabled", "false")
    snapshot = args.scene.read_text()
    with zenoh.open(conf) as session:
        replies = session.get(selector(args), payload=snapshot.encode(),
                              encoding=zenoh.Encoding.APPLICATION_JSON,
                              consolidation=zenoh.ConsolidationMode.NONE, timeout=args.timeout)
        for reply in replies:
            if reply.ok is None:
                err = json.loads(reply.err.payload.to_bytes())
                print(f"label_client: server replied {err['code']}: {err['message']}",
                      file=sys.stderr)
                return 1
            labels = json.loads(reply.ok.payload.to_bytes())
            if args.format == "json":
                print(json.dumps(labels, indent=2))
                return 0
            block = labels["interactions"]
            print(f"{block['calculus']} threshold {block['threshold']} q12 {labels['q12_rule']}, "
                  f"{labels['frames']} frames of {labels['time_step']} s")
            for pair in block["pairs"]:
                print(f"{pair['ego']} -> {pair['other']}: {' '.join(pair['states'])} "
                      f"alpha {pair['alpha'][-1]:.3f}")
            return 0
    print("label_client: no reply on neurosym/v1/qtc (is a server reachable?)", file=sys.stderr)
    return 2


if __name__ == "__main__":
    sys.exit(main())
