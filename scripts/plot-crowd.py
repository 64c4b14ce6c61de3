#!/usr/bin/env python3
"""The crowd curve as a picture (docs/img/crowd-curve.png): single-query p50 latency and closed-loop
scenes/s against agents per scene, per server, from the JSON reports scripts/perf-crowd.sh wrote
(median over its rounds). Needs matplotlib (`python3 -m pip install --user matplotlib`).

Usage: scripts/plot-crowd.py OUT_DIR_OF_PERF_CROWD PNG
"""
import os
import re
import statistics
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

sys.path.insert(0, os.path.dirname(__file__))
from ab_reports import reports  # noqa: E402


def load(out_dir):
    """{(label, kind, n): [report, ...]} of the crowd runs (idle-n<N>, sat-n<N>) that answered."""
    rows = {}
    for (label, run), rs in reports(out_dir).items():
        m = re.match(r"(idle|sat)-n(\d+)$", run)
        ok = [r for r in rs if r.get("ok", 0) > 0]
        if m and ok:
            rows[(label, m.group(1), int(m.group(2)))] = ok
    return rows


def main():
    rows = load(sys.argv[1])
    labels = sorted({k[0] for k in rows})
    fig, (lat, rate) = plt.subplots(1, 2, figsize=(10, 4))
    for label in labels:
        ns = sorted(n for (l, kind, n) in rows if l == label and kind == "idle")
        p50 = [statistics.median(r["latency_us"]["p50"] / 1000 for r in rows[(label, "idle", n)]) for n in ns]
        lat.plot(ns, p50, marker="o", label=label)
        per_s = [statistics.median(r["ok_per_s"] for r in rows[(label, "idle", n)]) for n in ns]
        rate.plot(ns, [s * n for s, n in zip(per_s, ns)], marker="o", label=f"{label}, 1 in flight")
        sat = sorted(n for (l, kind, n) in rows if l == label and kind == "sat")
        sat_rate = [statistics.median(r["ok_per_s"] for r in rows[(label, "sat", n)]) * n for n in sat]
        rate.plot(sat, sat_rate, marker="s", linestyle="--", label=f"{label}, closed loop")
    for ax in (lat, rate):
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("agents per scene")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=8)
    lat.set_ylabel("single query p50 (ms), idle server")
    rate.set_ylabel("agent forecasts per second")
    fig.suptitle("default model, K = 20, horizon 12, server + load tester on 2 cores")
    fig.tight_layout()
    fig.savefig(sys.argv[2], dpi=110)


if __name__ == "__main__":
    main()
