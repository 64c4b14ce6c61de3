#!/usr/bin/env bash
# Container tests: builds the images (deploy/docker/build.sh), brings up deploy/compose.yaml
# (zenohd + 2 replicas, on a 10.88.x.0/24 network of its own) and checks, from a planner on the
# host that connects to the router:
#
#   predict   the neurosym CLI and the Python client get forecasts through the router
#   capacity  the stack's closed-loop capacity (16 in flight, N = 10 agents, K = 20, the shipped
#             default model, copied into the models volume first); the load of every check below is an open loop at CT_LOAD % of it (default
#             50; or CT_RATE queries/s) of the same scenes
#   kill      `docker kill` of replica 1 under open-loop load (then started again): none lost
#   router    `docker restart` of the router under load: none lost (failures by code reported,
#             not yet required to be none: see the check)
#   rolling   `docker restart` of replica 1, then replica 2, under load: none lost
#   update    a rolling update to a new server image (same binaries, a new label: a new image
#             id), one replica at a time (`up -d --no-deps`), under load: none lost (failures by
#             code reported), both replicas on the new image
#   swap      a model swap under load: a released SGAN checkpoint dropped over `default` in the
#             models volume; both replicas serve it, none lost
#   train     the trainer container writes a model into the volume under load: both replicas
#             serve it (2 models each) within the poll interval of the file appearing, none lost
#   degraded  a corrupt file in the volume: both replicas' probes fail (`probe --live`, the
#             liveness probe, still passes), docker says `unhealthy`; removed: `healthy` again
#   drain     `docker stop` of a replica with a full queue: its probe answers `draining` (exit 1)
#             while it drains (unless the drain is over within a second), it exits within the
#             grace period, none lost
#   tls       the stack again with deploy/compose.tls.yaml (fresh certificates, compose secrets):
#             planners (CLI and Python) with the password in a file get forecasts; a plain TCP
#             one does not
#
# Exit 0: every check passed, or no container engine can run here (SKIPPED, loudly); 1: a check
# failed; 2: a setup error. Everything it started is torn down at the end (containers, network,
# volume, and dockerd if this script started it).
#
# Needs: root, nsenter, docker (installed with apt-get when missing: docker.io, docker-compose), jq, python3 with
# eclipse-zenoh, the release binaries ($NEUROSYM_BIN, default $CARGO_TARGET_DIR/release) and
# zenohd 1.10.2 ($ZENOHD).
set -euo pipefail

ROOT="$(cd "$(dirname "$0")/../.." && pwd)"
BIN="${NEUROSYM_BIN:-${CARGO_TARGET_DIR:-$ROOT/target}/release}"
RATE="${CT_RATE:-}"      # queries/s of the checks' load (empty: CT_LOAD % of the capacity)
LOAD_PCT="${CT_LOAD:-50}"
WORKLOAD=(--agents 10 --samples 20)
TAG="${CT_TAG:-$$}"
PROJECT="nsym-ct-$TAG"
NET3="$((TAG % 200 + 20))"
export NEUROSYM_TAG="ct"
export NEUROSYM_SUBNET="10.88.$NET3.0/24"
export NEUROSYM_ROUTER_IP="10.88.$NET3.2"
export NEUROSYM_ROUTER_PUBLISH="127.0.0.1:" # a free host port (the test uses the router's IP)
ROUTER="tcp/$NEUROSYM_ROUTER_IP:7447"
POLL_MS=500 # NEUROSYM_POLL_INTERVAL_MS in deploy/compose.yaml

LOG_TAG=containers
# shellcheck source=../script-lib.sh
. "$ROOT/tests/script-lib.sh"

# ---- the engine: use a running one, else start dockerd (and stop it at the end) ----
# shellcheck source=tests/containers/engine.sh
. "$ROOT/tests/containers/engine.sh"
# dockerd's default bridge (if it starts one) on 10.89.0.0/24, unused by the stack.
engine_start 10.89.0.1/24 nsym-ct
compose() { docker-compose -p "$PROJECT" -f "$ROOT/deploy/compose.yaml" "$@"; }

command -v jq >/dev/null || die "jq missing"
for b in neurosym-server neurosym neurosym-train neurosym-bundle; do [ -x "$BIN/$b" ] || die "$BIN/$b missing (cargo build --release)"; done
python3 -c 'import neurosym' 2>/dev/null || die "python3 has no neurosym package (pip install ./clients/python)"

WORK="$(mktemp -d /tmp/nsym-containers.XXXXXX)"
declare -A PID=()
cleanup() {
  set +e
  for name in "${!PID[@]}"; do kill -KILL "${PID[$name]}" 2>/dev/null; wait "${PID[$name]}" 2>/dev/null; done
  if [ -n "${KEEP_WORK:-}" ]; then compose logs --no-color >"$WORK/compose.log" 2>&1; fi
  compose --profile train --profile load down -v --remove-orphans >/dev/null 2>&1
  docker image rm "neurosym-server:$NEUROSYM_TAG-next" >/dev/null 2>&1
  [ -z "${NEUROSYM_TLS_DIR:-}" ] || compose -f "$ROOT/deploy/compose.tls.yaml" down -v >/dev/null 2>&1
  engine_stop
  [ -n "${KEEP_WORK:-}" ] || rm -rf "$WORK"
}
trap cleanup EXIT
trap 'exit 2' INT TERM

log "building the images"
TAG="$NEUROSYM_TAG" NEUROSYM_BIN="$BIN" "$ROOT/deploy/docker/build.sh" 2>&1 | tee "$WORK/images.txt" >&2
server_mb="$(docker image inspect -f '{{.Size}}' "neurosym-server:$NEUROSYM_TAG" | awk '{ printf "%.1f", $1 / 1e6 }')"

client() { "$BIN/neurosym" "$1" -c "$ROOT/deploy/zenoh-client.json5" -e "$ROUTER" "${@:2}"; }
# A service's container id, taken once the stack is up (it survives kill, start and restart;
# compose tools name containers differently, ids are the same everywhere).
declare -A CID=()
container() { echo "${CID[$1]}"; }
docker_health() { docker inspect -f '{{.State.Health.Status}}' "$(container "$1")" 2>/dev/null || echo gone; }

# wait_for WHAT SECONDS CMD...: polls CMD every 0.2 s until it succeeds.
wait_for() {
  local what="$1" deadline=$((SECONDS + $2)); shift 2
  while [ "$SECONDS" -lt "$deadline" ]; do "$@" && return 0; sleep 0.2; done
  log "timed out waiting for: $what"
  return 1
}
health_is() { # JQ over `neurosym health --format json` (every replica, via the router)
  local out
  out="$(client health --format json --timeout-ms 1000 2>/dev/null || true)"
  [ -n "$out" ] && jq -e "$1" >/dev/null 2>&1 <<<"$out"
}
both_healthy() { [ "$(docker_health server-1)" = healthy ] && [ "$(docker_health server-2)" = healthy ]; }
settled() { both_healthy && health_is 'length == 2 and all(.[]; .status == "ok")'; }


# load_start NAME SECONDS [ARGS...]: open-loop load from the host through the router.
load_start() {
  local name="$1" secs="$2"; shift 2
  client load --rate "$RATE" --duration "$secs" --warmup 1 --retries 1 --timeout-ms 2000 \
    "${WORKLOAD[@]}" --format json "$@" >"$WORK/$name.json" 2>"$WORK/$name.load.log" &
  PID[load]=$!
}
# load_check NAME [EXTRA [lost-only]]: waits for the load run; PASS when none lost and every query
# got a forecast (with `lost-only`: when none lost; the failures by code are reported either way).
load_check() {
  local name="$1" out="$WORK/$1.json" extra="${2:-}" bar="${3:-strict}"
  if ! wait "${PID[load]}"; then
    unset 'PID[load]'
    record "$name" FAIL "the load run failed: $(tail -2 "$WORK/$name.load.log" | tr '\n' ' ')"; return
  fi
  unset 'PID[load]'
  local sent ok lost codes lat verdict=PASS
  sent=$(jq .sent "$out"); ok=$(jq .ok "$out"); lost=$(jq '.errors.lost // 0' "$out")
  codes=$(jq -r '[.errors | to_entries[] | "\(.key) \(.value)"] | join(", ")' "$out")
  lat=$(jq -r '.latency_us | "p50 \(.p50 / 1000 | floor) / p99 \(.p99 / 1000 | floor) / max \(.max / 1000 | floor) ms"' "$out")
  { [ "$lost" -eq 0 ] && { [ "$ok" -eq "$sent" ] || [ "$bar" = lost-only ]; }; } || verdict=FAIL
  record "$name" "$verdict" "sent $sent, forecasts $ok, failed/lost [${codes:-none}], $lat$extra"
}

# ---- up ----
log "compose up: router + 2 replicas on $NEUROSYM_SUBNET"
compose up -d >"$WORK/up.log" 2>&1 || { cat "$WORK/up.log" >&2; die "compose up failed"; }
for s in zenohd server-1 server-2; do CID[$s]="$(compose ps -q "$s")"; done
wait_for "both replicas healthy and ok through the router" 60 settled ||
  { KEEP_WORK=1; die "the stack did not come up (KEEP_WORK=1 keeps $WORK)"; }
ro="$(docker inspect -f 'read-only root fs {{.HostConfig.ReadonlyRootfs}}, user {{.Config.User}}' "$(container server-1)")"

# ---- predict: CLI and Python through the router ----
SCENE="$ROOT/examples/scene-crossing.json"
n=0
for i in $(seq 1 10); do
  client predict --scene "$SCENE" --format json --timeout-ms 2000 >"$WORK/predict-$i.json" 2>&1 &&
    jq -e '.agents | length == 4' "$WORK/predict-$i.json" >/dev/null && n=$((n + 1))
done
[ "$n" = 10 ] && v=PASS || v=FAIL
record "predict (CLI)" "$v" "$n / 10 forecasts of 4 agents"
n=0
for i in $(seq 1 10); do
  python3 "$ROOT/examples/python/planner_client.py" --scene "$SCENE" --format json -m client \
    -e "$ROUTER" --no-multicast-scouting >"$WORK/python-$i.json" 2>&1 &&
    jq -e '.agents | length == 4' "$WORK/python-$i.json" >/dev/null && n=$((n + 1))
done
[ "$n" = 10 ] && v=PASS || v=FAIL
record "predict (Python)" "$v" "$n / 10 forecasts of 4 agents"

# ---- the shipped default model into the models volume (the images carry none) ----
VOLUME_DIR="$(docker volume inspect -f '{{.Mountpoint}}' "${PROJECT}_models")"
before=$(client health --format json --timeout-ms 1000 | jq '[.[].models] | min')
cp "$ROOT/models/default.safetensors" "$VOLUME_DIR/default.safetensors.tmp"
mv "$VOLUME_DIR/default.safetensors.tmp" "$VOLUME_DIR/default.safetensors"
wait_for "both replicas serve the shipped default" 30 \
  health_is "length == 2 and all(.[]; .models == $((before + 1)) and .status == \"ok\")" ||
  die "the replicas did not load models/default.safetensors"

# ---- capacity: closed loop through the router; the checks' load is CT_LOAD % of it ----
client load --concurrency 16 --duration 5 --warmup 1 "${WORKLOAD[@]}" --format json \
  >"$WORK/capacity.json" 2>"$WORK/capacity.load.log" || die "the capacity run failed"
capacity=$(jq '.ok_per_s | floor' "$WORK/capacity.json")
[ -n "$RATE" ] || RATE=$((capacity * LOAD_PCT / 100))
[ "$RATE" -ge 1 ] || die "capacity $capacity/s gives no load"
record capacity PASS "${capacity} forecasts/s closed loop (16 in flight, N = 10, K = 20); checks at ${RATE}/s"

# ---- kill: docker kill under load, started again 2 s later ----
load_start kill 12
sleep 5
docker kill "$(container server-1)" >/dev/null
sleep 2
docker start "$(container server-1)" >/dev/null
load_check kill
wait_for "settled after kill" 60 settled || record kill FAIL "replicas did not settle"

# ---- router: docker restart of the router under load ----
load_start router 15
sleep 5
docker restart -t 2 "$(container zenohd)" >/dev/null
# Passes on none lost only: at 50 % load the queries held while the router is down (2-3 s) come
# back together and overflow the replicas' queues (64 each, deploy/compose.yaml); some then end
# `overloaded` or `timeout` within the predict's bound (docs/operations.md, issue 30). The row
# reports them.
load_check router ", failures allowed (none lost)" lost-only
wait_for "settled after the router restart" 60 settled || record router FAIL "replicas did not settle"

# ---- rolling: docker restart of each replica in turn, under load ----
load_start rolling 30
sleep 3
t0=$SECONDS
for s in server-1 server-2; do
  docker restart -t 10 "$(container "$s")" >/dev/null
  wait_for "$s healthy again" 30 both_healthy || break
done
roll_s=$((SECONDS - t0))
load_check rolling ", both restarted in ${roll_s} s"
wait_for "settled after rolling" 60 settled || record rolling FAIL "replicas did not settle"

# ---- update: a rolling update of the server image, one replica at a time, under load ----
# The new image: the same binaries with a revision label, so a new image id (what a release
# gives). Each replica in turn is recreated from it (`up -d --no-deps`: SIGTERM, drain, a new
# container); the next only once it is healthy.
printf 'FROM neurosym-server:%s\nLABEL org.neurosym.revision=update-test\n' "$NEUROSYM_TAG" |
  docker build -q -t "neurosym-server:$NEUROSYM_TAG-next" - >/dev/null
next_id="$(docker image inspect -f '{{.Id}}' "neurosym-server:$NEUROSYM_TAG-next")"
load_start update 40
sleep 3
t0=$SECONDS
for s in server-1 server-2; do
  NEUROSYM_TAG="$NEUROSYM_TAG-next" compose up -d --no-deps "$s" >"$WORK/update-$s.log" 2>&1 ||
    log "update of $s failed: $(tail -2 "$WORK/update-$s.log")"
  CID[$s]="$(compose ps -q "$s")"
  wait_for "$s healthy on the new image" 30 both_healthy || break
done
update_s=$((SECONDS - t0))
running=0
for s in server-1 server-2; do
  [ "$(docker inspect -f '{{.Image}}' "$(container "$s")")" = "$next_id" ] && running=$((running + 1))
done
# Passes on none lost only: while a replica is recreated (stop, drain, a new container, its
# health check: about 10 s) the other carries the whole load, 50 % of two replicas' capacity
# being all of one, so some queries may end `overloaded` after their backoff; the row reports them.
load_check update ", $running / 2 replicas on the new image after ${update_s} s, failures allowed (none lost)" lost-only
[ "$running" = 2 ] || record "update (image)" FAIL "$running / 2 replicas run the new image"
wait_for "settled after the update" 60 settled || record update FAIL "replicas did not settle"

# ---- train: the trainer writes trained.safetensors into the volume, under load ----
# A tiny run (the compose file's own command trains longer): the point is the file's path.
# The models each replica serves before the trainer's file lands (built-ins and the shipped
# default): the trained file adds one.
BASE_MODELS=$(client health --format json --timeout-ms 1000 | jq '[.[].models] | min')
load_start train 45
t0=$(date +%s.%N)
compose --profile train run --rm trainer train sgan --arch neurosym-sgan --dataset zara1 \
  --pred-len 12 --iterations 10 --max-windows 256 --final-eval none \
  --out /models/trained.safetensors >"$WORK/trainer.log" 2>&1 &
PID[trainer]=$!
seen_file="" seen_both=""
deadline=$((SECONDS + 40))
while [ "$SECONDS" -lt "$deadline" ]; do
  [ -z "$seen_file" ] && [ -f "$VOLUME_DIR/trained.safetensors" ] && seen_file=$(date +%s.%N)
  if [ -n "$seen_file" ] && health_is "length == 2 and all(.[]; .models == $((BASE_MODELS + 1)) and .status == \"ok\")"; then
    seen_both=$(date +%s.%N); break
  fi
  sleep 0.1
done
wait "${PID[trainer]}" || log "the trainer failed: $(tail -3 "$WORK/trainer.log")"
unset 'PID[trainer]'
if [ -n "$seen_both" ]; then
  lag_ms=$(awk -v a="$seen_file" -v b="$seen_both" 'BEGIN { printf "%d", (b - a) * 1000 }')
  train_s=$(awk -v a="$t0" -v b="$seen_file" 'BEGIN { printf "%d", b - a }')
  extra=", model written after ${train_s} s, both replicas serve it ${lag_ms} ms later (poll ${POLL_MS} ms)"
  load_check train "$extra"
  # Seen within a poll, plus the time one health round takes.
  [ "$lag_ms" -le $((POLL_MS + 1500)) ] || record "train (poll bound)" FAIL "$lag_ms ms > poll + 1.5 s"
else
  load_check train
  record "train (new model)" FAIL "the replicas never served the trained model"
fi
wait_for "settled after train" 60 settled || record train FAIL "replicas did not settle"

# ---- swap: a released SGAN checkpoint over `default`, under load ----
load_start swap 15
sleep 5
cp "$ROOT/data/sgan-released/sgan-20vp-20/zara1_12.safetensors" "$VOLUME_DIR/default.safetensors.tmp"
mv "$VOLUME_DIR/default.safetensors.tmp" "$VOLUME_DIR/default.safetensors"
swapped() { client models --format json --timeout-ms 1000 2>/dev/null | jq -e '[.. | objects | select(.name? == "default" and .architecture? == "sgan")] | length >= 1' >/dev/null; }
wait_for "the swapped default served" 20 swapped || record "swap (served)" FAIL "the new default was not listed"
load_check swap
wait_for "settled after swap" 60 settled || record swap FAIL "replicas did not settle"

# ---- degraded: a corrupt model file makes both replicas degraded, so docker says unhealthy ----
head -c 4096 /dev/urandom >"$VOLUME_DIR/corrupt.safetensors.tmp"
mv "$VOLUME_DIR/corrupt.safetensors.tmp" "$VOLUME_DIR/corrupt.safetensors"
t0=$SECONDS
probe_rc=0
unhealthy() { [ "$(docker_health server-1)" = unhealthy ] && [ "$(docker_health server-2)" = unhealthy ]; }
if wait_for "both unhealthy" 30 unhealthy; then
  to_bad=$((SECONDS - t0))
  docker exec "$(container server-1)" neurosym-server probe >"$WORK/probe-degraded.json" 2>&1 || probe_rc=$?
  live_rc=0; docker exec "$(container server-1)" neurosym-server probe --live >/dev/null 2>&1 || live_rc=$?
  status=$(jq -r .status "$WORK/probe-degraded.json" 2>/dev/null || echo "?")
  health_rc=0; client health --timeout-ms 1000 >/dev/null 2>&1 || health_rc=$?
  rm "$VOLUME_DIR/corrupt.safetensors"
  t0=$SECONDS
  if wait_for "both healthy again" 30 both_healthy && [ "$probe_rc" = 1 ] && [ "$status" = degraded ] && [ "$health_rc" = 1 ] && [ "$live_rc" = 0 ]; then
    record degraded PASS "unhealthy after ${to_bad} s; probe exit $probe_rc ($status), probe --live exit $live_rc; neurosym health exit $health_rc; healthy $((SECONDS - t0)) s after the file went"
  else
    record degraded FAIL "probe exit $probe_rc ($status), probe --live exit $live_rc, neurosym health exit $health_rc, $(docker_health server-1)/$(docker_health server-2)"
  fi
else
  rm -f "$VOLUME_DIR/corrupt.safetensors"
  record degraded FAIL "not unhealthy within 30 s: $(docker_health server-1)/$(docker_health server-2)"
fi
wait_for "settled after degraded" 60 settled || record degraded FAIL "replicas did not settle"

# ---- drain: docker stop of a replica with a full queue of heavy queries ----
# A closed loop of 160 queries in flight (the trained SGAN, 16 agents, K = 20) keeps both
# replicas' queues (64, deploy/compose.yaml) full on any machine (a fixed 400/s did not on an
# AVX-512 Xeon, which served it with an empty queue), so the stop comes with a full queue, whose
# drain the probe must see as `draining`. (32 agents, K = 40 took 11 s to drain on the 2 shared
# cores at load average 13, past the 10 s grace: the grace must cover a full queue of the
# heaviest queries a deployment expects.)
client load --concurrency 160 --duration 8 --warmup 0 --retries 1 --timeout-ms 8000 --model trained \
  --agents 16 --samples 20 --format json >"$WORK/drain.json" 2>"$WORK/drain.load.log" &
PID[load]=$!
sleep 3
# The probe runs in the container's network namespace (nsenter: the same binary, its loopback),
# every 50 ms: `docker exec` takes about a second here, too coarse for a drain of a few seconds.
pid="$(docker inspect -f '{{.State.Pid}}' "$(container server-1)")"
t0=$(date +%s.%N)
docker stop -t 10 "$(container server-1)" >/dev/null &
stopper=$!
draining=0 polls=0 states=""
while kill -0 "$stopper" 2>/dev/null; do
  out="$(nsenter -t "$pid" -n "$BIN/neurosym-server" probe --timeout-ms 500 2>/dev/null)" && rc=0 || rc=$?
  sleep 0.05
  polls=$((polls + 1))
  if [ "$rc" = 1 ] && [ "$(jq -r .status <<<"$out" 2>/dev/null)" = draining ]; then draining=$((draining + 1)); fi
  s="$(docker_health server-1)"; case " $states " in *" $s "*) ;; *) states="$states $s";; esac
done
wait "$stopper"
stop_ms=$(awk -v a="$t0" -v b="$(date +%s.%N)" 'BEGIN { printf "%d", (b - a) * 1000 }')
exit_code="$(docker inspect -f '{{.State.ExitCode}}' "$(container server-1)")"
wait "${PID[load]}" || true
unset 'PID[load]'
sent=$(jq .sent "$WORK/drain.json" 2>/dev/null || echo 0)
lost=$(jq '.errors.lost // 0' "$WORK/drain.json" 2>/dev/null || echo "?")
codes=$(jq -r '[.errors | to_entries[] | "\(.key) \(.value)"] | join(", ")' "$WORK/drain.json" 2>/dev/null || echo "?")
detail="stopped in ${stop_ms} ms (grace 10 s), exit code $exit_code; probe said draining in $draining of $polls polls; docker health seen:$states; load sent $sent, lost $lost [${codes:-none}]"
# A drain shorter than a second can finish between two probes (each opens a zenoh session):
# then only the exit code, the grace and "none lost" are checked, and the report says so.
seen_or_short=0
if [ "$draining" -ge 1 ]; then seen_or_short=1
elif [ "$stop_ms" -lt 1000 ]; then seen_or_short=1; detail="$detail; drained faster than the probe can see"
fi
if [ "$exit_code" = 0 ] && [ "$stop_ms" -lt 10000 ] && [ "$seen_or_short" = 1 ] && [ "$lost" = 0 ]; then
  record drain PASS "$detail"
else
  record drain FAIL "$detail"
fi
docker start "$(container server-1)" >/dev/null
wait_for "settled after drain" 60 settled || record drain FAIL "replicas did not settle"

# ---- tls: the same stack with deploy/compose.tls.yaml (mutual TLS, user/password, ACL) ----
compose down -v >/dev/null 2>&1
export NEUROSYM_TLS_DIR="$WORK/tls" NEUROSYM_SECRETS_DIR="$WORK/secrets"
export NEUROSYM_ROUTER_TLS_PUBLISH="127.0.0.1:"
tls_compose() { compose -f "$ROOT/deploy/compose.tls.yaml" "$@"; }
"$ROOT/deploy/tls/make-certs.sh" "$NEUROSYM_TLS_DIR" "DNS:zenohd,DNS:localhost,IP:$NEUROSYM_ROUTER_IP" >/dev/null
mkdir -p "$NEUROSYM_SECRETS_DIR"
PASS="p-$RANDOM$RANDOM"
printf 'neurosym-server:%s\nplanner:%s\nmonitor:%s\n' "$PASS" "$PASS" "$PASS" >"$NEUROSYM_SECRETS_DIR/credentials.txt"
printf '%s' "$PASS" >"$NEUROSYM_SECRETS_DIR/server-password"
printf '%s' "$PASS" >"$WORK/planner-password"
chmod 600 "$NEUROSYM_SECRETS_DIR"/* "$WORK/planner-password" "$NEUROSYM_TLS_DIR"/*-key.pem
# The images' user reads the router's and the replicas' keys and secrets (bind mounts keep owners).
chown 10001:10001 "$NEUROSYM_SECRETS_DIR"/* "$NEUROSYM_TLS_DIR"/neurosym-{router,server}-key.pem
tls_client() {
  local t="$NEUROSYM_TLS_DIR"
  NEUROSYM_ZENOH_PASSWORD_FILE="$WORK/planner-password" "$BIN/neurosym" "$1" \
    -c "$ROOT/deploy/zenoh-client-secure.json5" -e "tls/$NEUROSYM_ROUTER_IP:7448" \
    --cfg "transport/link/tls/root_ca_certificate:\"$t/ca.pem\"" \
    --cfg "transport/link/tls/connect_certificate:\"$t/neurosym-client.pem\"" \
    --cfg "transport/link/tls/connect_private_key:\"$t/neurosym-client-key.pem\"" "${@:2}"
}
# The Python planner the same way: certificates with --cfg, the password from its file.
tls_python() {
  local t="$NEUROSYM_TLS_DIR"
  python3 "$ROOT/examples/python/planner_client.py" -c "$ROOT/deploy/zenoh-client-secure.json5" \
    -e "tls/$NEUROSYM_ROUTER_IP:7448" --password-file "$WORK/planner-password" \
    --cfg "transport/link/tls/root_ca_certificate:\"$t/ca.pem\"" \
    --cfg "transport/link/tls/connect_certificate:\"$t/neurosym-client.pem\"" \
    --cfg "transport/link/tls/connect_private_key:\"$t/neurosym-client-key.pem\"" "$@"
}
tls_up() {
  local out
  out="$(tls_client health --format json --timeout-ms 1000 2>/dev/null || true)"
  both_healthy && [ -n "$out" ] && jq -e 'length == 2 and all(.[]; .status == "ok")' >/dev/null 2>&1 <<<"$out"
}
tls_ids() { for s in zenohd server-1 server-2; do CID[$s]="$(tls_compose ps -q "$s")"; done; }
if tls_compose up -d >"$WORK/tls-up.log" 2>&1 && tls_ids && wait_for "TLS stack up" 60 tls_up; then
  n=0
  for i in $(seq 1 10); do
    tls_client predict --scene "$SCENE" --format json --timeout-ms 2000 >"$WORK/tls-$i.json" 2>&1 &&
      jq -e '.agents | length == 4' "$WORK/tls-$i.json" >/dev/null && n=$((n + 1))
  done
  py=0
  for i in $(seq 1 5); do
    tls_python --scene "$SCENE" --format json >"$WORK/tls-python-$i.json" 2>&1 &&
      jq -e '.agents | length == 4' "$WORK/tls-python-$i.json" >/dev/null && py=$((py + 1))
  done
  plain=0; client health --timeout-ms 1000 >/dev/null 2>&1 || plain=$?
  if [ "$n" = 10 ] && [ "$py" = 5 ] && [ "$plain" != 0 ]; then v=PASS; else v=FAIL; fi
  record tls "$v" "2 replicas ok over mutual TLS + password file; $n / 10 forecasts (CLI), $py / 5 (Python); plain TCP client refused (exit $plain)"
else
  record tls FAIL "the TLS stack did not come up: $(tail -2 "$WORK/tls-up.log" | tr '\n' ' ')"
fi
tls_compose down -v >/dev/null 2>&1

finish containers \
  "Container tests ($(date -u +%Y-%m-%dT%H:%MZ)): deploy/compose.yaml (zenohd + 2 replicas, cpus 1," \
  "workers 1, $ro), network $NEUROSYM_SUBNET; planner on the host;" \
  "open loop ${RATE}/s, one retry, per-attempt timeout 2000 ms, K = 4. Server image ${server_mb} MB."
