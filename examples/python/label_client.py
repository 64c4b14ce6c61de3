#!/usr/bin/env python3
"""Ask a neurosym server for the QTC states of a scene's agent pairs (``neurosym/v1/qtc``).

Prints one line per ordered pair: its states, oldest first, and the alpha weight of the last
frame. Options left out take the server's default model's settings.

Exit codes: 0 labels printed, 1 the server answered with an error reply, 2 anything else.
"""

import argparse
import json
import pathlib
import sys

import neurosym
from common import add_zenoh_flags, client_from

DEFAULT_SCENE = pathlib.Path(__file__).resolve().parent.parent / "scene-crossing.json"


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--scene", type=pathlib.Path, default=DEFAULT_SCENE, help="JSON Snapshot file")
    p.add_argument("--calculus", choices=["b", "c", "bc", "c2"])
    p.add_argument("--threshold", type=float)
    p.add_argument("--q12", choices=["projection", "distance"])
    p.add_argument("--ids", help="comma-separated agent ids: only the pairs involving them")
    p.add_argument("--format", choices=["summary", "json"], default="summary")
    add_zenoh_flags(p)
    args = p.parse_args(argv)
    ids = args.ids.split(",") if args.ids else None
    try:
        with client_from(args) as client:
            labels = client.label(json.loads(args.scene.read_text()), calculus=args.calculus,
                                  threshold=args.threshold, q12=args.q12, ids=ids)
    except neurosym.ServerError as e:
        print(f"label_client: {e}", file=sys.stderr)
        return 1
    except (neurosym.NeurosymError, OSError, ValueError) as e:
        print(f"label_client: {e}", file=sys.stderr)
        return 2
    if args.format == "json":
        print(json.dumps(labels.to_json(), indent=2))
        return 0
    block = labels.interactions
    print(f"{block.calculus} threshold {block.threshold} q12 {labels.q12_rule.value}, "
          f"{labels.frames} frames of {labels.time_step} s")
    for pair in block.pairs:
        print(f"{pair.ego} -> {pair.other}: {' '.join(pair.states)} alpha {pair.alpha[-1]:.3f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
