#!/usr/bin/env python3
"""A robot planner's side of the neurosym forecast service, with the ``neurosym`` package.

Sends one scene snapshot (a JSON file, see ../scene-*.json) and prints a summary per agent (or
the whole forecast as JSON). ``neurosym.Client`` finds the replicas, spreads queries over them
and retries as the Rust client does (docs/client.md).

Exit codes: 0 forecast printed, 1 the server answered with an error reply, 2 anything else.
"""

import argparse
import json
import pathlib
import sys

import neurosym
from common import add_zenoh_flags, client_from

DEFAULT_SCENE = pathlib.Path(__file__).resolve().parent.parent / "scene-crossing.json"


def parse_args(argv):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--scene", type=pathlib.Path, default=DEFAULT_SCENE, help="JSON Snapshot file")
    p.add_argument("--model", default="default", help="model name, alias or 'default'")
    for name in ("samples", "horizon", "seed", "modes", "draws"):
        p.add_argument(f"--{name}", type=int, help=f"options.{name} (overrides the scene)")
    p.add_argument("--format", choices=["summary", "json"], default="summary")
    add_zenoh_flags(p)
    return p.parse_args(argv)


def summary(f: neurosym.Forecast) -> str:
    """A line per agent: mean and spread of the final positions, then its modes."""
    lines = [f"forecast {f.request_id} by {f.model.name} {f.model.version}: "
             f"{f.horizon} steps of {f.time_step} s"]
    for agent in f.agents:
        finals = agent.samples[:, -1, :]  # K x 2
        mean = finals.mean(axis=0)
        spread = ((finals - mean) ** 2).sum(axis=1).mean() ** 0.5
        lines.append(f"  {agent.id}: {len(finals)} samples, final mean ({mean[0]:.2f}, "
                     f"{mean[1]:.2f}), spread {spread:.2f} m")
        paths, confidences = neurosym.modes_arrays(agent)
        for i, (path, conf) in enumerate(zip(paths, confidences)):
            lines.append(f"    mode {i + 1}: confidence {conf:.2f}, "
                         f"ends ({path[-1, 0]:.2f}, {path[-1, 1]:.2f})")
    lines += [f"  warning {w.code} ({w.agent}): {w.message}" for w in f.warnings]
    return "\n".join(lines)


def main(argv=None):
    args = parse_args(argv)
    try:
        snapshot = json.loads(args.scene.read_text())
    except (OSError, ValueError) as e:
        print(f"planner_client: cannot read {args.scene}: {e}", file=sys.stderr)
        return 2
    overrides = {k: getattr(args, k) for k in ("samples", "seed", "modes", "draws", "horizon")}
    try:
        with client_from(args) as client:
            forecast = client.predict(snapshot, args.model, **overrides)
    except neurosym.ServerError as e:
        print(f"planner_client: {e}", file=sys.stderr)
        return 1
    except neurosym.NeurosymError as e:
        print(f"planner_client: {e}", file=sys.stderr)
        return 2
    print(json.dumps(forecast.to_json(), indent=2) if args.format == "json" else summary(forecast))
    return 0


if __name__ == "__main__":
    sys.exit(main())
