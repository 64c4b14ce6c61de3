#!/usr/bin/env bash
# The 50%-of-saturation tail (docs/performance.md, "The p99 target at 50 % load"): the server and
# the load tester on the same 2 cores, open loop at RATE (default 851/s = 50 % of the measured
# 1,702/s saturation), N = 10, K = 20, 10 s after a 2 s warm-up, per variant. Training processes
# (neurosym-train ... train) are paused with SIGSTOP for the run and resumed after.
# Prints, per variant: client latency from the intended send time, the load tester's own send
# lag, the server's own arrival-to-reply latency, queue and forward quantiles (since its start),
# CPU of each process and context switches per query on the whole machine.
# Usage: scripts/perf-tail.sh [ROUNDS]   (cargo build --release -p neurosym-server -p neurosym-client)
set -u
cd "$(dirname "$0")/.."
rounds=${1:-3}
rate=${RATE:-851}
out=$(mktemp -d /tmp/neurosym-tail.XXXXXX)
pids=$(pgrep -f " train (sgan|darnn) " | tr '\n' ' ')
echo "pausing trainers: ${pids:-none}"
[ -n "$pids" ] && kill -STOP $pids
trap '[ -n "$pids" ] && kill -CONT $pids; echo "resumed trainers"' EXIT
sleep 1
export RAYON_NUM_THREADS=1
ticks() { awk '{print $14+$15}' "/proc/$1/stat"; }
variant() { # name server-args...
  local name=$1; shift
  target/release/neurosym-server -l tcp/127.0.0.1:7447 "$@" >"$out/server-$name.log" 2>&1 &
  local srv=$!
  sleep 3
  local x0 s0; x0=$(awk '/^ctxt/{print $2}' /proc/stat); s0=$(ticks $srv)
  target/release/neurosym load --samples 20 --format json --agents 10 --rate "$rate" \
    --duration 10 --warmup 2 >"$out/$name.json" 2>>"$out/err.log" &
  local cl=$!
  sleep 0.5
  local c0 t0 c1 s1 t1; c0=$(ticks $cl); t0=$(date +%s.%N)
  sleep 9
  c1=$(ticks $cl); s1=$(ticks $srv); t1=$(date +%s.%N)
  wait $cl
  local x1; x1=$(awk '/^ctxt/{print $2}' /proc/stat)
  kill -TERM $srv; wait $srv
  python3 - "$out/$name.json" "$name" "$(echo "($c1-$c0)/100/($t1-$t0)" | bc -l)" \
    "$(echo "($s1-$s0)/100/($t1-$t0+0.5)" | bc -l)" "$(( (x1 - x0) / (rate * 12) ))" <<'PY'
import json, sys
r = json.load(open(sys.argv[1])); name = sys.argv[2]
l, lag = r["latency_us"], r.get("send_lag_us") or {}
s = r["server"]["replicas"][0]
ms = lambda d, k: d.get(k, 0) / 1e3
print(f"| {name} | {r['ok_per_s']:.0f} | {ms(l,'p50'):.2f} | {ms(l,'p90'):.1f} | **{ms(l,'p99'):.1f}** | "
      f"{ms(lag,'p99'):.1f} | {ms(s['latency_us_since_start'],'p50'):.2f} / {ms(s['latency_us_since_start'],'p99'):.1f} | "
      f"{ms(s['queue_us_since_start'],'p99'):.1f} | {ms(s['inference_us_since_start'],'p99'):.1f} | "
      f"{float(sys.argv[3]):.2f} / {float(sys.argv[4]):.2f} | {sys.argv[5]} | {sum(v for v in r['errors'].values()) or '-'} |")
PY
}
echo "| run | ok/s | p50 ms | p90 ms | p99 ms | send lag p99 ms | server latency p50 / p99 ms | server queue p99 ms | forward p99 ms | CPU cores client / server | ctxt per query | errors |"
echo "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|"
for i in $(seq "$rounds"); do
  variant "unpinned-$i"
  variant "pinned-$i" --pin-workers true
done
echo "raw reports: $out"
