#!/usr/bin/env python3
"""Issue 26's choice on val: scores model files (and the built-in baselines) on the ETH/UCY union
val split and the café's val windows (split in time) with per-person modes, and ranks them by the
mean over the two domains of brier-minFDE_6 (ties within 0.01 m broken by minFDE_20), printing the
joint samples' scene protocol (best of 20) beside it as the stated constraint.

Usage: scripts/ood-select.py [--draws M] [--rule R] [--space S] [--representative P] MODEL...
  MODEL: a model file, `cv`, `fan` or `speed-fan`. Appends one JSON line per model and setting to
  runs/ood/val.jsonl (the provenance of docs/results.md's val tables). No test split is read.
"""
import argparse, json, subprocess, sys

p = argparse.ArgumentParser()
p.add_argument("--bin", default="target/release/neurosym-train")
p.add_argument("--draws", type=int, default=200)
p.add_argument("--rule", default="farthest-point")
p.add_argument("--space", default="endpoint")
p.add_argument("--representative", default="mean")
p.add_argument("--pred-len", type=int, default=12)
p.add_argument("--out", default="runs/ood/val.jsonl")
p.add_argument("models", nargs="+")
a = p.parse_args()

rows = []
for model in a.models:
    cmd = [a.bin, "eval", "--model", model, "--samples", "20", "--dataset", "union,cafe",
           "--split", "val", "--pred-len", str(a.pred_len), "--modes", "1,6,10,20",
           "--draws", str(a.draws), "--cluster-rule", a.rule, "--cluster-space", a.space,
           "--representative", a.representative, "--format", "json"]
    r = json.loads(subprocess.run(cmd, check=True, capture_output=True, text=True).stdout)
    avg = {m["k"]: m for m in r["modes"]["average"]}
    row = {"model": model, "draws": a.draws, "rule": a.rule, "space": a.space,
           "representative": a.representative, "pred_len": a.pred_len,
           "brier6": avg[6]["brier_min_fde"], "minfde20": avg[20]["min_fde"],
           "minade20": avg[20]["min_ade"], "scene_ade": r["average"]["ade"],
           "scene_fde": r["average"]["fde"], "report": r, "command": " ".join(cmd)}
    rows.append(row)
    with open(a.out, "a") as f:
        f.write(json.dumps(row) + "\n")

best = min(r["brier6"] for r in rows)
rows.sort(key=lambda r: (r["brier6"] > best + 0.01, r["minfde20"] if r["brier6"] <= best + 0.01 else r["brier6"]))
print(f"val (mean of ETH/UCY union val and café val), modes from {a.draws} draws, {a.rule}, {a.space}, {a.representative}\n")
print("| model | brier-minFDE_6 | minADE_6 / minFDE_6 | minADE_20 / minFDE_20 | MR_6 % | scene ADE / FDE (joint, best of 20) |")
print("|---|---|---|---|---|---|")
for r in rows:
    avg = {m["k"]: m for m in r["report"]["modes"]["average"]}
    m6, m20 = avg[6], avg[20]
    print(f"| {r['model']} | {r['brier6']:.3f} | {m6['min_ade']:.3f} / {m6['min_fde']:.3f} | "
          f"{m20['min_ade']:.3f} / {m20['min_fde']:.3f} | {100 * m6['miss_rate']:.1f} | "
          f"{r['scene_ade']:.3f} / {r['scene_fde']:.3f} |")
