#!/usr/bin/env python3
"""Summarises scripts/darnn-table.sh's JSON lines: per horizon and configuration, mean ± sample std
over seeds of RMSE, MAE, ADE, FDE on a split (default test), and the paired differences
(NeuroSyM DA-RNN minus DA-RNN, same seed) per seed and as mean ± std.
Usage: scripts/summarize-darnn.py table.jsonl [val|test]"""
import collections
import json
import statistics as st
import sys

KEYS = ["rmse", "mae", "ade", "fde"]


def fmt(values):
    sd = st.stdev(values) if len(values) > 1 else 0.0
    return f"{st.mean(values):.3f} ± {sd:.3f}"


def main():
    path, split = sys.argv[1], (sys.argv[2] if len(sys.argv) > 2 else "test")
    rows = [json.loads(l) for l in open(path) if l.strip()]
    by = collections.defaultdict(dict)
    for r in rows:
        by[(r["pred_len"], r["config"])][r["seed"]] = r[split]
    print(f"split {split}; mean ± std over seeds")
    print("| H | configuration | seeds | RMSE | MAE | ADE | FDE |")
    print("|---|---|---|---|---|---|---|")
    for (h, config), seeds in sorted(by.items()):
        cols = [fmt([m[k] for m in seeds.values()]) for k in KEYS]
        print(f"| {h} | {config} | {len(seeds)} | " + " | ".join(cols) + " |")
    print("\npaired: neurosym-darnn minus darnn, same seed")
    print("| H | seed | RMSE | MAE | ADE | FDE |")
    print("|---|---|---|---|---|---|")
    for h in sorted({h for h, _ in by}):
        a, b = by.get((h, "neurosym-darnn"), {}), by.get((h, "darnn"), {})
        common = sorted(set(a) & set(b))
        diffs = {k: [a[s][k] - b[s][k] for s in common] for k in KEYS}
        for i, s in enumerate(common):
            print(f"| {h} | {s} | " + " | ".join(f"{diffs[k][i]:+.3f}" for k in KEYS) + " |")
        if common:
            print(f"| {h} | mean | " + " | ".join(fmt(diffs[k]) for k in KEYS) + " |")


main()
