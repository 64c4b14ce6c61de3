#!/usr/bin/env python3
"""Paired differences between the recipe's variants, from the JSON lines of scripts/recipe-table.sh.

Rows named "<variant> recipe, seed <n>" are paired by scene and training seed (the same data, the
same seed, only the architecture differs): each variant against SGAN, NeuroSyM-SGAN against
constant alpha (the QTC weighting alone), the speed-gated NeuroSyM-SGAN (G = 0.2) against the
ungated one, and the gated recipe at 4,000 iterations and with the per-agent variety term (λ = 1)
against the gated recipe at 2,000. Negative = the first model better; the last column splits the mean by training
seed. Prints Markdown;
prints nothing when no pair exists.
Usage: python3 scripts/paired-recipe.py runs/recipe/table-test-12-scene.jsonl
"""
import collections
import json
import re
import statistics as st
import sys

ROW = re.compile(r"^(.*) recipe, seed (\d+)$")
NAMES = {"NeuroSyM-SGAN": "NeuroSyM-SGAN", "sgan": "SGAN", "neurosym-sgan-const": "const-alpha",
         "gate0.2": "gated (G = 0.2)", "gate0.2_4000": "gated, 4,000 its",
         "gate0.2_agent1": "gated, per-agent term λ = 1"}
PAIRS = [("NeuroSyM-SGAN", "sgan"), ("neurosym-sgan-const", "sgan"), ("NeuroSyM-SGAN", "neurosym-sgan-const"),
         ("gate0.2", "NeuroSyM-SGAN"), ("gate0.2_4000", "gate0.2"), ("gate0.2_agent1", "gate0.2")]

runs = collections.defaultdict(dict)  # variant -> (scene, seed) -> line
for line in open(sys.argv[1]):
    if not line.strip():
        continue
    r = json.loads(line)
    m = ROW.match(r["row"])
    if m:
        runs[m.group(1)][(r["scene"], int(m.group(2)))] = r

lines = []
for first, second in PAIRS:
    keys = sorted(set(runs[first]) & set(runs[second]))
    if not keys:
        continue
    da = [runs[first][k]["ade"] - runs[second][k]["ade"] for k in keys]
    df = [runs[first][k]["fde"] - runs[second][k]["fde"] for k in keys]
    sd = lambda v: f"{st.stdev(v):.3f}" if len(v) > 1 else "—"
    lower = sum(1 for d in da if d < 0)
    # The mean ΔADE of each training seed over its scenes: how much the verdict moves with the seed.
    by_seed = collections.defaultdict(list)
    for k, d in zip(keys, da):
        by_seed[k[1]].append(d)
    seeds = ", ".join(f"s{seed} {st.mean(v):+.3f} ({len(v)})" for seed, v in sorted(by_seed.items()))
    lines.append(f"| {NAMES[first]} − {NAMES[second]} | {len(keys)} | {st.mean(da):+.3f} | {sd(da)} "
                 f"| {st.mean(df):+.3f} | {sd(df)} | {lower} of {len(keys)} | {seeds} |")
if lines:
    print("Paired differences (same scene and training seed; negative = the first model better)\n")
    print("| pair | pairs | mean ΔADE | std ΔADE | mean ΔFDE | std ΔFDE | first lower (ADE) "
          "| mean ΔADE per training seed (scenes) |")
    print("|---|---|---|---|---|---|---|---|")
    print("\n".join(lines))
