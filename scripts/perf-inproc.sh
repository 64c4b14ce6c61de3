#!/usr/bin/env bash
# The server against the same model in-process, N = 10 (docs/performance.md, "Crowds"; issue 29's
# N = 10 goals), in alternating rounds on the same two cores: in-process, `sgan-compare` with two
# worker threads (each answering one scene per `predict` call, as the server's workers do) for
# SGAN-20VP-20 and the default model on the load tester's own scenes (`neurosym load
# --write-scenes`); then one replica on loopback with the load tester's closed loop (16 in flight)
# on the default model. K = 20, horizon 12, the fast path. Training processes are paused (SIGSTOP)
# and resumed after.
# Usage: scripts/perf-inproc.sh OUT_DIR ROUNDS   (AGENTS=10, SECONDS_PER_RUN=5)
set -eu
cd "$(dirname "$0")/.."
out=$1; rounds=$2
agents=${AGENTS:-10}; secs=${SECONDS_PER_RUN:-5}
mkdir -p "$out"
[ -x /usr/bin/time ] || { echo "perf-inproc: needs GNU time (apt-get install -y time)" >&2; exit 2; }
cargo build --release -q -p neurosym-server -p neurosym-client
CARGO_TARGET_DIR=target cargo build --release -q --manifest-path bench/sgan-compare/Cargo.toml
target/release/neurosym load --agents "$agents" --scenes 64 --write-scenes "$out/snapshots.json"
python3 - "$out/snapshots.json" "$out/scenes.json" <<'PY'
import json, sys
snaps = json.load(open(sys.argv[1]))
frames = lambda s: [[[a["history"][t]["x"], a["history"][t]["y"]] for a in s["agents"]]
                    for t in range(len(s["agents"][0]["history"]))]
json.dump({"samples": 20, "horizon": 12, "obs_len": 8, "scenes": [frames(s) for s in snaps]},
          open(sys.argv[2], "w"))
PY
sgan="${NEUROSYM_DATA:-data}/sgan-released/sgan-20vp-20/zara1_12.safetensors"
. scripts/ab-servers.sh
trainers_pause
trap trainers_resume EXIT
for r in $(seq 1 "$rounds"); do
  target/release/sgan-compare "$sgan" "$out/scenes.json" 2 "$secs" fast sgan > "$out/sgan-r$r.json"
  target/release/sgan-compare models/default.safetensors "$out/scenes.json" 2 "$secs" fast neurosym \
    > "$out/default-r$r.json"
  target/release/neurosym-server -l tcp/127.0.0.1:7447 > "$out/server-r$r.log" 2>&1 & srv=$!
  sleep 5
  cpu0=$(awk '{print $14 + $15}' "/proc/$srv/stat")
  /usr/bin/time -f '%U %S %e' -o "$out/load-r$r.time" \
    target/release/neurosym load --format json --duration "$secs" --warmup 1 --agents "$agents" \
    --concurrency 16 --samples 20 > "$out/server-r$r.json"
  echo "$(( $(awk '{print $14 + $15}' "/proc/$srv/stat") - cpu0 )) $(getconf CLK_TCK)" > "$out/server-r$r.cpu"
  kill -TERM $srv; wait $srv || true
done
python3 - "$out" "$rounds" <<'PY'
import json, statistics, sys
out, rounds = sys.argv[1], int(sys.argv[2])
rd = lambda name: [json.load(open(f"{out}/{name}-r{r}.json")) for r in range(1, rounds + 1)]
sg, de, sv = rd("sgan"), rd("default"), rd("server")
med = lambda xs: statistics.median(xs)
print("| round | SGAN-20VP-20 in-process | default in-process | default through the server | server / in-process | default GFLOP/s / SGAN's |")
print("|---|---:|---:|---:|---:|---:|")
for i, (s, d, v) in enumerate(zip(sg, de, sv), 1):
    print(f"| {i} | {s['scenes_per_s']:,.0f} scenes/s ({s['gflop_per_s']:.1f} GFLOP/s) "
          f"| {d['scenes_per_s']:,.0f} ({d['gflop_per_s']:.1f}) | {v['throughput_per_s']:,.0f} "
          f"| {v['throughput_per_s'] / d['scenes_per_s']:.0%} | {d['gflop_per_s'] / s['gflop_per_s']:.0%} |")
def cpu(r):  # the server's and the load tester's CPU seconds per wall second of the load run
    u, sy, wall = map(float, open(f"{out}/load-r{r}.time").read().split()[-3:])
    ticks, hz = map(float, open(f"{out}/server-r{r}.cpu").read().split())
    return ticks / hz / wall, (u + sy) / wall
cores = [cpu(r) for r in range(1, rounds + 1)]
print("\n| round | server's cores | load tester's cores | server, scenes per core-second | in-process, per core-second |")
print("|---|---:|---:|---:|---:|")
for i, ((c_s, c_l), d, v) in enumerate(zip(cores, de, sv), 1):
    print(f"| {i} | {c_s:.2f} | {c_l:.2f} | {v['throughput_per_s'] / c_s:,.0f} | {d['scenes_per_s'] / 2:,.0f} |")
ratio = med([v["throughput_per_s"] / d["scenes_per_s"] for d, v in zip(de, sv)])
flops = med([d["gflop_per_s"] / s["gflop_per_s"] for s, d in zip(sg, de)])
print(f"\nmedians: server / in-process {ratio:.0%}; default GFLOP/s / SGAN-20VP-20's {flops:.0%}; "
      f"MFLOP per scene {sg[0]['mflop_per_scene']:.2f} (SGAN) and {de[0]['mflop_per_scene']:.2f} (default)")
PY
