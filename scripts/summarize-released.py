#!/usr/bin/env python3
"""Turns the JSON lines of scripts/released-table.sh into the Markdown table of docs/results.md.

The PyTorch and MODEL_ZOO columns are the published numbers of
the staged reference notes on SGAN's released models (SGAN's own evaluate(), 3 seeds; see data/README.md) and SGAN's MODEL_ZOO.md.
Usage: python3 scripts/summarize-released.py released.jsonl
"""
import collections
import json
import statistics as st
import sys

PUBLISHED = {  # (variant, scene, pred): (PyTorch ADE, PyTorch FDE, MODEL_ZOO)
    ("sgan-20v-20", "eth", 8): ("0.581", "1.137", "0.58/1.13"), ("sgan-20v-20", "eth", 12): ("0.704", "1.285", "0.71/1.29"),
    ("sgan-20v-20", "hotel", 8): ("0.361", "0.714", "0.36/0.71"), ("sgan-20v-20", "hotel", 12): ("0.478", "1.014", "0.48/1.02"),
    ("sgan-20v-20", "univ", 8): ("0.334", "0.696", "0.33/0.70"), ("sgan-20v-20", "univ", 12): ("0.557", "1.181", "0.56/1.18"),
    ("sgan-20v-20", "zara1", 8): ("0.209", "0.415", "0.21/0.42"), ("sgan-20v-20", "zara1", 12): ("0.337", "0.684", "0.34/0.69"),
    ("sgan-20v-20", "zara2", 8): ("0.207", "0.425", "0.21/0.42"), ("sgan-20v-20", "zara2", 12): ("0.307", "0.643", "0.31/0.64"),
    ("sgan-20vp-20", "eth", 8): ("0.572", "1.144", "0.57/1.14"), ("sgan-20vp-20", "eth", 12): ("0.770", "1.405", "0.77/1.39"),
    ("sgan-20vp-20", "hotel", 8): ("0.378", "0.723", "0.38/0.73"), ("sgan-20vp-20", "hotel", 12): ("0.435", "0.879", "0.43/0.88"),
    ("sgan-20vp-20", "univ", 8): ("0.421", "0.798", "0.42/0.79"), ("sgan-20vp-20", "univ", 12): ("0.746", "1.499", "0.75/1.50"),
    ("sgan-20vp-20", "zara1", 8): ("0.223", "0.431", "0.22/0.43"), ("sgan-20vp-20", "zara1", 12): ("0.349", "0.700", "0.34/0.68"),
    ("sgan-20vp-20", "zara2", 8): ("0.241", "0.479", "0.24/0.48"), ("sgan-20vp-20", "zara2", 12): ("0.356", "0.721", "0.36/0.73"),
}

rows = [json.loads(line) for line in open(sys.argv[1]) if line.strip()]
groups = collections.defaultdict(list)
for r in rows:
    groups[(r["variant"], r["scene"], r["pred"])].append(r)
for variant in ["sgan-20v-20", "sgan-20vp-20"]:
    print(f"\n**{variant.upper()}** (ours: mean ± sample std over seeds 0, 1, 2)\n")
    print("| scene | pred | windows | agents | ADE ours | FDE ours | ADE / FDE PyTorch (3 seeds) | MODEL_ZOO |")
    print("|---|---|---|---|---|---|---|---|")
    for pred in [8, 12]:
        avg_a, avg_f = [], []
        for scene in ["eth", "hotel", "univ", "zara1", "zara2"]:
            rs = groups[(variant, scene, pred)]
            a = [r["ade"] for r in rs]
            f = [r["fde"] for r in rs]
            avg_a.append(st.mean(a))
            avg_f.append(st.mean(f))
            p = PUBLISHED[(variant, scene, pred)]
            print(f"| {scene} | {pred} | {rs[0]['n_windows']} | {rs[0]['n_agents']} | {st.mean(a):.3f} ± {st.stdev(a):.3f} "
                  f"| {st.mean(f):.3f} ± {st.stdev(f):.3f} | {p[0]} / {p[1]} | {p[2]} |")
        print(f"| **AVG** | {pred} | | | **{st.mean(avg_a):.3f}** | **{st.mean(avg_f):.3f}** | | |")
