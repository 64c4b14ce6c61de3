"""The table of scripts/perf-overload.sh: per server and round, saturation and 2x overload
forecasts/s, the `overloaded` replies, goodput / saturation (wall clock, both processes on the
same cores), the CPU seconds of the server and of the load tester, the server's CPU per forecast
(at saturation) and per rejection (at 2x, after the forecasts' share), and goodput per second of
server CPU at 2x against saturation.
Usage: python3 scripts/overload_report.py OUT_DIR"""
import glob
import json
import os
import re
import sys


def load(out, name):
    """(report, (server CPU s, load tester CPU s)) of one run."""
    report = json.load(open(os.path.join(out, name + ".json")))
    server, tester = (float(x) for x in open(os.path.join(out, name + ".cpu")).read().split())
    return report, server, tester


def row(out, label, rnd):
    """The table row of one server and round."""
    sat, s_srv, s_ld = load(out, f"{label}-r{rnd}-sat")
    ovl, o_srv, o_ld = load(out, f"{label}-r{rnd}-2x")
    rejected = ovl["errors"].get("overloaded", 0)
    per_forecast = s_srv / sat["ok"]
    per_reject = (o_srv - per_forecast * ovl["ok"]) / rejected if rejected else float("nan")
    per_cpu = (ovl["ok"] / o_srv) / (sat["ok"] / s_srv)
    return (
        f"| {label} | {rnd} | {sat['ok_per_s']:,.0f} | {ovl['ok_per_s']:,.0f} | {rejected:,} "
        f"| {ovl['ok_per_s'] / sat['ok_per_s']:.0%} | {s_srv:.1f} / {s_ld:.1f} "
        f"| {o_srv:.1f} / {o_ld:.1f} | {per_forecast * 1e6:,.0f} | {per_reject * 1e6:,.0f} "
        f"| {per_cpu:.0%} |"
    )


def main(out):
    runs = sorted(
        {re.match(r"(.+)-r(\d+)-sat\.json", os.path.basename(p)).groups()
         for p in glob.glob(os.path.join(out, "*-r*-sat.json"))},
        key=lambda lr: (int(lr[1]), lr[0]),
    )
    print("| server | round | saturation, forecasts/s | 2× overload, forecasts/s "
          "| `overloaded` replies | goodput / saturation "
          "| CPU s at saturation, server / load tester | CPU s at 2×, server / load tester "
          "| server µs per forecast | server µs per rejection "
          "| goodput per server CPU s, 2× / saturation |")
    print("|---|---:|---:|---:|---:|---:|---|---|---:|---:|---:|")
    for label, rnd in runs:
        print(row(out, label, rnd))


if __name__ == "__main__":
    main(sys.argv[1])
