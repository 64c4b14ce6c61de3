"""The load-tester reports that scripts/ab-servers.sh runs leave: OUT_DIR/<label>-r<round>-<run>.json.
Imported by scripts/ab-table.py and scripts/plot-crowd.py."""
import glob
import json
import re


def reports(out_dir):
    """{(label, run): [report, ...]} over rounds, unreadable reports (a refused run) left out."""
    rows = {}
    for path in glob.glob(out_dir + "/*-r*-*.json"):
        m = re.match(r"(.+)-r(\d+)-(.+)\.json", path.split("/")[-1])
        if not m:
            continue
        try:
            report = json.load(open(path))
        except ValueError:
            continue
        rows.setdefault((m.group(1), m.group(3)), []).append(report)
    return rows
