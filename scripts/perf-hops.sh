#!/usr/bin/env bash
# Old build vs new build, alternating, on the same 2 cores (docs/performance.md, "Hops per query"):
# per run the load tester's throughput and latency, the CPU of each process, and the context
# switches per answered query of every thread of the server and of the load tester (from
# /proc/<pid>/task/*/status, over the middle of the run). Training processes
# (neurosym-train... train) are paused with SIGSTOP for the window and resumed on exit (trap).
# Usage: scripts/perf-hops.sh OLD_BIN_DIR NEW_BIN_DIR [OUT_DIR] [ROUNDS] -- LOAD_ARGS...
#   (each dir holds neurosym-server and neurosym). VARIANTS (default "old new") names the
#   variants run per round: old, new, and new-t1 (the new build, load tester on one tokio worker:
#   TOKIO_WORKER_THREADS=1). Examples:
#   scripts/perf-hops.sh /tmp/old target/release /tmp/hops 3 -- --concurrency 32 --duration 8 --warmup 1
#   VARIANTS="old new" scripts/perf-hops.sh /tmp/old target/release /tmp/hops50 2 -- --rate 700 --duration 10 --warmup 2
set -u
cd "$(dirname "$0")/.."
old=$1 new=$2 out=${3:-/tmp/neurosym-hops} rounds=${4:-3}
shift 4
[ "${1:-}" = "--" ] && shift
mkdir -p "$out"
export RAYON_NUM_THREADS=1
pids=$(pgrep -f " train (sgan|darnn) " | tr '\n' ' ')
echo "pausing trainers: ${pids:-none}"
[ -n "$pids" ] && kill -STOP $pids
trap '[ -n "$pids" ] && kill -CONT $pids; echo "resumed trainers"' EXIT
# Context switches per thread name: "name count" lines.
snap() {
  { grep -H "" /proc/$1/task/*/comm; grep -H ctxt_switches /proc/$1/task/*/status; } 2>/dev/null |
    awk -F: '{split($1, p, "/"); t = p[5]} /comm:/ {c[t] = $2; next} {n[t] += $3}
      END {for (t in n) s[c[t]] += n[t]; for (k in s) print k, s[k]}' | sort
}
ticks() { awk '{print $14+$15}' "/proc/$1/stat"; }
secs() { # KEY DEFAULT ARGS...: the value after KEY in ARGS, else DEFAULT
  local key=$1 default=$2; shift 2
  while [ $# -gt 0 ]; do [ "$1" = "$key" ] && { echo "$2"; return; }; shift; done
  echo "$default"
}
run() { # name
  local name=$1 dir=$new cenv=
  [ "$name" = old ] && dir=$old
  [ "$name" = new-t1 ] && cenv=TOKIO_WORKER_THREADS=1
  "$dir/neurosym-server" -l tcp/127.0.0.1:7447 >"$out/server-$name-$r.log" 2>&1 &
  local srv=$!
  sleep 3
  env $cenv "$dir/neurosym" load --samples 20 --agents 10 --format json "${LOAD[@]}" \
    >"$out/$name-$r.json" 2>>"$out/err.log" &
  local cl=$!
  local w d; w=$(secs --warmup 0 "${LOAD[@]}"); d=$(secs --duration 10 "${LOAD[@]}")
  sleep "$(echo "$w + 1.5" | bc)"
  local t0 c0 s0; t0=$(date +%s.%N); snap $cl >"$out/c0"; snap $srv >"$out/s0"; c0=$(ticks $cl); s0=$(ticks $srv)
  sleep "$(echo "$d - 3" | bc)"
  local t1 c1 s1; t1=$(date +%s.%N); snap $cl >"$out/c1"; snap $srv >"$out/s1"; c1=$(ticks $cl); s1=$(ticks $srv)
  local rss; rss=$(awk '/VmRSS/{print $2}' /proc/$srv/status)
  wait $cl
  kill -TERM $srv; wait $srv
  python3 - "$out" "$name-$r" "$t0" "$t1" "$c0" "$c1" "$s0" "$s1" "$rss" <<'PY'
import json, sys
out, name = sys.argv[1], sys.argv[2]
t0, t1 = float(sys.argv[3]), float(sys.argv[4])
c0, c1, s0, s1, rss = (int(x) for x in sys.argv[5:10])
j = json.load(open(f"{out}/{name}.json"))
q = j["ok_per_s"] * (t1 - t0)
def rd(f): return {l.rsplit(None, 1)[0]: int(l.rsplit(None, 1)[1]) for l in open(f)}
def per_query(a, b):
    A, B = rd(f"{out}/{a}"), rd(f"{out}/{b}")
    d = {k: (B[k] - A.get(k, 0)) / q for k in B}
    return sum(d.values()), " ".join(f"{k} {v:.1f}" for k, v in sorted(d.items()) if v >= 0.05)
srv, srv_parts = per_query("s0", "s1")
cl, cl_parts = per_query("c0", "c1")
l, s = j["latency_us"], j["server"]
errors = sum(j["errors"].values())
row = {"name": name, "ok_per_s": j["ok_per_s"], "p50": l["p50"] / 1e3, "p99": l["p99"] / 1e3,
       "cores_client": (c1 - c0) / 100 / (t1 - t0), "cores_server": (s1 - s0) / 100 / (t1 - t0),
       "ctxt_server": srv, "ctxt_client": cl, "batch": s.get("mean_batch_size", 0),
       "forward_us": s.get("inference_us_mean", 0), "rss_kb": rss, "errors": errors}
json.dump(row, open(f"{out}/{name}.row.json", "w"))
print(f"| {name} | {row['ok_per_s']:.0f} | {row['p50']:.2f} | {row['p99']:.2f} | "
      f"{row['cores_client']:.2f} / {row['cores_server']:.2f} | {srv:.1f} | {cl:.1f} | "
      f"{row['batch']:.1f} | {row['forward_us'] / max(row['batch'], 1):.0f} | {rss // 1024} | {errors or '-'} |")
print(f"  server: {srv_parts}\n  client: {cl_parts}", file=sys.stderr)
PY
}
LOAD=("$@")
echo "load: ${LOAD[*]}"
echo "| run | ok/s | p50 ms | p99 ms | cores client / server | ctxt/query server | ctxt/query client | mean batch | forward µs/scene | RSS MB | errors |"
echo "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|"
for r in $(seq 1 "$rounds"); do
  for v in ${VARIANTS:-old new}; do run "$v"; done
done
python3 - "$out" "$rounds" ${VARIANTS:-old new} <<'PY'
import json, statistics, sys
out, rounds, variants = sys.argv[1], int(sys.argv[2]), sys.argv[3:]
print("\nmedians:\n| variant | ok/s | p50 ms | p99 ms | cores client / server | ctxt/query server | ctxt/query client |")
print("|---|---:|---:|---:|---:|---:|---:|")
for v in variants:
    rows = [json.load(open(f"{out}/{v}-{r}.row.json")) for r in range(1, rounds + 1)]
    m = lambda k: statistics.median(x[k] for x in rows)
    print(f"| {v} | {m('ok_per_s'):.0f} | {m('p50'):.2f} | {m('p99'):.2f} | "
          f"{m('cores_client'):.2f} / {m('cores_server'):.2f} | {m('ctxt_server'):.1f} | {m('ctxt_client'):.1f} |")
PY
