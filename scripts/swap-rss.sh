#!/usr/bin/env bash
# A server's resident memory across model swaps (docs/operations.md, "Soak"): one replica on
# loopback (port 7611, one worker, a models folder holding a copy of the shipped default), an
# open loop of 100 queries/s (N = 10, K = 20) throughout, and `default.safetensors` replaced
# every INTERVAL seconds (a copy as .tmp, then a rename) by the released SGAN ZARA1 checkpoint and
# the shipped default in turn, as the soak does every 10 minutes. Prints the RSS (VmRSS, KiB)
# before the first swap and after each, then the count of `model loaded` log lines.
# Usage: scripts/swap-rss.sh SERVER_BIN [SWAPS (24)] [INTERVAL_S (5)] [ENV=VALUE ...]
#   e.g. scripts/swap-rss.sh target/release/neurosym-server 24 5 MALLOC_ARENA_MAX=1
set -u
cd "$(dirname "$0")/.."
bin=$1; swaps=${2:-24}; every=${3:-5}; shift $(( $# < 3 ? $# : 3 ))
client="$(dirname "$bin")/neurosym"
dir=$(mktemp -d); trap 'rm -rf "$dir"' EXIT
mkdir "$dir/models"; cp models/default.safetensors "$dir/models/"
env "$@" "$bin" -l tcp/127.0.0.1:7611 --models-dir "$dir/models" --workers 1 > "$dir/server.log" 2>&1 &
pid=$!
sleep 4
rss() { awk '/VmRSS/ { print $2 }' "/proc/$pid/status"; }
echo "before $(rss)"
"$client" load -e tcp/127.0.0.1:7611 --rate 100 --duration $((swaps * every + 5)) --agents 10 \
  --samples 20 --format json > "$dir/load.json" 2>/dev/null &
load=$!
for i in $(seq 1 "$swaps"); do
  src=models/default.safetensors
  [ $((i % 2)) = 1 ] && src=data/sgan-released/sgan-20vp-20/zara1_12.safetensors
  cp "$src" "$dir/models/.default.tmp" && mv "$dir/models/.default.tmp" "$dir/models/default.safetensors"
  sleep "$every"
  echo "swap $i $(rss)"
done
wait $load
echo "after load $(rss)"
kill -TERM $pid; wait $pid
echo "loaded $(grep -c 'model loaded' "$dir/server.log")"
echo "load $(jq -c '{sent, ok, errors}' "$dir/load.json")"
