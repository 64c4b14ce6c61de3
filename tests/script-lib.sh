# shellcheck shell=bash
# Helpers of the test scripts in tests/faults and tests/containers (sourced, not run). The caller
# sets LOG_TAG (the name in its log lines) before sourcing.
#
#   log MESSAGE          a timestamped line on stderr: [TAG hh:mm:ss] MESSAGE
#   die MESSAGE          logs `error: MESSAGE`, exits 2 (a setup error)
#   skip MESSAGE         logs SKIPPED loudly, exits 0 (where the test cannot run here)
#   record CHECK RESULT DETAILS
#                        adds a row to ROWS (`| CHECK | DETAILS | RESULT |`), logs it; any RESULT
#                        other than PASS sets FAILED=1
#   finish NAME HEADER_LINE...
#                        writes the header lines and the ROWS table to $WORK/report.md, prints it,
#                        copies it to $CARGO_TARGET_DIR/NAME-report.md (else target/); exits 1
#                        (keeping $WORK: KEEP_WORK=1) if any check failed

ROWS=()
FAILED=0

log() { printf '[%s %s] %s\n' "$LOG_TAG" "$(date -u +%H:%M:%S)" "$*" >&2; }
die() { log "error: $*"; exit 2; }
skip() {
  log "************************************************************************"
  log "SKIPPED: $*"
  log "************************************************************************"
  exit 0
}

record() {
  ROWS+=("| $1 | $3 | $2 |")
  log "$1: $2 ($3)"
  [ "$2" = PASS ] || FAILED=1
}

finish() {
  local name="$1"
  shift
  {
    printf '%s\n' "$@"
    echo
    echo "| check | counts | result |"
    echo "|---|---|---|"
    printf '%s\n' "${ROWS[@]}"
  } >"$WORK/report.md"
  cat "$WORK/report.md"
  cp "$WORK/report.md" "${CARGO_TARGET_DIR:-$ROOT/target}/$name-report.md" 2>/dev/null || true
  if [ "$FAILED" -ne 0 ]; then
    KEEP_WORK=1
    log "FAILED; logs kept in $WORK"
    exit 1
  fi
  log "all $name checks passed"
}
