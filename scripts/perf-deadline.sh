#!/usr/bin/env bash
# Deadlines under 2x overload (docs/performance.md, "Deadlines under overload"): the old and the
# new build side by side, alternating, each server with its own load tester (the bincode layout of
# a snapshot changed with options.deadline_ms, so the two builds do not talk to each other), on
# the same 2 cores. Open loop at 2x the old build's closed-loop saturation, N = 10, K = 20,
# per-attempt timeout $TIMEOUT_MS, no retries: a forecast that the server computed but that reached
# its client after the timeout is a forward spent on an expired request; it is counted as the
# server's forecasts minus the client's in-time ones.
# Usage: scripts/perf-deadline.sh OLD_BIN_DIR NEW_BIN_DIR [OUT_DIR] [ROUNDS]
#   (each dir holds neurosym-server and neurosym). Nothing is paused: say what else ran.
set -u
cd "$(dirname "$0")/.."
old=$1 new=$2 out=${3:-/tmp/neurosym-deadline} rounds=${4:-2}
TIMEOUT_MS=${TIMEOUT_MS:-100}
mkdir -p "$out"
export RAYON_NUM_THREADS=1
start() { # bin dir, name
  "$1/neurosym-server" -l tcp/127.0.0.1:7447 >"$out/server-$2.log" 2>&1 &
  srv=$!
  sleep 4
}
stop() { kill -TERM "$srv"; wait "$srv"; }
load() { "$1/neurosym" load --agents 10 --samples 20 --format json "${@:2}"; }
start "$old" sat
load "$old" --concurrency 32 --duration 8 --warmup 2 >"$out/old-sat.json"
stop
sat=$(python3 -c "import json; print(int(json.load(open('$out/old-sat.json'))['ok_per_s']))")
rate=$((sat * 2))
echo "old saturation $sat/s; offered $rate/s; timeout $TIMEOUT_MS ms"
for r in $(seq 1 "$rounds"); do
  for build in old new; do
    dir=$old; [ "$build" = new ] && dir=$new
    start "$dir" "$build-$r"
    load "$dir" --rate "$rate" --duration 10 --warmup 2 --timeout-ms "$TIMEOUT_MS" --retries 0 \
      >"$out/$build-$r.json"
    echo "$build-$r rss_kb $(grep VmRSS /proc/$srv/status | awk '{print $2}')"
    stop
  done
done
python3 - "$out" "$rounds" <<'PY'
import json, sys
out, rounds = sys.argv[1], int(sys.argv[2])
print("| run | sent | client forecasts in time | server forecasts | forwards on expired | share | deadline_exceeded | overloaded | timeouts | client p50 / p99 ms |")
print("|---|---:|---:|---:|---:|---:|---:|---:|---:|---|")
for r in range(1, rounds + 1):
    for build in ("old", "new"):
        j = json.load(open(f"{out}/{build}-{r}.json"))
        srv = j["server"]["requests"]
        late = srv["ok"] - j["ok"]
        share = late / srv["ok"] if srv["ok"] else 0.0
        e = j["errors"]
        lat = j["latency_us"]
        print(f"| {build}-{r} | {j['sent']} | {j['ok']} | {srv['ok']} | {late} | {share:.1%} | "
              f"{srv.get('deadline_exceeded', 0)} | {e.get('overloaded', 0)} | {e.get('timeout', 0)} | "
              f"{lat['p50'] / 1000:.1f} / {lat['p99'] / 1000:.1f} |")
PY
