#!/usr/bin/env python3
"""The soak's resource series as a picture (docs/img/soak.png): RSS, open fds, threads, zenoh
sessions and the streams held, one panel each, one line per process (the router and the two
replicas), against the minutes of load, from the CSV scripts/soak.sh wrote (SOAK_DIR/soak.csv).
The warm-up (soak.sh's: 10 % of the run or its first four swaps, unless --warmup says) is
shaded; the model swaps (swaps.csv next to the CSV) are dotted lines; the sample taken after the
load, once the clients had gone and the streams idled out, is drawn as a marker at its own time. Needs matplotlib
(`python3 -m pip install --user matplotlib`).

Usage: scripts/plot-soak.py SOAK_DIR/soak.csv PNG [--warmup SECONDS] [--title TEXT]
"""
import argparse
import csv
import os

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

PANELS = [
    ("rss_kib", "RSS (MiB)", lambda v: v / 1024),
    ("fds", "open fds", None),
    ("threads", "threads", None),
    ("sessions", "zenoh sessions", None),
    ("streams", "streams held", None),
]
PROCS = [("router", "zenohd router"), ("s1", "replica 1"), ("s2", "replica 2")]


def load(path):
    """{proc: {"load": [(t, row)], "idle": [(t, row)]}} from the soak CSV."""
    series = {}
    with open(path, newline="") as f:
        for row in csv.DictReader(f):
            phase = series.setdefault(row["proc"], {}).setdefault(row["phase"], [])
            phase.append((int(row["t_s"]), row))
    return series


def swaps(csv_path):
    path = os.path.join(os.path.dirname(csv_path), "swaps.csv")
    if not os.path.exists(path):
        return []
    with open(path, newline="") as f:
        return [int(r["t_s"]) for r in csv.DictReader(f)]


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("csv")
    p.add_argument("png")
    p.add_argument("--warmup", type=float,
                   help="warm-up seconds (default: soak.sh's, 10 %% of the run or four swaps)")
    p.add_argument("--title", default="soak: zenohd + 2 replicas on loopback, 50 % of capacity open loop")
    args = p.parse_args()
    series = load(args.csv)
    t_end = max(t for phases in series.values() for t, _ in phases.get("load", []))
    swap_ts = swaps(args.csv)
    # scripts/soak.sh's default: 10 % of the run or its first four swaps, whichever is longer
    fourth = swap_ts[3] if len(swap_ts) >= 4 else 0
    warmup = args.warmup if args.warmup is not None else max(t_end / 10, fourth)
    fig, axes = plt.subplots(len(PANELS), 1, figsize=(9, 2.1 * len(PANELS)), sharex=True)
    for ax, (col, label, scale) in zip(axes, PANELS):
        for proc, name in PROCS:
            for phase, style in (("load", dict(marker=".", linestyle="-")), ("idle", dict(marker="x", linestyle=""))):
                pts = [(t / 60, float(r[col])) for t, r in series.get(proc, {}).get(phase, []) if r[col] != ""]
                if not pts:
                    continue
                xs, ys = zip(*pts)
                if scale:
                    ys = [scale(y) for y in ys]
                color = {"router": "C0", "s1": "C1", "s2": "C2"}[proc]
                # replica 1 wider, underneath: where the replicas' lines coincide both still show
                width = 3.5 if proc == "s1" else 1.5
                ax.plot(xs, ys, color=color, lw=width, label=name if phase == "load" else None, **style)
        ax.axvspan(0, warmup / 60, color="grey", alpha=0.15, lw=0)
        for t in swap_ts:
            ax.axvline(t / 60, color="grey", linestyle=":", lw=0.8)
        ax.set_ylabel(label)
        ax.grid(True, alpha=0.3)
        lo, hi = ax.get_ylim()
        if hi - lo < 4 and col != "rss_kib":
            mid = (hi + lo) / 2
            ax.set_ylim(max(0, mid - 2.5), mid + 2.5)
    axes[0].set_ylim(bottom=0)
    axes[0].legend(fontsize=8, loc="lower right", ncol=3)
    axes[-1].set_xlabel("minutes of load (shaded: warm-up; dotted: model swaps; x: after the load)")
    fig.suptitle(args.title, fontsize=10)
    fig.tight_layout()
    fig.savefig(args.png, dpi=100)


if __name__ == "__main__":
    main()
