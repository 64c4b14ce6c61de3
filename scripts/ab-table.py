#!/usr/bin/env python3
"""Markdown tables of a side-by-side run (median over rounds): `crowd` for scripts/perf-crowd.sh
(runs idle-n<N>, sat-n<N>), `modes` for scripts/perf-modes.sh (runs k20, modes6-m<M>).

Usage: scripts/ab-table.py crowd|modes OUT_DIR
"""
import os
import re
import statistics
import sys

sys.path.insert(0, os.path.dirname(__file__))
from ab_reports import reports  # noqa: E402


def med(values):
    return statistics.median(values)


def crowd(rows):
    print("| run | N | server | scenes/s (median of rounds) | p50 ms | p99 ms |")
    print("|---|---:|---|---:|---:|---:|")
    keyed = {}
    for (label, run), rs in rows.items():
        m = re.match(r"(idle|sat)-n(\d+)$", run)
        if m:
            keyed[(m.group(1), int(m.group(2)), label)] = rs
    for (kind, n, label), rs in sorted(keyed.items()):
        lat = [r.get("latency_us") or {} for r in rs]
        p50 = med((x.get("p50") or 0) for x in lat) / 1000
        p99 = med((x.get("p99") or 0) for x in lat) / 1000
        print(f"| {kind} | {n} | {label} | {med(r.get('ok_per_s', 0) for r in rs):,.0f} | {p50:.1f} | {p99:.1f} |")


def modes(rows):
    print("| server | query | scenes/s (median of rounds) | of the same server's K = 20 |")
    print("|---|---|---:|---:|")
    for (label, run), rs in sorted(rows.items()):
        base = med(r.get("ok_per_s", 0) for r in rows.get((label, "k20"), [{}])) or 1
        ok = med(r.get("ok_per_s", 0) for r in rs)
        print(f"| {label} | {run} | {ok:,.0f} | {100 * ok / base:.0f} % |")


if __name__ == "__main__":
    {"crowd": crowd, "modes": modes}[sys.argv[1]](reports(sys.argv[2]))
