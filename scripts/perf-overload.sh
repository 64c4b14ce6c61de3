#!/usr/bin/env bash
# Goodput under 2x overload (docs/performance.md, "Overload at the edge"): for each server binary,
# in alternating rounds, the closed-loop saturation rate (16 in flight, N = 10, K = 20, the
# default model), then an open loop at twice it; the load tester on the same 2 cores. Training
# processes are paused (SIGSTOP) and resumed after. No warm-up run: every query a process spent
# CPU on is counted.
#
# Each run also records the CPU time (user + system) the server and the load tester used, so
# the cost of a rejection can be set against the cost of a forecast on the server's own cores:
#   per forecast   c_f = server CPU at saturation / its forecasts
#   per rejection  c_r = (server CPU at 2x - c_f * forecasts at 2x) / `overloaded` replies at 2x
# and the goodput per second of server CPU, which does not depend on how the two processes
# shared the machine.
#
# OVERLOAD_PIN=1 gives each process a core of its own instead (the server pinned to CPU 0 with
# one worker, the load tester to CPU 1, with taskset): the server's cores then do not depend on
# how much the load tester needs, as when the clients run on other machines.
# Usage: scripts/perf-overload.sh OUT_DIR ROUNDS LABEL=SERVER_BIN [LABEL=SERVER_BIN ...]
set -u
cd "$(dirname "$0")/.."
. scripts/ab-servers.sh
out=$1; rounds=$2; shift 2
if [ "${OVERLOAD_PIN:-0}" = 1 ]; then
  export AB_SERVER_PREFIX="taskset -c 0"
  pin_load="taskset -c 1 "
  export AB_SERVER_ARGS="--workers 1"
fi
L="${pin_load:-}target/release/neurosym load --format json --agents 10 --samples 20 --duration 8 --warmup 0"

# CPU seconds (user + system) a live process has used so far.
cpu_of() { awk -v hz="$(getconf CLK_TCK)" '{ print ($14 + $15) / hz }' "/proc/$1/stat"; }

# One measured load run: run NAME LOAD_FLAGS...; the load tester's report in NAME.json, the
# CPU seconds of both processes in NAME.cpu (server, load tester).
run() {
  local name=$1 before after
  shift
  before=$(cpu_of "$AB_SERVER_PID")
  /usr/bin/time -f '%U %S' -o "$out/$name.time" $L "$@" > "$out/$name.json" 2>>"$out/err.log"
  after=$(cpu_of "$AB_SERVER_PID")
  awk -v b="$before" -v a="$after" '{ print a - b, $1 + $2 }' "$out/$name.time" > "$out/$name.cpu"
}

runs() { # label round
  local sat
  run "$1-r$2-sat" --concurrency 16
  sat=$(jq '.ok_per_s | floor' "$out/$1-r$2-sat.json")
  run "$1-r$2-2x" --rate $((sat * 2))
}
ab_servers "$out" "$rounds" runs "$@"
python3 scripts/overload_report.py "$out"
