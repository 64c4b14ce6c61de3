# shellcheck shell=bash
# The container engine for the scripts in tests/containers (sourced, not run). The caller defines
# `log MESSAGE` and `skip MESSAGE` (which exits).
#
#   engine_start BIP NAME   uses a running docker daemon; else installs docker.io and
#                           docker-compose with apt-get when missing, starts dockerd with its
#                           default bridge on BIP (a 10.x CIDR of the caller's own; the caller's
#                           containers use networks of their own) and logs to /tmp/NAME-dockerd.log.
#                           Calls skip where no engine can run.
#   engine_stop             stops the dockerd that engine_start started, nothing else.

ENGINE_STARTED=""

engine_start() {
  local bip="$1" name="$2"
  if ! command -v docker >/dev/null || ! command -v docker-compose >/dev/null; then
    command -v apt-get >/dev/null || skip "no docker and no apt-get to install it"
    log "installing docker.io and docker-compose"
    { apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq docker.io docker-compose; } \
      >"/tmp/$name-apt.log" 2>&1 || skip "cannot install docker (see /tmp/$name-apt.log)"
  fi
  docker info >/dev/null 2>&1 && return 0
  command -v dockerd >/dev/null || skip "no docker daemon running and no dockerd to start"
  log "starting dockerd"
  dockerd --bip "$bip" >"/tmp/$name-dockerd.log" 2>&1 &
  ENGINE_STARTED=$!
  for _ in $(seq 1 60); do docker info >/dev/null 2>&1 && return 0; sleep 0.5; done
  kill "$ENGINE_STARTED" 2>/dev/null || true
  ENGINE_STARTED=""
  skip "dockerd does not start here: $(tail -2 "/tmp/$name-dockerd.log" | tr '\n' ' ')"
}

engine_stop() {
  [ -n "$ENGINE_STARTED" ] || return 0
  kill "$ENGINE_STARTED"
  wait "$ENGINE_STARTED" 2>/dev/null || true
  ENGINE_STARTED=""
}
