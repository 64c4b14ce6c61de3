#!/usr/bin/env python3
"""How a Python planner's predicts spread over two replicas: the neurosym package's Client
(round-robin over each replica's own key) or a plain zenoh client (one ``session.get`` on the
shared key ``neurosym/v1/predict/default``, which zenoh routes to one replica). Threads send the
crossing scene back to back for ``--seconds``; the forecasts each replica served come from its
stats before and after. Prints one JSON object (for scripts/capacity.sh).
"""

import argparse
import json
import pathlib
import threading
import time

import zenoh

import neurosym

SCENE = json.loads((pathlib.Path(__file__).resolve().parent.parent / "examples"
                    / "scene-crossing.json").read_text())


def plain_predict(session):
    replies = session.get("neurosym/v1/predict/default", payload=json.dumps(SCENE).encode(),
                          encoding=zenoh.Encoding.APPLICATION_JSON,
                          consolidation=zenoh.ConsolidationMode.NONE, timeout=2.0)
    for reply in replies:  # parsed, as a planner would (the package decodes too)
        return reply.ok is not None and bool(json.loads(reply.ok.payload.to_bytes()))
    return False


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--mode", choices=["package", "plain"], required=True)
    p.add_argument("--seconds", type=float, default=6.0)
    p.add_argument("--threads", type=int, default=8)
    p.add_argument("-e", "--connect", action="append", required=True)
    args = p.parse_args()
    client = neurosym.Client.connect(connect=args.connect, multicast_scouting=False)
    if client.wait_for_replicas(2, 5.0) < 2:
        raise SystemExit("two replicas were not found")
    before = {s.zid: s.requests.ok for s in client.stats_all()}
    counts = [0] * args.threads
    failures = [0] * args.threads
    stop = time.monotonic() + args.seconds

    def worker(i):
        while time.monotonic() < stop:
            try:
                ok = (client.predict(SCENE) is not None) if args.mode == "package" \
                    else plain_predict(client.session)
            except neurosym.NeurosymError:
                ok = False
            counts[i] += ok
            failures[i] += not ok

    threads = [threading.Thread(target=worker, args=(i,)) for i in range(args.threads)]
    start = time.monotonic()
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    elapsed = time.monotonic() - start
    after = {s.zid: s.requests.ok for s in client.stats_all()}
    client.close()
    print(json.dumps({"mode": args.mode, "threads": args.threads, "seconds": elapsed,
                      "forecasts": sum(counts), "failures": sum(failures),
                      "per_s": sum(counts) / elapsed,
                      "per_replica": {z: after[z] - before.get(z, 0) for z in after}}))


if __name__ == "__main__":
    main()
