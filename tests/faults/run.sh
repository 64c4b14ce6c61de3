#!/usr/bin/env bash
# Fault tests across simulated hosts: a zenohd router, two neurosym-server replicas and one
# load client, each in its own network namespace (nsym-<tag>-{rt,s1,s2,cl}), linked to the
# router's namespace by veth pairs. First the topology's closed-loop capacity is measured (the
# default model, N = 10 agents, K = 20, the model's horizon, 16 in flight); then, under an open
# loop at FAULTS_LOAD % of it (default 50; or FAULTS_RATE queries/s), one retry, each phase
# injects one fault and checks the client's books:
#
#   steady    no fault
#   kill      SIGKILL replica 1, restart it 2 s later (new zenoh id)
#   router    SIGKILL the router, start it again at once
#   cut       replica 1's link down for 5 s (longer than the 3 s lease), then up again
#   model     a model swap: a released SGAN checkpoint dropped over `default` in both folders
#   corrupt   a corrupt file dropped over it in both folders (must be rejected, old one serves)
#   rolling   a rolling restart: SIGTERM replica 1, start it again, wait until both serve, then
#             the same for replica 2
#   slow      replica 1 throttled to FAULTS_SLOW_PCT % of one core (default 25) for 6 s with a
#             cgroup v1 CPU quota (cpu.cfs_quota_us; skipped where /sys/fs/cgroup/cpu is not
#             writable), then released
#
# Every phase must end with lost = 0 (a query with no answer at all: closed unanswered or still
# out at the end) and only the failures its fault explains (see ALLOWED below); the report
# (Markdown) goes to $FAULTS_REPORT. Exit 0: every phase passed, or namespaces cannot be
# created here (skipped, with a message); 1: a phase failed; 2: a setup error.
#
# Needs: root (CAP_NET_ADMIN), iproute2, jq, zenohd 1.10.2 ($ZENOHD or on PATH), the release
# binaries neurosym-server and neurosym ($NEUROSYM_BIN, default $CARGO_TARGET_DIR/release).
set -euo pipefail

ROOT="$(cd "$(dirname "$0")/../.." && pwd)"
BIN="${NEUROSYM_BIN:-${CARGO_TARGET_DIR:-$ROOT/target}/release}"
ZENOHD="${ZENOHD:-$(command -v zenohd || true)}"
RATE="${FAULTS_RATE:-}"                # queries per second (empty: FAULTS_LOAD % of the capacity)
LOAD_PCT="${FAULTS_LOAD:-50}"          # % of the measured capacity
AGENTS="${FAULTS_AGENTS:-10}"          # agents per scene
SAMPLES="${FAULTS_SAMPLES:-20}"        # samples K
SLOW_PCT="${FAULTS_SLOW_PCT:-25}"      # the slow replica's share of one core, %
DURATION="${FAULTS_DURATION:-12}"     # measured seconds per phase
AT="${FAULTS_AT:-4}"                  # seconds after the load starts when the fault hits
TIMEOUT_MS="${FAULTS_TIMEOUT_MS:-2000}"
PHASES="${FAULTS_PHASES:-steady kill router cut model corrupt rolling slow}"  # a phase may repeat
REPORT="${FAULTS_REPORT:-${CARGO_TARGET_DIR:-$ROOT/target}/faults-report.md}"
MODEL_FILE="${FAULTS_MODEL:-$ROOT/data/sgan-released/sgan-20vp-20/zara1_12.safetensors}"
DEFAULT_MODEL="$ROOT/models/default.safetensors"
TAG="${FAULTS_TAG:-$$}"
NS_RT="nsym-$TAG-rt" NS_S1="nsym-$TAG-s1" NS_S2="nsym-$TAG-s2" NS_CL="nsym-$TAG-cl"

LOG_TAG=faults
# shellcheck source=../script-lib.sh
. "$ROOT/tests/script-lib.sh"

# ---- preconditions: skip only where namespaces cannot be created ----
if ! ip netns add "nsym-$TAG-probe" 2>/dev/null; then
  log "SKIPPED: cannot create network namespaces here (needs root / CAP_NET_ADMIN and iproute2)"
  exit 0
fi
ip netns del "nsym-$TAG-probe"
[ -x "$ZENOHD" ] || die "zenohd not found (set ZENOHD=/path/to/zenohd; .ci/run builds it)"
"$ZENOHD" --version | grep -q '1\.10\.2' || die "$ZENOHD is not zenohd 1.10.2: $("$ZENOHD" --version)"
for b in neurosym-server neurosym; do [ -x "$BIN/$b" ] || die "$BIN/$b missing (cargo build --release)"; done
command -v jq >/dev/null || die "jq missing"
[ -f "$MODEL_FILE" ] || die "model file $MODEL_FILE missing"
[ -f "$DEFAULT_MODEL" ] || die "the shipped default model $DEFAULT_MODEL missing"

WORK="$(mktemp -d /tmp/nsym-faults.XXXXXX)"
declare -A PID=()
CGROUP="/sys/fs/cgroup/cpu/nsym-$TAG-slow"   # the slow phase's CPU quota

cleanup() {
  set +e
  for name in "${!PID[@]}"; do stop "$name" KILL; done
  for ns in "$NS_CL" "$NS_S1" "$NS_S2" "$NS_RT"; do ip netns del "$ns" 2>/dev/null; done
  rmdir "$CGROUP" 2>/dev/null
  [ -n "${KEEP_WORK:-}" ] || rm -rf "$WORK"
}
trap cleanup EXIT
trap 'exit 2' INT TERM

# stop NAME [SIGNAL]: signals the process this script started as NAME (by its pid) and reaps it.
stop() {
  local pid="${PID[$1]:-}"
  [ -n "$pid" ] || return 0
  kill "-${2:-TERM}" "$pid" 2>/dev/null || true
  wait "$pid" 2>/dev/null || true
  unset "PID[$1]"
}

# ---- topology: the router's namespace has one veth per host ----
ip netns add "$NS_RT"
ip -n "$NS_RT" link set lo up
i=0
for ns in "$NS_S1" "$NS_S2" "$NS_CL"; do
  i=$((i + 1))
  ip netns add "$ns"
  ip -n "$ns" link set lo up
  ip link add "h$i" netns "$NS_RT" type veth peer name eth0 netns "$ns"
  ip -n "$NS_RT" addr add "10.77.$i.1/24" dev "h$i"
  ip -n "$NS_RT" link set "h$i" up
  ip -n "$ns" addr add "10.77.$i.2/24" dev eth0
  ip -n "$ns" link set eth0 up
done
# The router listens on its side of each link; each host connects to the address on its own
# link (a connected route, which comes back by itself when a cut link comes back up).
router_at() { echo "tcp/10.77.$1.1:7447"; }

start_router() {
  ip netns exec "$NS_RT" "$ZENOHD" -c "$ROOT/deploy/zenohd.json5" \
    -l "$(router_at 1)" -l "$(router_at 2)" -l "$(router_at 3)" \
    >>"$WORK/router.log" 2>&1 &
  PID[router]=$!
}

# start_server N: replica N in namespace nsym-<tag>-sN, models in $WORK/sN/models (the shipped
# default model, until a phase drops another).
start_server() {
  local ns="nsym-$TAG-s$1"
  mkdir -p "$WORK/s$1/models"
  [ -e "$WORK/s$1/models/default.safetensors" ] || cp "$DEFAULT_MODEL" "$WORK/s$1/models/"
  ip netns exec "$ns" env RUST_LOG=info,zenoh=warn "$BIN/neurosym-server" \
    -c "$ROOT/deploy/zenoh-server.json5" -e "$(router_at "$1")" \
    --serve-config "$ROOT/deploy/server.example.toml" \
    --models-dir "$WORK/s$1/models" --poll-interval-ms 200 --workers 1 \
    >>"$WORK/s$1.log" 2>&1 &
  PID[s$1]=$!
}

# client CMD...: a neurosym CLI command from the client's namespace.
client() {
  ip netns exec "$NS_CL" "$BIN/neurosym" "$1" -c "$ROOT/deploy/zenoh-client.json5" -e "$(router_at 3)" "${@:2}"
}

# health_is JQ: waits up to 20 s until `neurosym health` (JSON, every replica) satisfies JQ.
health_is() {
  local deadline=$((SECONDS + 20)) out
  while [ "$SECONDS" -lt "$deadline" ]; do
    out="$(client health --format json 2>/dev/null || true)"
    if [ -n "$out" ] && jq -e "$1" >/dev/null 2>&1 <<<"$out"; then return 0; fi
    sleep 0.2
  done
  log "health never satisfied $1; last: $out"
  return 1
}

# drop N NAME SRC: installs SRC as NAME.safetensors in replica N's folder the way the trainer
# does (a *.tmp file the watcher ignores, then a rename), so no replica sees half a file.
drop() {
  local dir="$WORK/s$1/models"
  cp "$3" "$dir/$2.safetensors.tmp"
  mv "$dir/$2.safetensors.tmp" "$dir/$2.safetensors"
}

# Failures each phase may show, with the reason (the report prints it). Anything else fails.
declare -A ALLOWED=(
  [steady]=""
  [kill]=""
  [router]=""
  # while replica 1 is out, replica 2 carries the whole load (50 % of two replicas' capacity
  # is all of one), and the queries the router held for the cut link arrive at once
  [cut]="overloaded"
  [model]=""
  [corrupt]=""
  [rolling]=""
  [slow]=""
)

# throttle N: moves replica N into a cgroup limited to SLOW_PCT % of one core; unthrottle N back.
throttle() {
  mkdir -p "$CGROUP"
  echo 100000 >"$CGROUP/cpu.cfs_period_us"
  echo $((SLOW_PCT * 1000)) >"$CGROUP/cpu.cfs_quota_us"
  local t
  for t in /proc/"${PID[s$1]}"/task/*; do echo "${t##*/}" >"$CGROUP/tasks"; done
}
unthrottle() {
  local t
  for t in /proc/"${PID[s$1]}"/task/*; do echo "${t##*/}" >/sys/fs/cgroup/cpu/tasks 2>/dev/null || true; done
  rmdir "$CGROUP" 2>/dev/null || true
}

# restart N: SIGTERM replica N (it withdraws its token and drains), start it again, and wait
# until both replicas answer.
restart() {
  stop "s$1" TERM; start_server "$1"
  health_is 'length == 2'
}

fault() {
  case "$1" in
    steady) ;;
    kill)
      stop s1 KILL; sleep 2; start_server 1 ;;
    router)
      stop router KILL; start_router ;;
    cut)
      ip -n "$NS_S1" link set eth0 down; sleep 5; ip -n "$NS_S1" link set eth0 up ;;
    model)
      drop 1 default "$MODEL_FILE"; drop 2 default "$MODEL_FILE" ;;
    corrupt)
      head -c 4096 /dev/urandom >"$WORK/corrupt.safetensors"
      drop 1 default "$WORK/corrupt.safetensors"; drop 2 default "$WORK/corrupt.safetensors" ;;
    rolling)
      restart 1; restart 2 ;;
    slow)
      if [ -w /sys/fs/cgroup/cpu ]; then throttle 1; sleep 6; unthrottle 1
      else log "phase slow: /sys/fs/cgroup/cpu is not writable; no throttle"; fi ;;
  esac
}

# After a phase: the state every replica must be in before the next one.
settled() {
  case "$1" in
    model) health_is "length == 2 and all(.[]; .models == $BASE_MODELS and .status == \"ok\")" ;;
    corrupt) health_is "length == 2 and all(.[]; .models == $BASE_MODELS and .status == \"degraded\")" ;;
    rolling|slow) health_is 'length == 2' ;;
    *) health_is 'length == 2 and all(.[]; .status == "ok")' ;;
  esac
}

phase() {
  local name="$1" out="$WORK/$1.json"
  log "phase $name: ${RATE}/s for ${DURATION}s, fault at +${AT}s"
  client load --rate "$RATE" --duration "$DURATION" --warmup 1 --retries 1 \
    --timeout-ms "$TIMEOUT_MS" --agents "$AGENTS" --samples "$SAMPLES" --format json \
    >"$out" 2>"$WORK/$name.load.log" &
  local load=$!
  # The measured run starts after discovery (< 1 s here) and the 1 s warm-up.
  sleep "$((AT + 1))"
  local fault_ok=1
  fault "$name" || fault_ok=0
  if ! wait "$load"; then
    log "phase $name: the load run failed: $(tail -3 "$WORK/$name.load.log")"
    FAILED=1; ROWS+=("| $name | - | - | - | load run failed | - | - | - | - | FAIL |"); return
  fi
  local sent answered ok lost failed codes verdict=PASS
  sent=$(jq .sent "$out"); answered=$(jq .answered "$out"); ok=$(jq .ok "$out")
  lost=$(jq '.errors.lost // 0' "$out")
  failed=$(jq '[.errors | to_entries[] | select(.key != "lost") | .value] | add // 0' "$out")
  codes=$(jq -r '[.errors | to_entries[] | select(.key != "lost") | "\(.key) \(.value)"] | join(", ")' "$out")
  [ -n "$codes" ] || codes="none"
  # Books: every query sent ended one way: a forecast, a failure by code, or lost.
  if [ "$((ok + failed + lost))" -ne "$sent" ]; then verdict="FAIL (books: ok+failed+lost != sent)"; fi
  if [ "$lost" -ne 0 ]; then verdict="FAIL (lost)"; fi
  local code
  for code in $(jq -r '.errors | keys[] | select(. != "lost")' "$out"); do
    case " ${ALLOWED[$name]} " in *" $code "*) ;; *) verdict="FAIL (unexplained $code)";; esac
  done
  if ! settled "$name"; then verdict="FAIL (replicas did not settle)"; fi
  [ "$fault_ok" -eq 1 ] || verdict="FAIL (the fault's own steps failed)"
  [ "$verdict" = PASS ] || FAILED=1
  local lat served retried
  retried=$(jq -r '"\(.retried) (\(if .sent > 0 then (1000 * .retried / .sent | round) / 10 else 0 end) %)"' "$out")
  lat=$(jq -r '.latency_us | "\(.p50 / 1000 | floor) / \(.p99 / 1000 | floor) / \(.max / 1000 | floor)"' "$out")
  served=$(jq -r '[.server.replicas[]? | .requests.ok] | map(tostring) | join(" + ")' "$out")
  log "phase $name: sent $sent answered $answered ok $ok failed [$codes] lost $lost: $verdict"
  ROWS+=("| $name | $sent | $answered | $ok | $codes | $lost | $retried | $lat | ${served:-?} | $verdict |")
}

start_router
start_server 1
start_server 2
settled steady || die "the replicas did not come up (logs in $WORK; set KEEP_WORK=1 to keep them)"
# The models each replica serves before any file is dropped (the built-in ones and `default`);
# the model phase replaces `default`, so the count stays.
BASE_MODELS=$(client health --format json | jq '[.[].models] | min')
# The topology's capacity: closed loop, 16 in flight, the phases' scenes.
client load --concurrency 16 --duration 5 --warmup 1 --agents "$AGENTS" --samples "$SAMPLES" \
  --format json >"$WORK/capacity.json" 2>"$WORK/capacity.load.log" || die "the capacity run failed"
CAPACITY=$(jq '.ok_per_s | floor' "$WORK/capacity.json")
[ -n "$RATE" ] || RATE=$((CAPACITY * LOAD_PCT / 100))
[ "$RATE" -ge 1 ] || die "capacity $CAPACITY/s gives no load"
log "capacity ${CAPACITY}/s (N = $AGENTS, K = $SAMPLES, 16 in flight); phases at ${RATE}/s"
for p in $PHASES; do phase "$p"; done

{
  echo "Fault tests ($(date -u +%Y-%m-%dT%H:%MZ)): router + 2 replicas + 1 client in network namespaces;"
  echo "capacity ${CAPACITY}/s measured first (closed loop, 16 in flight, N = $AGENTS agents, K = $SAMPLES, the default model);"
  echo "open loop ${RATE}/s for ${DURATION} s per phase, fault at +${AT} s, per-attempt timeout ${TIMEOUT_MS} ms, one retry;"
  echo "zenoh lease 3 s (deploy/*.json5)."
  echo
  echo "| fault | sent | answered | forecasts | failed by code | lost | retried (share of sent) | latency p50 / p99 / max, ms | forecasts per replica (server stats) | result |"
  echo "|---|---:|---:|---:|---|---:|---:|---|---|---|"
  printf '%s\n' "${ROWS[@]}"
} >"$REPORT"
cat "$REPORT"
if [ "$FAILED" -ne 0 ]; then
  KEEP_WORK=1
  log "FAILED; logs kept in $WORK"
  exit 1
fi
