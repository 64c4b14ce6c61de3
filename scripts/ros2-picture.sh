#!/usr/bin/env bash
# The picture of docs/ros2.md: a ZARA1 test sequence (frames START.., 10 at 0.4 s) replayed as
# TrackedObjects by the independent rmw_zenoh node (tests/ros2/rmw_node.py) to a server with the
# ROS 2 interface on (the shipped default model, 6 paths per person, seed 7), and the MarkerArray
# it publishes drawn by `neurosym-train plot-ros2`.
# Usage: scripts/ros2-picture.sh [OUT.png] [START]   (needs target/release/neurosym-server and
# neurosym-train, and tests/ros2/requirements.txt installed)
set -euo pipefail
cd "$(dirname "$0")/.."
out="${1:-docs/img/ros2-markers.png}"
start="${2:-190}"
work="$(mktemp -d)"
trap 'kill $srv 2>/dev/null || true; rm -rf "$work"' EXIT
python3 - "$start" >"$work/frames.json" <<'PY'
import json, sys
start = int(sys.argv[1])
rows = [l.split() for l in open('data/eth_ucy/zara1/test/crowds_zara01.txt')]
frames = {}
for f, p, x, y in rows:
    f = int(float(f))
    if start <= f < start + 100:
        frames.setdefault(f, []).append({'id': f'{int(float(p)):032x}', 'x': float(x), 'y': float(y)})
out = [{'stamp': (f - start) / 25.0, 'frame_id': 'map', 'type': 'tracked', 'objects': objs}
       for f, objs in sorted(frames.items())]
print(json.dumps(out))
PY
printf '[ros2]\nenabled = true\nseed = 7\n' >"$work/server.toml"
target/release/neurosym-server -l tcp/127.0.0.1:7477 --serve-config "$work/server.toml" >"$work/server.log" 2>&1 &
srv=$!
sleep 4
python3 tests/ros2/rmw_node.py run --connect tcp/127.0.0.1:7477 --frames "$work/frames.json" \
  --rate-hz 10 --linger-s 3 >"$work/received.jsonl"
mkdir -p "$(dirname "$out")"
target/release/neurosym-train plot-ros2 --input "$work/received.jsonl" --out "$out" \
  --caption "ZARA1 test, frames $start.., replayed as TrackedObjects; model default, 6 paths per person"
echo "wrote $out"
