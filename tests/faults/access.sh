#!/usr/bin/env bash
# TLS and access-control test: the secure router (deploy/zenohd-secure.json5: mutual TLS,
# user/password, ACL default deny), one replica (deploy/zenoh-server-secure.json5) and a series
# of clients (deploy/zenoh-client-secure.json5, varied), all on loopback inside one network
# namespace (nsym-<tag>-acl). Certificates come from deploy/tls/make-certs.sh, made fresh.
#
#   planner          right certificate, user planner        -> predict answers
#   monitor          right certificate, user monitor        -> health answers, predict does not
#   no-certificate   no client certificate                  -> cannot connect
#   foreign-ca       certificate of another CA              -> cannot connect
#   wrong-password   right certificate, wrong password      -> cannot connect
#   no-credentials   right certificate, no user/password    -> cannot connect
#   tcp              plain TCP (no TLS)                     -> cannot connect
#   ros2-robot       right certificate, user robot          -> its tracked people get predictions
#   ros2-planner     right certificate, user planner        -> publishes tracks: no predictions
#
# Exit 0: all cases as expected, or namespaces cannot be created here (skipped, with a message);
# 1: a case failed; 2: a setup error. Needs what tests/faults/run.sh needs, plus openssl.
set -euo pipefail

ROOT="$(cd "$(dirname "$0")/../.." && pwd)"
BIN="${NEUROSYM_BIN:-${CARGO_TARGET_DIR:-$ROOT/target}/release}"
ZENOHD="${ZENOHD:-$(command -v zenohd || true)}"
TAG="${FAULTS_TAG:-$$}"
NS="nsym-$TAG-acl"
ROUTER="tls/127.0.0.1:7448"

LOG_TAG=access
# shellcheck source=../script-lib.sh
. "$ROOT/tests/script-lib.sh"

if ! ip netns add "$NS" 2>/dev/null; then
  log "SKIPPED: cannot create network namespaces here (needs root / CAP_NET_ADMIN and iproute2)"
  exit 0
fi
WORK="$(mktemp -d /tmp/nsym-access.XXXXXX)"
declare -A PID=()
cleanup() {
  set +e
  for name in "${!PID[@]}"; do kill -KILL "${PID[$name]}" 2>/dev/null; wait "${PID[$name]}" 2>/dev/null; done
  ip netns del "$NS" 2>/dev/null
  [ -n "${KEEP_WORK:-}" ] || rm -rf "$WORK"
}
trap cleanup EXIT
trap 'exit 2' INT TERM
ip -n "$NS" link set lo up

[ -x "$ZENOHD" ] || die "zenohd not found (set ZENOHD=/path/to/zenohd; .ci/run builds it)"
for b in neurosym-server neurosym; do [ -x "$BIN/$b" ] || die "$BIN/$b missing (cargo build --release)"; done
command -v openssl >/dev/null || die "openssl missing"

"$ROOT/deploy/tls/make-certs.sh" "$WORK/tls" >/dev/null
"$ROOT/deploy/tls/make-certs.sh" "$WORK/other" >/dev/null # another CA, same names
PASS="p-$RANDOM$RANDOM"
printf 'neurosym-server:%s\nplanner:%s\nmonitor:%s\nrobot:%s\n' "$PASS" "$PASS" "$PASS" "$PASS" >"$WORK/credentials.txt"
# The password reaches the server and the clients through a file (never their command lines).
printf '%s\n' "$PASS" >"$WORK/password"
chmod 600 "$WORK/password"
export NEUROSYM_ZENOH_PASSWORD_FILE="$WORK/password"
T="$WORK/tls"
q() { printf '"%s"' "$1"; } # a JSON string for --cfg

ip netns exec "$NS" "$ZENOHD" -c "$ROOT/deploy/zenohd-secure.json5" -l "$ROUTER" \
  --cfg "transport/link/tls/root_ca_certificate:$(q "$T/ca.pem")" \
  --cfg "transport/link/tls/listen_certificate:$(q "$T/neurosym-router.pem")" \
  --cfg "transport/link/tls/listen_private_key:$(q "$T/neurosym-router-key.pem")" \
  --cfg "transport/auth/usrpwd/dictionary_file:$(q "$WORK/credentials.txt")" \
  >"$WORK/router.log" 2>&1 &
PID[router]=$!
mkdir -p "$WORK/models"
ip netns exec "$NS" "$BIN/neurosym-server" -c "$ROOT/deploy/zenoh-server-secure.json5" -e "$ROUTER" \
  --models-dir "$WORK/models" --workers 1 --ros2 true \
  --cfg "transport/link/tls/root_ca_certificate:$(q "$T/ca.pem")" \
  --cfg "transport/link/tls/connect_certificate:$(q "$T/neurosym-server.pem")" \
  --cfg "transport/link/tls/connect_private_key:$(q "$T/neurosym-server-key.pem")" \
  >"$WORK/server.log" 2>&1 &
PID[server]=$!

# as CASE CMD ARGS... [-- CFG...]: runs `neurosym CMD ARGS` as a client; CFG are --cfg
# overrides of the planner's settings (applied after them). Output in $WORK/CASE.out.
as() {
  local name="$1" cmd="$2"; shift 2
  local args=() cfg=(
    --cfg "connect/timeout_ms:3000"
    --cfg "transport/link/tls/root_ca_certificate:$(q "$T/ca.pem")"
    --cfg "transport/link/tls/connect_certificate:$(q "$T/neurosym-client.pem")"
    --cfg "transport/link/tls/connect_private_key:$(q "$T/neurosym-client-key.pem")"
  )
  while [ $# -gt 0 ] && [ "$1" != -- ]; do args+=("$1"); shift; done
  [ $# -gt 0 ] && shift
  while [ $# -gt 0 ]; do cfg+=(--cfg "$1"); shift; done
  ip netns exec "$NS" timeout 30 "$BIN/neurosym" "$cmd" "${args[@]}" \
    -c "$ROOT/deploy/zenoh-client-secure.json5" -e "${ENDPOINT:-$ROUTER}" "${cfg[@]}" \
    >"$WORK/$name.out" 2>&1
}

SCENE="$ROOT/examples/scene-crossing.json"
# Wait (bounded) for the replica to be up behind the router, as the planner sees it.
up=0
for _ in $(seq 1 50); do
  if as wait health --format json && jq -e 'length == 1' "$WORK/wait.out" >/dev/null 2>&1; then up=1; break; fi
  sleep 0.3
done
[ "$up" = 1 ] || { KEEP_WORK=1; die "the replica never answered the planner (logs in $WORK): $(tail -2 "$WORK/wait.out")"; }

# expect ok|fail CASE WHAT WHY CMD...: CMD must succeed, or fail with WHY in its output (a
# failure for another reason, a broken command say, fails the case).
expect() {
  local want="$1" name="$2" what="$3" why="$4"; shift 4
  local got=fail
  if "$@"; then got=ok; elif ! grep -q -- "$why" "$WORK/$name.out"; then got="fail for another reason"; fi
  if [ "$got" = "$want" ]; then
    log "PASS $name: $what ($got)"
  else
    FAILED=1
    log "FAIL $name: $what: expected $want, got $got: $(tail -3 "$WORK/$name.out" | tr '\n' ' ')"
  fi
}
predicts() { # predicts CASE [-- CFG...]: a forecast of the example scene with `cv`
  local name="$1"; shift
  as "$name" predict --scene "$SCENE" --model cv --format json --timeout-ms 1500 "$@" &&
    jq -e '.agents | length > 0' "$WORK/$name.out" >/dev/null 2>&1
}
healthy() {
  local name="$1"; shift
  as "$name" health --format json --timeout-ms 1500 "$@" &&
    jq -e 'length == 1' "$WORK/$name.out" >/dev/null 2>&1
}

expect ok planner "planner predicts" - predicts planner
expect ok monitor-health "monitor reads health" - healthy monitor-health -- 'transport/auth/usrpwd/user:"monitor"'
expect fail monitor-predict "monitor predicts" "no reply on neurosym/v1/predict/cv" predicts monitor-predict -- 'transport/auth/usrpwd/user:"monitor"'
expect fail no-certificate "no client certificate" "opening the zenoh session: Unable to connect" predicts no-certificate -- \
  'transport/link/tls/connect_certificate:null' 'transport/link/tls/connect_private_key:null'
expect fail foreign-ca "certificate of another CA" "opening the zenoh session: Unable to connect" predicts foreign-ca -- \
  "transport/link/tls/connect_certificate:$(q "$WORK/other/neurosym-client.pem")" \
  "transport/link/tls/connect_private_key:$(q "$WORK/other/neurosym-client-key.pem")"
expect fail wrong-password "wrong password" "opening the zenoh session: Unable to connect" predicts wrong-password -- 'transport/auth/usrpwd/password:"wrong"'
expect fail no-credentials "no user/password" "opening the zenoh session: Unable to connect" predicts no-credentials -- \
  'transport/auth/usrpwd/user:null' 'transport/auth/usrpwd/password:null'
ENDPOINT=tcp/127.0.0.1:7448 expect fail tcp "plain TCP" "opening the zenoh session: Unable to connect" predicts tcp -- 'transport/link/protocols:["tcp"]'
# ROS 2 (docs/ros2.md, "Access"): a robot's tracked people in, predictions back; a planner may not
# publish tracks. The independent rmw_zenoh node (tests/ros2/rmw_node.py) over the same TLS and
# credentials; skipped with a message where its Python packages cannot be had.
robot() { # robot CASE USER: one People message out, its PredictedObjects and MarkerArray back
  # (rc 3 if fewer than both: the two topics' samples may arrive in either order)
  local name="$1" user="$2"
  printf '[{"stamp": 1.0, "frame_id": "map", "type": "people", "objects": [{"id": "p", "x": 1.0, "y": 2.0}]}]' >"$WORK/frames.json"
  ip netns exec "$NS" timeout 40 python3 "$ROOT/tests/ros2/rmw_node.py" run --frames "$WORK/frames.json" \
    --connect "$ROUTER" --config "$ROOT/deploy/zenoh-client-secure.json5" --expect 2 --linger-s 4 \
    --settle-s 2 \
    --cfg "transport/link/tls/root_ca_certificate:$(q "$T/ca.pem")" \
    --cfg "transport/link/tls/connect_certificate:$(q "$T/neurosym-client.pem")" \
    --cfg "transport/link/tls/connect_private_key:$(q "$T/neurosym-client-key.pem")" \
    --cfg "transport/auth/usrpwd/user:$(q "$user")" --cfg "transport/auth/usrpwd/password:$(q "$PASS")" \
    >"$WORK/$name.out" 2>&1 || { echo "rmw_node exit $?" >>"$WORK/$name.out"; return 1; }
  grep -q '"PredictedObjects"' "$WORK/$name.out"
}
if python3 -c "import rosbags, zenoh" 2>/dev/null; then
  expect ok ros2-robot "a robot gets predictions for its tracked people" - robot ros2-robot robot
  expect fail ros2-planner "a planner publishes tracks" "rmw_node exit 3" robot ros2-planner planner
else
  log "SKIPPED ros2 cases: python3 cannot import rosbags and zenoh (pip install --user -r tests/ros2/requirements.txt)"
fi
# Last: the planner still works (the failures above were theirs, not the router's).
expect ok planner-again "planner predicts again" - predicts planner-again

if [ "$FAILED" -ne 0 ]; then KEEP_WORK=1; log "FAILED; logs kept in $WORK"; exit 1; fi
log "all access cases as expected"
