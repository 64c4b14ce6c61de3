#!/usr/bin/env bash
# Load test in containers beside the same test as bare processes (docs/performance.md, "In
# containers"): the server on one CPU, the load tester on the other, in both layouts:
#
#   bare        taskset -c SERVER_CPU neurosym-server / taskset -c CLIENT_CPU neurosym load,
#               over loopback
#   container   the neurosym-server image with --cpuset-cpus SERVER_CPU, the load tester in the
#               same image (its `neurosym` CLI) with --cpuset-cpus CLIENT_CPU, on a docker
#               network of its own (10.93.x.0/24)
#
# Both: one worker, the checkout's models/ (NeuroSyM-SGAN `default`), the server in peer mode
# listening on TCP (deploy/zenoh-peer.json5, no scouting), the tester in client mode
# (deploy/zenoh-client.json5) connected to it; N = 10 agents, K = 20, H = 12 steps, bincode. Each
# round measures the layout's capacity (closed loop, LOAD_CONCURRENCY requesters) and then its
# latency at 50 % of that capacity (open loop); the layouts alternate, LOAD_ROUNDS rounds each,
# so that the machine's other work falls on both alike. Printed: one row per run, the medians per
# layout, the busy share of each CPU during each run (what else ran shows there), the load
# average and the busiest processes before and after. Nothing it measures is hard-coded.
#
#   tests/containers/load.sh [OUT_DIR]     # report in OUT_DIR/report.md (default: a temp folder)
#
# Environment: LOAD_ROUNDS (3), LOAD_DURATION (15 s per run, after a 2 s warm-up),
# LOAD_CONCURRENCY (32, as docs/performance.md's saturation row), LOAD_SERVER_CPU (0),
# LOAD_CLIENT_CPU (1), NEUROSYM_BIN (default $CARGO_TARGET_DIR/release or target/release: needs
# neurosym-server, neurosym and neurosym-bundle, after `cargo build --release -p neurosym-server
# -p neurosym-client -p neurosym-bundle`), DOCKER_HOST (docker's own: another daemon than the
# default). Needs root, docker (installed and started as in tests/containers/run.sh, and stopped
# after if this script started it), jq, taskset. Exit 0: measured; 2: a setup error; 0 with
# SKIPPED where no container engine can run.
set -euo pipefail

ROOT="$(cd "$(dirname "$0")/../.." && pwd)"
BIN="${NEUROSYM_BIN:-${CARGO_TARGET_DIR:-$ROOT/target}/release}"
ROUNDS="${LOAD_ROUNDS:-3}"
DURATION="${LOAD_DURATION:-15}"
CONCURRENCY="${LOAD_CONCURRENCY:-32}"
SERVER_CPU="${LOAD_SERVER_CPU:-0}"
CLIENT_CPU="${LOAD_CLIENT_CPU:-1}"
TAG="load"
NAME="nsym-load-$$"
NET3="$(($$ % 200 + 20))"
SUBNET="10.93.$NET3.0/24"
SERVER_IP="10.93.$NET3.2"
BARE_PORT="$((17000 + $$ % 1000))"
WORKLOAD=(--agents 10 --samples 20 --horizon 12 --codec bincode --warmup 2 --duration "$DURATION"
  --timeout-ms 5000 --format json)
SERVER_ENV=(NEUROSYM_WORKERS=1 RUST_LOG=warn)
ZENOH_SERVER=(--no-multicast-scouting)

LOG_TAG=load
# shellcheck source=../script-lib.sh
. "$ROOT/tests/script-lib.sh"

command -v jq >/dev/null || die "jq missing"
command -v taskset >/dev/null || die "taskset missing (util-linux)"
for b in neurosym-server neurosym neurosym-bundle; do [ -x "$BIN/$b" ] || die "$BIN/$b missing (cargo build --release)"; done
for c in "$SERVER_CPU" "$CLIENT_CPU"; do grep -q "^cpu$c " /proc/stat || die "no CPU $c here"; done
[ "$SERVER_CPU" != "$CLIENT_CPU" ] || die "the server and the load tester need different CPUs"

# shellcheck source=tests/containers/engine.sh
. "$ROOT/tests/containers/engine.sh"
# dockerd's default bridge (if it starts one) on 10.94.0.0/24, unused here.
engine_start 10.94.0.1/24 nsym-load

OUT="${1:-$(mktemp -d /tmp/nsym-load.XXXXXX)}"
mkdir -p "$OUT"
BARE_PID=""
cleanup() {
  set +e
  [ -z "$BARE_PID" ] || { kill -TERM "$BARE_PID" 2>/dev/null; wait "$BARE_PID" 2>/dev/null; }
  docker rm -f "$NAME-server" >/dev/null 2>&1
  docker network rm "$NAME" >/dev/null 2>&1
  engine_stop
}
trap cleanup EXIT
trap 'exit 2' INT TERM

log "building the server image"
TAG="$TAG" NEUROSYM_BIN="$BIN" IMAGES=neurosym-server "$ROOT/deploy/docker/build.sh" >"$OUT/images.txt" 2>&1 ||
  { cat "$OUT/images.txt" >&2; die "building the image failed"; }
# The bridge named after the subnet (nsymld<x>), so that a host's firewall can tell it apart.
docker network create --subnet "$SUBNET" -o com.docker.network.bridge.name="nsymld$NET3" "$NAME" >/dev/null

# cpu_ticks CPU: busy and total jiffies of one CPU so far (/proc/stat; iowait counts as idle).
cpu_ticks() {
  awk -v c="cpu$1" '$1 == c { busy = $2 + $3 + $4 + $7 + $8 + $9; print busy, busy + $5 + $6 }' /proc/stat
}
# busy_share BEFORE AFTER: the busy percentage between two cpu_ticks readings.
busy_share() {
  awk -v a="$1" -v b="$2" 'BEGIN { split(a, x, " "); split(b, y, " ");
    t = y[2] - x[2]; printf "%d", (t > 0 ? 100 * (y[1] - x[1]) / t : 0) }'
}
# proc_cpu PID: the process's CPU time so far, in clock ticks (utime + stime, /proc/PID/stat).
proc_cpu() { awk '{ sub(/^.*\) /, ""); print $12 + $13 }' "/proc/$1/stat"; }
busiest() { ps -eo pid,ni,pcpu,etime,args --sort=-pcpu | head -7 | cut -c1-110; }

# ---- the two layouts: start a server, run the load tester against it, stop the server ----
start_bare() {
  # The image's settings: its server.toml is deploy/server.example.toml.
  env "${SERVER_ENV[@]}" NEUROSYM_SERVE_CONFIG="$ROOT/deploy/server.example.toml" \
    NEUROSYM_MODELS_DIR="$ROOT/models" taskset -c "$SERVER_CPU" \
    "$BIN/neurosym-server" -c "$ROOT/deploy/zenoh-peer.json5" -l "tcp/127.0.0.1:$BARE_PORT" \
    "${ZENOH_SERVER[@]}" >>"$OUT/server-bare.log" 2>&1 &
  BARE_PID=$!
  SERVER_PID="$BARE_PID"
  ADDR="127.0.0.1:$BARE_PORT"
}
stop_bare() { kill -TERM "$BARE_PID"; wait "$BARE_PID" || log "bare server exit $?"; BARE_PID=""; }
load_bare() {
  taskset -c "$CLIENT_CPU" "$BIN/neurosym" load -c "$ROOT/deploy/zenoh-client.json5" -e "tcp/$ADDR" "$@"
}
start_container() {
  local e envs=()
  for e in "${SERVER_ENV[@]}"; do envs+=(-e "$e"); done
  docker run -d --name "$NAME-server" --network "$NAME" --ip "$SERVER_IP" \
    --cpuset-cpus "$SERVER_CPU" --read-only --cap-drop ALL -v "$ROOT/models:/models:ro" "${envs[@]}" \
    "neurosym-server:$TAG" -c /etc/neurosym/zenoh-peer.json5 -l tcp/0.0.0.0:7447 \
    "${ZENOH_SERVER[@]}" >/dev/null
  # The server is the container's first process (the image's exec-form ENTRYPOINT).
  SERVER_PID="$(docker inspect -f '{{.State.Pid}}' "$NAME-server")"
  ADDR="$SERVER_IP:7447"
}
stop_container() {
  docker stop -t 10 "$NAME-server" >/dev/null
  docker logs "$NAME-server" >>"$OUT/server-container.log" 2>&1
  docker rm "$NAME-server" >/dev/null
}
load_container() {
  docker run --rm --network "$NAME" --cpuset-cpus "$CLIENT_CPU" --read-only --cap-drop ALL \
    --entrypoint /usr/local/bin/neurosym "neurosym-server:$TAG" \
    load -c /etc/neurosym/zenoh-client.json5 -e "tcp/$ADDR" "$@"
}
ready() { "$BIN/neurosym" health -c "$ROOT/deploy/zenoh-client.json5" -e "tcp/$ADDR" --timeout-ms 1000 >/dev/null 2>&1; }
wait_ready() {
  local deadline=$((SECONDS + 60))
  until ready; do [ "$SECONDS" -lt "$deadline" ] || die "the $1 server did not come up"; sleep 0.5; done
}

# measure LAYOUT FILE ARGS...: one load run, its report in FILE; in FILE.cpu the busy share of
# both CPUs during it ("server-CPU% / tester-CPU%") and in FILE.srv the server process's CPU
# time during it (seconds; warm-up and the tester's start included).
measure() {
  local layout="$1" file="$2" s0 c0 p0 hz; shift 2
  hz="$(getconf CLK_TCK)"
  s0="$(cpu_ticks "$SERVER_CPU")" c0="$(cpu_ticks "$CLIENT_CPU")" p0="$(proc_cpu "$SERVER_PID")"
  "load_$layout" "${WORKLOAD[@]}" "$@" >"$file" 2>"$file.log" || die "load run $file failed: $(tail -2 "$file.log")"
  echo "$(busy_share "$s0" "$(cpu_ticks "$SERVER_CPU")") / $(busy_share "$c0" "$(cpu_ticks "$CLIENT_CPU")")" >"$file.cpu"
  awk -v a="$p0" -v b="$(proc_cpu "$SERVER_PID")" -v hz="$hz" 'BEGIN { printf "%.2f", (b - a) / hz }' >"$file.srv"
}

# round LAYOUT I: capacity, then 50 % of it, on a fresh server.
round() {
  local layout="$1" i="$2" cap rate sat="$OUT/$1-$2-closed.json" half="$OUT/$1-$2-half.json"
  "start_$layout"
  wait_ready "$layout"
  measure "$layout" "$sat" --concurrency "$CONCURRENCY"
  cap="$(jq .ok_per_s "$sat")"
  rate="$(awk -v c="$cap" 'BEGIN { printf "%d", c / 2 }')"
  measure "$layout" "$half" --rate "$rate"
  "stop_$layout"
  ROWS+=("$(jq -r --arg l "$layout" --arg i "$i" --arg cs "$(cat "$sat.cpu")" --arg ch "$(cat "$half.cpu")" \
    --argjson ps "$(cat "$sat.srv")" --argjson ph "$(cat "$half.srv")" --argjson w "$((DURATION + 2))" \
    --slurpfile s "$sat" '
    def ms: . / 1000 | . * 100 | round / 100;
    def errs: [.errors | to_entries[] | "\(.key) \(.value)"] | join(", ") | if . == "" then "-" else . end;
    "| \($l) | \($i) | \($s[0].ok_per_s | round) | \($s[0].latency_us.p50 | ms) | \($cs) | \($ps / $w | . * 100 | round / 100) | \($s[0].ok_per_s * $w / $ps | round) | \(.run.rate | round) | \(.ok_per_s | round) | \(.latency_us.p50 | ms) | \(.latency_us.p99 | ms) | \(.send_lag_us.p99 // 0 | ms) | \($ch) | \($ph / $w | . * 100 | round / 100) | \($s[0] | errs); \(errs) |"' "$half")")
  log "$layout round $i: capacity $cap/s; at $rate/s p50 $(jq .latency_us.p50 "$half") us, p99 $(jq .latency_us.p99 "$half") us"
}

{ echo "before:"; uptime; busiest; } >"$OUT/machine-before.txt"
log "rounds: $ROUNDS x (bare, container), ${DURATION} s each run; server on CPU $SERVER_CPU, load tester on CPU $CLIENT_CPU"
for i in $(seq 1 "$ROUNDS"); do
  round bare "$i"
  round container "$i"
done
{ echo "after:"; uptime; busiest; } >"$OUT/machine-after.txt"

# median LAYOUT EXPR: the median over the layout's rounds of a jq expression on $s (closed), $h
# (half) and $c (the server's CPU seconds in the closed run).
median() {
  local f
  for f in "$OUT/$1"-*-half.json; do
    jq -n --slurpfile s "${f%-half.json}-closed.json" --slurpfile h "$f" \
      --argjson c "$(cat "${f%-half.json}-closed.json.srv")" "\$s[0] as \$s | \$h[0] as \$h | $2"
  done | sort -n | awk '{ v[NR] = $1 } END { m = NR % 2 ? v[(NR + 1) / 2] : (v[NR / 2] + v[NR / 2 + 1]) / 2; printf "%.2f", m }'
}
{
  echo "Load test in containers ($(date -u +%Y-%m-%dT%H:%MZ)), tests/containers/load.sh: server on CPU $SERVER_CPU, load tester"
  echo "on CPU $CLIENT_CPU, one worker, NeuroSyM-SGAN default, N = 10, K = 20, H = 12, bincode; closed loop"
  echo "$CONCURRENCY requesters, then open loop at 50 % of that run's capacity; ${DURATION} s per run after 2 s warm-up."
  echo "Server image $(docker image inspect -f '{{.Size}}' "neurosym-server:$TAG" | awk '{ printf "%.1f", $1 / 1e6 }') MB."
  echo
  echo "Closed loop: capacity, its p50, the busy share of the server's / the tester's CPU (all processes), the"
  echo "server's CPU use in cores (its CPU time over warm-up + run) and forecasts per server CPU second. Open loop at half of it: the same, latency from"
  echo "the intended send time, the tester's own send lag."
  echo
  echo "| layout | round | capacity ok/s | closed p50 ms | CPU busy % srv / tester | server cores | ok per server CPU s | open rate /s | ok/s | p50 ms | p99 ms | send lag p99 ms | CPU busy % srv / tester | server cores | errors (closed; open) |"
  echo "|---|---|---:|---:|---|---:|---:|---:|---:|---:|---:|---:|---|---:|---|"
  printf '%s\n' "${ROWS[@]}"
  echo
  echo "Medians over the rounds:"
  echo
  echo "| layout | capacity ok/s | ok per server CPU s | p50 ms at 50 % | p99 ms at 50 % |"
  echo "|---|---:|---:|---:|---:|"
  for layout in bare container; do
    echo "| $layout | $(median "$layout" '$s.ok_per_s') | $(median "$layout" "\$s.ok_per_s * $((DURATION + 2)) / \$c") | $(median "$layout" '$h.latency_us.p50 / 1000') | $(median "$layout" '$h.latency_us.p99 / 1000') |"
  done
  echo
  echo '```'
  cat "$OUT/machine-before.txt" "$OUT/machine-after.txt"
  echo '```'
} >"$OUT/report.md"
cat "$OUT/report.md"
log "report: $OUT/report.md"
