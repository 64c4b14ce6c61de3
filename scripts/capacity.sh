#!/usr/bin/env bash
# The capacity plan's measurements (docs/operations.md, "Capacity plan"), all on loopback:
#
#   per core   one replica (--workers 1) pinned to core 0 with `taskset`, the load tester pinned
#              to core 1: closed-loop capacity (16 in flight, the default model, horizon 12) for
#              N = 1, 10, 20, 30, 100, 256 agents per scene and K = 1, 6, 20 samples; then, at
#              K = 20, the latency of an open loop at 50 % and at 80 % of that capacity
#   router     the same replica with the cheapest query (cv, N = 1, K = 1, 64 in flight) direct and
#              through a zenohd router pinned to core 1: what one router core relays
#   spreading  two replicas (one per core) and the Python package's Client (round-robin over the
#              replicas' own keys) against a plain zenoh Python client on the shared key, each
#              from 8 threads: forecasts per replica (scripts/spread_check.py)
#
# Training processes (`neurosym-train train sgan|darnn`) are paused (SIGSTOP) and resumed after.
# Writes JSON per run and report.md into OUT_DIR (default target/capacity).
# Needs: the release binaries (cargo build --release -p neurosym-server -p neurosym-client),
# zenohd 1.10.2 ($ZENOHD), taskset, jq, python3 with the neurosym package (pip install
# ./clients/python). CAP_SECONDS (default 6) is each run's measured time.
# Usage: scripts/capacity.sh [OUT_DIR]
set -euo pipefail
cd "$(dirname "$0")/.."
ROOT="$PWD"
OUT="${1:-target/capacity}"
BIN="${NEUROSYM_BIN:-${CARGO_TARGET_DIR:-$ROOT/target}/release}"
ZENOHD="${ZENOHD:-$(command -v zenohd || echo "$HOME/.cache/neurosym/zenohd-1.10.2-tcp-tls/bin/zenohd")}"
SECS="${CAP_SECONDS:-6}"
P1=18711 P2=18712 PR=18713
mkdir -p "$OUT"
for b in neurosym-server neurosym; do [ -x "$BIN/$b" ] || { echo "$BIN/$b missing" >&2; exit 2; }; done
[ -x "$ZENOHD" ] || { echo "zenohd not found (ZENOHD=...)" >&2; exit 2; }
python3 -c 'import neurosym' || { echo "pip install ./clients/python first" >&2; exit 2; }

declare -a STARTED=()
trainers=$(pgrep -f " train (sgan|darnn) " | tr '\n' ' ' || true)
cleanup() {
  set +e
  for pid in "${STARTED[@]}"; do kill -TERM "$pid" 2>/dev/null; wait "$pid" 2>/dev/null; done
  [ -n "$trainers" ] && kill -CONT $trainers
}
trap cleanup EXIT
[ -n "$trainers" ] && kill -STOP $trainers

# server CORE PORT [ARGS]: one replica, one worker, pinned to CORE, listening on PORT.
server() {
  local core=$1 port=$2; shift 2
  taskset -c "$core" "$BIN/neurosym-server" -l "tcp/127.0.0.1:$port" --no-multicast-scouting \
    --workers 1 "$@" >"$OUT/server-$port.log" 2>&1 &
  STARTED+=($!)
  sleep 4
}
stop_all() { for pid in "${STARTED[@]}"; do kill -TERM "$pid" 2>/dev/null; wait "$pid" 2>/dev/null || true; done; STARTED=(); }
load() { # load PORT OUTFILE ARGS...: the load tester on core 1
  local port=$1 out=$2; shift 2
  taskset -c 1 "$BIN/neurosym" load -e "tcp/127.0.0.1:$port" --duration "$SECS" --warmup 1 \
    --format json "$@" >"$OUT/$out.json" 2>>"$OUT/err.log"
}

# ---- per core ----
server 0 $P1
for n in 1 10 20 30 100 256; do
  for k in 1 6 20; do
    load $P1 "cap-n$n-k$k" --concurrency 16 --agents "$n" --samples "$k"
  done
  cap=$(jq '.ok_per_s' "$OUT/cap-n$n-k20.json")
  for pct in 50 80; do
    rate=$(awk -v c="$cap" -v p="$pct" 'BEGIN { r = c * p / 100; printf "%d", (r < 1 ? 1 : r) }')
    load $P1 "lat-n$n-p$pct" --rate "$rate" --agents "$n" --samples 20
  done
done
stop_all

# ---- router: the cheapest query, direct and through one router core ----
server 0 $P1
load $P1 router-direct --concurrency 64 --model cv --agents 1 --samples 1
taskset -c 1 "$ZENOHD" --no-multicast-scouting -l "tcp/127.0.0.1:$PR" -e "tcp/127.0.0.1:$P1" \
  >"$OUT/zenohd.log" 2>&1 &
STARTED+=($!)
sleep 3
load $PR router-relayed -m client --concurrency 64 --model cv --agents 1 --samples 1
stop_all

# ---- spreading: two replicas, the package's Client against a plain zenoh client ----
server 0 $P1
server 1 $P2 -e "tcp/127.0.0.1:$P1"
for mode in package plain; do
  python3 scripts/spread_check.py --mode "$mode" --seconds "$SECS" --threads 8 \
    -e "tcp/127.0.0.1:$P1" -e "tcp/127.0.0.1:$P2" >"$OUT/spread-$mode.json" 2>>"$OUT/err.log"
done
stop_all

python3 scripts/capacity_report.py "$OUT" | tee "$OUT/report.md"
