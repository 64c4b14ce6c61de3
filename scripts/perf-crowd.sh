#!/usr/bin/env bash
# The crowd curve through the server (docs/performance.md, "Crowds"): for each server binary given,
# in alternating rounds, one replica on loopback and the load tester on the same 2 cores; single
# queries on an idle server (concurrency 1) for N = 1, 10, 30, 100, 256, 512 agents, and closed
# loops at N = 10 (16 in flight) and N = 100 (8 in flight); the default model, K = 20, horizon 12.
# Training processes are paused (SIGSTOP) and resumed after. An old server's `max_agents` may stop
# at 256: its N = 512 rows then read `bad_request`.
# Usage: scripts/perf-crowd.sh OUT_DIR ROUNDS LABEL=SERVER_BIN [LABEL=SERVER_BIN ...]
set -u
cd "$(dirname "$0")/.."
. scripts/ab-servers.sh
out=$1; rounds=$2; shift 2
L="target/release/neurosym load --format json --duration 5 --warmup 1 --samples 20"
runs() { # label round
  local n
  for n in 1 10 30 100 256 512; do
    $L --agents $n --concurrency 1 > "$out/$1-r$2-idle-n$n.json" 2>>"$out/err.log"
  done
  $L --agents 10 --concurrency 16 > "$out/$1-r$2-sat-n10.json" 2>>"$out/err.log"
  $L --agents 100 --concurrency 8 > "$out/$1-r$2-sat-n100.json" 2>>"$out/err.log"
}
ab_servers "$out" "$rounds" runs "$@"
scripts/ab-table.py crowd "$out"
