# Sourced by the side-by-side server benchmarks (perf-crowd.sh, perf-modes.sh, perf-overload.sh;
# perf-inproc.sh uses only the trainers' pause):
# alternating rounds over server binaries on loopback, training processes paused meanwhile.
#   ab_servers OUT_DIR ROUNDS RUNS_FUNCTION LABEL=SERVER_BIN [LABEL=SERVER_BIN ...]
# For each round and each LABEL=SERVER_BIN: starts SERVER_BIN on tcp/127.0.0.1:7447 (its log in
# OUT_DIR/server-LABEL.log), calls `RUNS_FUNCTION LABEL ROUND` (the server's pid in
# AB_SERVER_PID), stops it (SIGTERM). Training
# processes (`neurosym-train train sgan|darnn`) are paused with SIGSTOP before and resumed after.
# AB_SERVER_PREFIX (e.g. `taskset -c 0`) is put before each server's command line, AB_SERVER_ARGS
# (e.g. `--workers 1`) after it.
# trainers_pause / trainers_resume: SIGSTOP / SIGCONT to the training processes
# (`neurosym-train train sgan|darnn`), the ones paused kept in AB_TRAINER_PIDS.
trainers_pause() {
  AB_TRAINER_PIDS=$(pgrep -f " train (sgan|darnn) " | tr '\n' ' ' || true)
  [ -z "$AB_TRAINER_PIDS" ] || kill -STOP $AB_TRAINER_PIDS
}
trainers_resume() {
  [ -z "${AB_TRAINER_PIDS:-}" ] || kill -CONT $AB_TRAINER_PIDS
}
ab_servers() {
  local out=$1 rounds=$2 runs=$3 round spec label bin srv
  shift 3
  mkdir -p "$out"
  trainers_pause
  for round in $(seq 1 "$rounds"); do
    for spec in "$@"; do
      label=${spec%%=*}; bin=${spec#*=}
      ${AB_SERVER_PREFIX:-} "$bin" -l tcp/127.0.0.1:7447 ${AB_SERVER_ARGS:-} > "$out/server-$label.log" 2>&1 & srv=$!
      sleep 5
      AB_SERVER_PID=$srv "$runs" "$label" "$round"
      kill -TERM $srv; wait $srv
    done
  done
  trainers_resume
  return 0
}
