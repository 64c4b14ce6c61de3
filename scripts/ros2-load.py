#!/usr/bin/env python3
"""ROS 2 under load (docs/performance.md, "ROS 2 under load").

ROBOTS independent rmw_zenoh nodes (tests/ros2/rmw_node.py, one process each, namespace
/robot<k>) publish PEOPLE tracked people as TrackedObjects at RATE Hz for DURATION s; the
server (target/release/neurosym-server, the shipped default model, its default paths K and
draws M) forecasts every message and publishes PredictedObjects + MarkerArray in each robot's
namespace. Server and publishers share the machine's cores; training processes are paused
(SIGSTOP) while it runs. Latency: publication (the attachment's wall-clock stamp) to the
PredictedObjects of the same header stamp received by the publishing node.

Usage: scripts/ros2-load.py [--robots 10] [--people 20] [--rate 10] [--duration 30] [--draws M]
                            [--out DIR]
Prints a JSON summary and writes it to OUT/summary.json.
"""
import argparse
import json
import math
import os
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
CLIENT = ROOT / 'tests/ros2/rmw_node.py'
TRACKED = 'perception/object_recognition/tracking/objects'
PREDICTED = 'neurosym/predicted_objects'
MARKERS = 'neurosym/markers'


def frames(robot, people, rate, duration):
    """People walking straight lines at 0.8-1.6 m/s, one frame per 1/rate s."""
    out = []
    for i in range(int(rate * duration)):
        t = i / rate
        objects = []
        for k in range(people):
            angle = 2 * math.pi * k / people
            speed = 0.8 + 0.8 * ((k * 7 + robot) % 10) / 10
            objects.append({'id': f'{robot:08x}{k:024x}', 'x': 10 * math.cos(angle) + speed * math.cos(angle + 2) * t,
                            'y': 10 * math.sin(angle) + speed * math.sin(angle + 2) * t})
        out.append({'stamp': 1000.0 + t, 'frame_id': 'map', 'type': 'tracked', 'objects': objects})
    return out


def server_config(robots, draws, path):
    namespaces = ', '.join(f'"/robot{r}"' for r in range(robots))
    modes = f'[modes]\ndraws = {draws}\n' if draws else ''
    path.write_text(modes + f'''[ros2]
enabled = true
robot_namespaces = [{namespaces}]
tracked_objects_topic = "{TRACKED}"
people_topic = ""
predicted_objects_topic = "{PREDICTED}"
markers_topic = "{MARKERS}"
''')


def percentile(values, q):
    values = sorted(values)
    if not values:
        return None
    return values[min(len(values) - 1, math.ceil(q * len(values)) - 1)]


def main():
    ap = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    ap.add_argument('--robots', type=int, default=10)
    ap.add_argument('--people', type=int, default=20)
    ap.add_argument('--rate', type=float, default=10.0)
    ap.add_argument('--duration', type=float, default=30.0)
    ap.add_argument('--draws', type=int, default=None, help='[modes] draws M (default: the server\'s)')
    ap.add_argument('--endpoint', default='tcp/127.0.0.1:7457')
    ap.add_argument('--out', default=tempfile.mkdtemp(prefix='neurosym-ros2-load-'))
    ap.add_argument('--python', default=sys.executable)
    args = ap.parse_args()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    trainers = subprocess.run(['pgrep', '-f', ' train (sgan|darnn) '], capture_output=True, text=True).stdout.split()
    for pid in trainers:
        os.kill(int(pid), signal.SIGSTOP)
    server = None
    try:
        server_config(args.robots, args.draws, out / 'server.toml')
        env = dict(os.environ, RAYON_NUM_THREADS='1')
        server = subprocess.Popen([str(ROOT / 'target/release/neurosym-server'), '-l', args.endpoint,
                                   '--serve-config', str(out / 'server.toml')],
                                  cwd=ROOT, env=env, stdout=open(out / 'server.log', 'w'), stderr=subprocess.STDOUT)
        time.sleep(4)
        nodes = []
        for r in range(args.robots):
            (out / f'frames-{r}.json').write_text(json.dumps(frames(r, args.people, args.rate, args.duration)))
            cmd = [args.python, str(CLIENT), 'run', '--connect', args.endpoint, '--namespace', f'/robot{r}',
                   '--node-name', f'tracker{r}', '--tracked-topic', TRACKED, '--predicted-topic', PREDICTED,
                   '--markers-topic', MARKERS, '--frames', str(out / f'frames-{r}.json'),
                   '--rate-hz', str(args.rate), '--settle-s', '2', '--linger-s', '2']
            nodes.append(subprocess.Popen(cmd, stdout=open(out / f'node-{r}.out', 'w'),
                                          stderr=open(out / f'node-{r}.err', 'w')))
        for n in nodes:
            n.wait()
        stats = subprocess.run([str(ROOT / 'target/release/neurosym'), 'stats', '--format', 'json',
                                '-e', args.endpoint, '--no-multicast-scouting'],
                               capture_output=True, text=True, cwd=ROOT).stdout
    finally:
        if server:
            server.send_signal(signal.SIGTERM)
            server.wait()
        for pid in trainers:
            os.kill(int(pid), signal.SIGCONT)
    latencies, sent, received = [], 0, 0
    for r in range(args.robots):
        published = {}
        for line in open(out / f'node-{r}.err'):
            if line.startswith('{'):
                p = json.loads(line)
                published[round(p['stamp'], 6)] = p['ns']
        sent += len(published)
        for line in open(out / f'node-{r}.out'):
            m = json.loads(line)
            if m['type'] != 'PredictedObjects' or m['msg'] is None:
                continue
            received += 1
            s = m['msg']['header']['stamp']
            stamp = round(s['sec'] + s['nanosec'] / 1e9, 6)
            if stamp in published:
                latencies.append((m['received_ns'] - published[stamp]) / 1e6)
    stats = json.loads(stats)
    ros2 = stats[0]['ros2'] if isinstance(stats, list) else stats['ros2']
    summary = {
        'robots': args.robots, 'people': args.people, 'draws': args.draws or 'default', 'rate_hz': args.rate, 'duration_s': args.duration,
        'cpu': next((l.split(':', 1)[1].strip() for l in open('/proc/cpuinfo') if l.startswith('model name')), ''),
        'cores': os.cpu_count(), 'sent': sent, 'predicted_received': received,
        'latency_ms': {'p50': percentile(latencies, 0.5), 'p99': percentile(latencies, 0.99),
                       'max': max(latencies) if latencies else None, 'n': len(latencies)},
        'server': {'messages': ros2['messages'], 'forecasts': ros2['forecasts'],
                   'forecasts_dropped': ros2['forecasts_dropped'], 'latency_us': ros2['latency_us']},
    }
    (out / 'summary.json').write_text(json.dumps(summary, indent=2))
    print(json.dumps(summary, indent=2))


if __name__ == '__main__':
    main()
