#!/usr/bin/env python3
"""The capacity plan's tables from scripts/capacity.sh's JSON files (Markdown on stdout)."""

import json
import math
import pathlib
import platform
import subprocess
import sys

AGENTS = [1, 10, 20, 30, 100, 256]
SAMPLES = [1, 6, 20]
# The fleet the plan sizes: robots, scenes per robot per second, people per scene.
ROBOTS, HZ, PEOPLE = 1000, 2.5, 20


def cpu() -> str:
    try:
        out = subprocess.run(["lscpu"], capture_output=True, text=True).stdout
        return next(line.split(":", 1)[1].strip() for line in out.splitlines()
                    if line.startswith("Model name"))
    except (OSError, StopIteration):
        return platform.processor() or "unknown CPU"


def main(out: pathlib.Path) -> None:
    load = lambda name: json.loads((out / f"{name}.json").read_text())  # noqa: E731
    ms = lambda us: f"{us / 1000:.1f}"  # noqa: E731
    print(f"Measured by `scripts/capacity.sh` on {cpu()} (one replica per core, `--workers 1`, "
          "pinned with taskset; the load tester on the other core; the default model, "
          "horizon 12).\n")
    print("Scenes per second per replica per core (closed loop, 16 in flight):\n")
    print("| agents N | " + " | ".join(f"K = {k}" for k in SAMPLES) + " |")
    print("|---:|" + "---:|" * len(SAMPLES))
    caps = {}
    for n in AGENTS:
        row = []
        for k in SAMPLES:
            r = load(f"cap-n{n}-k{k}")
            caps[(n, k)] = r["ok_per_s"]
            row.append(f"{r['ok_per_s']:.0f}")
        print(f"| {n} | " + " | ".join(row) + " |")
    print("\nLatency of an open loop at 50 % and 80 % of that capacity (K = 20), ms from each "
          "query's due time:\n")
    print("| agents N | capacity /s | at 50 %: rate, p50 / p99 | at 80 %: rate, p50 / p99 | lost |")
    print("|---:|---:|---|---|---:|")
    for n in AGENTS:
        cells, lost = [], 0
        for pct in (50, 80):
            r = load(f"lat-n{n}-p{pct}")
            lost += r["errors"].get("lost", 0)
            cells.append(f"{r['run']['rate']:.0f}/s, {ms(r['latency_us']['p50'])} / "
                         f"{ms(r['latency_us']['p99'])}")
        print(f"| {n} | {caps[(n, 20)]:.0f} | {cells[0]} | {cells[1]} | {lost} |")
    direct, relayed = load("router-direct"), load("router-relayed")
    print("\nOne router core (zenohd, pinned), the cheapest query (cv, N = 1, K = 1, 64 in "
          "flight):\n")
    print("| path | queries/s | p50 ms | p99 ms |")
    print("|---|---:|---:|---:|")
    for name, r in (("direct to the replica", direct), ("through the router", relayed)):
        print(f"| {name} | {r['ok_per_s']:.0f} | {ms(r['latency_us']['p50'])} | "
              f"{ms(r['latency_us']['p99'])} |")
    print("\nTwo replicas (one core each), a Python planner (8 threads, the crossing scene, "
          "default model, K = 20):\n")
    print("| client | forecasts/s | failures | forecasts per replica |")
    print("|---|---:|---:|---|")
    for mode, label in (("package", "neurosym.Client (round-robin over the replicas)"),
                        ("plain", "plain zenoh `session.get` on the shared key")):
        r = load(f"spread-{mode}")
        per = " + ".join(str(v) for v in sorted(r["per_replica"].values(), reverse=True))
        print(f"| {label} | {r['per_s']:.0f} | {r['failures']} | {per} |")
    need = ROBOTS * HZ
    n = min(a for a in AGENTS if a >= PEOPLE)
    cores = math.ceil(need / (0.5 * caps[(n, 20)]))
    routers = math.ceil(need / (0.5 * relayed["ok_per_s"]))
    print(f"\nFleet: {ROBOTS} robots at {HZ} Hz with {PEOPLE} people each = {need:.0f} scenes/s; "
          f"at N = {n}, K = 20 one core serves {caps[(n, 20)]:.0f}/s, so at 50 % utilisation "
          f"**{cores} replica cores**; one router core relayed {relayed['ok_per_s']:.0f} "
          f"queries/s (the replica behind it answered {direct['ok_per_s']:.0f}/s direct: the "
          "router's own limit is at least that), so at 50 % of it "
          f"**{routers} router core(s)**.")


if __name__ == "__main__":
    main(pathlib.Path(sys.argv[1] if len(sys.argv) > 1 else "target/capacity"))
