#!/usr/bin/env bash
# Soak test (issue 30, item 4; docs/operations.md, "Soak"): the deployment's topology held at half
# its capacity for hours, with everything that comes and goes in production coming and going, and
# the resources of every process sampled to show that nothing accumulates.
#
# Topology: a zenohd router and two neurosym-server replicas (client mode, --workers 1, a models
# folder each, starting with a copy of models/default.safetensors) on loopback, the deploy/
# configs, the router on tcp/127.0.0.1:$SOAK_PORT (default 17447; no multicast scouting anywhere).
# This is the topology of docs/operations.md and tests/faults/run.sh, so the router's session
# table is the one a deployment has; it runs on loopback rather than in network namespaces
# because the soak injects no link faults (and so needs no root).
#
# What runs, for SOAK_SECONDS (default 7200) after the capacity is measured:
#   load     the topology's closed-loop capacity is measured first (16 in flight, 5 s, the
#            default model, N = SOAK_AGENTS = 10 agents, K = SOAK_SAMPLES = 20; as the fault
#            tests do), then SOAK_LOAD % of it (default 50; or SOAK_RATE queries/s) is held open
#            loop by SOAK_LANES (default 2) lanes of chained `neurosym load` runs, each run a new
#            client (a new zenoh session) of SOAK_RUN_SECONDS (default 120; the second lane's
#            first run is half as long, so the lanes reconnect at different times and the load
#            never stops), one retry, 2 s per-attempt timeout, a new scene seed per run, no
#            warm-up (every query is counted);
#   streams  every SOAK_STREAM_SECONDS (default 20) a stream client (`neurosym stream`, a new
#            session and a new stream name, bincode and JSON in turn) replays SOAK_STREAM_FRAMES
#            (default 10) frames of the ZARA1 test file at their own rate (0.4 s apart), then
#            leaves; the replicas drop the stream after their idle timeout (60 s);
#   swaps    every SOAK_SWAP_SECONDS (default 600) `default.safetensors` is replaced in both
#            replicas' folders (a copy as *.tmp, then a rename) by the next file of
#            SOAK_SWAP_MODELS (default: the released SGAN ZARA1 checkpoint, then the shipped
#            default, in turn);
#   samples  every SOAK_SAMPLE_SECONDS (default 60), for the router and each replica: RSS
#            (VmRSS), open fds (/proc/PID/fd), threads, established TCP connections owned by the
#            process (socket inodes of /proc/PID/fd matched in /proc/PID/net/tcp{,6}), zenoh
#            sessions and, for the replicas, the streams they hold (`neurosym stats`). Zenoh
#            sessions: the router's are counted in its admin space (a query on `@/*/router`,
#            its `sessions` list, less the querying session; python3 with eclipse-zenoh, else
#            its TCP connections); a replica's are its established TCP connections (a client-mode
#            session keeps one link to the router).
#
# Pass (every check below; exit 0), else fail (exit 1); 2: a setup error. After the warm-up (the
# first SOAK_WARMUP_SECONDS, default 10 % of SOAK_SECONDS or the first four swaps, whichever is
# longer), for each process and series, the
# growth = median of the last W samples - median of the first W samples after the warm-up
# (W = 10 % of those samples, at least 3) must stay within:
#   RSS       max(SOAK_RSS_MIB = 8 MiB, SOAK_RSS_PCT = 10 % of the first window's median)
#             (the three processes hold 15-30 MiB here, so 8 MiB is over a quarter of each)
#   fds       SOAK_FDS = 8
#   threads   SOAK_THREADS = 4
#   sessions  SOAK_SESSIONS = 2
#   streams   SOAK_STREAMS = 2 (replicas)
# (the least-squares slope of each series is reported too, per hour, for reading, not judged);
# every load run must have ended with a JSON report whose books balance (forecasts + failures +
# lost = sent) and lost = 0, failures (answered with an error code or timed out after the retry)
# at most SOAK_MAX_FAILED_PPM (default 0) per million queries sent; every stream client must have
# connected and published its frames, and each replica must have received every frame published,
# accepted the frames of the streams it owns and left the others (accepted + elsewhere =
# received), answered every accepted frame (a forecast, a forecast superseded by a newer frame,
# or an error reply) and held no stream after the load; over both replicas every frame accepted
# once and every stream dropped once by the idle timeout (each stream has one owner); every swap must have been loaded by both replicas (`model loaded` in their
# logs), no file rejected; once the clients are gone the router holds exactly the two replicas'
# sessions; the three processes must still be alive at the end.
#
# Output under SOAK_DIR (default $CARGO_TARGET_DIR/soak, i.e. target/soak): soak.csv (the
# samples), runs.csv (one line per load run), streams.csv (one per stream client), swaps.csv,
# logs/ (router, replicas, load testers) and the replicas' model folders; the Markdown report goes
# to SOAK_REPORT (default $CARGO_TARGET_DIR/soak-report.md). Plot: scripts/plot-soak.py
# SOAK_DIR/soak.csv docs/img/soak.png.
#
# Needs: zenohd 1.10.2 ($ZENOHD, on PATH, or ~/.cache/neurosym/zenohd-1.10.2-tcp-tls/bin/zenohd),
# the release binaries neurosym-server and neurosym ($NEUROSYM_BIN, default
# $CARGO_TARGET_DIR/release), jq, python3 (+ eclipse-zenoh for the router's admin space).
set -euo pipefail
# The whole script is one compound command ({ ...; exit; }), which bash reads in full before it
# runs any of it: editing this file cannot disturb a soak in progress. That is also why it is
# one file of over 500 lines (the header above is the soak's specification) rather than a few.
{

ROOT="$(cd "$(dirname "$0")/.." && pwd)"
TARGET="${CARGO_TARGET_DIR:-$ROOT/target}"
BIN="${NEUROSYM_BIN:-$TARGET/release}"
ZENOHD="${ZENOHD:-$(command -v zenohd || echo "$HOME/.cache/neurosym/zenohd-1.10.2-tcp-tls/bin/zenohd")}"
DURATION="${SOAK_SECONDS:-7200}"       # seconds of load
LOAD_PCT="${SOAK_LOAD:-50}"            # % of the measured capacity
RATE="${SOAK_RATE:-}"                  # queries per second (empty: SOAK_LOAD % of the capacity)
LANES="${SOAK_LANES:-2}"               # concurrent chains of load runs
RUN_S="${SOAK_RUN_SECONDS:-120}"       # seconds per load run (a new client each; <= 3600)
AGENTS="${SOAK_AGENTS:-10}"            # agents per scene
SAMPLES="${SOAK_SAMPLES:-20}"          # samples K
TIMEOUT_MS="${SOAK_TIMEOUT_MS:-2000}"  # per-attempt timeout
SWAP_S="${SOAK_SWAP_SECONDS:-600}"     # seconds between model swaps
SAMPLE_S="${SOAK_SAMPLE_SECONDS:-60}"  # seconds between resource samples
STREAM_S="${SOAK_STREAM_SECONDS:-20}"  # seconds between stream clients
STREAM_FRAMES="${SOAK_STREAM_FRAMES:-10}"
# The warm-up holds the first four model swaps: glibc's heap grows over a server's first swaps and
# then holds (scripts/swap-rss.sh: +2.7-3.0 MiB by the fourth swap, under 0.6 MiB over the next 20).
WARMUP_S="${SOAK_WARMUP_SECONDS:-$(( DURATION / 10 > 4 * SWAP_S ? DURATION / 10 : 4 * SWAP_S ))}"
PORT="${SOAK_PORT:-17447}"
DIR="${SOAK_DIR:-$TARGET/soak}"
REPORT="${SOAK_REPORT:-$TARGET/soak-report.md}"
SWAP_MODELS="${SOAK_SWAP_MODELS:-$ROOT/data/sgan-released/sgan-20vp-20/zara1_12.safetensors $ROOT/models/default.safetensors}"
REPLAY="${SOAK_REPLAY:-$ROOT/data/eth_ucy/zara1/test/crowds_zara01.txt}"
RSS_MIB="${SOAK_RSS_MIB:-8}" RSS_PCT="${SOAK_RSS_PCT:-10}"
FDS_MAX="${SOAK_FDS:-8}" THREADS_MAX="${SOAK_THREADS:-4}" SESSIONS_MAX="${SOAK_SESSIONS:-2}"
STREAMS_MAX="${SOAK_STREAMS:-2}" MAX_FAILED_PPM="${SOAK_MAX_FAILED_PPM:-0}"
IDLE_TIMEOUT_S=60                      # stream.idle_timeout_s of deploy/server.example.toml
DEFAULT_MODEL="$ROOT/models/default.safetensors"
ENDPOINT="tcp/127.0.0.1:$PORT"
TAG="$$"

log() { printf '[soak %s] %s\n' "$(date -u +%H:%M:%S)" "$*" >&2; }
die() { log "error: $*"; exit 2; }

# ---- preconditions ----
[ -x "$ZENOHD" ] || die "zenohd not found (set ZENOHD=/path/to/zenohd; .ci/run builds it)"
"$ZENOHD" --version 2>/dev/null | grep -q '1\.10\.2' || die "$ZENOHD is not zenohd 1.10.2"
for b in neurosym-server neurosym; do [ -x "$BIN/$b" ] || die "$BIN/$b missing (cargo build --release)"; done
command -v jq >/dev/null || die "jq missing"
command -v python3 >/dev/null || die "python3 missing"
[ -f "$DEFAULT_MODEL" ] || die "the shipped default model $DEFAULT_MODEL missing"
[ -f "$REPLAY" ] || die "the stream clients' track file $REPLAY missing"
read -r -a MODELS <<<"$SWAP_MODELS"
for m in "${MODELS[@]}"; do [ -f "$m" ] || die "swap model $m missing"; done
[ "$RUN_S" -ge 10 ] && [ "$RUN_S" -le 3600 ] || die "SOAK_RUN_SECONDS must be 10..3600"
[ "$DURATION" -ge $((SAMPLE_S * 6)) ] || die "SOAK_SECONDS must cover at least 6 samples"
if ss -Htln "sport = :$PORT" 2>/dev/null | grep -q .; then die "port $PORT is in use (set SOAK_PORT)"; fi
SESS_SRC="admin space"
python3 -c 'import zenoh' 2>/dev/null || { SESS_SRC="TCP connections"; log "python3 has no zenoh module: router sessions counted as its TCP connections"; }

# Only the files this script writes are removed from an existing SOAK_DIR.
mkdir -p "$DIR"
rm -rf "$DIR/logs" "$DIR/runs" "$DIR/s1" "$DIR/s2" "$DIR"/{soak,runs,streams,swaps}.csv
mkdir -p "$DIR/logs" "$DIR/runs"
CSV="$DIR/soak.csv"

declare -A PID=() ZID=()
BG=()
cleanup() {
  set +e
  local p
  for p in "${BG[@]}"; do pkill -TERM -P "$p" 2>/dev/null; kill "$p" 2>/dev/null; done
  for p in "${BG[@]}"; do wait "$p" 2>/dev/null; done
  for name in s1 s2 router; do
    p="${PID[$name]:-}"
    [ -n "$p" ] || continue
    kill -TERM "$p" 2>/dev/null; wait "$p" 2>/dev/null
  done
}
trap cleanup EXIT
trap 'exit 2' INT TERM

# ---- topology ----
"$ZENOHD" -c "$ROOT/deploy/zenohd.json5" -l "$ENDPOINT" >>"$DIR/logs/router.log" 2>&1 &
PID[router]=$!
for i in 1 2; do
  mkdir -p "$DIR/s$i/models"
  cp "$DEFAULT_MODEL" "$DIR/s$i/models/default.safetensors"
  RUST_LOG=info,zenoh=warn "$BIN/neurosym-server" -c "$ROOT/deploy/zenoh-server.json5" -e "$ENDPOINT" \
    --serve-config "$ROOT/deploy/server.example.toml" --models-dir "$DIR/s$i/models" \
    --workers 1 >>"$DIR/logs/s$i.log" 2>&1 &
  PID[s$i]=$!
done

# client CMD...: a neurosym CLI command through the router.
client() { "$BIN/neurosym" "$1" -c "$ROOT/deploy/zenoh-client.json5" -e "$ENDPOINT" "${@:2}"; }

deadline=$((SECONDS + 30))
until [ "$(client health --format json 2>/dev/null | jq 'map(select(.status == "ok")) | length' 2>/dev/null)" = 2 ]; do
  [ "$SECONDS" -lt "$deadline" ] || die "the replicas did not come up (logs in $DIR/logs)"
  sleep 0.5
done
for i in 1 2; do
  ZID[s$i]=$(sed -n 's/.*serving on .* zid=\([0-9a-f]*\).*/\1/p' "$DIR/logs/s$i.log" | tail -1)
  [ -n "${ZID[s$i]}" ] || die "no zid in $DIR/logs/s$i.log"
done

# The router's sessions from its admin space, less the querying session's own.
cat >"$DIR/adminspace.py" <<'EOF'
import json, sys
import zenoh
conf = zenoh.Config()
conf.insert_json5("mode", '"client"')
conf.insert_json5("connect/endpoints", json.dumps([sys.argv[1]]))
conf.insert_json5("scouting/multicast/enabled", "false")
with zenoh.open(conf) as s:
    me = str(s.info.zid())
    n = None
    for r in s.get("@/*/router", timeout=5.0):
        if r.ok:
            body = json.loads(r.ok.payload.to_string())
            n = sum(1 for x in body.get("sessions", []) if x.get("peer") != me)
    if n is None:
        sys.exit(1)
    print(n)
EOF

# ---- capacity ----
client load --concurrency 16 --duration 5 --warmup 1 --agents "$AGENTS" --samples "$SAMPLES" \
  --format json >"$DIR/capacity.json" 2>"$DIR/logs/capacity.log" || die "the capacity run failed"
CAPACITY=$(jq '.ok_per_s | floor' "$DIR/capacity.json")
[ -n "$RATE" ] || RATE=$((CAPACITY * LOAD_PCT / 100))
[ "$RATE" -ge "$LANES" ] || die "capacity $CAPACITY/s gives no load"
LOAD_AT_START="$(cut -d' ' -f1-3 /proc/loadavg)"
log "capacity ${CAPACITY}/s (N = $AGENTS, K = $SAMPLES, 16 in flight); holding ${RATE}/s for ${DURATION} s in $LANES lanes"

# ---- sampling ----
# tcp_est PID: established TCP connections whose socket the process holds.
tcp_est() {
  local inodes
  inodes=$(find "/proc/$1/fd" -lname 'socket:*' -printf '%l\n' 2>/dev/null | tr -dc '0-9\n' || true)
  awk -v list="$inodes" 'BEGIN { n = split(list, a, "\n"); for (i = 1; i <= n; i++) s[a[i]] = 1 }
    FNR > 1 && $4 == "01" && ($10 in s) { c++ } END { print c + 0 }' \
    "/proc/$1/net/tcp" "/proc/$1/net/tcp6" 2>/dev/null || echo ""
}
# cpu_s PID: user + system CPU seconds so far.
cpu_s() { awk -v hz="$(getconf CLK_TCK)" '{ sub(/^.*\) /, ""); printf "%.1f", ($12 + $13) / hz }' "/proc/$1/stat"; }

echo "t_s,utc,phase,proc,pid,rss_kib,fds,threads,tcp,sessions,streams,cpu_s,load1" >"$CSV"
DEAD=""
# sample PHASE: one row per process.
sample() {
  local t utc load1 name pid rss fds thr tcp sess streams stats
  declare -A R=()
  t=$(( $(date +%s) - T0 )); utc=$(date -u +%H:%M:%S); load1=$(cut -d' ' -f1 /proc/loadavg)
  for name in router s1 s2; do
    pid=${PID[$name]}
    if [ ! -d "/proc/$pid" ]; then R[$name]="DEAD"; continue; fi
    rss=$(awk '/^VmRSS:/ { print $2 }' "/proc/$pid/status")
    thr=$(awk '/^Threads:/ { print $2 }' "/proc/$pid/status")
    fds=$(find "/proc/$pid/fd" -mindepth 1 -maxdepth 1 2>/dev/null | wc -l)
    tcp=$(tcp_est "$pid")
    R[$name]="$pid,$rss,$fds,$thr,$tcp,$(cpu_s "$pid")"
  done
  sess=""
  if [ "$SESS_SRC" = "admin space" ]; then
    sess=$(timeout 15 python3 "$DIR/adminspace.py" "$ENDPOINT" 2>>"$DIR/logs/adminspace.log" || true)
  fi
  stats=$(timeout 15 "$BIN/neurosym" stats -c "$ROOT/deploy/zenoh-client.json5" -e "$ENDPOINT" --format json 2>>"$DIR/logs/stats.log" || echo '[]')
  for name in router s1 s2; do
    if [ "${R[$name]}" = DEAD ]; then
      echo "$t,$utc,$1,$name,,,,,,,,,$load1" >>"$CSV"; continue
    fi
    IFS=, read -r pid rss fds thr tcp cpu <<<"${R[$name]}"
    if [ "$name" = router ]; then
      [ "$SESS_SRC" = "admin space" ] || sess="$tcp"
      echo "$t,$utc,$1,$name,$pid,$rss,$fds,$thr,$tcp,$sess,,$cpu,$load1" >>"$CSV"
    else
      streams=$(jq --arg z "${ZID[$name]}" '.[] | select(.zid == $z) | .streams.streams' <<<"$stats" 2>/dev/null || true)
      echo "$t,$utc,$1,$name,$pid,$rss,$fds,$thr,$tcp,$tcp,$streams,$cpu,$load1" >>"$CSV"
    fi
  done
}

sleep_until() { local d=$(( $1 - $(date +%s) )); [ "$d" -le 0 ] || sleep "$d"; }

# lane N RATE FIRST_S: chained load runs until the end of the soak.
lane() {
  local n=0 dur left rc out
  while :; do
    left=$(( END - $(date +%s) ))
    if [ "$n" -eq 0 ]; then dur=$3; else dur=$RUN_S; fi
    [ "$dur" -le "$left" ] || dur=$left
    [ "$dur" -ge 5 ] || break
    n=$((n + 1))
    out="$DIR/runs/l$1-$(printf %04d "$n").json"
    rc=0
    client load --rate "$2" --duration "$dur" --warmup 0 --retries 1 --timeout-ms "$TIMEOUT_MS" \
      --agents "$AGENTS" --samples "$SAMPLES" --seed $(( $1 * 100000 + n )) --format json \
      >"$out" 2>>"$DIR/logs/load-l$1.log" || rc=$?
    echo "$1,$n,$(( $(date +%s) - T0 )),$dur,$rc,$(basename "$out")" >>"$DIR/runs.csv"
  done
}

# The frame ids a stream may start at (leaving room for its frames).
mapfile -t FRAME_IDS < <(awk '{ printf "%d\n", $1 }' "$REPLAY" | sort -un | head -n -"$STREAM_FRAMES")
[ "${#FRAME_IDS[@]}" -gt 0 ] || die "$REPLAY has too few frames"

streamer() {
  local n=0 rc codec start line
  # Half a period off the samples' times, so that a sample sees the load clients, not a stream
  # client in passing.
  while [ $(( T0 + n * STREAM_S + STREAM_S / 2 + 15 )) -lt "$END" ]; do
    sleep_until $(( T0 + n * STREAM_S + STREAM_S / 2 ))
    n=$((n + 1))
    start=${FRAME_IDS[$(( (n * 37) % ${#FRAME_IDS[@]} ))]}
    if [ $((n % 2)) -eq 0 ]; then codec=json; else codec=bincode; fi
    rc=0
    client stream --stream "soak-$TAG-$n" --replay "$REPLAY" --start "$start" --frames "$STREAM_FRAMES" \
      --samples "$SAMPLES" --codec "$codec" --linger-ms 2000 >/dev/null 2>"$DIR/logs/stream.last" || rc=$?
    # "neurosym stream: 10 frames published on neurosym/v1/observe/X, 18 forecasts and 0 errors received"
    line=$(grep 'frames published' "$DIR/logs/stream.last" | sed 's/.*stream: \([0-9]*\) frames.*, \([0-9]*\) forecasts and \([0-9]*\) errors.*/\1,\2,\3/' || true)
    [ -n "$line" ] || { line=",,"; cat "$DIR/logs/stream.last" >>"$DIR/logs/stream-failed.log"; }
    echo "$n,$(( $(date +%s) - T0 )),$codec,$start,$line,$rc" >>"$DIR/streams.csv"
  done
}

# drop N SRC: installs SRC as default.safetensors in replica N's folder the trainer's way.
drop() {
  cp "$2" "$DIR/s$1/models/default.safetensors.tmp"
  mv "$DIR/s$1/models/default.safetensors.tmp" "$DIR/s$1/models/default.safetensors"
}
swapper() {
  local k=0 src
  while [ $(( T0 + (k + 1) * SWAP_S )) -le $(( END - 15 )) ]; do
    sleep_until $(( T0 + (k + 1) * SWAP_S ))
    src=${MODELS[$(( k % ${#MODELS[@]} ))]}
    k=$((k + 1))
    drop 1 "$src"; drop 2 "$src"
    echo "$k,$(( $(date +%s) - T0 )),${src#"$ROOT"/}" >>"$DIR/swaps.csv"
  done
}

sampler() {
  local j=0
  while [ $(( T0 + j * SAMPLE_S )) -lt "$END" ]; do
    sleep_until $(( T0 + j * SAMPLE_S ))
    sample load
    j=$((j + 1))
  done
}

# ---- the soak ----
echo "lane,run,end_s,duration_s,rc,file" >"$DIR/runs.csv"
echo "n,end_s,codec,start_frame,frames,forecasts,errors,rc" >"$DIR/streams.csv"
echo "swap,t_s,file" >"$DIR/swaps.csv"
T0=$(date +%s)
END=$((T0 + DURATION))
START_UTC=$(date -u +%Y-%m-%dT%H:%MZ)
for l in $(seq 1 "$LANES"); do
  r=$(( RATE / LANES + (l <= RATE % LANES ? 1 : 0) ))
  first=$(( RUN_S - (l - 1) * RUN_S / LANES ))
  lane "$l" "$r" "$first" &
  BG+=($!)
done
streamer & BG+=($!)
swapper & BG+=($!)
sampler & BG+=($!)
for p in "${BG[@]}"; do wait "$p" || log "background job $p exited $?"; done
BG=()
log "load over; waiting up to $((IDLE_TIMEOUT_S + 30)) s for the replicas to drop the idle streams"

# ---- after the load: the streams idle out, every client is gone ----
deadline=$((SECONDS + IDLE_TIMEOUT_S + 30))
while :; do
  held=$(client stats --format json 2>/dev/null | jq '[.[].streams.streams] | add // 0' 2>/dev/null || echo "?")
  [ "$held" != 0 ] || break
  [ "$SECONDS" -lt "$deadline" ] || { log "streams still held: $held"; break; }
  sleep 5
done
sleep 5
sample idle
FINAL_STATS=$(client stats --format json 2>/dev/null || echo '[]')
LOAD_AT_END="$(cut -d' ' -f1-3 /proc/loadavg)"

# ---- verdict ----
FAILED=0
NOTES=()
fail() { FAILED=1; NOTES+=("FAIL: $*"); log "FAIL: $*"; }

for name in router s1 s2; do
  if [ ! -d "/proc/${PID[$name]}" ]; then fail "$name (pid ${PID[$name]}) is not running at the end"; fi
done

# Load runs.
runs=0 sent=0 ok=0 failed=0 lost=0 retried=0 retried_na=0 bad_runs=0 p99max=0 maxmax=0 p50s=()
declare -A CODES=()
while IFS=, read -r l n _end dur rc file; do
  [ "$l" = lane ] && continue
  runs=$((runs + 1))
  f="$DIR/runs/$file"
  if ! jq -e '.sent' "$f" >/dev/null 2>&1; then
    bad_runs=$((bad_runs + 1)); fail "load run $file (lane $l, run $n) left no report (exit $rc; logs/load-l$l.log)"; continue
  fi
  s=$(jq .sent "$f"); o=$(jq .ok "$f"); lo=$(jq '.errors.lost // 0' "$f")
  fa=$(jq '[.errors | to_entries[] | select(.key != "lost") | .value] | add // 0' "$f")
  [ $((o + fa + lo)) -eq "$s" ] || fail "load run $file: books do not balance (ok $o + failed $fa + lost $lo != sent $s)"
  [ "$lo" -eq 0 ] || fail "load run $file: lost $lo"
  sent=$((sent + s)); ok=$((ok + o)); failed=$((failed + fa)); lost=$((lost + lo))
  if jq -e 'has("retried")' "$f" >/dev/null; then retried=$((retried + $(jq .retried "$f"))); else retried_na=1; fi
  while IFS=' ' read -r code cnt; do
    [ -n "$code" ] && CODES[$code]=$(( ${CODES[$code]:-0} + cnt ))
  done < <(jq -r '.errors | to_entries[] | select(.key != "lost") | "\(.key) \(.value)"' "$f")
  p99=$(jq '.latency_us.p99 // 0' "$f"); mx=$(jq '.latency_us.max // 0' "$f")
  p50s+=("$(jq '.latency_us.p50 // 0' "$f")")
  [ "$p99" -le "$p99max" ] || p99max=$p99
  [ "$mx" -le "$maxmax" ] || maxmax=$mx
done <"$DIR/runs.csv"
[ "$runs" -gt 0 ] || fail "no load run"
[ "$retried_na" -eq 0 ] || retried="n/a"   # a load tester that does not count retries
codes="none"
if [ "${#CODES[@]}" -gt 0 ]; then codes=$(for c in "${!CODES[@]}"; do printf '%s %s, ' "$c" "${CODES[$c]}"; done); codes=${codes%, }; fi
if [ "$sent" -gt 0 ] && [ $((failed * 1000000)) -gt $((MAX_FAILED_PPM * sent)) ]; then
  fail "load: $failed failed of $sent sent (more than $MAX_FAILED_PPM per million): $codes"
fi
p50med=$(printf '%s\n' "${p50s[@]:-0}" | sort -n | awk '{ a[NR] = $1 } END { print a[int((NR + 1) / 2)] + 0 }')

# Streams: what the clients published, what each replica saw.
n_streams=0 published=0 s_bad=0
while IFS=, read -r n _end _codec _start frames _fc errs rc; do
  [ "$n" = n ] && continue
  n_streams=$((n_streams + 1))
  if [ -z "$frames" ]; then s_bad=$((s_bad + 1)); fail "stream client $n did not run (exit $rc; logs/stream-failed.log)"; continue; fi
  published=$((published + frames))
  [ "$errs" -eq 0 ] || fail "stream client $n received $errs error replies"
done <"$DIR/streams.csv"
STREAM_ROWS=()
acc_all=0 exp_all=0
for name in s1 s2; do
  st=$(jq -c --arg z "${ZID[$name]}" '.[] | select(.zid == $z) | .streams' <<<"$FINAL_STATS" 2>/dev/null || true)
  if [ -z "$st" ]; then fail "$name gave no stats at the end"; continue; fi
  rcv=$(jq .frames.received <<<"$st"); acc=$(jq .frames.accepted <<<"$st")
  rej=$(jq .frames.rejected <<<"$st"); drp=$(jq .frames.dropped <<<"$st")
  fok=$(jq .forecasts.ok <<<"$st"); ferr=$(jq '[.forecasts | to_entries[] | select(.key != "ok") | .value] | add // 0' <<<"$st")
  fdrop=$(jq .forecasts_dropped <<<"$st"); held=$(jq .streams <<<"$st"); exp=$(jq .streams_expired <<<"$st")
  els=$(jq '.frames.elsewhere // 0' <<<"$st")
  acc_all=$((acc_all + acc)); exp_all=$((exp_all + exp))
  [ "$rcv" -eq "$published" ] || fail "$name received $rcv stream frames of $published published"
  [ $((acc + els)) -eq "$rcv" ] || fail "$name: accepted $acc + left to the other $els != $rcv received"
  [ "$rej" -eq 0 ] && [ "$drp" -eq 0 ] || fail "$name rejected $rej and dropped $drp stream frames"
  [ $((fok + ferr + fdrop)) -eq "$acc" ] || fail "$name: forecasts $fok + errors $ferr + superseded $fdrop != $acc frames accepted"
  [ "$held" -eq 0 ] || fail "$name still holds $held streams after the idle timeout"
  STREAM_ROWS+=("| $name | $rcv | $acc | $els | $fok | $fdrop | $ferr | $exp | $held |")
done
# Each stream has one owner (docs/protocol.md, section 17): every frame accepted once, every
# stream expired once, over both replicas.
[ "$acc_all" -eq "$published" ] || fail "the replicas accepted $acc_all stream frames of $published published (each once)"
[ "$exp_all" -eq "$((n_streams - s_bad))" ] || fail "the replicas expired $exp_all streams of $((n_streams - s_bad)) opened"

# Model swaps: each loaded by both replicas, nothing rejected.
swaps=$(( $(wc -l <"$DIR/swaps.csv") - 1 ))
SWAP_ROWS=()
for name in s1 s2; do
  loads=$(grep -c 'model loaded.*model=default ' "$DIR/logs/$name.log" || true)
  rejected=$(grep -c 'model file rejected' "$DIR/logs/$name.log" || true)
  [ "$loads" -eq $((swaps + 1)) ] || fail "$name loaded default $loads times (expected 1 + $swaps swaps)"
  [ "$rejected" -eq 0 ] || fail "$name rejected $rejected model files"
  SWAP_ROWS+=("$name $loads times, $rejected files rejected")
done

# After the load: only the replicas' sessions at the router, one link per replica.
idle_sess=$(awk -F, '$3 == "idle" && $4 == "router" { print $10 }' "$CSV")
[ "$idle_sess" = 2 ] || fail "after the load the router holds ${idle_sess:-?} sessions (expected the 2 replicas')"
for name in s1 s2; do
  v=$(awk -F, -v p="$name" '$3 == "idle" && $4 == p { print $9 }' "$CSV")
  [ "$v" = 1 ] || fail "after the load $name holds ${v:-?} TCP connections (expected 1, to the router)"
done

# Growth after the warm-up.
# vals PROC COL: the load-phase values after the warm-up, in time order (empty cells skipped).
vals() { awk -F, -v p="$1" -v c="$2" -v w="$WARMUP_S" 'NR > 1 && $3 == "load" && $4 == p && $1 >= w && $c != "" { print $c }' "$CSV"; }
median() { sort -n | awk '{ a[NR] = $1 } END { if (NR == 0) print ""; else if (NR % 2) print a[(NR + 1) / 2]; else print (a[NR / 2] + a[NR / 2 + 1]) / 2 }'; }
slope_h() { awk -F, -v p="$1" -v c="$2" -v w="$WARMUP_S" 'NR > 1 && $3 == "load" && $4 == p && $1 >= w && $c != "" {
    n++; x = $1 / 3600; sx += x; sy += $c; sxx += x * x; sxy += x * $c }
    END { d = n * sxx - sx * sx; if (n < 2 || d == 0) print 0; else printf "%.2f", (n * sxy - sx * sy) / d }' "$CSV"; }
GROWTH_ROWS=()
for name in router s1 s2; do
  for m in rss_kib:6 fds:7 threads:8 sessions:10 streams:11; do
    metric=${m%%:*} col=${m##*:}
    [ "$metric" = streams ] && [ "$name" = router ] && continue
    mapfile -t v < <(vals "$name" "$col")
    cnt=${#v[@]}
    win=$(( (cnt + 9) / 10 )); [ "$win" -ge 3 ] || win=3
    if [ "$cnt" -lt $((2 * win)) ]; then fail "$name $metric: $cnt samples after the warm-up, too few"; continue; fi
    first=$(printf '%s\n' "${v[@]:0:win}" | median)
    last=$(printf '%s\n' "${v[@]: -win}" | median)
    growth=$(awk -v a="$first" -v b="$last" 'BEGIN { print b - a }')
    slope=$(slope_h "$name" "$col")
    case $metric in
      rss_kib) bound=$(awk -v f="$first" -v m="$RSS_MIB" -v p="$RSS_PCT" 'BEGIN { b = m * 1024; q = f * p / 100; print (q > b ? q : b) }')
               shown="$(awk -v a="$first" -v b="$last" -v g="$growth" -v s="$slope" -v B="$bound" 'BEGIN { printf "%.1f | %.1f | %+.1f | %.1f | %+.1f", a/1024, b/1024, g/1024, B/1024, s/1024 }')";;
      fds) bound=$FDS_MAX;; threads) bound=$THREADS_MAX;; sessions) bound=$SESSIONS_MAX;; streams) bound=$STREAMS_MAX;;
    esac
    [ "$metric" = rss_kib ] || shown="$first | $last | $(awk -v g="$growth" 'BEGIN { printf "%+g", g }') | $bound | $(awk -v s="$slope" 'BEGIN { printf "%+.2f", s }')"
    verdict=PASS
    if awk -v g="$growth" -v b="$bound" 'BEGIN { exit !(g > b) }'; then verdict=FAIL; fail "$name $metric grew by $growth (bound $bound)"; fi
    label=$metric; [ "$metric" = rss_kib ] && label="RSS, MiB"
    GROWTH_ROWS+=("| $name | $label | $shown | $verdict |")
  done
done

# ---- report ----
{
  echo "Soak ($START_UTC, $(( DURATION / 60 )) min of load; scripts/soak.sh): zenohd + 2 replicas on loopback (client mode,"
  echo "--workers 1 each, deploy/ configs); capacity ${CAPACITY}/s measured first (closed loop, 16 in flight,"
  echo "N = $AGENTS, K = $SAMPLES, the default model), then ${RATE}/s open loop (SOAK_LOAD $LOAD_PCT %${SOAK_RATE:+, SOAK_RATE}) in $LANES lanes of"
  echo "${RUN_S} s \`neurosym load\` runs (a new client each; one retry, ${TIMEOUT_MS} ms timeout); a stream client every"
  echo "${STREAM_S} s ($STREAM_FRAMES frames, then idle); \`default\` swapped every ${SWAP_S} s; samples every ${SAMPLE_S} s, warm-up ${WARMUP_S} s."
  echo "Load average (1/5/15 min) $LOAD_AT_START at the start, $LOAD_AT_END at the end; the machine's other work"
  echo "shares the cores, so the capacity (and the load) are those under that contention. Zenoh sessions:"
  echo "the router's from its $SESS_SRC, a replica's its established TCP connections."
  echo
  echo "| load | runs | sent | forecasts | failed by code | lost | retried | latency p50 (median of runs) / worst p99 / max, ms |"
  echo "|---|---:|---:|---:|---|---:|---:|---|"
  echo "| $RATE/s | $runs | $sent | $ok | $codes | $lost | $retried | $(awk -v a="$p50med" -v b="$p99max" -v c="$maxmax" 'BEGIN { printf "%.1f / %.0f / %.0f", a/1000, b/1000, c/1000 }') |"
  echo
  echo "Streams: $n_streams clients, $published frames published (each frame reaches both replicas; its stream's owner serves it)."
  echo
  echo "| replica | frames received | accepted | left to the other | forecasts | superseded | errors | streams expired | held after |"
  echo "|---|---:|---:|---:|---:|---:|---:|---:|---:|"
  printf '%s\n' "${STREAM_ROWS[@]}"
  echo
  echo "Model swaps: $swaps; \`default\` loaded by ${SWAP_ROWS[0]}, by ${SWAP_ROWS[1]}."
  echo
  echo "Growth after the warm-up (median of the last window - median of the first; windows of 10 % of the samples, at least 3; slope: least squares, per hour):"
  echo
  echo "| process | series | first window | last window | growth | bound | slope / h | result |"
  echo "|---|---|---:|---:|---:|---:|---:|---|"
  printf '%s\n' "${GROWTH_ROWS[@]}"
  echo
  if [ "$FAILED" -eq 0 ]; then echo "Result: PASS"; else echo "Result: FAIL"; printf -- '- %s\n' "${NOTES[@]}"; fi
} >"$REPORT"
cat "$REPORT"
log "report $REPORT, samples $CSV (plot: scripts/plot-soak.py $CSV docs/img/soak.png)"
exit "$FAILED"
}
