#!/usr/bin/env bash
# The Kubernetes manifests (deploy/k8s/) run, not only validated: `podman kube play` (Debian's
# podman 4.3, installed with apt-get when missing) plays zenohd.yaml and server.yaml with the
# scratch images (deploy/docker/build.sh, built with podman itself: no registry, no docker) on a
# podman network of its own (10.95.0.0/24), and a planner on the host checks:
#
#   up        the router pod accepts TCP on 7447 (its tcpSocket probes, done from the host as the
#             kubelet does them); both replica pods (the Deployment's 2 replicas) pass their
#             liveness probe as podman runs it (`podman healthcheck run`, then the health status
#             podman records) and their readiness probe (`podman exec ... probe`, exit 0); both
#             are `ok` through the router (`neurosym health`)
#   model     the shipped models/default.safetensors copied into the PVC's volume (the images
#             carry no model): both replicas serve it
#   predict   10 forecasts from the host through the router, each by `default` at the shipped
#             file's version: 4 agents, K = 20 samples of 12 steps
#   liveness  replica 0's probe port blocked (iptables in its pod's network namespace): its
#             liveness probe fails 3 times (failureThreshold) and podman restarts the container
#             (what the kubelet does; where podman 4.3 stops the whole pod instead, a race with
#             its pod exit policy, the script starts the pod again and says so); unblocked, it
#             is healthy and serves the model again
#   down      podman kube down, the volumes and the network: nothing left
#
# podman does not model everything the manifests say (docs/operations.md, "The Kubernetes
# manifests under podman"); what this script changes or does in its place, on temporary copies
# only (the manifests stay as they are and pass deploy/k8s/validate.sh):
#
#   - the images are tagged :kube (not :latest) in podman's own store;
#   - Service `zenohd`: podman ignores Services; the router pod gets the network alias `zenohd`
#     (and a fixed IP), so the replicas' `-e tcp/zenohd:7447` resolves through podman's DNS;
#   - exec liveness probes: podman 4.3 runs them as `/bin/sh -c "CMD || exit 1"`, and the server
#     image (FROM scratch) has no shell: the copy mounts the host's dash (which needs only the
#     libc and loader the image already holds) read-only at /bin/sh; the probe command itself is
#     unchanged;
#   - the router's tcpSocket probes: podman 4.3 turns them into `nc -z -v "" 0` inside the
#     container (no nc, no shell there, and a named port read as 0): the copy drops them and the
#     script connects from the host instead, as the kubelet does;
#   - the router's containerPort: podman 4.3 publishes it on the host (0.0.0.0:7447), which
#     Kubernetes does not do (and which fails where the port is taken): the copy drops it;
#   - readiness probes: podman ignores them; the script runs the readiness command itself;
#   - health checks are scheduled by systemd timers, and where systemd is not PID 1 (as here)
#     nothing runs them: the script calls `podman healthcheck run`, which also applies podman's
#     on-failure action (restart, from the Deployment's restartPolicy Always);
#   - podman's rootful defaults of 1048576 open files and processes exceed what some hosts (this
#     VM) allow, and runc fails with EPERM: a containers.conf of the script's own
#     (CONTAINERS_CONF) sets nofile to the shell's hard limit and nproc to 4096.
#
#   tests/containers/podman-kube.sh
#
# Exit 0: every check passed, or podman cannot run here (SKIPPED, loudly); 1: a check failed;
# 2: a setup error. Everything it started is torn down at the end, also on failure (`podman kube
# down`, the volumes, the network, the images). Report: $CARGO_TARGET_DIR/podman-kube-report.md.
#
# Needs: root, nsenter, jq, flock, dash, podman + catatonit + iptables (installed with apt-get
# when missing), the release binaries ($NEUROSYM_BIN, default $CARGO_TARGET_DIR/release: the
# neurosym CLI and neurosym-bundle) and zenohd 1.10.2 ($ZENOHD). One run at a time (the pod
# names come from the manifests): a second waits on a lock.
set -euo pipefail

ROOT="$(cd "$(dirname "$0")/../.." && pwd)"
BIN="${NEUROSYM_BIN:-${CARGO_TARGET_DIR:-$ROOT/target}/release}"
export ZENOHD="${ZENOHD:-$(command -v zenohd || echo "$HOME/.cache/neurosym/zenohd-1.10.2-tcp-tls/bin/zenohd")}"
TAG="kube"
NET="nsym-kube"
SUBNET="10.95.0.0/24" # not tests/containers/run.sh's 10.88.x / 10.89.0, nor load.sh's 10.93.x / 10.94.0
ROUTER_IP="10.95.0.2"
ROUTER="tcp/$ROUTER_IP:7447"
# The names podman gives what the manifests declare (Deployment NAME: pods NAME-pod-I, containers
# NAME-pod-I-CONTAINER; a PVC: a volume of its name; a ConfigMap volume: a volume of its name).
ROUTER_CTR="zenohd-pod-0-zenohd"
SERVER_PODS=(neurosym-server-pod-0 neurosym-server-pod-1)
SERVER_CTRS=(neurosym-server-pod-0-neurosym-server neurosym-server-pod-1-neurosym-server)
VOLUMES=(neurosym-models neurosym-server)
SCENE="$ROOT/examples/scene-crossing.json"

LOG_TAG=podman-kube
# shellcheck source=../script-lib.sh
. "$ROOT/tests/script-lib.sh"
ms() { date +%s%3N; }
secs_since() { awk -v a="$1" -v b="$(ms)" 'BEGIN { printf "%.1f", (b - a) / 1000 }'; }

[ "$(id -u)" = 0 ] || skip "needs root (rootful podman, nsenter, iptables)"
for tool in jq nsenter flock dash; do command -v "$tool" >/dev/null || die "$tool missing"; done
for b in neurosym neurosym-bundle; do [ -x "$BIN/$b" ] || die "$BIN/$b missing (cargo build --release -p neurosym-client -p neurosym-bundle)"; done

# ---- podman: installed when missing ----
t_install=$(ms) installed="podman already installed"
# catatonit: the pods' infra process; iptables: what netavark sets the network up with.
if ! command -v podman >/dev/null || ! command -v catatonit >/dev/null || ! command -v iptables >/dev/null; then
  command -v apt-get >/dev/null || skip "no podman (or catatonit, iptables) and no apt-get to install it"
  log "installing podman, catatonit and iptables"
  { apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq podman catatonit iptables; } \
    >/tmp/nsym-kube-apt.log 2>&1 || skip "cannot install podman (see /tmp/nsym-kube-apt.log)"
  installed="podman installed in $(secs_since "$t_install") s"
fi

exec 9>/tmp/nsym-podman-kube.lock
flock -w 600 9 || die "another podman-kube.sh run holds /tmp/nsym-podman-kube.lock"

WORK="$(mktemp -d /tmp/nsym-kube.XXXXXX)"
trap 'rm -rf "$WORK"' EXIT # until the teardown below takes over
export CONTAINERS_CONF="$WORK/containers.conf"
printf '[containers]\ndefault_ulimits = ["nofile=%s:%s", "nproc=4096:4096"]\n' \
  "$(ulimit -Hn)" "$(ulimit -Hn)" >"$CONTAINERS_CONF"
podman info >"$WORK/info.txt" 2>&1 || skip "podman does not run here: $(tail -2 "$WORK/info.txt" | tr '\n' ' ')"
PODMAN_VERSION="$(podman version --format '{{.Client.Version}}')"
log "podman $PODMAN_VERSION (network backend $(podman info --format '{{.Host.NetworkBackend}}'), runtime $(podman info --format '{{.Host.OCIRuntime.Name}}'))"

# ---- the manifests, as podman gets them (temporary copies, see the header) ----
K8S="$WORK/k8s"
mkdir -p "$K8S"
sed 's/^\(          image: [a-z-]*\):latest$/\1:'"$TAG"'/' "$ROOT/deploy/k8s/zenohd.yaml" |
  awk '/^          (ports|readinessProbe|livenessProbe):$/ { skip = 1; next } skip && /^            / { next } { skip = 0; print }' \
    >"$K8S/zenohd.yaml"
DASH="$(readlink -f "$(command -v dash)")"
sed -e 's/^\(          image: [a-z-]*\):latest$/\1:'"$TAG"'/' \
  -e '/^          volumeMounts:$/a\            - {name: podman-sh, mountPath: /bin/sh, readOnly: true}' \
  -e '/^      volumes:$/a\        - {name: podman-sh, hostPath: {path: '"$DASH"', type: File}}' \
  "$ROOT/deploy/k8s/server.yaml" >"$K8S/server.yaml"
# The anchors must have matched exactly once each (else the manifests changed: update this).
[ "$(grep -c "image: zenohd:$TAG\$" "$K8S/zenohd.yaml")" = 1 ] &&
  ! grep -q -e 'Probe:' -e 'containerPort' "$K8S/zenohd.yaml" &&
  [ "$(grep -c "image: neurosym-server:$TAG\$" "$K8S/server.yaml")" = 1 ] &&
  [ "$(grep -c 'podman-sh' "$K8S/server.yaml")" = 2 ] &&
  grep -q 'livenessProbe:' "$K8S/server.yaml" || {
  diff "$ROOT/deploy/k8s/zenohd.yaml" "$K8S/zenohd.yaml" >&2
  diff "$ROOT/deploy/k8s/server.yaml" "$K8S/server.yaml" >&2
  die "the podman copies of deploy/k8s/*.yaml did not come out as expected (the differences above)"
}
# dash must find its libraries in the image, which holds those of neurosym-bundle.
bundle_libs="$(ldd "$BIN/neurosym-bundle")"
for lib in $(ldd "$DASH" | awk '$2 == "=>" { print $3 } $1 ~ /^\// { print $1 }'); do
  grep -qF "$lib" <<<"$bundle_libs" || die "$DASH needs $lib, which the server image lacks"
done

# ---- teardown: on every exit ----
DOWN_TIMES=""
podman_down() { # what is not there is fine; DOWN_TIMES: the seconds each step took
  local t
  t=$(ms); podman kube down "$K8S/server.yaml" >>"$WORK/down.log" 2>&1 || true
  DOWN_TIMES="server.yaml $(secs_since "$t") s"
  t=$(ms); podman kube down "$K8S/zenohd.yaml" >>"$WORK/down.log" 2>&1 || true
  DOWN_TIMES+=", zenohd.yaml $(secs_since "$t") s"
  t=$(ms); podman volume rm -f "${VOLUMES[@]}" >>"$WORK/down.log" 2>&1 || true
  podman network rm -f "$NET" >>"$WORK/down.log" 2>&1 || true
  DOWN_TIMES+=", volumes and network $(secs_since "$t") s"
}
# keep_diagnostics: the containers' logs and states, taken while they still exist (before the
# down check or the teardown).
keep_diagnostics() {
  [ -z "${DIAGNOSED:-}" ] || return 0
  DIAGNOSED=1 KEEP_WORK=1
  for c in "$ROUTER_CTR" "${SERVER_CTRS[@]}"; do
    podman logs "$c" >"$WORK/$c.log" 2>&1
    podman inspect "$c" >"$WORK/$c.inspect.json" 2>&1
  done
  podman pod ps >"$WORK/pods.txt" 2>&1
  podman ps -a >"$WORK/ps.txt" 2>&1
}
cleanup() {
  local rc=$?
  set +e
  [ "$rc" = 0 ] || keep_diagnostics
  podman_down
  podman image rm "localhost/neurosym-server:$TAG" "localhost/zenohd:$TAG" >/dev/null 2>&1
  if [ -n "${KEEP_WORK:-}" ]; then log "logs kept in $WORK"; else rm -rf "$WORK"; fi
}
trap cleanup EXIT
trap 'exit 2' INT TERM

# Left over from an interrupted run: the same names would clash (a PVC's volume must not exist).
podman_down

# ---- the images, built with podman (FROM scratch, as deploy/docker/build.sh builds them) ----
t_build=$(ms)
DOCKER=podman TAG="$TAG" NEUROSYM_BIN="$BIN" IMAGES="neurosym-server zenohd" \
  "$ROOT/deploy/docker/build.sh" >"$WORK/images.txt" 2>&1 || { cat "$WORK/images.txt" >&2; die "building the images failed"; }
build_s=$(secs_since "$t_build")
server_mb="$(podman image inspect -f '{{.Size}}' "localhost/neurosym-server:$TAG" | awk '{ printf "%.1f", $1 / 1e6 }')"
# A container at all (the runtime, the rlimits, the store): where none runs, podman cannot run here.
podman run --rm --network none "localhost/zenohd:$TAG" --version >"$WORK/trial.txt" 2>&1 ||
  skip "podman cannot run a container here: $(tail -2 "$WORK/trial.txt" | tr '\n' ' ')"

client() { "$BIN/neurosym" "$1" -c "$ROOT/deploy/zenoh-client.json5" -e "$ROUTER" "${@:2}"; }
health_is() { # JQ over `neurosym health --format json` (every replica, via the router)
  local out
  out="$(client health --format json --timeout-ms 1000 2>/dev/null || true)"
  [ -n "$out" ] && jq -e "$1" >/dev/null 2>&1 <<<"$out"
}
# wait_for WHAT SECONDS CMD...: polls CMD every 0.2 s until it succeeds.
wait_for() {
  local what="$1" deadline=$((SECONDS + $2)); shift 2
  while [ "$SECONDS" -lt "$deadline" ]; do "$@" && return 0; sleep 0.2; done
  log "timed out waiting for: $what"
  return 1
}
health_of() { podman inspect "$1" 2>/dev/null | jq -r '.[0].State | (.Health // .Healthcheck).Status // "none"' || echo gone; }
# live CTR: runs the container's health check (its liveness probe) once; 0 when podman then says healthy.
live() { podman healthcheck run "$1" >/dev/null 2>&1; [ "$(health_of "$1")" = healthy ]; }
both_live() { live "${SERVER_CTRS[0]}" && live "${SERVER_CTRS[1]}"; }
# ready CTR: the readiness probe's command, run as the kubelet would (podman ignores readiness).
ready() { podman exec "$1" /usr/local/bin/neurosym-server probe >/dev/null 2>&1; }
both_ready() { ready "${SERVER_CTRS[0]}" && ready "${SERVER_CTRS[1]}"; }
# router_live: its tcpSocket probe from the host, as the kubelet makes it (to the pod's IP).
router_live() { timeout 2 bash -c "exec 3<>/dev/tcp/$ROUTER_IP/7447" 2>/dev/null; }

# ---- up: podman kube play ----
podman network create --subnet "$SUBNET" "$NET" >/dev/null
t_up=$(ms)
podman kube play --network "$NET:alias=zenohd,ip=$ROUTER_IP" "$K8S/zenohd.yaml" >"$WORK/play.log" 2>&1 ||
  { cat "$WORK/play.log" >&2; die "podman kube play zenohd.yaml failed"; }
podman kube play --network "$NET" "$K8S/server.yaml" >>"$WORK/play.log" 2>&1 ||
  { cat "$WORK/play.log" >&2; die "podman kube play server.yaml failed"; }
play_s=$(secs_since "$t_up")
pods="$(podman pod ps --format '{{.Name}}' | sort | tr '\n' ' ')"
ok=1
wait_for "the router accepts TCP on $ROUTER_IP:7447" 30 router_live || ok=0
router_s=$(secs_since "$t_up")
[ "$ok" = 1 ] && { wait_for "both replicas pass their liveness probe" 60 both_live || ok=0; }
live_s=$(secs_since "$t_up")
[ "$ok" = 1 ] && { wait_for "both replicas pass their readiness probe" 30 both_ready || ok=0; }
[ "$ok" = 1 ] && { wait_for "both replicas ok through the router" 30 \
  health_is 'length == 2 and all(.[]; .status == "ok")' || ok=0; }
up_s=$(secs_since "$t_up")
if [ "$ok" = 1 ]; then
  states="$(for c in "${SERVER_CTRS[@]}"; do printf '%s %s, ' "$c" "$(health_of "$c")"; done)"
  record up PASS "pods: ${pods% }; router TCP after ${router_s} s; liveness: ${states%, } after ${live_s} s; readiness exit 0; 2 replicas ok through the router after ${up_s} s (kube play ${play_s} s)"
else
  record up FAIL "pods: ${pods% }; router $(router_live && echo accepts || echo refuses) TCP; $(for c in "${SERVER_CTRS[@]}"; do printf '%s %s ' "$c" "$(health_of "$c")"; done)"
  log "FAILED: the pods did not come up"
  exit 1
fi
# What podman made of the security context and the resources (replica 0).
pid0="$(podman inspect -f '{{.State.Pid}}' "${SERVER_CTRS[0]}")"
sec="$(podman inspect "${SERVER_CTRS[0]}" | jq -r '.[0] | "user \(.Config.User), read-only root fs \(.HostConfig.ReadonlyRootfs), \(.HostConfig.SecurityOpt | join(",")), cpu \(.HostConfig.CpuQuota / .HostConfig.CpuPeriod), memory limit \(.HostConfig.Memory / 1048576) MiB, restart policy \(.HostConfig.RestartPolicy.Name), stop timeout \(.Config.StopTimeout) s"'), effective capabilities $(awk '/^CapEff/ { print $2 }' "/proc/$pid0/status")"

# ---- model: the shipped default into the PVC's volume (the images carry none) ----
t_model=$(ms)
VOLUME_DIR="$(podman volume inspect -f '{{.Mountpoint}}' neurosym-models)"
before=$(client health --format json --timeout-ms 1000 | jq '[.[].models] | min')
cp "$ROOT/models/default.safetensors" "$VOLUME_DIR/default.safetensors.tmp"
mv "$VOLUME_DIR/default.safetensors.tmp" "$VOLUME_DIR/default.safetensors"
SERVING="length == 2 and all(.[]; .models == $((before + 1)) and .status == \"ok\")"
if wait_for "both replicas serve the shipped default" 30 health_is "$SERVING"; then
  VER="$(client models --format json --timeout-ms 2000 2>/dev/null |
    jq -r '[.models[] | select(.name == "default" and .file == "/models/default.safetensors")][0] | "\(.version) \(.architecture)"')"
  ARCH="${VER#* }" VER="${VER%% *}"
  record model PASS "both replicas serve /models/default.safetensors ($ARCH, version $VER) $(secs_since "$t_model") s after the copy"
else
  record model FAIL "the replicas did not load models/default.safetensors from the volume"
  VER="?"
fi

# ---- predict: forecasts from the host through the router, by the shipped default ----
# forecasts N NAME: how many of N predicts came back by `default` at $VER, 4 agents, K = 20 of 12 steps.
forecasts() {
  local n=0 i
  for i in $(seq 1 "$1"); do
    client predict --scene "$SCENE" --format json --timeout-ms 2000 >"$WORK/$2-$i.json" 2>>"$WORK/$2.log" &&
      jq -e --arg v "$VER" '.model.name == "default" and .model.version == $v and (.agents | length == 4)
        and all(.agents[]; (.samples | length == 20)
          and all(.samples[]; length == 12 and all(.[]; length == 2 and all(.[]; type == "number"))))' \
        "$WORK/$2-$i.json" >/dev/null && n=$((n + 1))
  done
  echo "$n"
}
n=$(forecasts 10 predict)
LINE="$(client predict --scene "$SCENE" --timeout-ms 2000 2>/dev/null | head -1)"
[ "$n" = 10 ] && v=PASS || v=FAIL
record predict "$v" "$n / 10 forecasts by default $VER (4 agents, K = 20, 12 steps); e.g. \`$LINE\`"

# ---- liveness: a replica whose probe does not answer is restarted ----
# The probe port is blocked in the pod's network namespace (the infra container's, which outlives
# the server container's restarts), so `probe --live` times out (exit 2) while the replica still
# serves zenoh: podman's health check fails, and after failureThreshold (3) failures in a row its
# on-failure action restarts the container (SIGTERM: it drains and exits 0, then starts again).
# podman 4.3 races there: kube play gives every pod the exit policy `stop`, so when the restart
# stops the pod's only container, podman may stop the pod's infra container too before the
# restart starts it again, and the restart fails, leaving the pod stopped (about one run in
# three here). The script then starts the pod again, as the kubelet would have restarted the
# container, and says so; the check still requires the health check's restart to have stopped
# the container cleanly (exit 0).
# The rule is set and removed through the server container's own PID, looked up at each call, and
# removal is retried while the script waits for the replica: CI (stop 36) hit the race with the
# infra's PID gone after the restart (nsenter could not open it), so the rule stayed in the
# namespace, which had outlived that process, and the restarted replica failed its probes until
# the script gave up.
c0="${SERVER_CTRS[0]}"
infra_ctr="$(podman pod inspect -f '{{.InfraContainerID}}' "${SERVER_PODS[0]}")"
infra_pid() { podman inspect -f '{{.State.Pid}}' "$infra_ctr"; }
infra_pid0="$(infra_pid)"
block() { nsenter -t "$(podman inspect -f '{{.State.Pid}}' "$c0")" -n iptables "$1" INPUT -p tcp --dport 7449 -j DROP; }
started="$(podman inspect -f '{{.State.StartedAt}}' "$c0")"
t_live=$(ms)
block -I
# Failures inside the start period (initialDelaySeconds: 10 s after the start) do not count.
fails=0 streak=0 restarted=0 seen=""
while [ "$fails" -lt 8 ]; do
  podman healthcheck run "$c0" >/dev/null 2>&1 || fails=$((fails + 1))
  st="$(podman inspect "$c0" | jq -r '.[0].State | (.Health // .Healthcheck) | "\(.Status) \(.FailingStreak)"')"
  case " $seen " in *" ${st% *} "*) ;; *) seen="$seen ${st% *}" ;; esac
  [ "${st#* }" -le "$streak" ] || streak="${st#* }"
  if [ "$(podman inspect -f '{{.State.StartedAt}}' "$c0")" != "$started" ]; then restarted=1; break; fi
  if [ "$(podman inspect -f '{{.State.Status}}' "$c0")" != running ]; then restarted=2; break; fi
done
restart_s=$(secs_since "$t_live")
how="restarted by podman"
[ "$restarted" != 0 ] || how="not restarted"
# start_pod_again CODE: starts the replica's pod again after the race, only where the replica
# exited cleanly (CODE, its exit code, 0: podman's restart stopped it, it drained).
start_pod_again() { [ "$1" = 0 ] && podman pod start "${SERVER_PODS[0]}" >>"$WORK/play.log" 2>&1; }
exit_code() { podman inspect -f '{{.State.ExitCode}}' "$c0"; }
if [ "$restarted" = 2 ]; then
  code="$(exit_code)"
  how="stopped by podman's restart (exit code $code), whose start lost the race with the pod's exit policy (pod $(podman pod inspect -f '{{.State}}' "${SERVER_PODS[0]}")): pod started again by the script"
  if start_pod_again "$code"; then restarted=1; fi
fi
# unblocked_live: removes the rule from the namespace the server is in now (-D fails where the rule
# is not there: a new namespace, or removed by an earlier call), then checks both replicas.
# CI (stop 39) failed with the restart seen (a new start time) and the infra container changed,
# the replica never healthy again within 60 s and podman's health status left at `starting`: the
# same race, after the restart had started the container (the pod's exit policy then stopping the
# pod with it). Where the replica is found exited, the pod is started again once, as above, and
# the row says so; keep_diagnostics keeps what a failure looked like.
repaired=0
start_pod_if_exited() {
  [ "$repaired" = 0 ] && [ "$(podman inspect -f '{{.State.Status}}' "$c0")" = exited ] || return 0
  local code
  code="$(exit_code)"
  start_pod_again "$code" || return 0
  repaired=1
  how="$how, then stopped with its pod (exit code $code) after the restart: pod started again by the script"
}
unblocked_live() { start_pod_if_exited; block -D 2>/dev/null || true; both_live; }
[ "$(infra_pid)" = "$infra_pid0" ] || how="$how (the pod's infra container stopped or restarted with it)"
t_back=$(ms)
if [ "$restarted" = 1 ] && wait_for "the restarted replica healthy" 60 unblocked_live &&
  wait_for "both replicas serve the default again" 30 health_is "$SERVING"; then
  back_s=$(secs_since "$t_back")
  n=$(forecasts 4 after)
  [ "$n" = 4 ] && v=PASS || v=FAIL
  record liveness "$v" "probe port blocked: $fails failed liveness checks (health seen:$seen; those inside the 10 s start period not counted), $how at a failing streak of $streak after ${restart_s} s; unblocked: healthy and serving the default ${back_s} s later; $n / 4 forecasts after"
else
  { # where the replica's network namespace stands against its pod's, and what is in it
    p0="$(podman inspect -f '{{.State.Pid}}' "$c0")" pi="$(infra_pid)"
    echo "server pid $p0 netns $(readlink "/proc/$p0/ns/net"); infra pid $pi (was $infra_pid0) netns $(readlink "/proc/$pi/ns/net")"
    nsenter -t "$p0" -n iptables -S INPUT
    nsenter -t "$p0" -n ip -brief addr
    podman healthcheck run "$c0"
    echo "healthcheck exit $?"
  } >"$WORK/liveness.txt" 2>&1 || true
  record liveness FAIL "$how after $fails failed checks (failing streak $streak, health seen:$seen); now $(health_of "$c0"), container $(podman inspect -f '{{.State.Status}}' "$c0" 2>/dev/null || echo gone)"
fi

# ---- down: podman kube down, timed ----
[ "$FAILED" = 0 ] || keep_diagnostics
t_down=$(ms)
podman_down
down_s=$(secs_since "$t_down")
left_pods="$(podman pod ps --format '{{.Name}}' | grep -cxF -e zenohd-pod-0 -e "${SERVER_PODS[0]}" -e "${SERVER_PODS[1]}" || true)"
left_vols="$(podman volume ls -q | grep -cxF -e "${VOLUMES[0]}" -e "${VOLUMES[1]}" || true)"
[ "$left_pods$left_vols" = 00 ] && v=PASS || v=FAIL
record down "$v" "podman kube down, then the volumes and the network, in ${down_s} s ($DOWN_TIMES); left: $left_pods pods, $left_vols volumes"

finish podman-kube \
  "podman kube play ($(date -u +%Y-%m-%dT%H:%MZ)): deploy/k8s/zenohd.yaml + server.yaml, podman $PODMAN_VERSION," \
  "network $NET ($SUBNET, router alias zenohd at $ROUTER_IP); planner on the host. Server image ${server_mb} MB." \
  "Replica 0 as podman ran it: $sec." \
  "Times: $installed, image build ${build_s} s, up ${up_s} s, down ${down_s} s, total ${SECONDS} s."
