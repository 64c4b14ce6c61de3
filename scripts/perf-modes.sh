#!/usr/bin/env bash
# The cost of per-person modes through the server (docs/performance.md, "Crowds"): closed loop, 16
# in flight, N = 10 agents, the default model, for each server binary given in alternating rounds:
# joint samples only (K = 20) against modes K = 6 from M = 200 draws (the default) and M = 50.
# Training processes are paused (SIGSTOP) and resumed after.
# Usage: scripts/perf-modes.sh OUT_DIR ROUNDS LABEL=SERVER_BIN [LABEL=SERVER_BIN ...]
set -u
cd "$(dirname "$0")/.."
. scripts/ab-servers.sh
out=$1; rounds=$2; shift 2
L="target/release/neurosym load --format json --duration 5 --warmup 1 --agents ${AGENTS:-10} --concurrency 16"
runs() { # label round
  $L --samples 20 > "$out/$1-r$2-k20.json" 2>>"$out/err.log"
  $L --modes 6 > "$out/$1-r$2-modes6-m200.json" 2>>"$out/err.log"
  $L --modes 6 --draws 50 > "$out/$1-r$2-modes6-m50.json" 2>>"$out/err.log"
}
ab_servers "$out" "$rounds" runs "$@"
python3 - "$out" <<'P'
import json, glob, sys, re, statistics
rows = {}
for f in glob.glob(sys.argv[1] + '/*-r*-*.json'):
    m = re.match(r'(.+)-r(\d+)-(.+)\.json', f.split('/')[-1])
    try:
        d = json.load(open(f))
    except ValueError:
        continue
    rows.setdefault((m.group(1), m.group(3)), []).append(d.get('ok_per_s', 0))
print('| server | query | scenes/s (median of rounds) | of the same server\'s K = 20 |')
print('|---|---|---:|---:|')
for (label, q), v in sorted(rows.items()):
    base = statistics.median(rows.get((label, 'k20'), [0])) or 1
    ok = statistics.median(v)
    print(f'| {label} | {q} | {ok:,.0f} | {100 * ok / base:.0f} % |')
P
