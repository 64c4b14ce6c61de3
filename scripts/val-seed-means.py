#!/usr/bin/env python3
"""Seed means of issue 26's val scores: reads the JSON lines of scripts/ood-select.py (M = 200,
pred 12 or --pred-len) and prints, per recipe, noise draws and σ that every listed seed has, the seeds'
brier-minFDE_6 and the means of the columns the val rule reads (docs/results.md, "Third seeds").
A run's σ = 1 file is runs/ood/<run>.safetensors; its σ copies are
runs/noise/<run>-s<σ>[-sobol].safetensors (scripts/noise-copies.sh), and session 18's copies of
the shipped seed 1, runs/noise/default-s<σ>.safetensors, count as all_12_l2_nogate_c4_8000_s1's.

Usage: scripts/val-seed-means.py [--seeds 0,1,2] [--recipes k10_,] [--pred-len 8] JSONL...
  --recipes: the run-name infixes to list (`` for the session-18 recipe, `k10_`, `k10_sp2_`, ...).
Example: scripts/val-seed-means.py runs/ood/val.jsonl runs/ood/val-noise.jsonl runs/ood/val-noise-sobol.jsonl
"""
import argparse, json, re

p = argparse.ArgumentParser()
p.add_argument("--seeds", default="0,1,2")
p.add_argument("--pred-len", type=int, default=12)
p.add_argument("--recipes", default=",k10_")
p.add_argument("jsonl", nargs="+")
a = p.parse_args()
seeds = a.seeds.split(",")
recipes = a.recipes.split(",")
name = re.compile(rf"all_{a.pred_len}_l2_nogate_c4_8000_((?:[a-z0-9]+_)*)s(\d)(?:-s([\d.]+))?(-sobol)?\.safetensors$")

rows = {}
for path in a.jsonl:
    for line in open(path):
        r = json.loads(line)
        if r.get("draws") != 200 or r.get("pred_len", 12) != a.pred_len:
            continue
        model = re.sub(r"runs/noise/default-s([\d.]+)\.safetensors$",
                       r"runs/noise/all_12_l2_nogate_c4_8000_s1-s\1.safetensors", r["model"])
        m = name.search(model)
        if not m or m.group(1) not in recipes:
            continue
        avg = {x["k"]: x for x in r["report"]["modes"]["average"]}
        key = (m.group(1), "Sobol" if m.group(4) else "iid", m.group(3) or "1")
        rows.setdefault(key, {})[m.group(2)] = (
            r["brier6"], avg[6]["min_ade"], avg[6]["min_fde"], r["minade20"], r["minfde20"],
            r["scene_ade"], r["scene_fde"])

print("| recipe | draws | σ | brier-minFDE_6, seed " + " / ".join(seeds) + " | mean brier-minFDE_6 | "
      "mean K = 6 minADE / minFDE | mean K = 20 minADE / minFDE | mean scene ADE / FDE, best of 20 |")
print("|---|---|---:|---|---:|---|---|---|")
order = sorted(rows, key=lambda k: (k[1] != "iid", recipes.index(k[0]), -float(k[2])))
for key in order:
    per = [rows[key].get(s) for s in seeds]
    if any(v is None for v in per):
        continue
    mean = [sum(v[i] for v in per) / len(per) for i in range(7)]
    label = {"": "session 18 (best-k 20)", "k10_": "best-k 10", "k10_sp2_": "best-k 10, speed augmentation ×2",
             "k10_sp2c_": "best-k 10, speed augmentation ×2, café unscaled"}.get(key[0], key[0].rstrip("_"))
    print(f"| {label} | {key[1]} | {key[2]} | {' / '.join(f'{v[0]:.3f}' for v in per)} | "
          f"{mean[0]:.4f} | {mean[1]:.3f} / {mean[2]:.3f} | {mean[3]:.3f} / {mean[4]:.4f} | "
          f"{mean[5]:.3f} / {mean[6]:.3f} |")
