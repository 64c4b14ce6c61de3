#!/usr/bin/env bash
# Service under load (docs/performance.md, "Service under load"): the server and the load tester on
# the same 2 cores; any neurosym-train training processes are paused (SIGSTOP) and resumed after.
# Usage: scripts/perf-service.sh [OUT_DIR]   (needs target/release/neurosym-server and neurosym)
set -u
cd "$(dirname "$0")/.."
out=${1:-/tmp/neurosym-perf}; mkdir -p $out
pids=$(pgrep -f " train (sgan|darnn) " | tr '\n' ' ')
echo "pausing trainers: $pids"; [ -n "$pids" ] && kill -STOP $pids
sleep 2
export RAYON_NUM_THREADS=1
run_server() { # name, env..., -- server args
  local name=$1; shift
  env "$@" target/release/neurosym-server -l tcp/127.0.0.1:7447 > $out/server-$name.log 2>&1 &
  srv=$!
  sleep 5
}
stop_server() { kill -TERM $srv; wait $srv; echo "server $1 rc $?"; }
rss() { grep VmRSS /proc/$srv/status | awk '{print $2}'; }
L="target/release/neurosym load --samples 20 --format json"

run_server fast NEUROSYM_INFERENCE=fast
for n in 1 5 10 20 50; do $L --agents $n --concurrency 1 --duration 6 --warmup 1 > $out/fast-idle-n$n.json 2>>$out/err.log; done
$L --agents 10 --concurrency 32 --duration 15 --warmup 2 > $out/fast-sat.json 2>>$out/err.log
sat=$(python3 -c "import json; print(int(json.load(open('$out/fast-sat.json'))['ok_per_s']))")
echo "saturation $sat"; echo "rss_before_open $(rss)"
for f in 50 80 200; do
  $L --agents 10 --rate $((sat * f / 100)) --duration 15 --warmup 2 > $out/fast-open$f.json 2>>$out/err.log
  echo "rss_after_open$f $(rss)"
done
stop_server fast
run_server fastb1 NEUROSYM_INFERENCE=fast NEUROSYM_MAX_BATCH=1
$L --agents 10 --concurrency 32 --duration 15 --warmup 2 > $out/fastb1-sat.json 2>>$out/err.log
stop_server fastb1
run_server candle NEUROSYM_INFERENCE=candle
$L --agents 10 --concurrency 1 --duration 6 --warmup 1 > $out/candle-idle-n10.json 2>>$out/err.log
$L --agents 10 --concurrency 32 --duration 15 --warmup 2 > $out/candle-sat.json 2>>$out/err.log
stop_server candle
[ -n "$pids" ] && kill -CONT $pids
echo "resumed trainers"
