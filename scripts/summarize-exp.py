#!/usr/bin/env python3
"""Turns the JSON lines of scripts/exp-table.sh into the fair-comparison tables of docs/results.md.

Learned models: mean ± sample std over training seeds (evaluation seed 0 for all); the count of
seeds is printed with every cell, so partial results are visible as such. The reference columns are
SGAN-20VP-20's released generators through our evaluator (docs/results.md, mean of evaluation seeds
0-2) and the NeuroSyM paper's Table I (shared/spec/anchors.md §3.1; trained with a different budget
and batch size, so not a like-for-like column).
Usage: python3 scripts/summarize-exp.py exp.jsonl
"""
import collections
import json
import statistics as st
import sys

SCENES = ["eth", "hotel", "univ", "zara1", "zara2"]
ARCHS = [("sgan", "SGAN"), ("neurosym-sgan", "NeuroSyM-SGAN"), ("neurosym-sgan-const", "const-alpha")]
RELEASED = {  # SGAN-20VP-20 released, our evaluator (docs/results.md)
    12: {"eth": (0.764, 1.393), "hotel": (0.434, 0.879), "univ": (0.746, 1.498), "zara1": (0.345, 0.694), "zara2": (0.356, 0.720)},
    8: {"eth": (0.567, 1.136), "hotel": (0.377, 0.723), "univ": (0.420, 0.797), "zara1": (0.224, 0.433), "zara2": (0.241, 0.478)},
}
PAPER = {  # NeuroSyM paper Table I (anchors.md §3.1)
    12: {"eth": (0.73, 1.44), "hotel": (0.50, 0.99), "univ": (0.62, 1.31), "zara1": (0.34, 0.70), "zara2": (0.30, 0.61)},
    8: {"eth": (0.63, 1.25), "hotel": (0.35, 0.67), "univ": (0.36, 0.74), "zara1": (0.21, 0.41), "zara2": (0.20, 0.40)},
}

rows = [json.loads(line) for line in open(sys.argv[1]) if line.strip()]
by = collections.defaultdict(list)
for r in rows:
    by[(r["arch"], r["scene"], r["pred"])].append(r)


def cell(rs, a, b):
    if not rs:
        return "—"
    xs, ys = [r[a] for r in rs], [r[b] for r in rs]
    if len(rs) == 1:
        return f"{xs[0]:.3f} / {ys[0]:.3f} (1)"
    return f"{st.mean(xs):.3f} ± {st.stdev(xs):.3f} / {st.mean(ys):.3f} ± {st.stdev(ys):.3f} ({len(rs)})"


for pred in [12, 8]:
    if not any(k[2] == pred and k[0] not in ("cv", "cv-s") for k in by):
        continue
    for metric, (a, b) in [("ADE / FDE", ("ade", "fde")), ("DE-STD / FDE-STD", ("de_std", "fde_std"))]:
        print(f"\n**pred {pred}, {metric}** (m; learned models: mean ± std over training seeds, seed count in brackets)\n")
        head = [name for _, name in ARCHS] + ["CV", "CV-S (K = 20)"]
        if metric == "ADE / FDE":
            head += ["SGAN-20VP-20 released", "paper Table I"]
        print("| scene | " + " | ".join(head) + " |")
        print("|---|" + "---|" * len(head))
        avg = collections.defaultdict(list)
        for scene in SCENES:
            cells = []
            for arch, _ in ARCHS + [("cv", ""), ("cv-s", "")]:
                rs = by[(arch, scene, pred)]
                cells.append(cell(rs, a, b))
                if rs:
                    avg[arch].append((st.mean(r[a] for r in rs), st.mean(r[b] for r in rs)))
            if metric == "ADE / FDE":
                cells += ["%.3f / %.3f" % RELEASED[pred][scene], "%.2f / %.2f" % PAPER[pred][scene]]
            print(f"| {scene} | " + " | ".join(cells) + " |")
        cells = []
        for arch, _ in ARCHS + [("cv", ""), ("cv-s", "")]:
            v = avg[arch]
            cells.append(f"**{st.mean(x for x, _ in v):.3f} / {st.mean(y for _, y in v):.3f}**" if len(v) == 5 else "—")
        if metric == "ADE / FDE":
            cells += ["%.3f / %.3f" % tuple(st.mean(RELEASED[pred][s][i] for s in SCENES) for i in (0, 1)),
                      "%.2f / %.2f" % tuple(st.mean(PAPER[pred][s][i] for s in SCENES) for i in (0, 1))]
        print("| **AVG** | " + " | ".join(cells) + " |")

# Paired differences (same scene, pred and training seed): each variant against SGAN, and
# NeuroSyM-SGAN against constant alpha (the QTC weighting alone: same network, same pooling input).
print("\n**Paired differences** (same scene, pred and training seed; negative = the first model better)\n")
print("| pred | pair | pairs | mean ΔADE | std ΔADE | mean ΔFDE | std ΔFDE | first lower (ADE) |")
print("|---|---|---|---|---|---|---|---|")
NAMES = dict(ARCHS)
PAIRS = [("neurosym-sgan", "sgan"), ("neurosym-sgan-const", "sgan"), ("neurosym-sgan", "neurosym-sgan-const")]
for pred in [12, 8]:
    for arch, baseline in PAIRS:
        d_a, d_f = [], []
        for scene in SCENES:
            base = {r["seed"]: r for r in by[(baseline, scene, pred)]}
            for r in by[(arch, scene, pred)]:
                if r["seed"] in base:
                    d_a.append(r["ade"] - base[r["seed"]]["ade"])
                    d_f.append(r["fde"] - base[r["seed"]]["fde"])
        if d_a:
            sd = lambda v: f"{st.stdev(v):.3f}" if len(v) > 1 else "—"
            lower = sum(1 for d in d_a if d < 0)
            print(f"| {pred} | {NAMES[arch]} − {NAMES[baseline]} | {len(d_a)} | {st.mean(d_a):+.3f} | {sd(d_a)} "
                  f"| {st.mean(d_f):+.3f} | {sd(d_f)} | {lower} of {len(d_a)} |")
